/*
 * Test FMU (FMI 2.0, model exchange only): harmonic oscillator  x'' = -w^2 x + u.
 *
 * States x, v (outputs, dependent on the states only); input u; output y = x + u (direct
 * feedthrough); parameters w, x0, v0, t_event (> 0: schedule a time event there, which the
 * smcosim FMUBlock refuses). A non-finite u makes fmi2GetDerivatives fail with a log message.
 * The functions not defined here are generated as stubs returning fmi2Error.
 *
 * Value references: 0 x, 1 v, 2 u, 3 y, 4 der(x), 5 der(v), 6 w, 7 x0, 8 v0, 9 t_event.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define GUID "{osc2-0000-smcosim-test}"

typedef struct {
    double r[10];
    fmi2CallbackFunctions cb;
    char name[64];
} Osc;

static void lg(Osc *m, fmi2Status s, const char *msg) {
    if (m->cb.logger) m->cb.logger(m->cb.componentEnvironment, m->name, s, "logStatusError",
                                   "%s", msg);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String k[]) {
    (void)c; (void)on; (void)n; (void)k;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean vis, fmi2Boolean lo) {
    Osc *m;
    (void)res; (void)vis; (void)lo;
    if (type != fmi2ModelExchange || strcmp(guid, GUID) != 0) return NULL;
    m = (Osc *)calloc(1, sizeof(Osc));
    m->cb = *cb;
    strncpy(m->name, name, sizeof(m->name) - 1);
    m->r[6] = 2.0;
    m->r[7] = 1.0;
    m->r[8] = 0.0;
    m->r[9] = -1.0;
    return m;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean a, fmi2Real b, fmi2Real d,
                               fmi2Boolean e, fmi2Real f) {
    (void)c; (void)a; (void)b; (void)d; (void)e; (void)f;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Osc *m = (Osc *)c;
    m->r[0] = m->r[7];
    m->r[1] = m->r[8];
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }

static void compute(Osc *m) {
    double *r = m->r;
    r[3] = r[0] + r[2];
    r[4] = r[1];
    r[5] = -r[6] * r[6] * r[0] + r[2];
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Osc *m = (Osc *)c;
    size_t i;
    compute(m);
    for (i = 0; i < n; i++) {
        if (vr[i] > 9) return fmi2Error;
        v[i] = m->r[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real v[]) {
    Osc *m = (Osc *)c;
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] != 2 && (vr[i] < 6 || vr[i] > 9)) {
            lg(m, fmi2Error, "fmi2SetReal: variable not settable");
            return fmi2Error;
        }
        m->r[vr[i]] = v[i];
    }
    return fmi2OK;
}

fmi2Status fmi2EnterEventMode(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *e) {
    Osc *m = (Osc *)c;
    memset(e, 0, sizeof(*e));
    if (m->r[9] > 0) {
        e->nextEventTimeDefined = fmi2True;
        e->nextEventTime = m->r[9];
    }
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean a, fmi2Boolean *e,
                                       fmi2Boolean *t) {
    (void)c; (void)a;
    *e = fmi2False;
    *t = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) { (void)c; (void)t; return fmi2OK; }

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t n) {
    Osc *m = (Osc *)c;
    if (n != 2) return fmi2Error;
    m->r[0] = x[0];
    m->r[1] = x[1];
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t n) {
    Osc *m = (Osc *)c;
    if (n != 2) return fmi2Error;
    x[0] = m->r[0];
    x[1] = m->r[1];
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t n) {
    Osc *m = (Osc *)c;
    if (n != 2) return fmi2Error;
    if (!isfinite(m->r[2])) {
        lg(m, fmi2Error, "osc2: non-finite input u");
        return fmi2Error;
    }
    compute(m);
    dx[0] = m->r[4];
    dx[1] = m->r[5];
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t n) {
    (void)c; (void)z;
    return n == 0 ? fmi2OK : fmi2Error;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t n) {
    size_t i;
    (void)c;
    for (i = 0; i < n; i++) x[i] = 1.0;
    return fmi2OK;
}
