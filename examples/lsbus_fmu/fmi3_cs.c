/* The FMI 3.0 co-simulation functions around the app_* hooks of fmi3_cs.h. */
#define _POSIX_C_SOURCE 200809L
#include "fmi3_cs.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define INST ((fmu_instance *)instance)

void fmu_log(fmu_instance *inst, fmi3Status status, const char *category, const char *fmt, ...) {
    if (!inst || !inst->logging || !inst->logger) return;
    char text[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    inst->logger(inst->env, status, category, text);
}

static fmi3Status unsupported(fmi3Instance instance, const char *what) {
    fmu_log(INST, fmi3Error, "logStatusError", "%s is not supported by this FMU", what);
    return fmi3Error;
}

static fmi3Status in_mode(fmi3Instance instance, const char *what, int ok) {
    if (ok) return fmi3OK;
    fmu_log(INST, fmi3Error, "logStatusError", "%s is not allowed in mode %d", what, (int)INST->mode);
    return fmi3Error;
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    (void)nCategories; (void)categories;
    INST->logging = loggingOn;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible;
    (void)loggingOn; (void)instanceEnvironment; (void)logMessage;
    return NULL;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible,
                                         fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)instantiationToken; (void)resourcePath; (void)visible; (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables; (void)nRequiredIntermediateVariables; (void)intermediateUpdate;
    fmu_instance *inst = calloc(1, sizeof *inst);
    if (!inst) return NULL;
    inst->name = strdup(instanceName ? instanceName : "");
    inst->env = instanceEnvironment;
    inst->logger = logMessage;
    inst->logging = loggingOn;
    inst->mode = MODE_INSTANTIATED;
    if (!eventModeUsed) {
        fmu_log(inst, fmi3Error, "logStatusError", "an LS-BUS node needs Event Mode (eventModeUsed)");
        free(inst->name);
        free(inst);
        return NULL;
    }
    inst->app = app_new(inst);
    if (!inst->app) {
        free(inst->name);
        free(inst);
        return NULL;
    }
    return inst;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible,
                                               fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible;
    (void)loggingOn; (void)instanceEnvironment; (void)logMessage; (void)clockUpdate;
    (void)lockPreemption; (void)unlockPreemption;
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) {
    if (!instance) return;
    app_free(INST->app);
    free(INST->name);
    free(instance);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    if (in_mode(instance, "fmi3EnterInitializationMode", INST->mode == MODE_INSTANTIATED)) return fmi3Error;
    INST->mode = MODE_INIT;
    INST->time = startTime;
    return app_enter_initialization(INST, startTime);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    if (in_mode(instance, "fmi3ExitInitializationMode", INST->mode == MODE_INIT)) return fmi3Error;
    INST->mode = MODE_EVENT; /* eventModeUsed: initialization ends in Event Mode */
    return app_exit_initialization(INST);
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    if (in_mode(instance, "fmi3EnterEventMode", INST->mode == MODE_STEP)) return fmi3Error;
    INST->mode = MODE_EVENT;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    INST->mode = MODE_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) { return unsupported(instance, "fmi3Reset"); }

#define UNSUPPORTED_ARRAY(NAME, T)                                                                 \
    fmi3Status NAME(fmi3Instance instance, const fmi3ValueReference valueReferences[],            \
                    size_t nValueReferences, T values[], size_t nValues) {                         \
        (void)valueReferences; (void)values; (void)nValues;                                       \
        return nValueReferences ? unsupported(instance, #NAME) : fmi3OK;                           \
    }
UNSUPPORTED_ARRAY(fmi3GetFloat32, fmi3Float32)
UNSUPPORTED_ARRAY(fmi3GetInt8, fmi3Int8)
UNSUPPORTED_ARRAY(fmi3GetUInt8, fmi3UInt8)
UNSUPPORTED_ARRAY(fmi3GetInt16, fmi3Int16)
UNSUPPORTED_ARRAY(fmi3GetUInt16, fmi3UInt16)
UNSUPPORTED_ARRAY(fmi3GetInt32, fmi3Int32)
UNSUPPORTED_ARRAY(fmi3GetUInt32, fmi3UInt32)
UNSUPPORTED_ARRAY(fmi3GetInt64, fmi3Int64)
UNSUPPORTED_ARRAY(fmi3GetUInt64, fmi3UInt64)
UNSUPPORTED_ARRAY(fmi3GetString, fmi3String)
UNSUPPORTED_ARRAY(fmi3SetFloat32, const fmi3Float32)
UNSUPPORTED_ARRAY(fmi3SetInt8, const fmi3Int8)
UNSUPPORTED_ARRAY(fmi3SetUInt8, const fmi3UInt8)
UNSUPPORTED_ARRAY(fmi3SetInt16, const fmi3Int16)
UNSUPPORTED_ARRAY(fmi3SetUInt16, const fmi3UInt16)
UNSUPPORTED_ARRAY(fmi3SetInt32, const fmi3Int32)
UNSUPPORTED_ARRAY(fmi3SetUInt32, const fmi3UInt32)
UNSUPPORTED_ARRAY(fmi3SetInt64, const fmi3Int64)
UNSUPPORTED_ARRAY(fmi3SetUInt64, const fmi3UInt64)
UNSUPPORTED_ARRAY(fmi3SetString, const fmi3String)

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                          fmi3Float64 values[], size_t nValues) {
    if (n != nValues) return unsupported(instance, "fmi3GetFloat64 with arrays");
    for (size_t i = 0; i < n; i++)
        if (app_get_float64(INST, vr[i], &values[i]) != fmi3OK) return fmi3Error;
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                          const fmi3Float64 values[], size_t nValues) {
    if (n != nValues) return unsupported(instance, "fmi3SetFloat64 with arrays");
    for (size_t i = 0; i < n; i++)
        if (app_set_float64(INST, vr[i], values[i]) != fmi3OK) return fmi3Error;
    return fmi3OK;
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                          fmi3Boolean values[], size_t nValues) {
    if (n != nValues) return unsupported(instance, "fmi3GetBoolean with arrays");
    for (size_t i = 0; i < n; i++) {
        bool v = false;
        if (app_get_boolean(INST, vr[i], &v) != fmi3OK) return fmi3Error;
        values[i] = v;
    }
    return fmi3OK;
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                          const fmi3Boolean values[], size_t nValues) {
    if (n != nValues) return unsupported(instance, "fmi3SetBoolean with arrays");
    for (size_t i = 0; i < n; i++)
        if (app_set_boolean(INST, vr[i], values[i]) != fmi3OK) return fmi3Error;
    return fmi3OK;
}

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues) {
    if (n != nValues) return unsupported(instance, "fmi3GetBinary with arrays");
    if (in_mode(instance, "fmi3GetBinary", INST->mode == MODE_EVENT || INST->mode == MODE_INIT)) return fmi3Error;
    for (size_t i = 0; i < n; i++)
        if (app_get_binary(INST, vr[i], &values[i], &valueSizes[i]) != fmi3OK) return fmi3Error;
    return fmi3OK;
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues) {
    if (n != nValues) return unsupported(instance, "fmi3SetBinary with arrays");
    if (in_mode(instance, "fmi3SetBinary", INST->mode == MODE_EVENT)) return fmi3Error;
    for (size_t i = 0; i < n; i++)
        if (app_set_binary(INST, vr[i], values[i], valueSizes[i]) != fmi3OK) return fmi3Error;
    return fmi3OK;
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                        fmi3Clock values[]) {
    if (in_mode(instance, "fmi3GetClock", INST->mode == MODE_EVENT)) return fmi3Error;
    for (size_t i = 0; i < n; i++) {
        bool v = false;
        if (app_get_clock(INST, vr[i], &v) != fmi3OK) return fmi3Error;
        values[i] = v;
    }
    return fmi3OK;
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                        const fmi3Clock values[]) {
    if (in_mode(instance, "fmi3SetClock", INST->mode == MODE_EVENT)) return fmi3Error;
    for (size_t i = 0; i < n; i++)
        if (app_set_clock(INST, vr[i], values[i]) != fmi3OK) return fmi3Error;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    (void)valueReference; (void)nDependencies;
    return unsupported(instance, "fmi3GetNumberOfVariableDependencies");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[], size_t nDependencies) {
    (void)dependent; (void)elementIndicesOfDependent; (void)independents;
    (void)elementIndicesOfIndependents; (void)dependencyKinds; (void)nDependencies;
    return unsupported(instance, "fmi3GetVariableDependencies");
}

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *s) { (void)s; return unsupported(instance, "fmi3GetFMUState"); }
fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState s) { (void)s; return unsupported(instance, "fmi3SetFMUState"); }
fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *s) { (void)s; return unsupported(instance, "fmi3FreeFMUState"); }
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState s, size_t *size) {
    (void)s; (void)size;
    return unsupported(instance, "fmi3SerializedFMUStateSize");
}
fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState s, fmi3Byte serializedState[], size_t size) {
    (void)s; (void)serializedState; (void)size;
    return unsupported(instance, "fmi3SerializeFMUState");
}
fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *s) {
    (void)serializedState; (void)size; (void)s;
    return unsupported(instance, "fmi3DeserializeFMUState");
}

#define UNSUPPORTED_DERIVATIVE(NAME)                                                              \
    fmi3Status NAME(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns, \
                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],   \
                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {                \
        (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;   \
        (void)sensitivity; (void)nSensitivity;                                                    \
        return unsupported(instance, #NAME);                                                      \
    }
UNSUPPORTED_DERIVATIVE(fmi3GetDirectionalDerivative)
UNSUPPORTED_DERIVATIVE(fmi3GetAdjointDerivative)

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    if (in_mode(instance, "fmi3EnterConfigurationMode", INST->mode == MODE_INSTANTIATED)) return fmi3Error;
    INST->mode = MODE_CONFIGURATION;
    return fmi3OK;
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    if (in_mode(instance, "fmi3ExitConfigurationMode", INST->mode == MODE_CONFIGURATION)) return fmi3Error;
    INST->mode = MODE_INSTANTIATED;
    return fmi3OK;
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                  fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[]) {
    (void)vr; (void)intervals;
    for (size_t i = 0; i < n; i++) qualifiers[i] = fmi3IntervalNotYetKnown;
    (void)instance;
    return fmi3OK;
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                   fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[]) {
    (void)vr; (void)counters; (void)resolutions;
    for (size_t i = 0; i < n; i++) qualifiers[i] = fmi3IntervalNotYetKnown;
    (void)instance;
    return fmi3OK;
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, fmi3Float64 shifts[]) {
    (void)vr; (void)n; (void)shifts;
    return unsupported(instance, "fmi3GetShiftDecimal");
}
fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
    (void)vr; (void)n; (void)counters; (void)resolutions;
    return unsupported(instance, "fmi3GetShiftFraction");
}
fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                  const fmi3Float64 intervals[]) {
    (void)vr; (void)n; (void)intervals;
    return unsupported(instance, "fmi3SetIntervalDecimal");
}
fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                   const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    (void)vr; (void)n; (void)counters; (void)resolutions;
    return unsupported(instance, "fmi3SetIntervalFraction");
}
fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                               const fmi3Float64 shifts[]) {
    (void)vr; (void)n; (void)shifts;
    return unsupported(instance, "fmi3SetShiftDecimal");
}
fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    (void)vr; (void)n; (void)counters; (void)resolutions;
    return unsupported(instance, "fmi3SetShiftFraction");
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) { (void)instance; return fmi3OK; }

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime) {
    if (in_mode(instance, "fmi3UpdateDiscreteStates", INST->mode == MODE_EVENT)) return fmi3Error;
    bool more = false, terminate = false;
    fmi3Status s = app_update(INST, &more, &terminate);
    *discreteStatesNeedUpdate = more;
    *terminateSimulation = terminate;
    *nominalsOfContinuousStatesChanged = fmi3False;
    *valuesOfContinuousStatesChanged = fmi3False;
    *nextEventTimeDefined = fmi3False;
    *nextEventTime = 0.0;
    return s;
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) { return unsupported(instance, "fmi3EnterContinuousTimeMode"); }
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint; (void)enterEventMode; (void)terminateSimulation;
    return unsupported(instance, "fmi3CompletedIntegratorStep");
}
fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) { (void)time; return unsupported(instance, "fmi3SetTime"); }
fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 x[], size_t nx) {
    (void)x; (void)nx;
    return unsupported(instance, "fmi3SetContinuousStates");
}
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 d[], size_t nx) {
    (void)d; (void)nx;
    return unsupported(instance, "fmi3GetContinuousStateDerivatives");
}
fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 e[], size_t ne) {
    (void)e; (void)ne;
    return unsupported(instance, "fmi3GetEventIndicators");
}
fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 x[], size_t nx) {
    (void)x; (void)nx;
    return unsupported(instance, "fmi3GetContinuousStates");
}
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 n[], size_t nx) {
    (void)n; (void)nx;
    return unsupported(instance, "fmi3GetNominalsOfContinuousStates");
}
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *n) { (void)instance; *n = 0; return fmi3OK; }
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *n) { (void)instance; *n = 0; return fmi3OK; }

fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    if (in_mode(instance, "fmi3EnterStepMode", INST->mode == MODE_EVENT)) return fmi3Error;
    INST->mode = MODE_STEP;
    return fmi3OK;
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                    const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues) {
    (void)vr; (void)n; (void)orders; (void)values; (void)nValues;
    return unsupported(instance, "fmi3GetOutputDerivatives");
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    (void)noSetFMUStatePriorToCurrentPoint;
    if (in_mode(instance, "fmi3DoStep", INST->mode == MODE_STEP)) return fmi3Error;
    bool event = false;
    fmi3Status s = app_do_step(INST, currentCommunicationPoint, communicationStepSize, &event);
    INST->time = currentCommunicationPoint + communicationStepSize;
    *eventHandlingNeeded = event;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = INST->time;
    return s;
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    (void)clockReference; (void)activationTime;
    return unsupported(instance, "fmi3ActivateModelPartition");
}
