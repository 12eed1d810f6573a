/* A toy FMI 3.0 co-simulation plant whose pedal, engine speed and distance are Float32
 * variables (the vehicle speed is Float64), its selector a UInt8 and its gear an Enumeration
 * (an Int64 to the accessors): in D (selector 3) the car accelerates at 0.1 m/s2 per % of pedal,
 * the engine turns at 800 rpm + 40 rpm per % of pedal, the gear is 2 from 5 m/s on.  Each typed
 * getter and setter answers only the value references of its own type, as FMI 3.0 requires
 * (fmi3GetFloat64 on a Float32 variable is an error), so an importer that binds a variable with
 * another type's accessor fails on it.
 * Only the functions an importer calls for co-simulation without Event Mode are defined. */
#include <stdlib.h>

#include "fmi3Functions.h"

enum { VR_TIME = 0, VR_PEDAL = 1, VR_N = 2, VR_V = 3, VR_S = 4, VR_GEAR = 5, VR_SELECTOR = 6 };

typedef struct {
    double time;
    fmi3Float32 pedal;
    fmi3Float32 n;
    double v;
    fmi3Float32 s;
    fmi3Int64 gear;
    fmi3UInt8 selector;
} plant;

#define P ((plant *)instance)

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible,
                                         fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible;
    (void)loggingOn; (void)earlyReturnAllowed; (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables; (void)instanceEnvironment; (void)logMessage;
    (void)intermediateUpdate;
    if (eventModeUsed) return NULL; /* no Event Mode in this plant */
    plant *p = calloc(1, sizeof *p);
    if (p) {
        p->n = 800.0f;
        p->gear = 1;
    }
    return p;
}

void fmi3FreeInstance(fmi3Instance instance) { free(instance); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    P->time = startTime;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) { (void)instance; return fmi3OK; }
fmi3Status fmi3Terminate(fmi3Instance instance) { (void)instance; return fmi3OK; }

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    (void)noSetFMUStatePriorToCurrentPoint;
    double h = communicationStepSize;
    fmi3Float32 pedal = P->selector == 3 ? P->pedal : 0.0f;
    P->n = 800.0f + 40.0f * pedal;
    P->v += 0.1 * pedal * h;
    P->gear = P->v >= 5.0 ? 2 : 1;
    P->s = (fmi3Float32)(P->s + P->v * h);
    P->time = currentCommunicationPoint + h;
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = P->time;
    return fmi3OK;
}

fmi3Status fmi3GetFloat32(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                          fmi3Float32 values[], size_t nValues) {
    if (n != nValues) return fmi3Error;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
        case VR_PEDAL: values[i] = P->pedal; break;
        case VR_N: values[i] = P->n; break;
        case VR_S: values[i] = P->s; break;
        default: return fmi3Error;
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat32(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                          const fmi3Float32 values[], size_t nValues) {
    if (n != nValues) return fmi3Error;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_PEDAL) return fmi3Error;
        P->pedal = values[i];
    }
    return fmi3OK;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                          fmi3Float64 values[], size_t nValues) {
    if (n != nValues) return fmi3Error;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
        case VR_TIME: values[i] = P->time; break;
        case VR_V: values[i] = P->v; break;
        default: return fmi3Error;
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                          const fmi3Float64 values[], size_t nValues) {
    (void)instance; (void)vr; (void)values;
    return n == 0 && nValues == 0 ? fmi3OK : fmi3Error; /* no Float64 input */
}

fmi3Status fmi3GetInt64(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                        fmi3Int64 values[], size_t nValues) {
    if (n != nValues) return fmi3Error;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_GEAR) return fmi3Error;
        values[i] = P->gear;
    }
    return fmi3OK;
}

fmi3Status fmi3SetUInt8(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                        const fmi3UInt8 values[], size_t nValues) {
    if (n != nValues) return fmi3Error;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_SELECTOR) return fmi3Error;
        P->selector = values[i];
    }
    return fmi3OK;
}
