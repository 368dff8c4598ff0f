/* Generic FMI 2.0 functions (model exchange + co-simulation) over fixture_model.h. */
#include "fmi2Functions.h"

#define LOG2(m, st, ...) do { char _b[256]; snprintf(_b, sizeof _b, __VA_ARGS__); \
    if ((m)->cb) ((fmi2CallbackFunctions *)(m)->cb)->logger( \
        ((fmi2CallbackFunctions *)(m)->cb)->componentEnvironment, (m)->name, st, "logAll", "%s", _b); } while (0)

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String k[]) {
    (void)c; (void)on; (void)n; (void)k; return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean vis, fmi2Boolean lo) {
    Inst *m;
    (void)res; (void)vis; (void)lo;
    if (strcmp(guid, MODEL_TOKEN) != 0) return NULL;
    m = (Inst *)calloc(1, sizeof(Inst));
    m->cb = calloc(1, sizeof(fmi2CallbackFunctions));
    memcpy(m->cb, cb, sizeof(fmi2CallbackFunctions));
    strncpy(m->name, name ? name : "", sizeof m->name - 1);
    m->cs = type == fmi2CoSimulation;
    m->mode = M_INST;
    m_defaults(m);
    return m;
}

void fmi2FreeInstance(fmi2Component c) { Inst *m = (Inst *)c; if (m) { free(m->cb); free(m); } }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0,
                               fmi2Boolean sd, fmi2Real ts) {
    (void)td; (void)tol; (void)sd; (void)ts; ((Inst *)c)->time = t0; return fmi2OK;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { ((Inst *)c)->mode = M_INIT; return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Inst *m = (Inst *)c;
    m_init(m);
    m->mode = m->cs ? M_STEP : M_EVENT;
    return fmi2OK;
}
fmi2Status fmi2Terminate(fmi2Component c) { ((Inst *)c)->mode = M_TERM; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { Inst *m = (Inst *)c; m->mode = M_INST; m_defaults(m); return fmi2OK; }

static fmi2Status get2(Inst *m, const fmi2ValueReference vr[], size_t n, void *out, int kind) {
    size_t i;
    M_OUTPUTS(m);
    for (i = 0; i < n; i++) {
        double x;
        if (vr[i] >= VR_COUNT) return fmi2Error;
        x = m->v[VARS[vr[i]].slot];
        if (kind == T_REAL) ((fmi2Real *)out)[i] = x;
        else if (kind == T_INT) ((fmi2Integer *)out)[i] = (fmi2Integer)x;
        else ((fmi2Boolean *)out)[i] = x != 0;
    }
    return fmi2OK;
}
static fmi2Status set2(Inst *m, const fmi2ValueReference vr[], size_t n, const void *in, int kind) {
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] >= VR_COUNT) return fmi2Error;
        if (!can_set(m, vr[i])) {
            LOG2(m, fmi2Error, "variable %u can only be set in initialization mode or event mode "
                 "(or is not settable)", (unsigned)vr[i]);
            return fmi2Error;
        }
        m->v[VARS[vr[i]].slot] = kind == T_REAL ? ((const fmi2Real *)in)[i]
            : kind == T_INT ? (double)((const fmi2Integer *)in)[i]
            : (double)(((const fmi2Boolean *)in)[i] != 0);
    }
    return fmi2OK;
}
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    return get2((Inst *)c, vr, n, v, T_REAL);
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    return get2((Inst *)c, vr, n, v, T_INT);
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    return get2((Inst *)c, vr, n, v, T_BOOL);
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    return set2((Inst *)c, vr, n, v, T_REAL);
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    return set2((Inst *)c, vr, n, v, T_INT);
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    return set2((Inst *)c, vr, n, v, T_BOOL);
}

/* model exchange */
fmi2Status fmi2EnterEventMode(fmi2Component c) { ((Inst *)c)->mode = M_EVENT; return fmi2OK; }
fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *ei) {
    Inst *m = (Inst *)c;
    double x0[MAXX], x1[MAXX];
    int i, changed = 0, n = m_nx(m);
    m_get_x(m, x0);
    m_event(m);
    m_get_x(m, x1);
    for (i = 0; i < n; i++) changed |= x0[i] != x1[i];
    ei->newDiscreteStatesNeeded = fmi2False;
    ei->terminateSimulation = m->terminate ? fmi2True : fmi2False;
    ei->nominalsOfContinuousStatesChanged = fmi2False;
    ei->valuesOfContinuousStatesChanged = changed ? fmi2True : fmi2False;
    ei->nextEventTimeDefined = m->next_defined ? fmi2True : fmi2False;
    ei->nextEventTime = m->next_time;
    return fmi2OK;
}
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { ((Inst *)c)->mode = M_CT; return fmi2OK; }
fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean np, fmi2Boolean *ev,
                                       fmi2Boolean *term) {
    (void)c; (void)np; *ev = fmi2False; *term = fmi2False; return fmi2OK;
}
fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) { ((Inst *)c)->time = t; return fmi2OK; }
fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t n) {
    Inst *m = (Inst *)c;
    if ((int)n != m_nx(m)) return fmi2Error;
    m_set_x(m, x);
    return fmi2OK;
}
fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t n) {
    Inst *m = (Inst *)c;
    if ((int)n != m_nx(m)) return fmi2Error;
    m_der(m, dx);
    return fmi2OK;
}
fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t n) {
    Inst *m = (Inst *)c;
    if ((int)n != m_nz(m)) return fmi2Error;
    m_z(m, z);
    return fmi2OK;
}
fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t n) {
    Inst *m = (Inst *)c;
    if ((int)n != m_nx(m)) return fmi2Error;
    m_get_x(m, x);
    return fmi2OK;
}
fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t n) {
    size_t i; (void)c;
    for (i = 0; i < n; i++) x[i] = 1.0;
    return fmi2OK;
}

/* co-simulation */
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean np) {
    Inst *m = (Inst *)c;
    (void)np;
    if (m->terminate) return fmi2Error;
    m->time = t;
    m_event(m); /* inputs set for this step count as an event */
    if (cs_advance(m, t + h)) {
        /* terminated at m->last_ok */
        return fmi2Discard;
    }
    return fmi2OK;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) {
    *v = s == fmi2Terminated && ((Inst *)c)->terminate; return fmi2OK;
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) {
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *v = ((Inst *)c)->last_ok; return fmi2OK;
}
