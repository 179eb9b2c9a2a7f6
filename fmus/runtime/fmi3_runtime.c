/* seasquirt's FMI 3.0 co-simulation binary: the FMI 2.0 runtime behind fmi3* functions.
 *
 * binaries/x86_64-linux/<modelIdentifier>.so is this file compiled. It links
 * nothing of Python: fmi3InstantiateCoSimulation loads the FMU's FMI 2.0 entry
 * library beside it (seasquirt_fmi2.so, fmi2_loader.c compiled, which finds the
 * interpreter and loads the FMI 2.0 runtime seasquirt_runtime.so) and every
 * fmi3 call becomes the FMI 2.0 call of the same meaning on the same Python
 * slave. So an FMI 3.0 FMU has, by construction, what the FMI 2.0 one has:
 *
 *  - the statuses: a bad value is fmi3Error from the fmi3Set<Type> that carried
 *    it, logged naming the variable; a Python exception is fmi3Error from its
 *    call; nothing is fmi3Fatal (the FMI 2.0 and 3.0 status codes are equal);
 *  - never unloaded: this library, the entry library and the runtime are
 *    loaded or linked with RTLD_NODELETE / -z nodelete, so a host's dlclose
 *    leaves them and the interpreter intact;
 *  - the interpreter discovery (the host's, else the one in
 *    resources/seasquirt_python.txt, SEASQUIRT_PYTHON_* overriding it);
 *  - the FMU state: fmi3GetFMUState / fmi3SerializeFMUState are the pickled
 *    state of fmi2GetFMUstate / fmi2SerializeFMUstate.
 *
 * What is FMI 3.0 here: value references, types and arrays, read from
 * resources/seasquirt_fmi3.txt (fmus/common/fmi3.py, variable_table): one line
 * "<vr> <type> <size> <name> <rows vr> <per row>" per variable. An array's
 * reference expands to as many consecutive FMI 2.0 references as it has
 * elements: <size>, or, where its first dimension is a structural parameter (a
 * table's row count, a UInt64 here, an FMI 2.0 Integer in the slave), that
 * count's current value times <per row>. An Enumeration moves through
 * fmi3SetInt64 / fmi3GetInt64 as an FMI 2.0 Integer; a call of the wrong type
 * (fmi3SetInt32 on an Enumeration) is fmi3Error naming the variable. Messages
 * the FMI 2.0 layer logs as "fmi2<Function>: ..." name the fmi3 function.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- FMI 3.0 types (fmi3PlatformTypes.h, fmi3FunctionTypes.h) ------------ */
typedef void *fmi3Instance;
typedef void *fmi3InstanceEnvironment;
typedef void *fmi3FMUState;
typedef uint32_t fmi3ValueReference;
typedef float fmi3Float32;
typedef double fmi3Float64;
typedef int8_t fmi3Int8;
typedef uint8_t fmi3UInt8;
typedef int16_t fmi3Int16;
typedef uint16_t fmi3UInt16;
typedef int32_t fmi3Int32;
typedef uint32_t fmi3UInt32;
typedef int64_t fmi3Int64;
typedef uint64_t fmi3UInt64;
typedef bool fmi3Boolean;
typedef const char *fmi3String;
typedef uint8_t fmi3Byte;
typedef const fmi3Byte *fmi3Binary;
typedef bool fmi3Clock;
typedef int fmi3DependencyKind;
typedef int fmi3IntervalQualifier;
typedef enum { fmi3OK, fmi3Warning, fmi3Discard, fmi3Error, fmi3Fatal } fmi3Status;
typedef void (*fmi3LogMessageCallback)(fmi3InstanceEnvironment, fmi3Status, fmi3String,
                                       fmi3String);
typedef void (*fmi3IntermediateUpdateCallback)(fmi3InstanceEnvironment, fmi3Float64, fmi3Boolean,
                                               fmi3Boolean, fmi3Boolean, fmi3Boolean,
                                               fmi3Boolean *, fmi3Float64 *);
typedef void (*fmi3ClockUpdateCallback)(fmi3InstanceEnvironment);
typedef void (*fmi3LockPreemptionCallback)(void);
typedef void (*fmi3UnlockPreemptionCallback)(void);

/* ---- the FMI 2.0 functions this forwards to ------------------------------- */
typedef void *fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef void (*fmi2CallbackLogger)(void *, const char *, int, const char *, const char *, ...);
typedef struct {
    fmi2CallbackLogger logger;
    void *(*allocate)(size_t, size_t);
    void (*release)(void *);
    void (*step_finished)(void *, int);
    void *environment;
} fmi2CallbackFunctions;

#define FMI2_FUNCTIONS(X)                                                                        \
    X(fmi2Component, fmi2Instantiate, (const char *, int, const char *, const char *,           \
                                       const fmi2CallbackFunctions *, int, int))                 \
    X(void, fmi2FreeInstance, (fmi2Component))                                                   \
    X(int, fmi2SetDebugLogging, (fmi2Component, int, size_t, const char *const[]))               \
    X(int, fmi2SetupExperiment, (fmi2Component, int, double, double, int, double))               \
    X(int, fmi2EnterInitializationMode, (fmi2Component))                                         \
    X(int, fmi2ExitInitializationMode, (fmi2Component))                                          \
    X(int, fmi2Terminate, (fmi2Component))                                                       \
    X(int, fmi2Reset, (fmi2Component))                                                           \
    X(int, fmi2GetReal, (fmi2Component, const fmi2ValueReference[], size_t, double[]))           \
    X(int, fmi2GetInteger, (fmi2Component, const fmi2ValueReference[], size_t, int[]))           \
    X(int, fmi2GetBoolean, (fmi2Component, const fmi2ValueReference[], size_t, int[]))           \
    X(int, fmi2GetString, (fmi2Component, const fmi2ValueReference[], size_t, const char *[]))   \
    X(int, fmi2SetReal, (fmi2Component, const fmi2ValueReference[], size_t, const double[]))     \
    X(int, fmi2SetInteger, (fmi2Component, const fmi2ValueReference[], size_t, const int[]))     \
    X(int, fmi2SetBoolean, (fmi2Component, const fmi2ValueReference[], size_t, const int[]))     \
    X(int, fmi2SetString, (fmi2Component, const fmi2ValueReference[], size_t,                   \
                           const char *const[]))                                                 \
    X(int, fmi2DoStep, (fmi2Component, double, double, int))                                     \
    X(int, fmi2GetFMUstate, (fmi2Component, void **))                                            \
    X(int, fmi2SetFMUstate, (fmi2Component, void *))                                             \
    X(int, fmi2FreeFMUstate, (fmi2Component, void **))                                           \
    X(int, fmi2SerializedFMUstateSize, (fmi2Component, void *, size_t *))                        \
    X(int, fmi2SerializeFMUstate, (fmi2Component, void *, char[], size_t))                       \
    X(int, fmi2DeSerializeFMUstate, (fmi2Component, const char[], size_t, void **))

#define POINTER(result, name, params) static result(*name) params;
FMI2_FUNCTIONS(POINTER)
#undef POINTER

#define EXPORT __attribute__((visibility("default")))
#define FMI2_LIBRARY "seasquirt_fmi2.so"
#define TABLE "seasquirt_fmi3.txt"

enum Type { FLOAT64, INT32, BOOLEAN, STRING, ENUMERATION, TIME, UINT64 };
static const char *const TYPE_NAMES[] = {"Float64", "Int32", "Boolean", "String",
                                         "Enumeration", "the independent variable", "UInt64"};

typedef struct {
    int type;
    uint32_t size;     /* elements at the largest extents */
    char *name;
    int64_t rows;      /* an array's row count: a structural parameter's reference, or -1 */
    uint32_t per_row;  /* its elements per row */
} Variable;

typedef struct {
    fmi2Component fmi2;
    fmi2CallbackFunctions callbacks; /* the FMI 2.0 layer logs through relay() */
    fmi3LogMessageCallback log;
    fmi3InstanceEnvironment environment;
    int logging_on;
    const char *function;          /* the fmi3 function running, for messages */
    Variable *variables;           /* indexed by value reference; size 0 = none */
    uint32_t count;                /* value references 0 .. count - 1 */
    fmi2ValueReference *references; /* expanded references of one call */
    void *buffer;                  /* Boolean / Int64 conversions of one call */
    size_t capacity;               /* elements of references and buffer */
    double time;                   /* the independent variable */
} Instance;

static void say(Instance *c, fmi3Status status, const char *format, ...) {
    if (!c || !c->log || (!c->logging_on && status < fmi3Error)) return;
    char text[1024];
    va_list arguments;
    va_start(arguments, format);
    vsnprintf(text, sizeof text, format, arguments);
    va_end(arguments);
    c->log(c->environment, status, status >= fmi3Error ? "logStatusError" : "logAll", text);
}

/* The FMI 2.0 layer's logger: its message is a format (a '%' comes as "%%"). */
static void relay(void *environment, const char *instance, int status, const char *category,
                  const char *message, ...) {
    (void)instance;
    Instance *c = environment;
    if (!c || !c->log || !message) return;
    va_list arguments;
    va_start(arguments, message);
    int n = vsnprintf(NULL, 0, message, arguments);
    va_end(arguments);
    char *text = malloc((size_t)(n > 0 ? n : 0) + strlen(c->function) + 2);
    if (!text) return;
    va_start(arguments, message);
    vsnprintf(text, (size_t)n + 1, message, arguments);
    va_end(arguments);
    size_t name = strspn(text, "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789");
    if (strncmp(text, "fmi2", 4) == 0 && text[name] == ':') { /* name the fmi3 function */
        size_t rest = strlen(text + name) + 1, own = strlen(c->function);
        memmove(text + own, text + name, rest);
        memcpy(text, c->function, own);
    }
    c->log(c->environment, status < fmi3OK || status > fmi3Fatal ? fmi3Error : (fmi3Status)status,
           category ? category : "logAll", text);
    free(text);
}

/* ---- loading the FMI 2.0 entry library, once per process ------------------- */
static char failure[4600] = "";

static void load(void) {
    Dl_info self;
    if (!dladdr((void *)&load, &self) || !self.dli_fname) {
        snprintf(failure, sizeof failure, "cannot find this library's own path (dladdr)");
        return;
    }
    char path[4200];
    snprintf(path, sizeof path, "%s", self.dli_fname);
    char *slash = strrchr(path, '/');
    snprintf(slash ? slash + 1 : path, sizeof path - (size_t)(slash ? slash + 1 - path : 0),
             "%s", FMI2_LIBRARY);
    void *library = dlopen(path, RTLD_NOW | RTLD_LOCAL | RTLD_NODELETE);
    if (!library) {
        snprintf(failure, sizeof failure, "cannot load %s: %s", path, dlerror());
        return;
    }
#define BIND(result, name, params)                                                        \
    if (!(*(void **)&name = dlsym(library, #name)) && !*failure)                          \
        snprintf(failure, sizeof failure, "%s lacks %s", path, #name);
    FMI2_FUNCTIONS(BIND)
#undef BIND
}

/* resources/seasquirt_fmi3.txt into c->variables; 0 with the reason logged on failure. */
static int read_table(Instance *c, const char *resources) {
    char path[4200];
    snprintf(path, sizeof path, "%s/" TABLE, resources);
    FILE *f = fopen(path, "r");
    if (!f) {
        say(c, fmi3Error, "fmi3InstantiateCoSimulation: cannot read %s (is the resource path "
            "right?)", path);
        return 0;
    }
    char line[1200], name[1024];
    unsigned long vr, size, per_row;
    long long rows;
    int type;
    while (fgets(line, sizeof line, f)) {
        if (line[0] == '#' || sscanf(line, "%lu %d %lu %1023s %lld %lu", &vr, &type, &size, name,
                                     &rows, &per_row) != 6)
            continue;
        if (vr >= c->count) {
            Variable *grown = realloc(c->variables, (vr + 1) * sizeof *grown);
            if (!grown) break;
            memset(grown + c->count, 0, (vr + 1 - c->count) * sizeof *grown);
            c->variables = grown;
            c->count = (uint32_t)vr + 1;
        }
        c->variables[vr] = (Variable){type, (uint32_t)size, strdup(name), rows,
                                      (uint32_t)per_row};
    }
    fclose(f);
    return c->count > 0;
}

/* The resource path as the file URI fmi2Instantiate takes ('%' escaped). */
static char *resource_uri(const char *path) {
    size_t n = strlen(path);
    char *uri = malloc(3 * n + 8), *q = uri;
    if (!uri) return NULL;
    q += sprintf(q, "file://");
    for (const char *p = path; *p; p++)
        q += (*p == '%') ? sprintf(q, "%%25") : sprintf(q, "%c", *p);
    return uri;
}

static void discard(Instance *c) {
    for (uint32_t i = 0; i < c->count; i++) free(c->variables[i].name);
    free(c->variables);
    free(c->references);
    free(c->buffer);
    free(c);
}

EXPORT fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
    fmi3Boolean logging_on, fmi3Boolean event_mode_used, fmi3Boolean early_return_allowed,
    const fmi3ValueReference intermediate[], size_t n_intermediate,
    fmi3InstanceEnvironment environment, fmi3LogMessageCallback log,
    fmi3IntermediateUpdateCallback intermediate_update) {
    (void)early_return_allowed; (void)intermediate; (void)n_intermediate;
    (void)intermediate_update;
    static pthread_once_t once = PTHREAD_ONCE_INIT;
    Instance *c = calloc(1, sizeof *c);
    if (!c) return NULL;
    c->log = log;
    c->environment = environment;
    c->logging_on = logging_on;
    c->function = "fmi3InstantiateCoSimulation";
    c->callbacks = (fmi2CallbackFunctions){relay, NULL, NULL, NULL, c};
    if (event_mode_used) {
        say(c, fmi3Error, "%s: this FMU has no event mode (hasEventMode=false)", c->function);
        discard(c);
        return NULL;
    }
    pthread_once(&once, load);
    if (*failure) {
        say(c, fmi3Error, "%s: %s", c->function, failure);
        discard(c);
        return NULL;
    }
    char *uri = resource_uri(resources ? resources : "");
    if (uri && read_table(c, resources ? resources : ""))
        c->fmi2 = fmi2Instantiate(name, 1 /* fmi2CoSimulation */, token, uri, &c->callbacks,
                                  visible, logging_on);
    free(uri);
    if (!c->fmi2) {
        discard(c);
        return NULL;
    }
    return c;
}

EXPORT fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token,
                                                 fmi3String resources, fmi3Boolean visible,
                                                 fmi3Boolean logging_on,
                                                 fmi3InstanceEnvironment environment,
                                                 fmi3LogMessageCallback log) {
    (void)name; (void)token; (void)resources; (void)visible; (void)logging_on;
    if (log) log(environment, fmi3Error, "logStatusError",
                 "fmi3InstantiateModelExchange: this FMU supports co-simulation only");
    return NULL;
}

EXPORT fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
    fmi3Boolean logging_on, fmi3InstanceEnvironment environment, fmi3LogMessageCallback log,
    fmi3ClockUpdateCallback clock_update, fmi3LockPreemptionCallback lock,
    fmi3UnlockPreemptionCallback unlock) {
    (void)name; (void)token; (void)resources; (void)visible; (void)logging_on;
    (void)clock_update; (void)lock; (void)unlock;
    if (log) log(environment, fmi3Error, "logStatusError",
                 "fmi3InstantiateScheduledExecution: this FMU supports co-simulation only");
    return NULL;
}

EXPORT void fmi3FreeInstance(fmi3Instance instance) {
    Instance *c = instance;
    if (!c) return;
    c->function = "fmi3FreeInstance";
    if (c->fmi2) fmi2FreeInstance(c->fmi2);
    discard(c);
}

EXPORT const char *fmi3GetVersion(void) { return "3.0"; }

static fmi3Status status_of(int status) {
    return status < fmi3OK || status > fmi3Fatal ? fmi3Error : (fmi3Status)status;
}

/* The instance of a call that needs the FMI 2.0 instance, named for messages; else NULL. */
static Instance *begin(fmi3Instance instance, const char *function) {
    Instance *c = instance;
    if (!c || !c->fmi2) return NULL;
    c->function = function;
    return c;
}

/* Run one forwarded call with c->function naming it; a NULL instance is fmi3Error. */
#define FORWARD(instance, name, call)                                         \
    do {                                                                      \
        Instance *c = begin(instance, name);                                  \
        return c ? status_of(call) : fmi3Error;                               \
    } while (0)

EXPORT fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean logging_on,
                                      size_t n, const fmi3String categories[]) {
    if (instance) ((Instance *)instance)->logging_on = logging_on;
    FORWARD(instance, "fmi3SetDebugLogging",
            fmi2SetDebugLogging(c->fmi2, logging_on, n, categories));
}

EXPORT fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean tolerance_defined,
                                              fmi3Float64 tolerance, fmi3Float64 start,
                                              fmi3Boolean stop_defined, fmi3Float64 stop) {
    Instance *c = begin(instance, "fmi3EnterInitializationMode");
    if (!c) return fmi3Error;
    c->time = start;
    fmi3Status setup = status_of(fmi2SetupExperiment(c->fmi2, tolerance_defined, tolerance, start,
                                                     stop_defined, stop));
    if (setup >= fmi3Error) return setup;
    fmi3Status entered = status_of(fmi2EnterInitializationMode(c->fmi2));
    return entered > setup ? entered : setup;
}

EXPORT fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    FORWARD(instance, "fmi3ExitInitializationMode", fmi2ExitInitializationMode(c->fmi2));
}

EXPORT fmi3Status fmi3Terminate(fmi3Instance instance) {
    FORWARD(instance, "fmi3Terminate", fmi2Terminate(c->fmi2));
}

EXPORT fmi3Status fmi3Reset(fmi3Instance instance) {
    if (instance) ((Instance *)instance)->time = 0.0;
    FORWARD(instance, "fmi3Reset", fmi2Reset(c->fmi2));
}

EXPORT fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    /* Without event mode the instance is in step mode after initialization already. */
    return instance ? fmi3OK : fmi3Error;
}

EXPORT fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 t, fmi3Float64 h,
                             fmi3Boolean no_set_prior, fmi3Boolean *event_handling_needed,
                             fmi3Boolean *terminate, fmi3Boolean *early_return,
                             fmi3Float64 *last_successful_time) {
    Instance *c = begin(instance, "fmi3DoStep");
    if (!c) return fmi3Error;
    fmi3Status status = status_of(fmi2DoStep(c->fmi2, t, h, no_set_prior));
    if (status <= fmi3Warning) c->time = t + h;
    if (event_handling_needed) *event_handling_needed = false;
    if (terminate) *terminate = false;
    if (early_return) *early_return = false;
    if (last_successful_time) *last_successful_time = c->time;
    return status;
}

/* ---- variables ------------------------------------------------------------ */
#include "fmi3_variables.c"

/* ---- FMU state: the FMI 2.0 runtime's (the slave's pickled state) --------- */
EXPORT fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *state) {
    FORWARD(instance, "fmi3GetFMUState", fmi2GetFMUstate(c->fmi2, state));
}

EXPORT fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState state) {
    FORWARD(instance, "fmi3SetFMUState", fmi2SetFMUstate(c->fmi2, state));
}

EXPORT fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *state) {
    FORWARD(instance, "fmi3FreeFMUState", fmi2FreeFMUstate(c->fmi2, state));
}

EXPORT fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState state,
                                             size_t *size) {
    FORWARD(instance, "fmi3SerializedFMUStateSize",
            fmi2SerializedFMUstateSize(c->fmi2, state, size));
}

EXPORT fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState state,
                                        fmi3Byte serialized[], size_t size) {
    FORWARD(instance, "fmi3SerializeFMUState",
            fmi2SerializeFMUstate(c->fmi2, state, (char *)serialized, size));
}

EXPORT fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serialized[],
                                          size_t size, fmi3FMUState *state) {
    FORWARD(instance, "fmi3DeserializeFMUState",
            fmi2DeSerializeFMUstate(c->fmi2, (const char *)serialized, size, state));
}

#include "fmi3_unsupported.c"
