"""The otm_footing FMU with the bridge (and the lean one) through fmpy (run by tests/tests/fmu_bridge.rs).

    python fmu_bridge.py stream FMU SCENE OUT RUN RRD N H
        one run with output.zenoh_key = RUN and output.rerun = RRD on the scene file SCENE, N steps
        of H seconds (stop time N*H); writes OUT/steps.json: [[time, step reaction read by fmpy]...]
    python fmu_bridge.py cycles FMU SCENE OUT CYCLES
        CYCLES instantiate / initialise / step / terminate / free cycles in this process, each with
        Zenoh, MCAP and Rerun on; prints JSON {"before": threads, "after": [threads after each free],
        "mapped": [library still mapped after each free], "names": thread names left after the last,
        "left": [{"cycle", "names", "threads_2s_later"} for each cycle whose free left a thread]}
    python fmu_bridge.py lean FMU
        the lean FMU asked for an MCAP file: prints JSON {"status": ..., "errors": [...]}

Threads are counted in /proc/self/task.
"""

import json
import os
import sys
import time
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException

from fmu_common import instantiate


def threads():
    return len(os.listdir("/proc/self/task"))


def thread_names():
    names = []
    for t in os.listdir("/proc/self/task"):
        try:
            names.append(Path(f"/proc/self/task/{t}/comm").read_text().strip())
        except OSError:
            pass
    return sorted(names)


def mapped(name):
    return any(name in line for line in Path("/proc/self/maps").read_text().splitlines())


class Instance:
    def __init__(self, md, unzip, name):
        self.messages = []
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.fmu, self._cb = instantiate(md, unzip, name, self.messages)

    def init(self, params, stop=None):
        f = self.fmu
        f.setupExperiment(startTime=0.0, stopTime=stop)
        for k, v in params.items():
            if isinstance(v, str):
                f.setString([self.vr[k]], [v])
            else:
                f.setInteger([self.vr[k]], [v])
        f.enterInitializationMode()
        f.exitInitializationMode()

    def step(self, t, h, u):
        self.fmu.setReal([self.vr["footing.settlement"]], [u])
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        return self.fmu.getReal([self.vr["footing.reaction"]])[0]

    def errors(self):
        # The footing-coverage warning of a coarse mesh (footing_dp at 8 divisions: two footing
        # nodes) is expected here; anything else is an error of the test.
        return [
            m
            for s, c, m in self.messages
            if c in ("logStatusError", "logStatusWarning") and "acts as a point load" not in m
        ]


def stream(fmu, scene, out, run, rrd, n, h):
    md = read_model_description(fmu)
    unzip = extract(fmu)
    inst = Instance(md, unzip, "stream")
    params = {"scene": scene, "mesh.divisions": 8, "output.zenoh_key": run, "output.rerun": rrd}
    inst.init(params, stop=n * h)
    rows = [[0.0, inst.fmu.getReal([inst.vr["footing.reaction"]])[0]]]
    for k in range(n):
        r = inst.step(k * h, h, 0.004 * (k + 1))
        rows.append([(k + 1) * h, r])
    inst.fmu.terminate()
    inst.fmu.freeInstance()
    assert not inst.errors(), inst.errors()
    Path(out).mkdir(parents=True, exist_ok=True)
    with open(Path(out) / "steps.json", "w") as f:
        json.dump(rows, f)
    print(f"stream: {n} steps, final reaction {rows[-1][1]:.6g} N/m")


def cycles(fmu, scene, out, count):
    md = read_model_description(fmu)
    unzip = extract(fmu)
    Path(out).mkdir(parents=True, exist_ok=True)
    before = threads()
    after, still_mapped, during, left = [], [], [], []
    for i in range(count):
        inst = Instance(md, unzip, f"cycle{i}")
        params = {
            "scene": scene,
            "mesh.divisions": 4,
            "output.zenoh_key": f"cycle{i}",
            "output.mcap": str(Path(out) / f"cycle{i}.mcap"),
            "output.rerun": str(Path(out) / f"cycle{i}.rrd"),
        }
        h = 0.02
        inst.init(params, stop=3 * h)
        for k in range(3):
            inst.step(k * h, h, 0.004 * (k + 1))
        during.append(threads())
        inst.fmu.terminate()
        inst.fmu.freeInstance()
        assert not inst.errors(), inst.errors()
        after.append(threads())
        if after[-1] != before:
            # What is left, and whether it is only late to end.
            time.sleep(2.0)
            left.append({"cycle": i, "names": thread_names(), "threads_2s_later": threads()})
        still_mapped.append(mapped("otm_footing"))
    print(json.dumps({"before": before, "during": during, "after": after, "mapped": still_mapped,
                      "names": thread_names(), "left": left}))


def lean(fmu):
    md = read_model_description(fmu)
    unzip = extract(fmu)
    inst = Instance(md, unzip, "lean")
    status = 0
    try:
        inst.init({"mesh.divisions": 4, "output.mcap": "run.mcap"})
    except FMICallException as e:
        status = e.status
    inst.fmu.freeInstance()
    print(json.dumps({"status": status, "errors": inst.errors(), "mcap_written": Path("run.mcap").exists()}))


if __name__ == "__main__":
    mode = sys.argv[1]
    if mode == "stream":
        stream(sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5], sys.argv[6], int(sys.argv[7]), float(sys.argv[8]))
    elif mode == "cycles":
        cycles(sys.argv[2], sys.argv[3], sys.argv[4], int(sys.argv[5]))
    elif mode == "lean":
        lean(sys.argv[2])
    else:
        raise SystemExit(f"unknown mode {mode}")
