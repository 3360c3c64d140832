/* FMI 3.0 Co-Simulation glue: the FMI 3 API on top of model.h (same model as the FMI 2 glue).
 *
 * Source FMUs name their functions <modelIdentifier>_fmi3... unless DISABLE_PREFIX is
 * defined (buildDescription.xml defines it: a shared library exports the plain names).
 * Only Float64 variables exist; the other types, Model Exchange, Scheduled Execution and
 * clocks return fmi3Error with a log message.
 */
#include <stdlib.h>
#include <string.h>

#include "model.h"

#if !defined(DISABLE_PREFIX)
#define PASTE_(a, b) a##b
#define PASTE(a, b) PASTE_(a, b)
#define FMI3_FUNCTION_PREFIX PASTE(MODEL_IDENTIFIER, _)
#endif
#include "fmi3Functions.h"

#define ALL_STATES (Instantiated | InitializationMode | StepMode | Terminated | Failed)

static void log_fmi3(const ModelInstance *comp, Status status, const char *category, const char *message) {
    fmi3LogMessageCallback logger = (fmi3LogMessageCallback)comp->logger;
    if (logger) logger(comp->environment, (fmi3Status)status, category, message);
}

static fmi3Status unsupported(fmi3Instance instance, const char *function) {
    log_error((ModelInstance *)instance, "%s is not supported by this FMU (Co-Simulation, Float64 only).", function);
    return fmi3Error;
}

static fmi3Status status_of(ModelInstance *comp, Status status) {
    if (status >= Error) comp->state = Failed;
    return (fmi3Status)status;
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories, const fmi3String categories[]) {
    (void)nCategories;
    (void)categories;
    if (!instance) return fmi3Error;
    ((ModelInstance *)instance)->loggingOn = loggingOn;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
                                         fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)resourcePath; (void)visible; (void)earlyReturnAllowed; (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables; (void)intermediateUpdate;
    const char *problem = NULL;
    if (eventModeUsed) problem = "fmi3InstantiateCoSimulation: event mode is not supported.";
    else if (!instantiationToken || strcmp(instantiationToken, INSTANTIATION_TOKEN) != 0)
        problem = "fmi3InstantiateCoSimulation: the instantiation token does not match (expected " INSTANTIATION_TOKEN ").";
    if (problem) {
        if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", problem);
        return NULL;
    }
    return instance_new(instanceName, instanceEnvironment, (void (*)(void))logMessage, log_fmi3, loggingOn);
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
                                          fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", "Model Exchange is not supported.");
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
                                               fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", "Scheduled Execution is not supported.");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) { instance_free((ModelInstance *)instance); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)toleranceDefined;
    (void)tolerance;
    ModelInstance *comp = instance;
    if (!instance_allowed(comp, "fmi3EnterInitializationMode", Instantiated)) return fmi3Error;
    if (stopTimeDefined && !(stopTime >= startTime)) {
        log_error(comp, "fmi3EnterInitializationMode: stopTime = %g s must not be before startTime = %g s.", stopTime, startTime);
        return fmi3Error;
    }
    comp->startTime = comp->time = startTime;
    comp->stopTimeDefined = stopTimeDefined;
    comp->stopTime = stopTime;
    comp->state = InitializationMode;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    ModelInstance *comp = instance;
    if (!instance_allowed(comp, "fmi3ExitInitializationMode", InitializationMode)) return fmi3Error;
    Status status = model_initialize(comp);
    if (status < Error) comp->state = StepMode;
    return status_of(comp, status);
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    ModelInstance *comp = instance;
    if (!instance_allowed(comp, "fmi3Terminate", StepMode | Failed)) return fmi3Error;
    comp->state = Terminated;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    ModelInstance *comp = instance;
    if (!instance_allowed(comp, "fmi3Reset", ALL_STATES)) return fmi3Error;
    comp->state = Instantiated;
    comp->startTime = comp->time = comp->stopTime = 0.0;
    comp->stopTimeDefined = false;
    model_set_defaults(comp);
    return fmi3OK;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Float64 values[], size_t nValues) {
    ModelInstance *comp = instance;
    if (!comp) return fmi3Error;
    if (nValues != nValueReferences) {
        log_error(comp, "fmi3GetFloat64: %zu values for %zu value references (all variables are scalars).", nValues, nValueReferences);
        return fmi3Error;
    }
    for (size_t i = 0; i < nValueReferences; i++) {
        if (valueReferences[i] >= N_VARIABLES) {
            log_error(comp, "fmi3GetFloat64: unknown value reference %u.", valueReferences[i]);
            return fmi3Error;
        }
        values[i] = comp->data.r[valueReferences[i]];
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          const fmi3Float64 values[], size_t nValues) {
    ModelInstance *comp = instance;
    if (!instance_allowed(comp, "fmi3SetFloat64", Instantiated | InitializationMode | StepMode)) return fmi3Error;
    if (nValues != nValueReferences) {
        log_error(comp, "fmi3SetFloat64: %zu values for %zu value references (all variables are scalars).", nValues, nValueReferences);
        return fmi3Error;
    }
    for (size_t i = 0; i < nValueReferences; i++) {
        if (model_check_real(comp, valueReferences[i], values[i]) >= Error) return fmi3Error;
    }
    for (size_t i = 0; i < nValueReferences; i++) model_store_real(comp, valueReferences[i], values[i]);
    return fmi3OK;
}

/* ---- the other variable types: none exist ---- */

static fmi3Status no_variables(fmi3Instance instance, const char *function, size_t nvr) {
    if (nvr == 0) return fmi3OK;
    log_error((ModelInstance *)instance, "%s: this FMU has only Float64 variables.", function);
    return fmi3Error;
}

#define NO_GET(Type, T)                                                                                          \
    fmi3Status fmi3Get##Type(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, T values[], size_t n) { \
        (void)vr; (void)values; (void)n;                                                                          \
        return no_variables(instance, "fmi3Get" #Type, nvr);                                                     \
    }
#define NO_SET(Type, T)                                                                                                \
    fmi3Status fmi3Set##Type(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const T values[], size_t n) { \
        (void)vr; (void)values; (void)n;                                                                                \
        return no_variables(instance, "fmi3Set" #Type, nvr);                                                           \
    }
#define NO_VARIABLES(Type, T) NO_GET(Type, T) NO_SET(Type, T)

NO_VARIABLES(Float32, fmi3Float32)
NO_VARIABLES(Int8, fmi3Int8)
NO_VARIABLES(UInt8, fmi3UInt8)
NO_VARIABLES(Int16, fmi3Int16)
NO_VARIABLES(UInt16, fmi3UInt16)
NO_VARIABLES(Int32, fmi3Int32)
NO_VARIABLES(UInt32, fmi3UInt32)
NO_VARIABLES(Int64, fmi3Int64)
NO_VARIABLES(UInt64, fmi3UInt64)
NO_VARIABLES(Boolean, fmi3Boolean)
NO_VARIABLES(String, fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, size_t valueSizes[],
                         fmi3Binary values[], size_t n) {
    (void)vr; (void)valueSizes; (void)values; (void)n;
    return no_variables(instance, "fmi3GetBinary", nvr);
}
fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const size_t valueSizes[],
                         const fmi3Binary values[], size_t n) {
    (void)vr; (void)valueSizes; (void)values; (void)n;
    return no_variables(instance, "fmi3SetBinary", nvr);
}
fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[]) {
    (void)vr; (void)values;
    return no_variables(instance, "fmi3GetClock", nvr);
}
fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock values[]) {
    (void)vr; (void)values;
    return no_variables(instance, "fmi3SetClock", nvr);
}

/* ---- FMU state ---- */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    if (!instance || !FMUState) return fmi3Error;
    free(*FMUState);
    *FMUState = instance_snapshot((ModelInstance *)instance);
    return *FMUState ? fmi3OK : fmi3Error;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    if (!instance || !FMUState) return fmi3Error;
    instance_restore((ModelInstance *)instance, FMUState);
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    (void)instance;
    if (FMUState) {
        free(*FMUState);
        *FMUState = NULL;
    }
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    (void)instance;
    (void)FMUState;
    *size = instance_snapshot_size();
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[], size_t size) {
    if (!instance || !FMUState || size != instance_snapshot_size()) return unsupported(instance, "fmi3SerializeFMUState (size)");
    memcpy(serializedState, FMUState, size);
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size, fmi3FMUState *FMUState) {
    if (!instance || !FMUState || size != instance_snapshot_size()) return unsupported(instance, "fmi3DeserializeFMUState (size)");
    free(*FMUState);
    *FMUState = malloc(size);
    if (!*FMUState) return fmi3Error;
    memcpy(*FMUState, serializedState, size);
    return fmi3OK;
}

/* ---- Co-Simulation ---- */

fmi3Status fmi3EnterStepMode(fmi3Instance instance) { return unsupported(instance, "fmi3EnterStepMode (event mode)"); }

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    (void)noSetFMUStatePriorToCurrentPoint;
    ModelInstance *comp = instance;
    if (!instance_allowed(comp, "fmi3DoStep", StepMode)) return fmi3Error;
    fmi3Status status = status_of(comp, model_do_step(comp, currentCommunicationPoint, communicationStepSize));
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = comp->time;
    return status;
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 orders[],
                                    fmi3Float64 values[], size_t n) {
    (void)vr; (void)nvr; (void)orders; (void)values; (void)n;
    return unsupported(instance, "fmi3GetOutputDerivatives");
}

/* ---- not provided: dependencies, derivatives, configuration, clocks, Model Exchange ---- */

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference vr, size_t *n) {
    (void)vr; (void)n;
    return unsupported(instance, "fmi3GetNumberOfVariableDependencies");
}
fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent, size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[], size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[], size_t nDependencies) {
    (void)dependent; (void)elementIndicesOfDependent; (void)independents; (void)elementIndicesOfIndependents;
    (void)dependencyKinds; (void)nDependencies;
    return unsupported(instance, "fmi3GetVariableDependencies");
}

#define NO_DERIVATIVE(Name)                                                                                     \
    fmi3Status Name(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,               \
                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,  \
                    fmi3Float64 sensitivity[], size_t nSensitivity) {                                           \
        (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;                  \
        (void)sensitivity; (void)nSensitivity;                                                                  \
        return unsupported(instance, #Name);                                                                    \
    }
NO_DERIVATIVE(fmi3GetDirectionalDerivative)
NO_DERIVATIVE(fmi3GetAdjointDerivative)

#define NO_CALL(Name) \
    fmi3Status Name(fmi3Instance instance) { return unsupported(instance, #Name); }
NO_CALL(fmi3EnterConfigurationMode)
NO_CALL(fmi3ExitConfigurationMode)
NO_CALL(fmi3EnterEventMode)
NO_CALL(fmi3EvaluateDiscreteStates)
NO_CALL(fmi3EnterContinuousTimeMode)

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[]) {
    (void)vr; (void)nvr; (void)intervals; (void)qualifiers;
    return unsupported(instance, "fmi3GetIntervalDecimal");
}
fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3UInt64 counters[],
                                   fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions; (void)qualifiers;
    return unsupported(instance, "fmi3GetIntervalFraction");
}
fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 shifts[]) {
    (void)vr; (void)nvr; (void)shifts;
    return unsupported(instance, "fmi3GetShiftDecimal");
}
fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3UInt64 counters[],
                                fmi3UInt64 resolutions[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    return unsupported(instance, "fmi3GetShiftFraction");
}
fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 intervals[]) {
    (void)vr; (void)nvr; (void)intervals;
    return unsupported(instance, "fmi3SetIntervalDecimal");
}
fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    return unsupported(instance, "fmi3SetIntervalFraction");
}
fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 shifts[]) {
    (void)vr; (void)nvr; (void)shifts;
    return unsupported(instance, "fmi3SetShiftDecimal");
}
fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3UInt64 counters[],
                                const fmi3UInt64 resolutions[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    return unsupported(instance, "fmi3SetShiftFraction");
}
fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference, fmi3Float64 activationTime) {
    (void)clockReference; (void)activationTime;
    return unsupported(instance, "fmi3ActivateModelPartition");
}
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate, fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged, fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime) {
    (void)discreteStatesNeedUpdate; (void)terminateSimulation; (void)nominalsOfContinuousStatesChanged;
    (void)valuesOfContinuousStatesChanged; (void)nextEventTimeDefined; (void)nextEventTime;
    return unsupported(instance, "fmi3UpdateDiscreteStates");
}
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint; (void)enterEventMode; (void)terminateSimulation;
    return unsupported(instance, "fmi3CompletedIntegratorStep");
}
fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    (void)time;
    return unsupported(instance, "fmi3SetTime");
}

#define NO_STATE_VECTOR(Name, Const)                                              \
    fmi3Status Name(fmi3Instance instance, Const fmi3Float64 values[], size_t n) { \
        (void)values; (void)n;                                                    \
        return unsupported(instance, #Name);                                      \
    }
NO_STATE_VECTOR(fmi3SetContinuousStates, const)
NO_STATE_VECTOR(fmi3GetContinuousStateDerivatives, )
NO_STATE_VECTOR(fmi3GetEventIndicators, )
NO_STATE_VECTOR(fmi3GetContinuousStates, )
NO_STATE_VECTOR(fmi3GetNominalsOfContinuousStates, )

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    (void)nEventIndicators;
    return unsupported(instance, "fmi3GetNumberOfEventIndicators");
}
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    (void)nContinuousStates;
    return unsupported(instance, "fmi3GetNumberOfContinuousStates");
}
