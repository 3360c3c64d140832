/* Model-independent parts of an FMU instance: allocation, logging, state checks. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"

static const char *const names[N_VARIABLES] = {
#define X(vr, name) [vr] = #name,
    MODEL_VARIABLES(X)
#undef X
};

const char *variable_name(unsigned vr) {
    return vr < N_VARIABLES && names[vr] ? names[vr] : "?";
}

ModelInstance *instance_new(const char *instanceName, void *environment, void (*logger)(void),
                            LogMessage logMessage, bool loggingOn) {
    ModelInstance *comp = calloc(1, sizeof(ModelInstance));
    if (!comp) return NULL;
    const char *name = instanceName ? instanceName : "";
    comp->instanceName = malloc(strlen(name) + 1);
    if (!comp->instanceName) {
        free(comp);
        return NULL;
    }
    strcpy(comp->instanceName, name);
    comp->environment = environment;
    comp->logger = logger;
    comp->logMessage = logMessage;
    comp->loggingOn = loggingOn;
    comp->state = Instantiated;
    model_set_defaults(comp);
    return comp;
}

void instance_free(ModelInstance *comp) {
    if (!comp) return;
    free(comp->instanceName);
    free(comp);
}

static void vlog(const ModelInstance *comp, Status status, const char *category, const char *format, va_list args) {
    if (!comp || !comp->logMessage) return;
    char message[1024];
    vsnprintf(message, sizeof message, format, args);
    for (char *c = message; *c; c++) {
        if (*c == '%') *c = ' ';   /* the importer may treat the text as a format string */
    }
    comp->logMessage(comp, status, category, message);
}

void log_error(const ModelInstance *comp, const char *format, ...) {
    va_list args;
    va_start(args, format);
    vlog(comp, Error, "logStatusError", format, args);
    va_end(args);
}

void log_info(const ModelInstance *comp, const char *format, ...) {
    if (!comp || !comp->loggingOn) return;
    va_list args;
    va_start(args, format);
    vlog(comp, OK, "logEvents", format, args);
    va_end(args);
}

bool instance_allowed(ModelInstance *comp, const char *function, int allowedStates) {
    if (!comp) return false;
    if (comp->state & allowedStates) return true;
    static const char *const stateNames[] = {"instantiated", "initialization mode", "step mode", "terminated", "failed"};
    const char *state = "unknown";
    for (int i = 0; i < 5; i++) {
        if ((int)comp->state == (1 << i)) state = stateNames[i];
    }
    log_error(comp, "%s is not allowed in state '%s'.", function, state);
    return false;
}

typedef struct {
    ModelState state;
    double startTime, stopTime;
    bool stopTimeDefined;
    double time;
    ModelData data;
} Snapshot;

size_t instance_snapshot_size(void) {
    return sizeof(Snapshot);
}

void *instance_snapshot(const ModelInstance *comp) {
    Snapshot *s = malloc(sizeof(Snapshot));
    if (!s) return NULL;
    s->state = comp->state;
    s->startTime = comp->startTime;
    s->stopTime = comp->stopTime;
    s->stopTimeDefined = comp->stopTimeDefined;
    s->time = comp->time;
    s->data = comp->data;
    return s;
}

void instance_restore(ModelInstance *comp, const void *snapshot) {
    Snapshot s;
    memcpy(&s, snapshot, sizeof s);   /* a serialized snapshot may be unaligned */
    comp->state = s.state;
    comp->startTime = s.startTime;
    comp->stopTime = s.stopTime;
    comp->stopTimeDefined = s.stopTimeDefined;
    comp->time = s.time;
    comp->data = s.data;
}
