/* An independent FMI 2.0 co-simulation master in C against the official headers
 * (tests/fmi2/headers, FMI 2.0.5): dlopen()s binaries/linux64/otm_footing.so of an unzipped FMU,
 * resolves every co-simulation function, instantiates, steps a settlement ramp and prints
 * "t,settlement,reaction" with 17 significant digits; checks a call in the wrong state.
 * usage: c_master UNZIPPED_DIR GUID RESOURCE_URI */
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    va_list ap;
    (void)env;
    fprintf(stderr, "[%s %d %s] ", name, (int)status, category);
    va_start(ap, message);
    vfprintf(stderr, message, ap);
    va_end(ap);
    fputc('\n', stderr);
}

#define LOAD(T, name)                                                   \
    T *name = (T *)dlsym(lib, #name);                                   \
    if (!name) { fprintf(stderr, "missing symbol %s\n", #name); return 2; } \
    n_symbols++;

int main(int argc, char **argv) {
    char so[4096];
    struct timespec t0, t1;
    int n_symbols = 0, k;
    if (argc != 4) { fprintf(stderr, "usage: c_master DIR GUID URI\n"); return 2; }
    snprintf(so, sizeof so, "%s/binaries/linux64/otm_footing.so", argv[1]);
    clock_gettime(CLOCK_MONOTONIC, &t0);
    void *lib = dlopen(so, RTLD_NOW | RTLD_LOCAL);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    if (!lib) { fprintf(stderr, "dlopen: %s\n", dlerror()); return 2; }
    fprintf(stderr, "dlopen took %.3f ms\n", (t1.tv_sec - t0.tv_sec) * 1e3 + (t1.tv_nsec - t0.tv_nsec) * 1e-6);

    LOAD(fmi2GetTypesPlatformTYPE, fmi2GetTypesPlatform)
    LOAD(fmi2GetVersionTYPE, fmi2GetVersion)
    LOAD(fmi2SetDebugLoggingTYPE, fmi2SetDebugLogging)
    LOAD(fmi2InstantiateTYPE, fmi2Instantiate)
    LOAD(fmi2FreeInstanceTYPE, fmi2FreeInstance)
    LOAD(fmi2SetupExperimentTYPE, fmi2SetupExperiment)
    LOAD(fmi2EnterInitializationModeTYPE, fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationModeTYPE, fmi2ExitInitializationMode)
    LOAD(fmi2TerminateTYPE, fmi2Terminate)
    LOAD(fmi2ResetTYPE, fmi2Reset)
    LOAD(fmi2GetRealTYPE, fmi2GetReal)
    LOAD(fmi2GetIntegerTYPE, fmi2GetInteger)
    LOAD(fmi2GetBooleanTYPE, fmi2GetBoolean)
    LOAD(fmi2GetStringTYPE, fmi2GetString)
    LOAD(fmi2SetRealTYPE, fmi2SetReal)
    LOAD(fmi2SetIntegerTYPE, fmi2SetInteger)
    LOAD(fmi2SetBooleanTYPE, fmi2SetBoolean)
    LOAD(fmi2SetStringTYPE, fmi2SetString)
    LOAD(fmi2GetFMUstateTYPE, fmi2GetFMUstate)
    LOAD(fmi2SetFMUstateTYPE, fmi2SetFMUstate)
    LOAD(fmi2FreeFMUstateTYPE, fmi2FreeFMUstate)
    LOAD(fmi2SerializedFMUstateSizeTYPE, fmi2SerializedFMUstateSize)
    LOAD(fmi2SerializeFMUstateTYPE, fmi2SerializeFMUstate)
    LOAD(fmi2DeSerializeFMUstateTYPE, fmi2DeSerializeFMUstate)
    LOAD(fmi2GetDirectionalDerivativeTYPE, fmi2GetDirectionalDerivative)
    LOAD(fmi2SetRealInputDerivativesTYPE, fmi2SetRealInputDerivatives)
    LOAD(fmi2GetRealOutputDerivativesTYPE, fmi2GetRealOutputDerivatives)
    LOAD(fmi2DoStepTYPE, fmi2DoStep)
    LOAD(fmi2CancelStepTYPE, fmi2CancelStep)
    LOAD(fmi2GetStatusTYPE, fmi2GetStatus)
    LOAD(fmi2GetRealStatusTYPE, fmi2GetRealStatus)
    LOAD(fmi2GetIntegerStatusTYPE, fmi2GetIntegerStatus)
    LOAD(fmi2GetBooleanStatusTYPE, fmi2GetBooleanStatus)
    LOAD(fmi2GetStringStatusTYPE, fmi2GetStringStatus)
    fprintf(stderr, "resolved %d functions; platform %s, version %s\n", n_symbols, fmi2GetTypesPlatform(),
            fmi2GetVersion());
    if (strcmp(fmi2GetTypesPlatform(), fmi2TypesPlatform) != 0) return 3;

    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("c_master", fmi2CoSimulation, argv[2], argv[3], &cb, fmi2False, fmi2False);
    if (!c) { fprintf(stderr, "fmi2Instantiate returned NULL\n"); return 3; }
    /* Wrong state: a step before initialisation is fmi2Error; reset brings it back. */
    if (fmi2DoStep(c, 0.0, 0.01, fmi2True) != fmi2Error) { fprintf(stderr, "doStep before init not refused\n"); return 4; }
    if (fmi2Reset(c) != fmi2OK) return 4;
    const fmi2ValueReference vr_div = 200, vr_u = 1, vr_r = 10, vr_scene = 300;
    const fmi2Integer div = 8;
    fmi2String scene = "footing_dp";
    if (fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) != fmi2OK) return 5;
    if (fmi2SetInteger(c, &vr_div, 1, &div) != fmi2OK) return 5;
    if (fmi2SetString(c, &vr_scene, 1, &scene) != fmi2OK) return 5;
    if (fmi2EnterInitializationMode(c) != fmi2OK) return 5;
    if (fmi2ExitInitializationMode(c) != fmi2OK) return 5;
    double t = 0.0, h = 0.01;
    printf("t_start,h,settlement,reaction\n");
    for (k = 0; k < 20; k++) {
        fmi2Real u = 0.002 * (k + 1), r;
        if (fmi2SetReal(c, &vr_u, 1, &u) != fmi2OK) return 6;
        if (fmi2DoStep(c, t, h, fmi2True) != fmi2OK) return 6;
        if (fmi2GetReal(c, &vr_r, 1, &r) != fmi2OK) return 6;
        printf("%.17g,%.17g,%.17g,%.17g\n", t, h, u, r);
        t += h;
    }
    if (fmi2Terminate(c) != fmi2OK) return 7;
    fmi2FreeInstance(c);
    dlclose(lib);
    return 0;
}
