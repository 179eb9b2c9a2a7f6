/* The binary of seasquirt's container FMU: fmu-manipulation-toolbox's container runtime behind
 * a logger that reports its informational lines as fmi2OK.
 *
 * The toolbox's runtime (its resources/linux64/container.so) logs three lines in every
 * fmi2Instantiate, before it reads container.txt and whatever loggingOn says: its version
 * ("FMUContainer 'V2.0'") and its mode ("Container use SEQUENTIAL mode.") as fmi2Warning, and
 * "Solver configure...." as fmi2Error, all with category "Error". A host that counts errors
 * (OMSimulator's summary) or stops on one then sees a failure in every clean run. The export
 * (seasquirt.container) puts that runtime into the FMU as binaries/linux64/TOOLBOX_LIBRARY and
 * this file, compiled, as binaries/linux64/<modelIdentifier>.so: the host loads this one, which
 * loads the toolbox's from beside itself and forwards every FMI 2.0 call to it unchanged, with
 * one difference: the runtime gets a logger of ours, which passes each message on to the host's
 * logger, except that a line logged during fmi2Instantiate that begins like one of the three
 * above, with status fmi2Warning or fmi2Error, goes as fmi2OK with category "Info" (the
 * informational category the container's modelDescription declares). A toolbox version that
 * fixes its statuses makes this a pass-through; one that words them differently lets them
 * through as they are.
 *
 * Messages reach the host's logger formatted, as a format string with no arguments (a literal
 * '%' as "%%"), the way seasquirt's own runtime logs.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2_forwarding.c"

#ifndef TOOLBOX_LIBRARY /* the toolbox's runtime, beside this library; set by the export */
#error "compile with -DTOOLBOX_LIBRARY='\"<file name>.so\"'"
#endif

#define EXPORT __attribute__((visibility("default")))
#define INFORMATIONAL_CATEGORY "Info"

/* How the toolbox's informational lines begin (its version, its mode, its solver). */
static const char *const INFORMATIONAL[] = {"FMUContainer '", "Container use ",
                                            "Solver configure"};

/* One instance: what the host gave, what the toolbox's runtime was given and returned. */
typedef struct {
    fmi2CallbackFunctions host;  /* a copy: the host need not keep its structure */
    fmi2CallbackFunctions given; /* to the toolbox's runtime, which may keep the pointer */
    fmi2Component inner;
    int instantiating;
} Shim;

#define POINTER(name, params, args) static fmi2Status (*inner_##name) params;
FMI2_FORWARDED(POINTER)
static fmi2Component (*inner_fmi2Instantiate)(fmi2String, fmi2Type, fmi2String, fmi2String,
                                              const fmi2CallbackFunctions *, fmi2Boolean,
                                              fmi2Boolean);
static void (*inner_fmi2FreeInstance)(fmi2Component);

/* The block's own `c` is the toolbox's instance behind the host's. */
#define FORWARD(name, params, args)                                       \
    EXPORT fmi2Status name params {                                       \
        Shim *shim = c;                                                   \
        {                                                                 \
            fmi2Component c = shim ? shim->inner : NULL;                  \
            return c && inner_##name ? inner_##name args : fmi2Error;     \
        }                                                                 \
    }
FMI2_FORWARDED(FORWARD)

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

static char failure[4400] = "the toolbox's container runtime was not loaded";

static void load(void) {
    Dl_info self;
    if (!dladdr((void *)&fmi2GetVersion, &self) || !self.dli_fname) {
        snprintf(failure, sizeof failure, "cannot find this library's own path (dladdr)");
        return;
    }
    char path[4200];
    snprintf(path, sizeof path, "%s", self.dli_fname);
    char *slash = strrchr(path, '/');
    size_t directory = slash ? (size_t)(slash - path) : 1;
    snprintf(path + directory, sizeof path - directory, "/%s", TOOLBOX_LIBRARY);
    if (!slash) path[0] = '.';
    void *library = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!library) {
        snprintf(failure, sizeof failure, "cannot load the container runtime %s: %s", path,
                 dlerror());
        return;
    }
#define BIND(name, params, args) *(void **)&inner_##name = dlsym(library, #name);
    FMI2_FORWARDED(BIND)
    BIND(fmi2Instantiate, , )
    BIND(fmi2FreeInstance, , )
#undef BIND
    if (!inner_fmi2Instantiate || !inner_fmi2FreeInstance || !inner_fmi2DoStep) {
        inner_fmi2Instantiate = NULL;
        snprintf(failure, sizeof failure, "%s lacks the FMI 2.0 functions", path);
    }
}

static int informational(const char *text) {
    for (size_t i = 0; i < sizeof INFORMATIONAL / sizeof *INFORMATIONAL; i++)
        if (strncmp(text, INFORMATIONAL[i], strlen(INFORMATIONAL[i])) == 0) return 1;
    return 0;
}

/* ``text`` to the host's logger as a format string without arguments. */
static void emit(const fmi2CallbackFunctions *host, fmi2String instance, fmi2Status status,
                 fmi2String category, const char *text) {
    size_t length = strlen(text);
    char small[2048];
    char *escaped = 2 * length + 1 <= sizeof small ? small : malloc(2 * length + 1);
    if (!escaped) return;
    char *q = escaped;
    for (const char *p = text; *p; p++) {
        *q++ = *p;
        if (*p == '%') *q++ = '%';
    }
    *q = 0;
    host->logger(host->componentEnvironment, instance, status, category, escaped);
    if (escaped != small) free(escaped);
}

static void shim_logger(void *environment, fmi2String instance, fmi2Status status,
                        fmi2String category, fmi2String message, ...) {
    Shim *shim = environment;
    if (!shim || !shim->host.logger) return;
    char small[2048];
    char *text = small;
    va_list args;
    va_start(args, message);
    int length = vsnprintf(small, sizeof small, message ? message : "", args);
    va_end(args);
    if (length < 0) return;
    if ((size_t)length >= sizeof small && (text = malloc((size_t)length + 1)) != NULL) {
        va_start(args, message);
        vsnprintf(text, (size_t)length + 1, message, args);
        va_end(args);
    }
    if (!text) text = small; /* no memory for the whole message: its first 2047 bytes */
    if (shim->instantiating && (status == fmi2Warning || status == fmi2Error) &&
        informational(text)) {
        status = fmi2OK;
        category = INFORMATIONAL_CATEGORY;
    }
    emit(&shim->host, instance, status, category, text);
    if (text != small) free(text);
}

static void shim_step_finished(void *environment, fmi2Status status) {
    Shim *shim = environment;
    shim->host.stepFinished(shim->host.componentEnvironment, status);
}

EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                                     fmi2String resources, const fmi2CallbackFunctions *functions,
                                     fmi2Boolean visible, fmi2Boolean logging) {
    static pthread_once_t once = PTHREAD_ONCE_INIT;
    pthread_once(&once, load);
    if (!inner_fmi2Instantiate) {
        if (functions && functions->logger) {
            char text[sizeof failure + 32];
            snprintf(text, sizeof text, "fmi2Instantiate: %s", failure);
            emit(functions, name ? name : "", fmi2Error, "Error", text);
        } else {
            fprintf(stderr, "fmi2Instantiate: %s\n", failure);
        }
        return NULL;
    }
    Shim *shim = calloc(1, sizeof *shim);
    if (!shim) return NULL;
    if (functions) {
        shim->host = *functions;
        shim->given = *functions;
        shim->given.logger = shim_logger;
        shim->given.stepFinished = functions->stepFinished ? shim_step_finished : NULL;
        shim->given.componentEnvironment = shim;
    }
    shim->instantiating = 1;
    shim->inner = inner_fmi2Instantiate(name, type, guid, resources,
                                        functions ? &shim->given : NULL, visible, logging);
    shim->instantiating = 0;
    if (!shim->inner) {
        free(shim);
        return NULL;
    }
    return shim;
}

EXPORT void fmi2FreeInstance(fmi2Component c) {
    Shim *shim = c;
    if (!shim) return;
    inner_fmi2FreeInstance(shim->inner);
    free(shim);
}
