/*
 * smcosim: the parts of an FMI 2.0 wrapper that do not depend on the model (logging, memory,
 * the FMU-state snapshot and its serialization, status queries, the functions the project's FMUs do not support),
 * shared by the plant wrapper (smc_fmi2_plant.c) and the exported-diagram wrapper
 * (smc_fmi2_export.c).
 *
 * The including wrapper defines, before including this file:
 *   Snapshot  a struct with `Mode mode; double time;` and everything fmi2GetFMUstate saves;
 *   Model     a struct with `Snapshot s; fmi2CallbackFunctions cb; char *name; int logging_on;`;
 *   a `fmi2Type type;` field in Model, and SMC_GUID, SMC_ME_SUPPORTED (0 or 1),
 *   SMC_START_AT_ZERO (1: fmi2SetupExperiment refuses a startTime other than 0);
 * and defines, after including it (prototypes below):
 *   void smc_state_restored(Model *m)   called after fmi2SetFMUstate (invalidate caches);
 *   void smc_reset_values(Model *m)     the start values (fmi2Instantiate, fmi2Reset);
 *   int  smc_alloc_work(Model *m)       the model's work memory (1: done, 0: out of memory);
 *   void smc_free_work(Model *m)        frees it (safe on what smc_alloc_work left NULL).
 */
#ifndef SMC_FMI2_SHARED_H
#define SMC_FMI2_SHARED_H

static void smc_state_restored(Model *m);
static void smc_reset_values(Model *m);
static int smc_alloc_work(Model *m);
static void smc_free_work(Model *m);

static void *smc_alloc(Model *m, size_t n, size_t size) {
    if (m != NULL && m->cb.allocateMemory != NULL) return m->cb.allocateMemory(n, size);
    return calloc(n, size);
}

static void smc_free(Model *m, void *p) {
    if (p == NULL) return;
    if (m != NULL && m->cb.freeMemory != NULL) m->cb.freeMemory(p);
    else free(p);
}

static void smc_log(Model *m, fmi2Status status, const char *category, const char *fmt, ...) {
    char buf[1024];
    va_list ap;
    if (m == NULL || m->cb.logger == NULL) return;
    if (status == fmi2OK && !m->logging_on) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof(buf), fmt, ap);
    va_end(ap);
    m->cb.logger(m->cb.componentEnvironment, m->name, status, category, "%s", buf);
}

static fmi2Status smc_error(Model *m, const char *fmt, ...) {
    char buf[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof(buf), fmt, ap);
    va_end(ap);
    smc_log(m, fmi2Error, "logStatusError", "%s", buf);
    return fmi2Error;
}

static int smc_all_finite(const double *v, int n) {
    int i;
    for (i = 0; i < n; i++)
        if (!isfinite(v[i])) return 0;
    return 1;
}

#define SMC_CHECK(c, fname)                                                                       \
    do {                                                                                          \
        if ((c) == NULL) return fmi2Error;                                                        \
        if (((Model *)(c))->s.mode == MODE_ERROR)                                                 \
            return smc_error((Model *)(c), "%s: the instance is in the error state", fname);      \
    } while (0)

/* ---------------------------------------------------------------------------------------- */
/* Common functions                                                                          */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    (void)nCategories;
    (void)categories;
    if (c == NULL) return fmi2Error;
    ((Model *)c)->logging_on = loggingOn ? 1 : 0;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    Model tmp, *m;
    const char *name = instanceName != NULL ? instanceName : "smcosim";
    (void)fmuResourceLocation;
    (void)visible;
    memset(&tmp, 0, sizeof(tmp));
    if (functions != NULL) tmp.cb = *functions;
    tmp.name = (char *)name;
    tmp.logging_on = loggingOn ? 1 : 0;
    if (fmuGUID == NULL || strcmp(fmuGUID, SMC_GUID) != 0) {
        smc_error(&tmp, "fmi2Instantiate: GUID mismatch: the modelDescription.xml says %s but "
                        "this binary was built for %s", fmuGUID != NULL ? fmuGUID : "(null)",
                  SMC_GUID);
        return NULL;
    }
    if (fmuType != fmi2CoSimulation && !(SMC_ME_SUPPORTED && fmuType == fmi2ModelExchange)) {
        smc_error(&tmp, "fmi2Instantiate: fmuType %d is not supported by this FMU", (int)fmuType);
        return NULL;
    }
    m = (Model *)smc_alloc(&tmp, 1, sizeof(Model));
    if (m == NULL) return NULL;
    memset(m, 0, sizeof(Model));
    m->cb = tmp.cb;
    m->logging_on = tmp.logging_on;
    m->type = fmuType;
    m->name = (char *)smc_alloc(m, strlen(name) + 1, 1);
    if (m->name != NULL) strcpy(m->name, name);
    if (m->name == NULL || !smc_alloc_work(m)) {
        smc_error(m, "fmi2Instantiate: out of memory");
        smc_free_work(m);
        smc_free(m, m->name);
        smc_free(m, m);
        return NULL;
    }
    smc_reset_values(m);
    m->s.mode = MODE_INSTANTIATED;
    smc_log(m, fmi2OK, "logAll", "instantiated (%s)",
            fmuType == fmi2ModelExchange ? "model exchange" : "co-simulation");
    return m;
}

void fmi2FreeInstance(fmi2Component c) {
    Model *m = (Model *)c;
    if (m == NULL) return;
    smc_free_work(m);
    smc_free(m, m->name);
    smc_free(m, m);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Model *m = (Model *)c;
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    SMC_CHECK(c, "fmi2SetupExperiment");
    if (m->s.mode != MODE_INSTANTIATED)
        return smc_error(m, "fmi2SetupExperiment: only allowed after fmi2Instantiate");
    if (SMC_START_AT_ZERO && startTime != 0.0)
        return smc_error(m, "fmi2SetupExperiment: startTime must be 0 (the diagram's schedule "
                            "starts at tick 0), got %g", startTime);
    m->s.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Model *m = (Model *)c;
    SMC_CHECK(c, "fmi2EnterInitializationMode");
    if (m->s.mode != MODE_INSTANTIATED)
        return smc_error(m, "fmi2EnterInitializationMode: only allowed after fmi2Instantiate");
    m->s.mode = MODE_INIT;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    SMC_CHECK(c, "fmi2Terminate");
    ((Model *)c)->s.mode = MODE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    Model *m = (Model *)c;
    if (m == NULL) return fmi2Error;
    smc_reset_values(m);
    m->s.mode = MODE_INSTANTIATED;
    return fmi2OK;
}

/* A getter or setter of a variable type the FMU has none of: an empty request is fine, any
 * other refused. Also used by the exported controller, which has no Integer variables. */
#define SMC_NO_VARIABLES(fname, value_type, kind)                                                 \
    fmi2Status fname(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,                  \
                     value_type value[]) {                                                        \
        (void)vr;                                                                                 \
        (void)value;                                                                              \
        SMC_CHECK(c, #fname);                                                                     \
        if (nvr > 0)                                                                              \
            return smc_error((Model *)c, #fname ": this FMU has no " kind " variables");          \
        return fmi2OK;                                                                            \
    }

SMC_NO_VARIABLES(fmi2GetBoolean, fmi2Boolean, "Boolean")
SMC_NO_VARIABLES(fmi2GetString, fmi2String, "String")
SMC_NO_VARIABLES(fmi2SetBoolean, const fmi2Boolean, "Boolean")
SMC_NO_VARIABLES(fmi2SetString, const fmi2String, "String")

/* ---------------------------------------------------------------------------------------- */
/* FMU state                                                                                 */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    Model *m = (Model *)c;
    Snapshot *s;
    SMC_CHECK(c, "fmi2GetFMUstate");
    if (FMUstate == NULL) return smc_error(m, "fmi2GetFMUstate: FMUstate is NULL");
    s = (Snapshot *)(*FMUstate);
    if (s == NULL) s = (Snapshot *)smc_alloc(m, 1, sizeof(Snapshot));
    if (s == NULL) return smc_error(m, "fmi2GetFMUstate: out of memory");
    *s = m->s;
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    Model *m = (Model *)c;
    SMC_CHECK(c, "fmi2SetFMUstate");
    if (FMUstate == NULL) return smc_error(m, "fmi2SetFMUstate: FMUstate is NULL");
    m->s = *(Snapshot *)FMUstate;
    smc_state_restored(m);
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    Model *m = (Model *)c;
    if (m == NULL) return fmi2Error;
    if (FMUstate != NULL && *FMUstate != NULL) {
        smc_free(m, *FMUstate);
        *FMUstate = NULL;
    }
    return fmi2OK;
}

/* A serialized FMU state: this header, then the Snapshot struct (plain data, no pointers). */
#define SMC_STATE_MAGIC 0x534d4353u /* "SMCS" */
typedef struct {
    unsigned int magic;
    unsigned int size; /* sizeof(Snapshot) of the FMU that wrote it */
} SmcStateHead;

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    SMC_CHECK(c, "fmi2SerializedFMUstateSize");
    if (FMUstate == NULL || size == NULL)
        return smc_error((Model *)c, "fmi2SerializedFMUstateSize: FMUstate or size is NULL");
    *size = sizeof(SmcStateHead) + sizeof(Snapshot);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size) {
    Model *m = (Model *)c;
    SmcStateHead h;
    SMC_CHECK(c, "fmi2SerializeFMUstate");
    if (FMUstate == NULL || serializedState == NULL)
        return smc_error(m, "fmi2SerializeFMUstate: FMUstate or serializedState is NULL");
    if (size < sizeof h + sizeof(Snapshot))
        return smc_error(m, "fmi2SerializeFMUstate: a buffer of %lu bytes, the state needs %lu",
                         (unsigned long)size, (unsigned long)(sizeof h + sizeof(Snapshot)));
    h.magic = SMC_STATE_MAGIC;
    h.size = (unsigned int)sizeof(Snapshot);
    memcpy(serializedState, &h, sizeof h);
    memcpy(serializedState + sizeof h, FMUstate, sizeof(Snapshot));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate) {
    Model *m = (Model *)c;
    SmcStateHead h;
    Snapshot *s;
    SMC_CHECK(c, "fmi2DeSerializeFMUstate");
    if (serializedState == NULL || FMUstate == NULL)
        return smc_error(m, "fmi2DeSerializeFMUstate: serializedState or FMUstate is NULL");
    if (size != sizeof h + sizeof(Snapshot))
        return smc_error(m, "fmi2DeSerializeFMUstate: %lu bytes, a state of this FMU has %lu",
                         (unsigned long)size, (unsigned long)(sizeof h + sizeof(Snapshot)));
    memcpy(&h, serializedState, sizeof h);
    if (h.magic != SMC_STATE_MAGIC || h.size != (unsigned int)sizeof(Snapshot))
        return smc_error(m, "fmi2DeSerializeFMUstate: not a state this FMU serialized");
    s = (Snapshot *)(*FMUstate);
    if (s == NULL) s = (Snapshot *)smc_alloc(m, 1, sizeof(Snapshot));
    if (s == NULL) return smc_error(m, "fmi2DeSerializeFMUstate: out of memory");
    memcpy(s, serializedState + sizeof h, sizeof(Snapshot));
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    return smc_error((Model *)c, "fmi2GetDirectionalDerivative: not supported");
}

/* ---------------------------------------------------------------------------------------- */
/* Co-simulation: what neither FMU supports, and the status queries                          */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return smc_error((Model *)c, "fmi2SetRealInputDerivatives: not supported (inputs are held "
                                 "constant over a step)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[]) {
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return smc_error((Model *)c, "fmi2GetRealOutputDerivatives: not supported");
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    return smc_error((Model *)c, "fmi2CancelStep: not supported (doStep is synchronous)");
}

/* A status query with no answer: fmi2Discard (doStep is synchronous, so there is no pending
 * status to report). */
#define SMC_DISCARD_STATUS(fname, value_type)                                                     \
    fmi2Status fname(fmi2Component c, const fmi2StatusKind s, value_type *value) {                \
        (void)s;                                                                                  \
        (void)value;                                                                              \
        SMC_CHECK(c, #fname);                                                                     \
        return fmi2Discard;                                                                       \
    }

SMC_DISCARD_STATUS(fmi2GetStatus, fmi2Status)
SMC_DISCARD_STATUS(fmi2GetIntegerStatus, fmi2Integer)
SMC_DISCARD_STATUS(fmi2GetStringStatus, fmi2String)

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    SMC_CHECK(c, "fmi2GetRealStatus");
    if (s != fmi2LastSuccessfulTime || value == NULL) return fmi2Discard;
    *value = ((Model *)c)->s.time;
    return fmi2OK;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    SMC_CHECK(c, "fmi2GetBooleanStatus");
    if (s != fmi2Terminated || value == NULL) return fmi2Discard;
    *value = fmi2False;
    return fmi2OK;
}

#endif
