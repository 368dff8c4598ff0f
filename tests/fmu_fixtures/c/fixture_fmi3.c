/* Generic FMI 3.0 functions (model exchange + co-simulation) over fixture_model.h. */
#include "fmi3Functions.h"

#define LOG3(m, st, ...) do { char _b[256]; snprintf(_b, sizeof _b, __VA_ARGS__); \
    if ((m)->cb) ((fmi3LogMessageCallback)(m)->cb)((m)->env, st, "logAll", _b); } while (0)

const char *fmi3GetVersion(void) { return fmi3Version; }
fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String k[]) {
    (void)c; (void)on; (void)n; (void)k; return fmi3OK;
}

static fmi3Instance make3(fmi3String name, fmi3String token, int cs, fmi3InstanceEnvironment env,
                          fmi3LogMessageCallback log) {
    Inst *m;
    if (strcmp(token, MODEL_TOKEN) != 0) return NULL;
    m = (Inst *)calloc(1, sizeof(Inst));
    m->cb = (void *)log;
    m->env = env;
    strncpy(m->name, name ? name : "", sizeof m->name - 1);
    m->cs = cs;
    m->mode = M_INST;
    m_defaults(m);
    return m;
}
fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String res,
                                          fmi3Boolean vis, fmi3Boolean lo,
                                          fmi3InstanceEnvironment env, fmi3LogMessageCallback log) {
    (void)res; (void)vis; (void)lo;
    return make3(name, token, 0, env, log);
}
fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String res,
                                         fmi3Boolean vis, fmi3Boolean lo, fmi3Boolean em,
                                         fmi3Boolean er, const fmi3ValueReference rv[], size_t nrv,
                                         fmi3InstanceEnvironment env, fmi3LogMessageCallback log,
                                         fmi3IntermediateUpdateCallback iu) {
    (void)res; (void)vis; (void)lo; (void)em; (void)er; (void)rv; (void)nrv; (void)iu;
    return make3(name, token, 1, env, log);
}
void fmi3FreeInstance(fmi3Instance c) { free(c); }
fmi3Status fmi3EnterConfigurationMode(fmi3Instance c) { ((Inst *)c)->mode = M_CONFIG; return fmi3OK; }
fmi3Status fmi3ExitConfigurationMode(fmi3Instance c) { ((Inst *)c)->mode = M_INST; return fmi3OK; }
fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean td, fmi3Float64 tol,
                                       fmi3Float64 t0, fmi3Boolean sd, fmi3Float64 ts) {
    Inst *m = (Inst *)c;
    (void)td; (void)tol; (void)sd; (void)ts;
    m->time = t0; m->mode = M_INIT; return fmi3OK;
}
fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
    Inst *m = (Inst *)c;
    m_init(m);
    m->mode = m->cs ? M_STEP : M_EVENT;
    return fmi3OK;
}
fmi3Status fmi3Terminate(fmi3Instance c) { ((Inst *)c)->mode = M_TERM; return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance c) { Inst *m = (Inst *)c; m->mode = M_INST; m_defaults(m); return fmi3OK; }

/* one getter / setter per type; arrays: nValues counts every element */
#define GETSET3(NAME, CT, TYPECHECK)                                                           \
fmi3Status fmi3Get##NAME(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, CT v[],    \
                         size_t nv) {                                                           \
    Inst *m = (Inst *)c; size_t i, k = 0; int j, s;                                              \
    M_OUTPUTS(m);                                                                                \
    for (i = 0; i < nvr; i++) {                                                                  \
        if (vr[i] >= VR_COUNT || !(TYPECHECK)) return fmi3Error;                                 \
        s = var_size(m, vr[i]);                                                                  \
        for (j = 0; j < s && k < nv; j++) v[k++] = (CT)m->v[VARS[vr[i]].slot + j];              \
    }                                                                                            \
    return k == nv ? fmi3OK : fmi3Error;                                                         \
}                                                                                                \
fmi3Status fmi3Set##NAME(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,            \
                         const CT v[], size_t nv) {                                             \
    Inst *m = (Inst *)c; size_t i, k = 0; int j, s;                                              \
    for (i = 0; i < nvr; i++) {                                                                  \
        if (vr[i] >= VR_COUNT || !(TYPECHECK)) return fmi3Error;                                 \
        if (!can_set(m, vr[i])) {                                                                \
            LOG3(m, fmi3Error, "variable %u can only be set in initialization mode or event "    \
                 "mode (or is not settable)", (unsigned)vr[i]);                                  \
            return fmi3Error;                                                                    \
        }                                                                                        \
        s = var_size(m, vr[i]);                                                                  \
        for (j = 0; j < s && k < nv; j++) m->v[VARS[vr[i]].slot + j] = (double)v[k++];          \
    }                                                                                            \
    return k == nv ? fmi3OK : fmi3Error;                                                         \
}
#define TY(t) (VARS[vr[i]].type == (t))
GETSET3(Float64, fmi3Float64, TY(T_REAL))
GETSET3(Float32, fmi3Float32, TY(T_F32))
GETSET3(Int32, fmi3Int32, TY(T_INT))
GETSET3(Int64, fmi3Int64, TY(T_I64))
GETSET3(UInt8, fmi3UInt8, TY(T_U8))
GETSET3(UInt64, fmi3UInt64, TY(T_U64))
fmi3Status fmi3GetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Boolean v[], size_t nv) {
    Inst *m = (Inst *)c; size_t i;
    M_OUTPUTS(m);
    if (nv != nvr) return fmi3Error;
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= VR_COUNT || !TY(T_BOOL)) return fmi3Error;
        v[i] = m->v[VARS[vr[i]].slot] != 0;
    }
    return fmi3OK;
}
fmi3Status fmi3SetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Boolean v[], size_t nv) {
    Inst *m = (Inst *)c; size_t i;
    if (nv != nvr) return fmi3Error;
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= VR_COUNT || !TY(T_BOOL)) return fmi3Error;
        if (!can_set(m, vr[i])) {
            LOG3(m, fmi3Error, "variable %u can only be set in initialization mode or event mode",
                 (unsigned)vr[i]);
            return fmi3Error;
        }
        m->v[VARS[vr[i]].slot] = v[i] ? 1.0 : 0.0;
    }
    return fmi3OK;
}

/* model exchange */
fmi3Status fmi3EnterEventMode(fmi3Instance c) { ((Inst *)c)->mode = M_EVENT; return fmi3OK; }
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *need, fmi3Boolean *term,
                                    fmi3Boolean *nom, fmi3Boolean *changed, fmi3Boolean *nd,
                                    fmi3Float64 *nt) {
    Inst *m = (Inst *)c;
    double x0[MAXX], x1[MAXX];
    int i, ch = 0, n = m_nx(m);
    m_get_x(m, x0);
    m_event(m);
    m_get_x(m, x1);
    for (i = 0; i < n; i++) ch |= x0[i] != x1[i];
    *need = fmi3False; *term = m->terminate ? fmi3True : fmi3False; *nom = fmi3False;
    *changed = ch ? fmi3True : fmi3False;
    *nd = m->next_defined ? fmi3True : fmi3False; *nt = m->next_time;
    return fmi3OK;
}
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) { ((Inst *)c)->mode = M_CT; return fmi3OK; }
fmi3Status fmi3EnterStepMode(fmi3Instance c) { ((Inst *)c)->mode = M_STEP; return fmi3OK; }
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean np, fmi3Boolean *ev,
                                       fmi3Boolean *term) {
    (void)c; (void)np; *ev = fmi3False; *term = fmi3False; return fmi3OK;
}
fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 t) { ((Inst *)c)->time = t; return fmi3OK; }
fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t n) {
    Inst *m = (Inst *)c;
    if ((int)n != m_nx(m)) return fmi3Error;
    m_set_x(m, x); return fmi3OK;
}
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 dx[], size_t n) {
    Inst *m = (Inst *)c;
    if ((int)n != m_nx(m)) return fmi3Error;
    m_der(m, dx); return fmi3OK;
}
fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 z[], size_t n) {
    Inst *m = (Inst *)c;
    if ((int)n != m_nz(m)) return fmi3Error;
    m_z(m, z); return fmi3OK;
}
fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t n) {
    Inst *m = (Inst *)c;
    if ((int)n != m_nx(m)) return fmi3Error;
    m_get_x(m, x); return fmi3OK;
}
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t n) {
    size_t i; (void)c;
    for (i = 0; i < n; i++) x[i] = 1.0;
    return fmi3OK;
}
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n) {
    *n = (size_t)m_nz((Inst *)c); return fmi3OK;
}
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n) {
    *n = (size_t)m_nx((Inst *)c); return fmi3OK;
}

/* co-simulation */
fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean np,
                      fmi3Boolean *ev, fmi3Boolean *term, fmi3Boolean *early, fmi3Float64 *last) {
    Inst *m = (Inst *)c;
    (void)np;
    m->time = t;
    m_event(m); /* inputs set for this step count as an event */
    *term = cs_advance(m, t + h) ? fmi3True : fmi3False;
    *ev = fmi3False; *early = fmi3False; *last = m->last_ok;
    /* *term: terminated at m->last_ok */
    return fmi3OK;
}
