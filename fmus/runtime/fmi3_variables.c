/* fmi3Get/Set<Type> of fmi3_runtime.c: FMI 3.0 value references and types over FMI 2.0.
 *
 * Included once, by fmi3_runtime.c, never compiled alone (split out to keep each file short;
 * a .c file so the package data that ships the runtime's sources ships it too). A
 * call's references are checked against resources/seasquirt_fmi3.txt and
 * expanded (an array's reference into its size consecutive FMI 2.0 ones) into
 * c->references; any problem is fmi3Error from that call, naming the variable.
 */

/* Room for n expanded references and n converted values (8 bytes each). */
static int reserve(Instance *c, size_t n) {
    if (n <= c->capacity) return 1;
    fmi2ValueReference *references = realloc(c->references, n * sizeof *references);
    if (references) c->references = references;
    void *buffer = realloc(c->buffer, n * sizeof(int64_t));
    if (buffer) c->buffer = buffer;
    if (!references || !buffer) return 0;
    c->capacity = n;
    return 1;
}

static Variable *variable(Instance *c, fmi3ValueReference vr) {
    return (vr < c->count && c->variables[vr].size > 0) ? &c->variables[vr] : NULL;
}

/* The elements of v now: an array with a structural row count has rows x per_row. */
static fmi3Status elements(Instance *c, const Variable *v, size_t *count) {
    *count = v->size;
    if (v->rows < 0) return fmi3OK;
    fmi2ValueReference rows_vr = (fmi2ValueReference)v->rows;
    int rows = 0;
    const char *function = c->function;
    fmi3Status status = status_of(fmi2GetInteger(c->fmi2, &rows_vr, 1, &rows));
    c->function = function;
    if (status >= fmi3Error) return status;
    if (rows >= 0 && (uint32_t)rows * v->per_row <= v->size) *count = (size_t)rows * v->per_row;
    return fmi3OK;
}

/* Check vr[] against type (the time only when reading a Float64) and expand it. */
static fmi3Status expand(Instance *c, int type, int reading, const fmi3ValueReference vr[],
                         size_t nvr, size_t n_values, size_t *total) {
    size_t count = 0, size = 0;
    for (size_t i = 0; i < nvr; i++) {
        Variable *v = variable(c, vr[i]);
        if (!v) {
            say(c, fmi3Error, "%s: no variable has value reference %u", c->function, vr[i]);
            return fmi3Error;
        }
        if (v->type == TIME && !(reading && type == FLOAT64)) {
            say(c, fmi3Error, "%s: %s (value reference %u) is the independent variable; "
                "fmi3DoStep advances it", c->function, v->name, vr[i]);
            return fmi3Error;
        }
        if (v->type != type && v->type != TIME) {
            say(c, fmi3Error, "%s: %s (value reference %u) is %s %s variable, not %s%s",
                c->function, v->name, vr[i], v->type == INT32 || v->type == ENUMERATION ? "an"
                : "a", TYPE_NAMES[v->type], TYPE_NAMES[type], v->type == ENUMERATION
                ? " (an Enumeration is set and read with fmi3SetInt64 / fmi3GetInt64)" : "");
            return fmi3Error;
        }
        if (elements(c, v, &size) != fmi3OK) return fmi3Error;
        count += size;
    }
    if (count != n_values) {
        say(c, fmi3Error, "%s: nValues = %zu, but the %zu variables have %zu elements",
            c->function, n_values, nvr, count);
        return fmi3Error;
    }
    if (!reserve(c, count)) {
        say(c, fmi3Error, "%s: out of memory for %zu values", c->function, count);
        return fmi3Error;
    }
    size_t j = 0;
    for (size_t i = 0; i < nvr; i++) {
        elements(c, &c->variables[vr[i]], &size);
        for (size_t k = 0; k < size; k++) c->references[j++] = vr[i] + (fmi2ValueReference)k;
    }
    *total = count;
    return fmi3OK;
}

static int has_time(Instance *c, const fmi3ValueReference vr[], size_t nvr) {
    for (size_t i = 0; i < nvr; i++)
        if (variable(c, vr[i]) && c->variables[vr[i]].type == TIME) return 1;
    return 0;
}

static fmi3Status set_values(fmi3Instance instance, const char *function, int type,
                             const fmi3ValueReference vr[], size_t nvr, const void *values,
                             size_t n_values) {
    Instance *c = begin(instance, function);
    size_t n = 0;
    if (!c || nvr == 0) return c ? fmi3OK : fmi3Error;
    if (!vr || !values || expand(c, type, 0, vr, nvr, n_values, &n) != fmi3OK) return fmi3Error;
    int *converted = c->buffer;
    switch (type) {
    case FLOAT64: return status_of(fmi2SetReal(c->fmi2, c->references, n, values));
    case INT32: return status_of(fmi2SetInteger(c->fmi2, c->references, n, values));
    case STRING: return status_of(fmi2SetString(c->fmi2, c->references, n, values));
    case BOOLEAN:
        for (size_t k = 0; k < n; k++) converted[k] = ((const fmi3Boolean *)values)[k];
        return status_of(fmi2SetBoolean(c->fmi2, c->references, n, converted));
    case UINT64: /* a row count, an FMI 2.0 Integer 0..max_rows */
        for (size_t k = 0; k < n; k++) {
            uint64_t value = ((const fmi3UInt64 *)values)[k];
            /* Beyond the int range: pass -1, which the slave refuses by name as out of bounds. */
            converted[k] = value > INT32_MAX ? -1 : (int)value;
        }
        return status_of(fmi2SetInteger(c->fmi2, c->references, n, converted));
    default: /* ENUMERATION: an item's value, an FMI 2.0 Integer */
        for (size_t k = 0; k < n; k++) {
            int64_t value = ((const fmi3Int64 *)values)[k];
            /* Outside the int range no item has it: pass 0, which the slave refuses by name. */
            converted[k] = (value < INT32_MIN || value > INT32_MAX) ? 0 : (int)value;
        }
        return status_of(fmi2SetInteger(c->fmi2, c->references, n, converted));
    }
}

static fmi3Status get_values(fmi3Instance instance, const char *function, int type,
                             const fmi3ValueReference vr[], size_t nvr, void *values,
                             size_t n_values) {
    Instance *c = begin(instance, function);
    size_t n = 0;
    if (!c || nvr == 0) return c ? fmi3OK : fmi3Error;
    if (!vr || !values) return fmi3Error;
    if (type == FLOAT64 && has_time(c, vr, nvr)) { /* one by one: time is no FMI 2.0 variable */
        fmi3Status worst = fmi3OK;
        for (size_t i = 0, offset = 0; i < nvr; i++) {
            Variable *v = variable(c, vr[i]);
            size_t size = 1;
            if (v && v->type != TIME && elements(c, v, &size) != fmi3OK) return fmi3Error;
            if (offset + size > n_values) return get_values(c, function, type, vr, nvr, values,
                                                            n_values); /* logs the count */
            fmi3Status status = fmi3OK;
            if (v && v->type == TIME) ((fmi3Float64 *)values)[offset] = c->time;
            else status = get_values(c, function, type, &vr[i], 1,
                                     (fmi3Float64 *)values + offset, size);
            if (status > worst) worst = status;
            if (worst >= fmi3Error) return worst;
            offset += size;
        }
        return worst;
    }
    if (expand(c, type, 1, vr, nvr, n_values, &n) != fmi3OK) return fmi3Error;
    int *converted = c->buffer;
    fmi3Status status;
    switch (type) {
    case FLOAT64: return status_of(fmi2GetReal(c->fmi2, c->references, n, values));
    case INT32: return status_of(fmi2GetInteger(c->fmi2, c->references, n, values));
    case STRING: return status_of(fmi2GetString(c->fmi2, c->references, n, values));
    case BOOLEAN:
        status = status_of(fmi2GetBoolean(c->fmi2, c->references, n, converted));
        for (size_t k = 0; k < n && status <= fmi3Warning; k++)
            ((fmi3Boolean *)values)[k] = converted[k] != 0;
        return status;
    case UINT64:
        status = status_of(fmi2GetInteger(c->fmi2, c->references, n, converted));
        for (size_t k = 0; k < n && status <= fmi3Warning; k++)
            ((fmi3UInt64 *)values)[k] = (fmi3UInt64)(converted[k] < 0 ? 0 : converted[k]);
        return status;
    default: /* ENUMERATION */
        status = status_of(fmi2GetInteger(c->fmi2, c->references, n, converted));
        for (size_t k = 0; k < n && status <= fmi3Warning; k++)
            ((fmi3Int64 *)values)[k] = converted[k];
        return status;
    }
}

#define ACCESSORS(Name, ctype, type)                                                          \
    EXPORT fmi3Status fmi3Set##Name(fmi3Instance instance, const fmi3ValueReference vr[],    \
                                    size_t nvr, const ctype values[], size_t n_values) {     \
        return set_values(instance, "fmi3Set" #Name, type, vr, nvr, values, n_values);       \
    }                                                                                         \
    EXPORT fmi3Status fmi3Get##Name(fmi3Instance instance, const fmi3ValueReference vr[],    \
                                    size_t nvr, ctype values[], size_t n_values) {           \
        return get_values(instance, "fmi3Get" #Name, type, vr, nvr, values, n_values);       \
    }
ACCESSORS(Float64, fmi3Float64, FLOAT64)
ACCESSORS(Int32, fmi3Int32, INT32)
ACCESSORS(Int64, fmi3Int64, ENUMERATION)
ACCESSORS(Boolean, fmi3Boolean, BOOLEAN)
ACCESSORS(String, fmi3String, STRING)
ACCESSORS(UInt64, fmi3UInt64, UINT64)
#undef ACCESSORS

/* The row counts are structural parameters, which the standard sets in configuration mode;
 * the slave takes them in any mode before initialization, so the mode changes nothing. */
EXPORT fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    return begin(instance, "fmi3EnterConfigurationMode") ? fmi3OK : fmi3Error;
}

EXPORT fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    return begin(instance, "fmi3ExitConfigurationMode") ? fmi3OK : fmi3Error;
}
