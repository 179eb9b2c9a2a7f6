/* The fmi3 functions of fmi3_runtime.c that a co-simulation FMU without clocks, event
 * mode or derivatives refuses: fmi3Error, logged, naming why.
 * Included once, by fmi3_runtime.c, after the instance and say() are defined; never
 * compiled alone. */

static fmi3Status refuse(fmi3Instance instance, const char *function, const char *why) {
    say(instance, fmi3Error, "%s: %s", function, why);
    return fmi3Error;
}

/* Types this FMU declares no variable of: zero references is fmi3OK, any is fmi3Error. */
#define NO_VARIABLES(Name, ctype)                                                             \
    EXPORT fmi3Status fmi3Get##Name(fmi3Instance instance, const fmi3ValueReference vr[],    \
                                    size_t nvr, ctype values[], size_t n_values) {           \
        (void)vr; (void)values; (void)n_values;                                               \
        return nvr ? refuse(instance, "fmi3Get" #Name, "this FMU has no " #Name " variables") \
                   : fmi3OK;                                                                  \
    }                                                                                         \
    EXPORT fmi3Status fmi3Set##Name(fmi3Instance instance, const fmi3ValueReference vr[],    \
                                    size_t nvr, const ctype values[], size_t n_values) {     \
        (void)vr; (void)values; (void)n_values;                                               \
        return nvr ? refuse(instance, "fmi3Set" #Name, "this FMU has no " #Name " variables") \
                   : fmi3OK;                                                                  \
    }
NO_VARIABLES(Float32, fmi3Float32)
NO_VARIABLES(Int8, fmi3Int8)
NO_VARIABLES(UInt8, fmi3UInt8)
NO_VARIABLES(Int16, fmi3Int16)
NO_VARIABLES(UInt16, fmi3UInt16)
NO_VARIABLES(UInt32, fmi3UInt32)
#undef NO_VARIABLES

EXPORT fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                size_t sizes[], fmi3Binary values[], size_t n_values) {
    (void)vr; (void)sizes; (void)values; (void)n_values;
    return nvr ? refuse(instance, "fmi3GetBinary", "this FMU has no Binary variables") : fmi3OK;
}

EXPORT fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                const size_t sizes[], const fmi3Binary values[],
                                size_t n_values) {
    (void)vr; (void)sizes; (void)values; (void)n_values;
    return nvr ? refuse(instance, "fmi3SetBinary", "this FMU has no Binary variables") : fmi3OK;
}

EXPORT fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               fmi3Clock values[]) {
    (void)vr; (void)values;
    return nvr ? refuse(instance, "fmi3GetClock", "this FMU has no clocks") : fmi3OK;
}

EXPORT fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               const fmi3Clock values[]) {
    (void)vr; (void)values;
    return nvr ? refuse(instance, "fmi3SetClock", "this FMU has no clocks") : fmi3OK;
}

/* No output depends directly on an input (the modelDescription's dependencies=""). */
EXPORT fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
                                                      fmi3ValueReference vr, size_t *n) {
    Instance *c = instance;
    if (!c || !n) return fmi3Error;
    c->function = "fmi3GetNumberOfVariableDependencies";
    if (!variable(c, vr)) return refuse(c, c->function, "no variable has this value reference");
    *n = 0;
    return fmi3OK;
}

EXPORT fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                              size_t element_of_dependent[],
                                              fmi3ValueReference independents[],
                                              size_t element_of_independents[],
                                              fmi3DependencyKind kinds[], size_t n) {
    (void)dependent; (void)element_of_dependent; (void)independents;
    (void)element_of_independents; (void)kinds;
    return n ? refuse(instance, "fmi3GetVariableDependencies", "no variable has dependencies")
             : fmi3OK;
}

#define DERIVATIVE(name)                                                                      \
    EXPORT fmi3Status name(fmi3Instance instance, const fmi3ValueReference unknowns[],       \
                           size_t n_unknowns, const fmi3ValueReference knowns[],             \
                           size_t n_knowns, const fmi3Float64 seed[], size_t n_seed,         \
                           fmi3Float64 sensitivity[], size_t n_sensitivity) {                \
        (void)unknowns; (void)n_unknowns; (void)knowns; (void)n_knowns; (void)seed;           \
        (void)n_seed; (void)sensitivity; (void)n_sensitivity;                                 \
        return refuse(instance, #name, "derivatives are not provided");                       \
    }
DERIVATIVE(fmi3GetDirectionalDerivative)
DERIVATIVE(fmi3GetAdjointDerivative)
#undef DERIVATIVE

/* name, why, the parameters' use, then the parameters after the instance (each after a comma) */
#define REFUSED(name, why, unused, ...)                                                       \
    EXPORT fmi3Status name(fmi3Instance instance __VA_ARGS__) {                               \
        unused;                                                                               \
        return refuse(instance, #name, why);                                                  \
    }
#define NO_CLOCKS "this FMU has no clocks"
#define NO_EVENTS "this FMU has no event mode (hasEventMode=false)"
#define CO_SIMULATION "this FMU supports co-simulation only"
#define REFERENCES , const fmi3ValueReference vr[], size_t nvr
REFUSED(fmi3GetIntervalDecimal, NO_CLOCKS, ((void)vr, (void)nvr, (void)i, (void)q), REFERENCES,
        fmi3Float64 i[], fmi3IntervalQualifier q[])
REFUSED(fmi3GetIntervalFraction, NO_CLOCKS, ((void)vr, (void)nvr, (void)c, (void)r, (void)q),
        REFERENCES, fmi3UInt64 c[], fmi3UInt64 r[], fmi3IntervalQualifier q[])
REFUSED(fmi3GetShiftDecimal, NO_CLOCKS, ((void)vr, (void)nvr, (void)s), REFERENCES, fmi3Float64 s[])
REFUSED(fmi3GetShiftFraction, NO_CLOCKS, ((void)vr, (void)nvr, (void)c, (void)r), REFERENCES,
        fmi3UInt64 c[], fmi3UInt64 r[])
REFUSED(fmi3SetIntervalDecimal, NO_CLOCKS, ((void)vr, (void)nvr, (void)i), REFERENCES,
        const fmi3Float64 i[])
REFUSED(fmi3SetIntervalFraction, NO_CLOCKS, ((void)vr, (void)nvr, (void)c, (void)r), REFERENCES,
        const fmi3UInt64 c[], const fmi3UInt64 r[])
REFUSED(fmi3SetShiftDecimal, NO_CLOCKS, ((void)vr, (void)nvr, (void)s), REFERENCES,
        const fmi3Float64 s[])
REFUSED(fmi3SetShiftFraction, NO_CLOCKS, ((void)vr, (void)nvr, (void)c, (void)r), REFERENCES,
        const fmi3UInt64 c[], const fmi3UInt64 r[])
REFUSED(fmi3ActivateModelPartition, CO_SIMULATION, ((void)clock, (void)t), ,
        fmi3ValueReference clock, fmi3Float64 t)
REFUSED(fmi3EnterEventMode, NO_EVENTS, (void)0)
REFUSED(fmi3EvaluateDiscreteStates, NO_EVENTS, (void)0)
REFUSED(fmi3UpdateDiscreteStates, NO_EVENTS,
        ((void)a, (void)b, (void)c, (void)d, (void)e, (void)t), , fmi3Boolean *a, fmi3Boolean *b,
        fmi3Boolean *c, fmi3Boolean *d, fmi3Boolean *e, fmi3Float64 *t)
REFUSED(fmi3EnterContinuousTimeMode, CO_SIMULATION, (void)0)
REFUSED(fmi3CompletedIntegratorStep, CO_SIMULATION, ((void)no_set, (void)event, (void)stop), ,
        fmi3Boolean no_set, fmi3Boolean *event, fmi3Boolean *stop)
REFUSED(fmi3SetTime, CO_SIMULATION, (void)t, , fmi3Float64 t)
REFUSED(fmi3SetContinuousStates, CO_SIMULATION, ((void)x, (void)n), , const fmi3Float64 x[],
        size_t n)
REFUSED(fmi3GetContinuousStateDerivatives, CO_SIMULATION, ((void)x, (void)n), , fmi3Float64 x[],
        size_t n)
REFUSED(fmi3GetEventIndicators, CO_SIMULATION, ((void)x, (void)n), , fmi3Float64 x[], size_t n)
REFUSED(fmi3GetContinuousStates, CO_SIMULATION, ((void)x, (void)n), , fmi3Float64 x[], size_t n)
REFUSED(fmi3GetNominalsOfContinuousStates, CO_SIMULATION, ((void)x, (void)n), , fmi3Float64 x[],
        size_t n)
REFUSED(fmi3GetNumberOfEventIndicators, CO_SIMULATION, (void)n, , size_t *n)
REFUSED(fmi3GetNumberOfContinuousStates, CO_SIMULATION, (void)n, , size_t *n)
REFUSED(fmi3GetOutputDerivatives, CO_SIMULATION,
        ((void)vr, (void)nvr, (void)orders, (void)values, (void)n_values), REFERENCES,
        const fmi3Int32 orders[], fmi3Float64 values[], size_t n_values)
