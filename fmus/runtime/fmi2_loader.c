/* seasquirt's FMI 2.0 entry library: the binary a host loads, which finds Python.
 *
 * binaries/linux64/<modelIdentifier>.so is this file compiled; it links nothing
 * of Python, so it loads in any process. The runtime proper (fmi2_runtime.c,
 * which calls the Python C API) is binaries/linux64/seasquirt_runtime.so beside
 * it; fmi2Instantiate loads it once the process has an interpreter, and every
 * FMI function is forwarded to it. Why two libraries: a library that uses the
 * C API has undefined Py* symbols (data such as PyExc_ValueError among them),
 * which a dlopen in a process without libpython cannot resolve, whatever the
 * binding mode; loaded after libpython is global, the same library resolves them.
 *
 * Which interpreter:
 *  - the host process has one running (fmpy, libcosimpy, ecospy): that one, as
 *    it is; nothing here touches it;
 *  - otherwise the one the FMU was built with, recorded by the build in
 *    resources/seasquirt_python.txt ("library=", "home=", "path=" lines):
 *    its libpython is dlopen()ed with RTLD_GLOBAL (extension modules such as
 *    numpy's resolve the C API from the global scope), the home is set, the
 *    interpreter starts without the site module's defaults, and the recorded
 *    site directories are added (site.addsitedir, so .pth files apply): the
 *    sys.path of the building environment. The interpreter is kept to process
 *    exit, never finalized.
 * SEASQUIRT_PYTHON_LIBRARY, SEASQUIRT_PYTHON_HOME and SEASQUIRT_PYTHON_PATH
 * (directories separated by ':') each replace their recorded line. Any failure
 * is an fmi2Instantiate that returns NULL after logging which file was tried
 * and which variable to set; the same failure is reported to every later call.
 */
#define _GNU_SOURCE
/* Messages are cut at their buffer; paths are at most PATH_MAX (4096) each. */
#pragma GCC diagnostic ignored "-Wformat-truncation"
#include <dlfcn.h>
#include <pthread.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <wchar.h>

#include "fmi2_forwarding.c" /* the FMI 2.0 types and FMI2_FORWARDED */

#define EXPORT __attribute__((visibility("default")))
#define RECORD "resources/seasquirt_python.txt"
#define RUNTIME "seasquirt_runtime.so"

#define FORWARDED FMI2_FORWARDED

/* The runtime's functions once loaded; until then NULL, and the call fails. */
#define POINTER(name, params, args) static fmi2Status (*runtime_##name) params;
FORWARDED(POINTER)
static fmi2Component (*runtime_fmi2Instantiate)(fmi2String, fmi2Type, fmi2String, fmi2String,
                                                const fmi2CallbackFunctions *, fmi2Boolean,
                                                fmi2Boolean);
static void (*runtime_fmi2FreeInstance)(fmi2Component);

#define FORWARD(name, params, args) \
    EXPORT fmi2Status name params { return runtime_##name ? runtime_##name args : fmi2Error; }
FORWARDED(FORWARD)

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

EXPORT void fmi2FreeInstance(fmi2Component c) {
    if (runtime_fmi2FreeInstance) runtime_fmi2FreeInstance(c);
}

/* ---- the interpreter's C API, looked up by name ------------------------- */
typedef struct {
    int (*is_initialized)(void);
    const char *(*version)(void);
    wchar_t *(*decode_locale)(const char *, size_t *);
    void (*set_home)(const wchar_t *);
    void (*initialize)(int);
    void *(*import)(const char *);
    void *(*call_method)(void *, const char *, const char *, ...);
    void *(*sys_object)(const char *);
    void *(*decode_path)(const char *);
    int (*list_insert)(void *, ptrdiff_t, void *);
    void (*dec_ref)(void *);
    void (*clear_error)(void);
    void *(*save_thread)(void);
    int *no_site_flag; /* NULL where the Python no longer has it */
} PythonApi;

static int bind_api(void *scope, PythonApi *api) {
#define LOOK(field, symbol) (*(void **)&api->field = dlsym(scope, symbol))
    LOOK(is_initialized, "Py_IsInitialized");
    LOOK(version, "Py_GetVersion");
    LOOK(decode_locale, "Py_DecodeLocale");
    LOOK(set_home, "Py_SetPythonHome");
    LOOK(initialize, "Py_InitializeEx");
    LOOK(import, "PyImport_ImportModule");
    LOOK(call_method, "PyObject_CallMethod");
    LOOK(sys_object, "PySys_GetObject");
    LOOK(decode_path, "PyUnicode_DecodeFSDefault");
    LOOK(list_insert, "PyList_Insert");
    LOOK(dec_ref, "Py_DecRef");
    LOOK(clear_error, "PyErr_Clear");
    LOOK(save_thread, "PyEval_SaveThread");
    api->no_site_flag = dlsym(scope, "Py_NoSiteFlag");
#undef LOOK
    return api->is_initialized && api->version && api->decode_locale && api->set_home
           && api->initialize && api->import && api->call_method && api->sys_object
           && api->decode_path && api->list_insert && api->dec_ref && api->clear_error
           && api->save_thread;
}

/* ---- what the build recorded --------------------------------------------- */
typedef struct {
    char library[4096];
    char home[4096];
    char path[16384]; /* site directories, ':'-separated */
    char record[4096]; /* the file read, for messages */
    const char *library_from, *home_from; /* the record or the variable */
    int readable; /* the record could be opened */
} Interpreter;

static void put(char *field, size_t size, const char *value, int append) {
    size_t used = append ? strlen(field) : 0;
    if (append && used) used += (size_t)snprintf(field + used, size - used, ":");
    if (used < size) snprintf(field + used, size - used, "%s", value);
}

/* root: the folder holding binaries/ and resources/ */
static void read_record(const char *root, Interpreter *found) {
    snprintf(found->record, sizeof found->record, "%s/" RECORD, root);
    found->library_from = found->home_from = found->record;
    FILE *f = fopen(found->record, "r");
    found->readable = f != NULL;
    char line[8192];
    while (f && fgets(line, sizeof line, f)) {
        line[strcspn(line, "\r\n")] = 0;
        if (strncmp(line, "library=", 8) == 0)
            put(found->library, sizeof found->library, line + 8, 0);
        if (strncmp(line, "home=", 5) == 0) put(found->home, sizeof found->home, line + 5, 0);
        if (strncmp(line, "path=", 5) == 0) put(found->path, sizeof found->path, line + 5, 1);
    }
    if (f) fclose(f);
    const char *variable;
    if ((variable = getenv("SEASQUIRT_PYTHON_LIBRARY")) && *variable) {
        put(found->library, sizeof found->library, variable, 0);
        found->library_from = "SEASQUIRT_PYTHON_LIBRARY";
    }
    if ((variable = getenv("SEASQUIRT_PYTHON_HOME")) && *variable) {
        put(found->home, sizeof found->home, variable, 0);
        found->home_from = "SEASQUIRT_PYTHON_HOME";
    }
    if ((variable = getenv("SEASQUIRT_PYTHON_PATH")) && *variable)
        put(found->path, sizeof found->path, variable, 0);
}

/* ---- loading, once per process -------------------------------------------- */
static char failure[8192] = "the runtime was not loaded"; /* why not, when it is not */

/* Start the recorded interpreter in a process that has none running. */
static int start_python(const Interpreter *found, void *scope) {
    PythonApi api;
    if (!bind_api(scope, &api)) {
        snprintf(failure, sizeof failure, "%s does not export the Python C API this runtime "
                 "uses (Py_InitializeEx, PyImport_ImportModule, ...): set SEASQUIRT_PYTHON_LIBRARY "
                 "to a CPython 3.11 or newer libpython", found->library);
        return 0;
    }
    if (api.is_initialized()) return 1;
    /* A wrong home is a fatal error inside Py_InitializeEx (the process exits):
     * check that it holds this version's standard library first. */
    char version[16] = "", probe[4200], prefix[4096];
    sscanf(api.version(), "%15[0-9.]", version);
    char *minor = strchr(version, '.');
    if (minor && (minor = strchr(minor + 1, '.'))) *minor = 0; /* "3.11.7" -> "3.11" */
    snprintf(prefix, sizeof prefix, "%s", found->home);
    prefix[strcspn(prefix, ":")] = 0; /* "prefix:exec_prefix" */
    snprintf(probe, sizeof probe, "%s/lib/python%s/os.py", prefix, version);
    FILE *f = *prefix ? fopen(probe, "r") : NULL;
    if (!f) {
        snprintf(failure, sizeof failure, "no Python %s standard library at %s (the home %s, "
                 "from %s): set SEASQUIRT_PYTHON_HOME to the prefix of the Python whose library "
                 "is %s", version, probe, *found->home ? found->home : "(none recorded)",
                 found->home_from, found->library);
        return 0;
    }
    fclose(f);
    static wchar_t *home; /* Python keeps the pointer: never freed */
    home = api.decode_locale(found->home, NULL);
    if (home) api.set_home(home);
    /* No site defaults (they would put the base installation's site-packages
     * first); the recorded directories stand in, as the building venv's did. */
    if (api.no_site_flag) *api.no_site_flag = 1;
    api.initialize(0);
    void *sys_path = api.sys_object("path"); /* borrowed */
    void *site = api.import("site");
    char directories[sizeof found->path];
    snprintf(directories, sizeof directories, "%s", found->path);
    ptrdiff_t position = 0;
    char *save = NULL;
    for (char *d = strtok_r(directories, ":", &save); d; d = strtok_r(NULL, ":", &save)) {
        void *entry = api.decode_path(d);
        /* Before the standard library where the site module's defaults ran. */
        if (!api.no_site_flag && entry && sys_path) api.list_insert(sys_path, position++, entry);
        if (entry) api.dec_ref(entry);
        void *done = site ? api.call_method(site, "addsitedir", "s", d) : NULL;
        if (done) api.dec_ref(done);
        else api.clear_error();
    }
    if (site) api.dec_ref(site);
    api.save_thread(); /* any thread may now take the GIL */
    return 1;
}

static void load(void) {
    Dl_info self;
    if (!dladdr((void *)&fmi2GetVersion, &self) || !self.dli_fname) {
        snprintf(failure, sizeof failure, "cannot find this library's own path (dladdr)");
        return;
    }
    char directory[4096];
    snprintf(directory, sizeof directory, "%s", self.dli_fname);
    char *slash = strrchr(directory, '/');
    if (slash) *slash = 0;
    else snprintf(directory, sizeof directory, ".");

    int (*running)(void) = (int (*)(void))dlsym(RTLD_DEFAULT, "Py_IsInitialized");
    if (!running || !running()) {
        static Interpreter found;
        char root[4096]; /* directory is <root>/binaries/linux64 */
        const char *platform = "/binaries/linux64";
        size_t n = strlen(directory), m = strlen(platform);
        if (n > m && strcmp(directory + n - m, platform) == 0)
            snprintf(root, sizeof root, "%.*s", (int)(n - m), directory);
        else
            snprintf(root, sizeof root, "%s/../..", directory);
        read_record(root, &found);
        void *scope = RTLD_DEFAULT;
        if (!running) {
            if (!*found.library) {
                snprintf(failure, sizeof failure, "no Python library recorded in %s (%s): set "
                         "SEASQUIRT_PYTHON_LIBRARY to a CPython 3.11 or newer libpython*.so",
                         found.record, found.readable ? "the FMU was built with a Python "
                         "without a shared libpython" : "the file cannot be read");
                return;
            }
            scope = dlopen(found.library, RTLD_NOW | RTLD_GLOBAL);
            if (!scope) {
                snprintf(failure, sizeof failure, "cannot load the Python library %s (from %s): "
                         "%s; set SEASQUIRT_PYTHON_LIBRARY to the libpython of a Python with numpy "
                         "and scipy (and SEASQUIRT_PYTHON_HOME, SEASQUIRT_PYTHON_PATH to its "
                         "prefix and site-packages)", found.library, found.library_from,
                         dlerror());
                return;
            }
        }
        if (!start_python(&found, scope)) return;
    }
    char path[4200];
    snprintf(path, sizeof path, "%s/" RUNTIME, directory);
    void *runtime = dlopen(path, RTLD_NOW | RTLD_LOCAL | RTLD_NODELETE);
    if (!runtime) {
        snprintf(failure, sizeof failure, "cannot load the runtime %s: %s", path, dlerror());
        return;
    }
#define BIND(name, params, args) *(void **)&runtime_##name = dlsym(runtime, #name);
    FORWARDED(BIND)
    BIND(fmi2Instantiate, , )
    BIND(fmi2FreeInstance, , )
#undef BIND
    if (!runtime_fmi2Instantiate || !runtime_fmi2FreeInstance || !runtime_fmi2DoStep) {
        runtime_fmi2Instantiate = NULL;
        snprintf(failure, sizeof failure, "%s lacks the FMI 2.0 functions", path);
        return;
    }
}

static void log_failure(const fmi2CallbackFunctions *functions, fmi2String instance) {
    if (!functions || !functions->logger) {
        fprintf(stderr, "fmi2Instantiate: %s\n", failure);
        return;
    }
    /* The message is the logger's format: a literal '%' goes as "%%". */
    char escaped[2 * sizeof failure + 32], *q = escaped;
    q += snprintf(escaped, 32, "fmi2Instantiate: ");
    for (const char *p = failure; *p; p++) {
        *q++ = *p;
        if (*p == '%') *q++ = '%';
    }
    *q = 0;
    functions->logger(functions->componentEnvironment, instance ? instance : "", fmi2Error,
                      "logStatusError", escaped);
}

EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                                     fmi2String resources, const fmi2CallbackFunctions *functions,
                                     fmi2Boolean visible, fmi2Boolean logging) {
    static pthread_once_t once = PTHREAD_ONCE_INIT;
    pthread_once(&once, load);
    if (!runtime_fmi2Instantiate) {
        log_failure(functions, name);
        return NULL;
    }
    return runtime_fmi2Instantiate(name, type, guid, resources, functions, visible, logging);
}
