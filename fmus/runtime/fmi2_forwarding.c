/* The FMI 2.0 types, and the list of the co-simulation functions that take an instance and
 * return a status, for a library that forwards the FMI calls a host makes to another library
 * (fmi2_loader.c, which a host loads, and fmi2_container_shim.c).
 *
 * FMI2_FORWARDED(X) expands X(name, (parameters), (arguments)) once per function; the first
 * parameter is always the instance, `fmi2Component c`. A header, included and never compiled
 * alone; named .c so that the package data (every .c file of runtime/) ships it.
 */
#ifndef SEASQUIRT_FMI2_FORWARDING_H
#define SEASQUIRT_FMI2_FORWARDING_H

#include <stddef.h>

typedef void *fmi2Component;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef const char *fmi2String;
typedef char fmi2Byte;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef int fmi2Type;
typedef int fmi2StatusKind;
typedef void (*fmi2CallbackLogger)(void *, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
typedef struct {
    fmi2CallbackLogger logger;
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, fmi2Status);
    void *componentEnvironment;
} fmi2CallbackFunctions;

#define FMI2_FORWARDED(X)                                                                      \
    X(fmi2SetDebugLogging, (fmi2Component c, fmi2Boolean on, size_t n, const fmi2String k[]), \
      (c, on, n, k))                                                                           \
    X(fmi2SetupExperiment, (fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real start,    \
                            fmi2Boolean sd, fmi2Real stop), (c, td, tol, start, sd, stop))     \
    X(fmi2EnterInitializationMode, (fmi2Component c), (c))                                     \
    X(fmi2ExitInitializationMode, (fmi2Component c), (c))                                      \
    X(fmi2Terminate, (fmi2Component c), (c))                                                   \
    X(fmi2Reset, (fmi2Component c), (c))                                                       \
    X(fmi2GetReal, (fmi2Component c, const fmi2ValueReference r[], size_t n, fmi2Real v[]),    \
      (c, r, n, v))                                                                            \
    X(fmi2GetInteger, (fmi2Component c, const fmi2ValueReference r[], size_t n,               \
                       fmi2Integer v[]), (c, r, n, v))                                         \
    X(fmi2GetBoolean, (fmi2Component c, const fmi2ValueReference r[], size_t n,               \
                       fmi2Boolean v[]), (c, r, n, v))                                         \
    X(fmi2GetString, (fmi2Component c, const fmi2ValueReference r[], size_t n,                \
                      fmi2String v[]), (c, r, n, v))                                           \
    X(fmi2SetReal, (fmi2Component c, const fmi2ValueReference r[], size_t n,                  \
                    const fmi2Real v[]), (c, r, n, v))                                         \
    X(fmi2SetInteger, (fmi2Component c, const fmi2ValueReference r[], size_t n,               \
                       const fmi2Integer v[]), (c, r, n, v))                                   \
    X(fmi2SetBoolean, (fmi2Component c, const fmi2ValueReference r[], size_t n,               \
                       const fmi2Boolean v[]), (c, r, n, v))                                   \
    X(fmi2SetString, (fmi2Component c, const fmi2ValueReference r[], size_t n,                \
                      const fmi2String v[]), (c, r, n, v))                                     \
    X(fmi2GetFMUstate, (fmi2Component c, fmi2FMUstate *s), (c, s))                             \
    X(fmi2SetFMUstate, (fmi2Component c, fmi2FMUstate s), (c, s))                              \
    X(fmi2FreeFMUstate, (fmi2Component c, fmi2FMUstate *s), (c, s))                            \
    X(fmi2SerializedFMUstateSize, (fmi2Component c, fmi2FMUstate s, size_t *n), (c, s, n))     \
    X(fmi2SerializeFMUstate, (fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n),        \
      (c, s, b, n))                                                                            \
    X(fmi2DeSerializeFMUstate, (fmi2Component c, const fmi2Byte b[], size_t n,                \
                                fmi2FMUstate *s), (c, b, n, s))                                \
    X(fmi2GetDirectionalDerivative, (fmi2Component c, const fmi2ValueReference u[], size_t nu, \
                                     const fmi2ValueReference z[], size_t nz,                  \
                                     const fmi2Real du[], fmi2Real dz[]),                      \
      (c, u, nu, z, nz, du, dz))                                                               \
    X(fmi2SetRealInputDerivatives, (fmi2Component c, const fmi2ValueReference r[], size_t n,  \
                                    const fmi2Integer o[], const fmi2Real v[]),                \
      (c, r, n, o, v))                                                                         \
    X(fmi2GetRealOutputDerivatives, (fmi2Component c, const fmi2ValueReference r[], size_t n, \
                                     const fmi2Integer o[], fmi2Real v[]), (c, r, n, o, v))    \
    X(fmi2DoStep, (fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_set),              \
      (c, t, h, no_set))                                                                       \
    X(fmi2CancelStep, (fmi2Component c), (c))                                                  \
    X(fmi2GetStatus, (fmi2Component c, fmi2StatusKind k, fmi2Status *v), (c, k, v))            \
    X(fmi2GetRealStatus, (fmi2Component c, fmi2StatusKind k, fmi2Real *v), (c, k, v))          \
    X(fmi2GetIntegerStatus, (fmi2Component c, fmi2StatusKind k, fmi2Integer *v), (c, k, v))    \
    X(fmi2GetBooleanStatus, (fmi2Component c, fmi2StatusKind k, fmi2Boolean *v), (c, k, v))    \
    X(fmi2GetStringStatus, (fmi2Component c, fmi2StatusKind k, fmi2String *v), (c, k, v))

#endif
