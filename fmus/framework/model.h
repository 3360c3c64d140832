/* The interface between the FMI glue (fmi2Functions.c, fmi3Functions.c) and a model.
 *
 * A model provides config.h (MODEL_IDENTIFIER, INSTANTIATION_TOKEN, the variable
 * list MODEL_VARIABLES(X) with X(valueReference, name), the value-reference ranges
 * and its ModelData struct) and implements the model_* functions below.  Every
 * variable is a 64-bit float held in ModelData.r[], indexed by value reference, so
 * getting a value is a copy.  The glue owns the FMI life cycle, the logger and the
 * checks that do not depend on the model.
 */
#ifndef FRAMEWORK_MODEL_H
#define FRAMEWORK_MODEL_H

#include <stdbool.h>
#include <stddef.h>

#include "config.h"

typedef enum { OK = 0, Warning = 1, Discard = 2, Error = 3, Fatal = 4 } Status;

/* Life-cycle states, as bit flags so that a call can be checked against a set. */
typedef enum {
    Instantiated       = 1 << 0,
    InitializationMode = 1 << 1,
    StepMode           = 1 << 2,
    Terminated         = 1 << 3,
    Failed             = 1 << 4   /* a call returned Error: only get, reset, terminate, free */
} ModelState;

typedef struct ModelInstance ModelInstance;

/* Forwards a finished message to the importer's logger (set by the glue). */
typedef void (*LogMessage)(const ModelInstance *comp, Status status, const char *category, const char *message);

struct ModelInstance {
    char *instanceName;
    void *environment;          /* the importer's componentEnvironment / instanceEnvironment */
    void (*logger)(void);       /* the importer's logger (fmi2CallbackLogger / fmi3LogMessageCallback) */
    LogMessage logMessage;
    bool loggingOn;
    ModelState state;
    double startTime;           /* s */
    double stopTime;            /* s, valid if stopTimeDefined */
    bool stopTimeDefined;
    double time;                /* s, communication point reached by the last step */
    ModelData data;             /* the model's variables and state, see config.h */
};

/* ---- implemented by the model ---- */

/* Start values of every variable (the FMU's defaults) and a consistent initial state. */
void model_set_defaults(ModelInstance *comp);

/* Whether vr may be set to value in comp->state (logs why not); the glue checks every value of a
 * call before it stores any, so a refused call changes nothing. */
Status model_check_real(const ModelInstance *comp, unsigned vr, double value);

/* Store a checked value. */
void model_store_real(ModelInstance *comp, unsigned vr, double value);

/* Leave initialization mode: check all parameters, set the initial state, compute outputs. */
Status model_initialize(ModelInstance *comp);

/* Advance from time t by h > 0 (s); on error the state stays at time t. */
Status model_do_step(ModelInstance *comp, double t, double h);

/* ---- implemented by the framework (instance.c) ---- */

ModelInstance *instance_new(const char *instanceName, void *environment, void (*logger)(void),
                            LogMessage logMessage, bool loggingOn);
void instance_free(ModelInstance *comp);

/* printf-style logging; the text reaches the importer already formatted. */
void log_error(const ModelInstance *comp, const char *format, ...);
void log_info(const ModelInstance *comp, const char *format, ...);

/* Returns true if comp is in one of the allowed states, else logs "<function> not allowed". */
bool instance_allowed(ModelInstance *comp, const char *function, int allowedStates);

/* Snapshots of everything but the name and callbacks (FMU state get/set/serialize). */
size_t instance_snapshot_size(void);
void *instance_snapshot(const ModelInstance *comp);               /* malloc'ed; NULL if out of memory */
void instance_restore(ModelInstance *comp, const void *snapshot);

/* Name of a value reference for messages ("?" if unknown). */
const char *variable_name(unsigned vr);

#endif
