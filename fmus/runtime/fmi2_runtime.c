/* seasquirt's FMI 2.0 co-simulation runtime: runs an FMU's Python slave.
 *
 * build_fmus.py compiles this file with the system C compiler into every FMU's
 * binaries/linux64/seasquirt_runtime.so; the library the host loads,
 * <modelIdentifier>.so, is fmi2_loader.c, which finds an interpreter and then
 * loads this one and forwards every FMI call to it. Both replace pythonfmu 0.7's
 * binary (which stays the fallback where no compiler exists). Why a runtime of
 * our own:
 *
 *  - Statuses as FMI 2.0 defines them. pythonfmu turns every Python exception into
 *    fmi2Fatal ("all instances irreparably corrupted") and has no way to return
 *    fmi2Error. Here a Python exception in one call is fmi2Error from that call,
 *    logged in one line (type and message, no traceback), and every other
 *    instance is unaffected; the slave's _fmi2_* methods return the status.
 *  - Never unloaded: linked with -z nodelete, so a host's dlclose (fmpy's
 *    freeInstance, Ecos's free) leaves the library and the interpreter's view of
 *    it intact; re-opening it at the same path gets the same library.
 *  - The interpreter is never finalized by the FMU: a Python host keeps its own;
 *    a non-Python host gets one started here on first use and kept to process
 *    exit (pythonfmu's Py_Finalize in a library destructor is what aborts with
 *    numpy's libgfortran).
 *  - No per-message leak: each log message's text is copied and the Python
 *    objects released (pythonfmu 0.7 keeps every message's bytes).
 *  - The slave module is imported once (PyImport_ImportModule), not re-executed
 *    per instance, so no reference-count workaround is needed.
 *
 * Python side (fmus/common/fmi.py, SlaveBase): the module named in
 * resources/seasquirt_runtime.txt has an attribute SLAVE, the slave class. The
 * runtime calls its methods _fmi2_setup_experiment(start, stop|None, tol|None),
 * _fmi2_enter_initialization_mode(), _fmi2_exit_initialization_mode(),
 * _fmi2_do_step(t, h), _fmi2_terminate(), _fmi2_set(kind, vrs, values) and
 * _fmi2_get(kind, vrs) (kind 0 Real, 1 Integer, 2 Boolean, 3 String); each
 * returns an fmi2Status (int; None means fmi2OK) or, for _fmi2_get, the values.
 * State: _get_fmu_state(), _set_fmu_state(s), SLAVE._fmu_state_to_bytes(s),
 * SLAVE._fmu_state_from_bytes(b), as pythonfmu's. Messages: the slave's
 * log_queue of objects with status, category and msg, drained after each call.
 *
 * The Python C API is used through the stable ABI (Py_LIMITED_API 3.11), so one
 * binary serves every CPython >= 3.11. libpython is not linked: the process's
 * interpreter is used, the host's own or the one the loader started.
 */
#define PY_SSIZE_T_CLEAN
#define Py_LIMITED_API 0x030B0000
#include <Python.h>

#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- FMI 2.0 types (fmi2TypesPlatform.h, fmi2FunctionTypes.h) ---------- */
typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;
#define fmi2True 1
#define fmi2False 0
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef enum { fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime, fmi2Terminated } fmi2StatusKind;
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
typedef void *(*fmi2CallbackAllocateMemory)(size_t, size_t);
typedef void (*fmi2CallbackFreeMemory)(void *);
typedef void (*fmi2StepFinished)(fmi2ComponentEnvironment, fmi2Status);
typedef struct {
    const fmi2CallbackLogger logger;
    const fmi2CallbackAllocateMemory allocateMemory;
    const fmi2CallbackFreeMemory freeMemory;
    const fmi2StepFinished stepFinished;
    const fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

#define EXPORT __attribute__((visibility("default")))

enum { KIND_REAL, KIND_INTEGER, KIND_BOOLEAN, KIND_STRING };

typedef struct {
    char *instance_name;
    char *resources;              /* a plain path, not a URI */
    int visible;
    int logging_on;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment environment;
    PyObject *cls;                /* the slave class */
    PyObject *slave;              /* the instance */
    PyObject *queue;              /* slave.log_queue */
    PyObject *set, *get, *do_step; /* bound methods used every step */
    PyObject *strings;            /* keeps fmi2GetString's results alive */
    double last_successful_time;
} Instance;

/* One log message copied out of Python, sent after the GIL is released. */
typedef struct Message {
    fmi2Status status;
    char *category;
    char *text;
    struct Message *next;
} Message;

static char *copy(const char *text) {
    size_t n = strlen(text ? text : "");
    char *out = malloc(n + 1);
    if (out) memcpy(out, text ? text : "", n + 1);
    return out;
}

static void emit(Instance *c, fmi2Status status, const char *category, const char *text) {
    /* Errors always reach the host (as the Reference FMUs' do); other messages
     * only with logging on. The message is the logger's format
     * argument (a host written in Python cannot read variadic arguments), so
     * a literal '%' goes as "%%". */
    if (!c->logger || (!c->logging_on && status < fmi2Error)) return;
    size_t n = 0;
    for (const char *p = text; *p; p++) n += (*p == '%') ? 2 : 1;
    char *escaped = malloc(n + 1);
    if (!escaped) return;
    char *q = escaped;
    for (const char *p = text; *p; p++) {
        *q++ = *p;
        if (*p == '%') *q++ = '%';
    }
    *q = 0;
    c->logger(c->environment, c->instance_name, status, category, escaped);
    free(escaped);
}

static void send(Instance *c, Message *list) {
    while (list) {
        Message *next = list->next;
        emit(c, list->status, list->category, list->text);
        free(list->category);
        free(list->text);
        free(list);
        list = next;
    }
}

static Message *push(Message **tail, fmi2Status status, const char *category, const char *text) {
    Message *m = calloc(1, sizeof *m);
    if (!m) return NULL;
    m->status = status;
    m->category = copy(category);
    m->text = copy(text);
    *tail = m;
    return m;
}

/* The pending Python exception as one line, "Type: message"; clears it. */
static char *exception_text(void) {
    PyObject *type, *value, *trace;
    PyErr_Fetch(&type, &value, &trace);
    char *out = NULL;
    PyObject *name = type ? PyObject_GetAttrString(type, "__name__") : NULL;
    PyObject *text = value ? PyObject_Str(value) : NULL;
    const char *n = name ? PyUnicode_AsUTF8AndSize(name, NULL) : NULL;
    const char *t = text ? PyUnicode_AsUTF8AndSize(text, NULL) : NULL;
    PyErr_Clear();
    size_t size = (n ? strlen(n) : 9) + (t ? strlen(t) : 0) + 4;
    out = malloc(size);
    if (out) snprintf(out, size, "%s: %s", n ? n : "exception", t ? t : "");
    Py_XDECREF(name);
    Py_XDECREF(text);
    Py_XDECREF(type);
    Py_XDECREF(value);
    Py_XDECREF(trace);
    return out;
}

/* Move the slave's queued messages into a C list and empty the queue. */
static void drain(Instance *c, Message **head) {
    Message **tail = head;
    while (*tail) tail = &(*tail)->next;
    if (!c->queue) return;
    Py_ssize_t n = PyList_Size(c->queue);
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *item = PyList_GetItem(c->queue, i); /* borrowed */
        PyObject *status = PyObject_GetAttrString(item, "status");
        PyObject *category = PyObject_GetAttrString(item, "category");
        PyObject *msg = PyObject_GetAttrString(item, "msg");
        PyObject *text = msg ? PyObject_Str(msg) : NULL;
        long s = status ? PyLong_AsLong(status) : fmi2Error;
        const char *cat = (category && category != Py_None) ? PyUnicode_AsUTF8AndSize(category, NULL) : NULL;
        const char *t = text ? PyUnicode_AsUTF8AndSize(text, NULL) : NULL;
        if (PyErr_Occurred()) PyErr_Clear();
        if (s < fmi2OK || s > fmi2Pending) s = fmi2Error;
        Message *m = push(tail, (fmi2Status)s, cat ? cat : "logAll", t ? t : "?");
        if (m) tail = &m->next;
        Py_XDECREF(status);
        Py_XDECREF(category);
        Py_XDECREF(msg);
        Py_XDECREF(text);
    }
    if (n > 0 && PyList_SetSlice(c->queue, 0, n, NULL) != 0) PyErr_Clear();
}

/* A failed Python call: one error message naming the FMI function. */
static fmi2Status failed(Instance *c, const char *function, Message **head) {
    (void)c;
    char *reason = exception_text();
    size_t size = strlen(function) + (reason ? strlen(reason) : 0) + 4;
    char *text = malloc(size);
    if (text) snprintf(text, size, "%s: %s", function, reason ? reason : "failed");
    Message **tail = head;
    while (*tail) tail = &(*tail)->next;
    push(tail, fmi2Error, "logStatusError", text ? text : function);
    free(text);
    free(reason);
    return fmi2Error;
}

/* The status a slave method returned: None -> OK, an int 0..4 -> itself. */
static fmi2Status status_of(PyObject *result) {
    if (result == Py_None) return fmi2OK;
    long s = PyLong_AsLong(result);
    if (PyErr_Occurred()) { PyErr_Clear(); return fmi2Error; }
    return (s < fmi2OK || s > fmi2Fatal) ? fmi2Error : (fmi2Status)s;
}

/* End of a call: collect the slave's messages, release the GIL, then send them
 * (the host's logger never runs while this thread holds the GIL). */
static void leave(Instance *c, Message *messages, PyGILState_STATE gil) {
    drain(c, &messages);
    PyGILState_Release(gil);
    send(c, messages);
}

/* Call a slave method by name and turn the outcome into a status. */
/* An instance without a slave (fmi2Reset failed to create one) answers fmi2Error. */
static int usable(Instance *c) {
    return c != NULL && c->slave != NULL && c->cls != NULL;
}

static fmi2Status call_named(Instance *c, const char *function, const char *name, PyObject *(*make_args)(void *), void *data) {
    Message *messages = NULL;
    fmi2Status status;
    if (!usable(c)) return fmi2Error;
    PyGILState_STATE gil = PyGILState_Ensure();
    PyObject *args = make_args ? make_args(data) : PyTuple_New(0);
    PyObject *method = PyObject_GetAttrString(c->slave, name);
    PyObject *result = (method && args) ? PyObject_CallObject(method, args) : NULL;
    status = result ? status_of(result) : failed(c, function, &messages);
    Py_XDECREF(result);
    Py_XDECREF(method);
    Py_XDECREF(args);
    leave(c, messages, gil);
    return status;
}

/* ---- the interpreter ------------------------------------------------------ */
static void start_interpreter(void) {
    if (!Py_IsInitialized()) {
        /* A non-Python host: start an interpreter and keep it for the life of
         * the process; release the GIL so any thread can take it. */
        Py_InitializeEx(0);
        PyEval_SaveThread();
    }
}

static void ensure_interpreter(void) {
    static pthread_once_t once = PTHREAD_ONCE_INIT;
    pthread_once(&once, start_interpreter);
}

static char *read_first_line(const char *path) {
    FILE *f = fopen(path, "r");
    if (!f) return NULL;
    char buffer[1024];
    char *out = NULL;
    if (fgets(buffer, sizeof buffer, f)) {
        buffer[strcspn(buffer, "\r\n")] = 0;
        out = copy(buffer);
    }
    fclose(f);
    return out;
}

/* "file:///a%20b/resources/" -> "/a b/resources" */
static char *uri_to_path(const char *uri) {
    const char *p = uri ? uri : "";
    if (strncmp(p, "file://", 7) == 0) {
        p += 7;
        if (strncmp(p, "localhost/", 10) == 0) p += 9;
    } else if (strncmp(p, "file:/", 6) == 0) {
        p += 5;
    }
    char *out = malloc(strlen(p) + 1);
    if (!out) return NULL;
    size_t n = 0;
    for (; *p; p++) {
        if (p[0] == '%' && p[1] && p[2]) {
            char hex[3] = {p[1], p[2], 0};
            out[n++] = (char)strtol(hex, NULL, 16);
            p += 2;
        } else {
            out[n++] = *p;
        }
    }
    while (n > 1 && out[n - 1] == '/') n--;
    out[n] = 0;
    return out;
}

static void release(Instance *c) {
    Py_XDECREF(c->set);
    Py_XDECREF(c->get);
    Py_XDECREF(c->do_step);
    Py_XDECREF(c->queue);
    Py_XDECREF(c->slave);
    Py_XDECREF(c->strings);
    c->set = c->get = c->do_step = c->queue = c->slave = c->strings = NULL;
}

/* Create the Python slave; on failure push the reason and return 0. GIL held. */
static int create_slave(Instance *c, Message **messages) {
    release(c);
    PyObject *kwargs = Py_BuildValue("{s:s,s:s,s:O}", "instance_name", c->instance_name,
                                     "resources", c->resources, "visible",
                                     c->visible ? Py_True : Py_False);
    PyObject *args = PyTuple_New(0);
    c->slave = (kwargs && args) ? PyObject_Call(c->cls, args, kwargs) : NULL;
    Py_XDECREF(kwargs);
    Py_XDECREF(args);
    if (!c->slave) { failed(c, "fmi2Instantiate", messages); return 0; }
    c->queue = PyObject_GetAttrString(c->slave, "log_queue");
    c->set = PyObject_GetAttrString(c->slave, "_fmi2_set");
    c->get = PyObject_GetAttrString(c->slave, "_fmi2_get");
    c->do_step = PyObject_GetAttrString(c->slave, "_fmi2_do_step");
    c->strings = PyList_New(0);
    if (!c->queue || !c->set || !c->get || !c->do_step || !c->strings || !PyList_Check(c->queue)) {
        failed(c, "fmi2Instantiate", messages);
        return 0;
    }
    return 1;
}

/* ---- FMI 2.0 functions ---------------------------------------------------- */
EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

EXPORT fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                     fmi2String fmuResourceLocation,
                                     const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                                     fmi2Boolean loggingOn) {
    (void)fmuGUID;
    Instance *c = calloc(1, sizeof *c);
    if (!c) return NULL;
    c->instance_name = copy(instanceName ? instanceName : "");
    c->resources = uri_to_path(fmuResourceLocation);
    c->visible = visible;
    c->logging_on = loggingOn;
    c->logger = functions ? functions->logger : NULL;
    c->environment = functions ? functions->componentEnvironment : NULL;
    c->last_successful_time = 0.0;
    if (fmuType != fmi2CoSimulation) {
        emit(c, fmi2Error, "logStatusError", "fmi2Instantiate: this FMU supports co-simulation only");
        free(c->instance_name); free(c->resources); free(c);
        return NULL;
    }
    ensure_interpreter();
    Message *messages = NULL;
    int ok = 0;
    PyGILState_STATE gil = PyGILState_Ensure();
    char *txt = NULL;
    size_t size = strlen(c->resources) + 32;
    char *path = malloc(size);
    if (path) {
        snprintf(path, size, "%s/seasquirt_runtime.txt", c->resources);
        txt = read_first_line(path);
        free(path);
    }
    if (!txt) {
        Message **tail = &messages;
        push(tail, fmi2Error, "logStatusError",
             "fmi2Instantiate: resources/seasquirt_runtime.txt is missing (is the resource location right?)");
    } else {
        PyObject *sys_path = PySys_GetObject("path"); /* borrowed */
        PyObject *resources = PyUnicode_FromString(c->resources);
        if (sys_path && resources && PySequence_Contains(sys_path, resources) == 0)
            PyList_Insert(sys_path, 0, resources);
        Py_XDECREF(resources);
        PyObject *module = PyImport_ImportModule(txt);
        c->cls = module ? PyObject_GetAttrString(module, "SLAVE") : NULL;
        Py_XDECREF(module);
        if (!c->cls)
            failed(c, "fmi2Instantiate", &messages);
        else
            ok = create_slave(c, &messages);
        drain(c, &messages);
        free(txt);
    }
    if (!ok) {
        release(c);
        Py_XDECREF(c->cls);
        c->cls = NULL;
    }
    PyGILState_Release(gil);
    send(c, messages);
    if (!ok) {
        free(c->instance_name); free(c->resources); free(c);
        return NULL;
    }
    return c;
}

EXPORT void fmi2FreeInstance(fmi2Component component) {
    Instance *c = component;
    if (!c) return;
    if (Py_IsInitialized()) {
        PyGILState_STATE gil = PyGILState_Ensure();
        release(c);
        Py_XDECREF(c->cls);
        PyGILState_Release(gil);
    }
    free(c->instance_name);
    free(c->resources);
    free(c);
}

EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component component, fmi2Boolean loggingOn, size_t n,
                                      const fmi2String categories[]) {
    (void)n; (void)categories;
    Instance *c = component;
    if (!c) return fmi2Error;
    c->logging_on = loggingOn;
    return fmi2OK;
}

typedef struct { double start, stop, tolerance; int has_stop, has_tolerance; } Setup;

static PyObject *setup_args(void *data) {
    Setup *s = data;
    PyObject *stop = s->has_stop ? PyFloat_FromDouble(s->stop) : Py_NewRef(Py_None);
    PyObject *tol = s->has_tolerance ? PyFloat_FromDouble(s->tolerance) : Py_NewRef(Py_None);
    PyObject *args = Py_BuildValue("(dOO)", s->start, stop, tol);
    Py_XDECREF(stop);
    Py_XDECREF(tol);
    return args;
}

EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                                      fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Setup s = {startTime, stopTime, tolerance, stopTimeDefined, toleranceDefined};
    if (c) ((Instance *)c)->last_successful_time = startTime;
    return call_named(c, "fmi2SetupExperiment", "_fmi2_setup_experiment", setup_args, &s);
}

EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    return call_named(c, "fmi2EnterInitializationMode", "_fmi2_enter_initialization_mode", NULL, NULL);
}

EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    return call_named(c, "fmi2ExitInitializationMode", "_fmi2_exit_initialization_mode", NULL, NULL);
}

EXPORT fmi2Status fmi2Terminate(fmi2Component c) {
    return call_named(c, "fmi2Terminate", "_fmi2_terminate", NULL, NULL);
}

EXPORT fmi2Status fmi2Reset(fmi2Component component) {
    Instance *c = component;
    if (!c) return fmi2Error;
    Message *messages = NULL;
    PyGILState_STATE gil = PyGILState_Ensure();
    int ok = create_slave(c, &messages);
    leave(c, messages, gil);
    return ok ? fmi2OK : fmi2Error;
}

/* ---- variables ------------------------------------------------------------ */
static PyObject *references(const fmi2ValueReference vr[], size_t nvr) {
    PyObject *t = PyTuple_New((Py_ssize_t)nvr);
    if (!t) return NULL;
    for (size_t i = 0; i < nvr; i++) {
        PyObject *v = PyLong_FromUnsignedLong(vr[i]);
        if (!v) { Py_DECREF(t); return NULL; }
        PyTuple_SetItem(t, (Py_ssize_t)i, v);
    }
    return t;
}

static fmi2Status set_values(Instance *c, const char *function, int kind, const fmi2ValueReference vr[],
                             size_t nvr, const void *values) {
    if (!usable(c)) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    Message *messages = NULL;
    fmi2Status status = fmi2Error;
    PyGILState_STATE gil = PyGILState_Ensure();
    PyObject *vrs = references(vr, nvr);
    PyObject *list = PyTuple_New((Py_ssize_t)nvr);
    for (size_t i = 0; list && i < nvr; i++) {
        PyObject *v;
        switch (kind) {
        case KIND_REAL: v = PyFloat_FromDouble(((const fmi2Real *)values)[i]); break;
        case KIND_INTEGER: v = PyLong_FromLong(((const fmi2Integer *)values)[i]); break;
        case KIND_BOOLEAN: v = PyBool_FromLong(((const fmi2Boolean *)values)[i]); break;
        default: {
            const char *s = ((const fmi2String *)values)[i];
            v = PyUnicode_FromString(s ? s : "");
        }
        }
        if (!v) { Py_CLEAR(list); break; }
        PyTuple_SetItem(list, (Py_ssize_t)i, v);
    }
    PyObject *result = (vrs && list) ? PyObject_CallFunction(c->set, "iOO", kind, vrs, list) : NULL;
    status = result ? status_of(result) : failed(c, function, &messages);
    Py_XDECREF(result);
    Py_XDECREF(vrs);
    Py_XDECREF(list);
    leave(c, messages, gil);
    return status;
}

static fmi2Status get_values(Instance *c, const char *function, int kind, const fmi2ValueReference vr[],
                             size_t nvr, void *values) {
    if (!usable(c)) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    Message *messages = NULL;
    fmi2Status status = fmi2OK;
    PyGILState_STATE gil = PyGILState_Ensure();
    PyObject *vrs = references(vr, nvr);
    PyObject *result = vrs ? PyObject_CallFunction(c->get, "iO", kind, vrs) : NULL;
    PyObject *seq = result ? PySequence_Fast(result, "_fmi2_get must return a sequence") : NULL;
    if (!seq) {
        status = failed(c, function, &messages);
    } else if (PySequence_Size(seq) != (Py_ssize_t)nvr) {
        PyErr_Format(PyExc_ValueError, "%zd values for %zu value references", PySequence_Size(seq), nvr);
        status = failed(c, function, &messages);
    } else {
        if (kind == KIND_STRING) PyList_SetSlice(c->strings, 0, PyList_Size(c->strings), NULL);
        for (size_t i = 0; i < nvr && status == fmi2OK; i++) {
            PyObject *item = PySequence_GetItem(seq, (Py_ssize_t)i); /* new */
            switch (kind) {
            case KIND_REAL: ((fmi2Real *)values)[i] = PyFloat_AsDouble(item); break;
            case KIND_INTEGER: ((fmi2Integer *)values)[i] = (fmi2Integer)PyLong_AsLong(item); break;
            case KIND_BOOLEAN: ((fmi2Boolean *)values)[i] = PyObject_IsTrue(item) == 1; break;
            default:
                PyList_Append(c->strings, item);
                ((fmi2String *)values)[i] = PyUnicode_AsUTF8AndSize(item, NULL);
            }
            Py_XDECREF(item);
            if (PyErr_Occurred()) status = failed(c, function, &messages);
        }
    }
    Py_XDECREF(seq);
    Py_XDECREF(result);
    Py_XDECREF(vrs);
    leave(c, messages, gil);
    return status;
}

EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    return set_values(c, "fmi2SetReal", KIND_REAL, vr, nvr, value);
}
EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    return set_values(c, "fmi2SetInteger", KIND_INTEGER, vr, nvr, value);
}
EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    return set_values(c, "fmi2SetBoolean", KIND_BOOLEAN, vr, nvr, value);
}
EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    return set_values(c, "fmi2SetString", KIND_STRING, vr, nvr, value);
}
EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    return get_values(c, "fmi2GetReal", KIND_REAL, vr, nvr, value);
}
EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    return get_values(c, "fmi2GetInteger", KIND_INTEGER, vr, nvr, value);
}
EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    return get_values(c, "fmi2GetBoolean", KIND_BOOLEAN, vr, nvr, value);
}
EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    return get_values(c, "fmi2GetString", KIND_STRING, vr, nvr, value);
}

/* ---- stepping ------------------------------------------------------------- */
EXPORT fmi2Status fmi2DoStep(fmi2Component component, fmi2Real t, fmi2Real h, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    Instance *c = component;
    if (!usable(c)) return fmi2Error;
    Message *messages = NULL;
    PyGILState_STATE gil = PyGILState_Ensure();
    PyObject *result = PyObject_CallFunction(c->do_step, "dd", t, h);
    fmi2Status status = result ? status_of(result) : failed(c, "fmi2DoStep", &messages);
    Py_XDECREF(result);
    leave(c, messages, gil);
    if (status <= fmi2Warning) c->last_successful_time = t + h;
    return status;
}

EXPORT fmi2Status fmi2CancelStep(fmi2Component c) {
    if (c) emit(c, fmi2Error, "logStatusError", "fmi2CancelStep: doStep never returns fmi2Pending");
    return fmi2Error;
}

EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s; (void)value;
    if (c) emit(c, fmi2Discard, "logStatusDiscard", "fmi2GetStatus: no asynchronous steps");
    return fmi2Discard;
}

EXPORT fmi2Status fmi2GetRealStatus(fmi2Component component, const fmi2StatusKind s, fmi2Real *value) {
    Instance *c = component;
    if (c && s == fmi2LastSuccessfulTime && value) {
        *value = c->last_successful_time;
        return fmi2OK;
    }
    if (c) emit(c, fmi2Discard, "logStatusDiscard", "fmi2GetRealStatus: only fmi2LastSuccessfulTime");
    return fmi2Discard;
}

EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s; (void)value;
    if (c) emit(c, fmi2Discard, "logStatusDiscard", "fmi2GetIntegerStatus: not provided");
    return fmi2Discard;
}

EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component component, const fmi2StatusKind s, fmi2Boolean *value) {
    Instance *c = component;
    if (c && s == fmi2Terminated && value) {
        *value = fmi2False;
        return fmi2OK;
    }
    if (c) emit(c, fmi2Discard, "logStatusDiscard", "fmi2GetBooleanStatus: only fmi2Terminated");
    return fmi2Discard;
}

EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s; (void)value;
    if (c) emit(c, fmi2Discard, "logStatusDiscard", "fmi2GetStringStatus: not provided");
    return fmi2Discard;
}

/* ---- derivatives: not provided (the modelDescription says so) -------------- */
EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                               const fmi2ValueReference z[], size_t nz,
                                               const fmi2Real du[], fmi2Real dz[]) {
    (void)u; (void)nu; (void)z; (void)nz; (void)du; (void)dz;
    if (c) emit(c, fmi2Error, "logStatusError", "fmi2GetDirectionalDerivative: not provided");
    return fmi2Error;
}

EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                              const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    if (c) emit(c, fmi2Error, "logStatusError", "fmi2SetRealInputDerivatives: not provided");
    return fmi2Error;
}

EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                               const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    if (c) emit(c, fmi2Error, "logStatusError", "fmi2GetRealOutputDerivatives: not provided");
    return fmi2Error;
}

/* ---- FMU state: a Python object (the slave's pickled state) --------------- */
EXPORT fmi2Status fmi2GetFMUstate(fmi2Component component, fmi2FMUstate *state) {
    Instance *c = component;
    if (!usable(c) || !state) return fmi2Error;
    Message *messages = NULL;
    fmi2Status status = fmi2OK;
    PyGILState_STATE gil = PyGILState_Ensure();
    PyObject *result = PyObject_CallMethod(c->slave, "_get_fmu_state", NULL);
    if (!result) {
        status = failed(c, "fmi2GetFMUstate", &messages);
    } else {
        Py_XDECREF((PyObject *)*state); /* a state passed in is overwritten */
        *state = result;
    }
    leave(c, messages, gil);
    return status;
}

EXPORT fmi2Status fmi2SetFMUstate(fmi2Component component, fmi2FMUstate state) {
    Instance *c = component;
    if (!usable(c) || !state) return fmi2Error;
    Message *messages = NULL;
    PyGILState_STATE gil = PyGILState_Ensure();
    PyObject *result = PyObject_CallMethod(c->slave, "_set_fmu_state", "(O)", (PyObject *)state);
    fmi2Status status = result ? fmi2OK : failed(c, "fmi2SetFMUstate", &messages);
    Py_XDECREF(result);
    leave(c, messages, gil);
    return status;
}

EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    if (!c || !state) return fmi2Error;
    if (*state) {
        PyGILState_STATE gil = PyGILState_Ensure();
        Py_DECREF((PyObject *)*state);
        PyGILState_Release(gil);
        *state = NULL;
    }
    return fmi2OK;
}

/* The serialized state as bytes (new reference), or NULL with the reason pushed. */
static PyObject *state_bytes(Instance *c, fmi2FMUstate state, const char *function, Message **messages) {
    PyObject *bytes = PyObject_CallMethod(c->cls, "_fmu_state_to_bytes", "(O)", (PyObject *)state);
    if (bytes && !PyBytes_Check(bytes)) {
        Py_DECREF(bytes);
        bytes = NULL;
        PyErr_SetString(PyExc_TypeError, "_fmu_state_to_bytes must return bytes");
    }
    if (!bytes) failed(c, function, messages);
    return bytes;
}

EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component component, fmi2FMUstate state, size_t *size) {
    Instance *c = component;
    if (!usable(c) || !state || !size) return fmi2Error;
    Message *messages = NULL;
    PyGILState_STATE gil = PyGILState_Ensure();
    PyObject *bytes = state_bytes(c, state, "fmi2SerializedFMUstateSize", &messages);
    if (bytes) *size = (size_t)PyBytes_Size(bytes);
    Py_XDECREF(bytes);
    leave(c, messages, gil);
    return bytes ? fmi2OK : fmi2Error;
}

EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component component, fmi2FMUstate state, fmi2Byte out[], size_t size) {
    Instance *c = component;
    if (!usable(c) || !state || !out) return fmi2Error;
    Message *messages = NULL;
    fmi2Status status = fmi2OK;
    PyGILState_STATE gil = PyGILState_Ensure();
    PyObject *bytes = state_bytes(c, state, "fmi2SerializeFMUstate", &messages);
    if (!bytes) {
        status = fmi2Error;
    } else if ((size_t)PyBytes_Size(bytes) != size) {
        PyErr_Format(PyExc_ValueError, "buffer of %zu bytes for a state of %zd", size, PyBytes_Size(bytes));
        status = failed(c, "fmi2SerializeFMUstate", &messages);
    } else {
        memcpy(out, PyBytes_AsString(bytes), size);
    }
    Py_XDECREF(bytes);
    leave(c, messages, gil);
    return status;
}

EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component component, const fmi2Byte serialized[], size_t size,
                                          fmi2FMUstate *state) {
    Instance *c = component;
    if (!usable(c) || !state || (!serialized && size)) return fmi2Error;
    Message *messages = NULL;
    PyGILState_STATE gil = PyGILState_Ensure();
    PyObject *bytes = PyBytes_FromStringAndSize(serialized, (Py_ssize_t)size);
    PyObject *result = bytes ? PyObject_CallMethod(c->cls, "_fmu_state_from_bytes", "(O)", bytes) : NULL;
    fmi2Status status = fmi2OK;
    if (!result) {
        status = failed(c, "fmi2DeSerializeFMUstate", &messages);
    } else {
        Py_XDECREF((PyObject *)*state);
        *state = result;
    }
    Py_XDECREF(bytes);
    leave(c, messages, gil);
    return status;
}
