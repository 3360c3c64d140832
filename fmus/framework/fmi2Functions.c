/* FMI 2.0 Co-Simulation glue: the FMI 2 API on top of model.h.
 *
 * The FMI 2 standard names the exported functions without a prefix unless the
 * importer defines FMI2_FUNCTION_PREFIX (fmpy compiles the <SourceFiles> of the
 * modelDescription.xml without any definition), so nothing is defined here.
 */
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "model.h"

#define ALL_STATES (Instantiated | InitializationMode | StepMode | Terminated | Failed)

static void log_fmi2(const ModelInstance *comp, Status status, const char *category, const char *message) {
    fmi2CallbackLogger logger = (fmi2CallbackLogger)comp->logger;
    if (logger) logger(comp->environment, comp->instanceName, (fmi2Status)status, category, message);
}

static fmi2Status unsupported(fmi2Component c, const char *function) {
    log_error((ModelInstance *)c, "%s is not supported by this FMU (FMI 2.0 Co-Simulation only).", function);
    return fmi2Error;
}

/* A step that failed leaves the instance in state Failed; other errors leave the state as it was. */
static fmi2Status status_of(ModelInstance *comp, Status status) {
    if (status >= Error) comp->state = Failed;
    return (fmi2Status)status;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories, const fmi2String categories[]) {
    (void)nCategories;
    (void)categories;
    if (!c) return fmi2Error;
    ((ModelInstance *)c)->loggingOn = loggingOn;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID, fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)fmuResourceLocation;
    (void)visible;
    fmi2CallbackLogger logger = functions ? functions->logger : NULL;
    void *environment = functions ? functions->componentEnvironment : NULL;
    const char *problem = NULL;
    if (fmuType != fmi2CoSimulation) problem = "this FMU supports Co-Simulation only";
    else if (!fmuGUID || strcmp(fmuGUID, INSTANTIATION_TOKEN) != 0) problem = "the GUID does not match the modelDescription.xml this binary was built from (expected " INSTANTIATION_TOKEN ")";
    if (problem) {
        if (logger) logger(environment, instanceName, fmi2Error, "logStatusError", "fmi2Instantiate: %s.", problem);
        return NULL;
    }
    return instance_new(instanceName, environment, (void (*)(void))logger, log_fmi2, loggingOn);
}

void fmi2FreeInstance(fmi2Component c) { instance_free((ModelInstance *)c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined;
    (void)tolerance;
    ModelInstance *comp = c;
    if (!instance_allowed(comp, "fmi2SetupExperiment", Instantiated)) return fmi2Error;
    if (stopTimeDefined && !(stopTime >= startTime)) {
        log_error(comp, "fmi2SetupExperiment: stopTime = %g s must not be before startTime = %g s.", stopTime, startTime);
        return fmi2Error;
    }
    comp->startTime = startTime;
    comp->time = startTime;
    comp->stopTimeDefined = stopTimeDefined;
    comp->stopTime = stopTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    ModelInstance *comp = c;
    if (!instance_allowed(comp, "fmi2EnterInitializationMode", Instantiated)) return fmi2Error;
    comp->state = InitializationMode;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    ModelInstance *comp = c;
    if (!instance_allowed(comp, "fmi2ExitInitializationMode", InitializationMode)) return fmi2Error;
    Status status = model_initialize(comp);
    if (status < Error) comp->state = StepMode;
    return status_of(comp, status);
}

fmi2Status fmi2Terminate(fmi2Component c) {
    ModelInstance *comp = c;
    if (!instance_allowed(comp, "fmi2Terminate", StepMode | Failed)) return fmi2Error;
    comp->state = Terminated;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    ModelInstance *comp = c;
    if (!instance_allowed(comp, "fmi2Reset", ALL_STATES)) return fmi2Error;
    comp->state = Instantiated;
    comp->startTime = comp->time = comp->stopTime = 0.0;
    comp->stopTimeDefined = false;
    model_set_defaults(comp);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    ModelInstance *comp = c;
    if (!comp) return fmi2Error;
    const double *r = comp->data.r;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] >= N_VARIABLES) {
            log_error(comp, "fmi2GetReal: unknown value reference %u (expected 0..%d).", vr[i], N_VARIABLES - 1);
            return fmi2Error;
        }
        value[i] = r[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    ModelInstance *comp = c;
    if (!instance_allowed(comp, "fmi2SetReal", Instantiated | InitializationMode | StepMode)) return fmi2Error;
    for (size_t i = 0; i < nvr; i++) {
        if (model_check_real(comp, vr[i], value[i]) >= Error) return fmi2Error;
    }
    for (size_t i = 0; i < nvr; i++) model_store_real(comp, vr[i], value[i]);
    return fmi2OK;
}

static fmi2Status no_variables(fmi2Component c, const char *function, size_t nvr) {
    if (nvr == 0) return fmi2OK;
    log_error((ModelInstance *)c, "%s: this FMU has only Real variables.", function);
    return fmi2Error;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    (void)vr; (void)value;
    return no_variables(c, "fmi2GetInteger", nvr);
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    (void)vr; (void)value;
    return no_variables(c, "fmi2GetBoolean", nvr);
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    (void)vr; (void)value;
    return no_variables(c, "fmi2GetString", nvr);
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    (void)vr; (void)value;
    return no_variables(c, "fmi2SetInteger", nvr);
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    (void)vr; (void)value;
    return no_variables(c, "fmi2SetBoolean", nvr);
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    (void)vr; (void)value;
    return no_variables(c, "fmi2SetString", nvr);
}

/* ---- FMU state: the whole instance data is plain values ---- */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    ModelInstance *comp = c;
    if (!comp || !FMUstate) return fmi2Error;
    free(*FMUstate);
    *FMUstate = instance_snapshot(comp);
    return *FMUstate ? fmi2OK : fmi2Error;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    if (!c || !FMUstate) return fmi2Error;
    instance_restore((ModelInstance *)c, FMUstate);
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    (void)c;
    if (FMUstate) {
        free(*FMUstate);
        *FMUstate = NULL;
    }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    (void)c;
    (void)FMUstate;
    *size = instance_snapshot_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    if (!c || !FMUstate || size != instance_snapshot_size()) {
        log_error((ModelInstance *)c, "fmi2SerializeFMUstate: expected a buffer of %zu bytes.", instance_snapshot_size());
        return fmi2Error;
    }
    memcpy(serializedState, FMUstate, size);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size, fmi2FMUstate *FMUstate) {
    if (!c || !FMUstate || size != instance_snapshot_size()) {
        log_error((ModelInstance *)c, "fmi2DeSerializeFMUstate: expected %zu bytes, got %zu.", instance_snapshot_size(), size);
        return fmi2Error;
    }
    free(*FMUstate);
    *FMUstate = malloc(size);
    if (!*FMUstate) return fmi2Error;
    memcpy(*FMUstate, serializedState, size);
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return unsupported(c, "fmi2GetDirectionalDerivative");
}

/* ---- Model Exchange: not provided ---- */

fmi2Status fmi2EnterEventMode(fmi2Component c) { return unsupported(c, "fmi2EnterEventMode"); }
fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo) {
    (void)eventInfo;
    return unsupported(c, "fmi2NewDiscreteStates");
}
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { return unsupported(c, "fmi2EnterContinuousTimeMode"); }
fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint; (void)enterEventMode; (void)terminateSimulation;
    return unsupported(c, "fmi2CompletedIntegratorStep");
}
fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    (void)time;
    return unsupported(c, "fmi2SetTime");
}
fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    (void)x; (void)nx;
    return unsupported(c, "fmi2SetContinuousStates");
}
fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    (void)derivatives; (void)nx;
    return unsupported(c, "fmi2GetDerivatives");
}
fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    (void)eventIndicators; (void)ni;
    return unsupported(c, "fmi2GetEventIndicators");
}
fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    (void)x; (void)nx;
    return unsupported(c, "fmi2GetContinuousStates");
}
fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    (void)x_nominal; (void)nx;
    return unsupported(c, "fmi2GetNominalsOfContinuousStates");
}

/* ---- Co-Simulation ---- */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    ModelInstance *comp = c;
    if (!instance_allowed(comp, "fmi2DoStep", StepMode)) return fmi2Error;
    return status_of(comp, model_do_step(comp, currentCommunicationPoint, communicationStepSize));
}

fmi2Status fmi2CancelStep(fmi2Component c) { return unsupported(c, "fmi2CancelStep"); }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s; (void)value;
    return unsupported(c, "fmi2GetStatus");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    ModelInstance *comp = c;
    if (!comp || s != fmi2LastSuccessfulTime) return unsupported(c, "fmi2GetRealStatus (other than fmi2LastSuccessfulTime)");
    *value = comp->time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s; (void)value;
    return unsupported(c, "fmi2GetIntegerStatus");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    ModelInstance *comp = c;
    if (!comp || s != fmi2Terminated) return unsupported(c, "fmi2GetBooleanStatus (other than fmi2Terminated)");
    *value = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s; (void)value;
    return unsupported(c, "fmi2GetStringStatus");
}
