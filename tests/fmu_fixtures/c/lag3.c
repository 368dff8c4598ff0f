/*
 * Test FMU (FMI 3.0, model exchange + co-simulation): two first-order lags on array
 * variables,  tau y' = u - y,  u and y Float64 arrays of 2.
 *
 * Model exchange: der(y) = (u - y) / tau. Co-simulation: exact step for a held input,
 * y <- u + (y - u) exp(-h / tau). Parameters tau (0.5) and y0 (array, start of y).
 * The functions not defined here are generated as stubs returning fmi3Error.
 *
 * Value references: 1 tau, 2 y0[2], 3 u[2], 4 y[2], 5 der(y)[2].
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"

#define TOKEN "{lag3-0000-smcosim-test}"

typedef struct {
    double tau, y0[2], u[2], y[2];
    int cs;
    fmi3LogMessageCallback log;
    fmi3InstanceEnvironment env;
} Lag;

static fmi3Instance make(fmi3String token, int cs, fmi3InstanceEnvironment env,
                         fmi3LogMessageCallback log) {
    Lag *m;
    if (strcmp(token, TOKEN) != 0) {
        if (log) log(env, fmi3Error, "logStatusError", "lag3: wrong instantiation token");
        return NULL;
    }
    m = (Lag *)calloc(1, sizeof(Lag));
    m->tau = 0.5;
    m->cs = cs;
    m->log = log;
    m->env = env;
    return m;
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n,
                               const fmi3String k[]) {
    (void)c; (void)on; (void)n; (void)k;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String res,
                                          fmi3Boolean vis, fmi3Boolean lo,
                                          fmi3InstanceEnvironment env,
                                          fmi3LogMessageCallback log) {
    (void)name; (void)res; (void)vis; (void)lo;
    return make(token, 0, env, log);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String res,
                                         fmi3Boolean vis, fmi3Boolean lo, fmi3Boolean em,
                                         fmi3Boolean er, const fmi3ValueReference rv[],
                                         size_t nrv, fmi3InstanceEnvironment env,
                                         fmi3LogMessageCallback log,
                                         fmi3IntermediateUpdateCallback iu) {
    (void)name; (void)res; (void)vis; (void)lo; (void)em; (void)er; (void)rv; (void)nrv;
    (void)iu;
    return make(token, 1, env, log);
}

void fmi3FreeInstance(fmi3Instance c) { free(c); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean a, fmi3Float64 b,
                                       fmi3Float64 d, fmi3Boolean e, fmi3Float64 f) {
    (void)c; (void)a; (void)b; (void)d; (void)e; (void)f;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
    Lag *m = (Lag *)c;
    m->y[0] = m->y0[0];
    m->y[1] = m->y0[1];
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance c) { (void)c; return fmi3OK; }
fmi3Status fmi3Terminate(fmi3Instance c) { (void)c; return fmi3OK; }

static double *slot(Lag *m, fmi3ValueReference vr, size_t *n) {
    switch (vr) {
    case 1: *n = 1; return &m->tau;
    case 2: *n = 2; return m->y0;
    case 3: *n = 2; return m->u;
    case 4: *n = 2; return m->y;
    default: *n = 0; return NULL;
    }
}

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float64 v[], size_t nv) {
    Lag *m = (Lag *)c;
    size_t i, j, k = 0, n;
    for (i = 0; i < nvr; i++) {
        if (vr[i] == 5) {
            for (j = 0; j < 2 && k < nv; j++) v[k++] = (m->u[j] - m->y[j]) / m->tau;
            continue;
        }
        double *p = slot(m, vr[i], &n);
        if (p == NULL) return fmi3Error;
        for (j = 0; j < n && k < nv; j++) v[k++] = p[j];
    }
    return k == nv ? fmi3OK : fmi3Error;
}

fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 v[], size_t nv) {
    Lag *m = (Lag *)c;
    size_t i, j, k = 0, n;
    for (i = 0; i < nvr; i++) {
        double *p = slot(m, vr[i], &n);
        if (p == NULL || vr[i] == 4) return fmi3Error;
        for (j = 0; j < n && k < nv; j++) p[j] = v[k++];
    }
    return k == nv ? fmi3OK : fmi3Error;
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *a, fmi3Boolean *b,
                                    fmi3Boolean *d, fmi3Boolean *e, fmi3Boolean *f,
                                    fmi3Float64 *g) {
    (void)c;
    *a = *b = *d = *e = *f = fmi3False;
    *g = 0.0;
    return fmi3OK;
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) { (void)c; return fmi3OK; }

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean a, fmi3Boolean *e,
                                       fmi3Boolean *t) {
    (void)c; (void)a;
    *e = *t = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 t) { (void)c; (void)t; return fmi3OK; }

fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t n) {
    Lag *m = (Lag *)c;
    if (n != 2) return fmi3Error;
    m->y[0] = x[0];
    m->y[1] = x[1];
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t n) {
    Lag *m = (Lag *)c;
    if (n != 2) return fmi3Error;
    x[0] = m->y[0];
    x[1] = m->y[1];
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 dx[], size_t n) {
    Lag *m = (Lag *)c;
    if (n != 2) return fmi3Error;
    dx[0] = (m->u[0] - m->y[0]) / m->tau;
    dx[1] = (m->u[1] - m->y[1]) / m->tau;
    return fmi3OK;
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t n) {
    size_t i;
    (void)c;
    for (i = 0; i < n; i++) x[i] = 1.0;
    return fmi3OK;
}

fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 z[], size_t n) {
    (void)c; (void)z;
    return n == 0 ? fmi3OK : fmi3Error;
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n) {
    (void)c;
    *n = 0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n) {
    (void)c;
    *n = 2;
    return fmi3OK;
}

fmi3Status fmi3EnterStepMode(fmi3Instance c) { (void)c; return fmi3OK; }

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean ns,
                      fmi3Boolean *ev, fmi3Boolean *term, fmi3Boolean *early,
                      fmi3Float64 *last) {
    Lag *m = (Lag *)c;
    double a = exp(-h / m->tau);
    (void)ns;
    m->y[0] = m->u[0] + (m->y[0] - m->u[0]) * a;
    m->y[1] = m->u[1] + (m->y[1] - m->u[1]) * a;
    *ev = *term = *early = fmi3False;
    *last = t + h;
    return fmi3OK;
}
