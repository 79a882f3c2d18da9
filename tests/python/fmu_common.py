"""What the fmpy test scripts share: an FMU instance whose logger keeps its messages."""

import ctypes

import fmpy
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
)
from fmpy.logging import addLoggerProxy


def instantiate(md, unzip, name, messages):
    """A co-simulation slave `name` of the unpacked FMU, instantiated with logging on; every
    message goes to `messages` as (status, category, text). Returns (slave, callbacks): keep the
    callbacks alive as long as the slave."""
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)

    def log(env, iname, status, category, message):
        messages.append((status, category.decode(), message.decode()))

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(log)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
    addLoggerProxy(ctypes.byref(cb))
    fmu.instantiate(callbacks=cb, loggingOn=True)
    return fmu, cb
