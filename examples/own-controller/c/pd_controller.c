/* A PD depth controller for the Sea Squirt as an FMI 2.0 co-simulation FMU in plain C.
 *
 * Written against the FMI 2.0 headers fmpy ships (fmpy/c-code); see README.md for how
 * to compile and zip it. The law, acting at every doStep (the host's step is the
 * sample period T = 0.2 s):
 *
 *     thrust  = 8 lbf/ft (desired - state_estimate)
 *               + 12 lbf s/ft (desired_rate - rate_estimate) - c
 *     thrust  = clip(thrust, -5 lbf, +5 lbf)
 *     control = the command that makes the thruster deliver `thrust` (the inverse of
 *               the identified thrust map, with forward/reverse_setpoint_error)
 *
 * Depth is positive down and so is T_v: a vehicle shallower than desired gets a
 * positive (downward) thrust. While safety_net_active the estimator's parameters are
 * the ones the net distrusts, and the law leaves its bias c out.
 *
 * A non-finite input is refused: fmi2SetReal logs the variable and the value and
 * returns fmi2Error, leaving the input as it was.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define POSITION_GAIN 8.0  /* [lbf/ft] */
#define RATE_GAIN 12.0     /* [lbf s/ft] */
#define THRUST_LIMIT 5.0   /* [lbf] the vertical thruster's saturation */

/* Value references, as in modelDescription.xml. */
enum { STATE_ESTIMATE, RATE_ESTIMATE, DESIRED, DESIRED_RATE, BIAS, FORWARD_ERROR,
       REVERSE_ERROR, REAL_INPUTS };
#define SAFETY_NET_ACTIVE 7
#define CONTROL 8

static const char *const REAL_NAMES[REAL_INPUTS] = {
    "state_estimate", "rate_estimate", "desired", "desired_rate", "c",
    "forward_setpoint_error", "reverse_setpoint_error"};

typedef struct {
    double inputs[REAL_INPUTS];
    fmi2Boolean safety_net_active;
    double control; /* [lbf] T_v command */
} State;

typedef struct {
    State state;
    char *instance_name;
    fmi2CallbackFunctions callbacks;
    fmi2Boolean logging_on;
} Instance;

static void log_message(Instance *instance, fmi2Status status, const char *category,
                        const char *message) {
    /* Errors are always logged; other messages only with debug logging on. */
    if (instance->callbacks.logger == NULL || (status < fmi2Error && !instance->logging_on)) {
        return;
    }
    /* The message is the logger's format string, with any '%' doubled, and no further
     * arguments: a host whose logger does not format variadic arguments shows it as is. */
    char format[512];
    size_t used = 0;
    for (const char *p = message; *p != '\0' && used + 2 < sizeof format; p++) {
        if (*p == '%') {
            format[used++] = '%';
        }
        format[used++] = *p;
    }
    format[used] = '\0';
    instance->callbacks.logger(instance->callbacks.componentEnvironment,
                               instance->instance_name, status, category, format);
}

static double thrust_command(double thrust, double forward_error, double reverse_error) {
    if (thrust > 0.0) {
        return fmax(thrust + forward_error, 0.0);
    }
    if (thrust < 0.0) {
        return fmin(thrust - reverse_error, 0.0);
    }
    return 0.0;
}

static void apply_law(State *s) {
    double bias = s->safety_net_active ? 0.0 : s->inputs[BIAS];
    double thrust = POSITION_GAIN * (s->inputs[DESIRED] - s->inputs[STATE_ESTIMATE])
                    + RATE_GAIN * (s->inputs[DESIRED_RATE] - s->inputs[RATE_ESTIMATE]) - bias;
    thrust = fmin(fmax(thrust, -THRUST_LIMIT), THRUST_LIMIT);
    s->control = thrust_command(thrust, s->inputs[FORWARD_ERROR], s->inputs[REVERSE_ERROR]);
}

static fmi2Status unknown_reference(Instance *instance, const char *function,
                                    fmi2ValueReference vr) {
    char message[160];
    snprintf(message, sizeof message, "%s: no variable of this type has value reference %u",
             function, vr);
    log_message(instance, fmi2Error, "logStatusError", message);
    return fmi2Error;
}

/* ---- common functions ------------------------------------------------------------ */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    (void)nCategories;
    (void)categories;
    ((Instance *)c)->logging_on = loggingOn;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    (void)fmuGUID;
    (void)fmuResourceLocation;
    (void)visible;
    if (fmuType != fmi2CoSimulation) {
        if (functions != NULL && functions->logger != NULL) {
            functions->logger(functions->componentEnvironment, instanceName, fmi2Error,
                              "logStatusError", "this FMU supports co-simulation only");
        }
        return NULL;
    }
    Instance *instance = calloc(1, sizeof(Instance));
    if (instance == NULL) {
        return NULL;
    }
    const char *name = instanceName != NULL ? instanceName : "pd_controller";
    instance->instance_name = malloc(strlen(name) + 1);
    if (instance->instance_name == NULL) {
        free(instance);
        return NULL;
    }
    strcpy(instance->instance_name, name);
    if (functions != NULL) {
        instance->callbacks = *functions;
    }
    instance->logging_on = loggingOn;
    return instance;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *instance = c;
    if (instance != NULL) {
        free(instance->instance_name);
        free(instance);
    }
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)c, (void)toleranceDefined, (void)tolerance, (void)startTime;
    (void)stopTimeDefined, (void)stopTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2ExitInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2Reset(fmi2Component c) {
    memset(&((Instance *)c)->state, 0, sizeof(State));
    return fmi2OK;
}

/* ---- getters and setters --------------------------------------------------------- */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    Instance *instance = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] < REAL_INPUTS) {
            value[i] = instance->state.inputs[vr[i]];
        } else if (vr[i] == CONTROL) {
            value[i] = instance->state.control;
        } else {
            return unknown_reference(instance, "fmi2GetReal", vr[i]);
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    Instance *instance = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] >= REAL_INPUTS) {
            return unknown_reference(instance, "fmi2SetReal", vr[i]);
        }
        if (!isfinite(value[i])) {
            char message[160];
            snprintf(message, sizeof message, "fmi2SetReal: %s = %g is not finite; refused",
                     REAL_NAMES[vr[i]], value[i]);
            log_message(instance, fmi2Error, "logStatusError", message);
            return fmi2Error;
        }
        instance->state.inputs[vr[i]] = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    Instance *instance = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != SAFETY_NET_ACTIVE) {
            return unknown_reference(instance, "fmi2GetBoolean", vr[i]);
        }
        value[i] = instance->state.safety_net_active;
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    Instance *instance = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != SAFETY_NET_ACTIVE) {
            return unknown_reference(instance, "fmi2SetBoolean", vr[i]);
        }
        instance->state.safety_net_active = value[i] ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    (void)value;
    return nvr == 0 ? fmi2OK : unknown_reference(c, "fmi2GetInteger", vr[0]);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    (void)value;
    return nvr == 0 ? fmi2OK : unknown_reference(c, "fmi2SetInteger", vr[0]);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    (void)value;
    return nvr == 0 ? fmi2OK : unknown_reference(c, "fmi2GetString", vr[0]);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    (void)value;
    return nvr == 0 ? fmi2OK : unknown_reference(c, "fmi2SetString", vr[0]);
}

/* ---- FMU state: the whole state is one plain struct -------------------------------- */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    State *copy = *FMUstate != NULL ? *FMUstate : malloc(sizeof(State));
    if (copy == NULL) {
        return fmi2Error;
    }
    *copy = ((Instance *)c)->state;
    *FMUstate = copy;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    ((Instance *)c)->state = *(State *)FMUstate;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    (void)c;
    free(*FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    (void)c, (void)FMUstate;
    *size = sizeof(State);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size) {
    if (size < sizeof(State)) {
        log_message(c, fmi2Error, "logStatusError", "fmi2SerializeFMUstate: buffer too small");
        return fmi2Error;
    }
    memcpy(serializedState, FMUstate, sizeof(State));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate) {
    if (size != sizeof(State)) {
        log_message(c, fmi2Error, "logStatusError",
                    "fmi2DeSerializeFMUstate: the state was not written by this FMU");
        return fmi2Error;
    }
    State *copy = malloc(sizeof(State));
    if (copy == NULL) {
        return fmi2Error;
    }
    memcpy(copy, serializedState, sizeof(State));
    *FMUstate = copy;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown[],
                                        size_t nUnknown, const fmi2ValueReference vKnown[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    (void)vUnknown, (void)nUnknown, (void)vKnown, (void)nKnown, (void)dvKnown, (void)dvUnknown;
    log_message(c, fmi2Error, "logStatusError", "directional derivatives are not provided");
    return fmi2Error;
}

/* ---- co-simulation --------------------------------------------------------------- */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    (void)vr, (void)nvr, (void)order, (void)value;
    log_message(c, fmi2Error, "logStatusError", "input derivatives are not supported");
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[]) {
    (void)vr, (void)nvr, (void)order, (void)value;
    log_message(c, fmi2Error, "logStatusError", "output derivatives are not provided");
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)currentCommunicationPoint, (void)communicationStepSize;
    (void)noSetFMUStatePriorToCurrentPoint;
    apply_law(&((Instance *)c)->state);
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)c, (void)s, (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    (void)c, (void)s, (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)c, (void)s, (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    (void)c, (void)s, (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)c, (void)s, (void)value;
    return fmi2Discard;
}
