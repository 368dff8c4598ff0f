/*
 * smcosim: FMI 2.0 wrapper (Model Exchange + Co-Simulation) around a CasADi-generated
 * forward-dynamics function  qdd = fd(q, qd, tau)  of an n-joint robot.
 *
 * Written for the smcosim project (fmus/build.py generates the two files included below and
 * compiles this one translation unit with the system C compiler against the FMI 2.0 headers
 * that fmpy ships).
 *
 *   smc_model.h : SMC_N, SMC_GUID, SMC_SUBSTEPS_DEFAULT, smc_q0_default[], smc_qd0_default[]
 *   smc_fd.c    : CasADi C code of the Function "smc_fd" with inputs (q, qd, tau), output qdd
 *
 * Continuous state x = [q, qd] (2n), input tau (n), outputs q, qd (the states).
 * Model exchange: dx/dt = [qd, fd(q, qd, tau)], no event indicators, no time events.
 * Co-simulation: doStep(t, h) integrates x over [t, t+h] with `substeps` classical RK4 steps
 * of size h/substeps, tau held constant over the step.
 *
 * Value references (Real unless noted), i = 0..n-1:
 *   0n+i q[i+1]       output, state            1n+i qd[i+1]      output, state
 *   2n+i tau[i+1]     input                    3n+i der(q[i+1])  local (= qd)
 *   4n+i der(qd[i+1]) local (= qdd)            5n+i q0[i+1]      parameter (start of q)
 *   6n+i qd0[i+1]     parameter (start of qd)  7n   substeps     Integer parameter
 */

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "smc_model.h"

/* The CasADi symbols stay private to the shared library (compiled with -fvisibility=hidden). */
#define CASADI_SYMBOL_EXPORT
#include "smc_fd.c"

#define N SMC_N
#define NX (2 * SMC_N)
#define VR_Q (0 * N)
#define VR_QD (1 * N)
#define VR_TAU (2 * N)
#define VR_DER_Q (3 * N)
#define VR_DER_QD (4 * N)
#define VR_Q0 (5 * N)
#define VR_QD0 (6 * N)
#define VR_REAL_END (7 * N)
#define VR_SUBSTEPS (7 * N)

typedef enum {
    MODE_INSTANTIATED,
    MODE_INIT,
    MODE_EVENT,      /* model exchange: event mode */
    MODE_CONTINUOUS, /* model exchange: continuous-time mode */
    MODE_STEP,       /* co-simulation: step mode */
    MODE_TERMINATED,
    MODE_ERROR
} Mode;

/* Everything an FMU state snapshot (fmi2GetFMUstate) must restore. */
typedef struct {
    Mode mode;
    double time;
    double x[NX];
    double tau[N];
    double q0[N];
    double qd0[N];
    int substeps;
} Snapshot;

typedef struct {
    Snapshot s;
    fmi2Type type;
    char *name;
    fmi2CallbackFunctions cb;
    int logging_on;
    /* derivative cache: valid while x, tau unchanged */
    int dirty;
    double qdd[N];
    /* CasADi work memory */
    const casadi_real **arg;
    casadi_real **res;
    casadi_int *iw;
    casadi_real *w;
    /* RK4 scratch */
    double k[4][NX];
    double xs[NX];
} Model;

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

/* Name of the variable with value reference vr, for messages. */
static const char *smc_var_name(fmi2ValueReference vr, char *buf, size_t len) {
    static const char *bases[] = {"q", "qd", "tau", "der(q", "der(qd", "q0", "qd0"};
    if (vr < VR_REAL_END) {
        unsigned k = vr / N, i = vr % N + 1;
        if (k == 3 || k == 4) snprintf(buf, len, "%s[%u])", bases[k], i);
        else snprintf(buf, len, "%s[%u]", bases[k], i);
    } else if (vr == VR_SUBSTEPS) {
        snprintf(buf, len, "substeps");
    } else {
        snprintf(buf, len, "<unknown value reference %u>", (unsigned)vr);
    }
    return buf;
}

/* qdd = fd(q, qd, tau) for the state y; returns 0 on success. */
static int smc_eval_fd(Model *m, const double *y, const double *tau, double *qdd) {
    m->arg[0] = y;
    m->arg[1] = y + N;
    m->arg[2] = tau;
    m->res[0] = qdd;
    return smc_fd(m->arg, m->res, m->iw, m->w, 0);
}

/* dy/dt = [qd, fd(q, qd, tau)] */
static int smc_rhs(Model *m, const double *y, double *dy) {
    memcpy(dy, y + N, N * sizeof(double));
    return smc_eval_fd(m, y, m->s.tau, dy + N);
}

static int smc_all_finite(const double *v, int n) {
    int i;
    for (i = 0; i < n; i++)
        if (!isfinite(v[i])) return 0;
    return 1;
}

static fmi2Status smc_update_derivatives(Model *m) {
    if (!m->dirty) return fmi2OK;
    if (smc_eval_fd(m, m->s.x, m->s.tau, m->qdd) != 0)
        return smc_error(m, "forward dynamics failed at t=%g", m->s.time);
    if (!smc_all_finite(m->qdd, N))
        return smc_error(m, "non-finite joint acceleration at t=%g (check the inputs tau and the "
                            "state)", m->s.time);
    m->dirty = 0;
    return fmi2OK;
}

static void smc_reset_values(Model *m) {
    int i;
    m->s.time = 0.0;
    m->s.substeps = SMC_SUBSTEPS_DEFAULT;
    for (i = 0; i < N; i++) {
        m->s.q0[i] = smc_q0_default[i];
        m->s.qd0[i] = smc_qd0_default[i];
        m->s.x[i] = m->s.q0[i];
        m->s.x[N + i] = m->s.qd0[i];
        m->s.tau[i] = 0.0;
    }
    m->dirty = 1;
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
    casadi_int sz_arg, sz_res, sz_iw, sz_w;
    (void)fmuResourceLocation;
    (void)visible;
    memset(&tmp, 0, sizeof(tmp));
    if (functions != NULL) tmp.cb = *functions;
    tmp.name = (char *)(instanceName != NULL ? instanceName : "smcosim");
    tmp.logging_on = loggingOn ? 1 : 0;
    if (fmuGUID == NULL || strcmp(fmuGUID, SMC_GUID) != 0) {
        smc_error(&tmp, "fmi2Instantiate: GUID mismatch: the modelDescription.xml says %s but "
                        "this binary was built for %s", fmuGUID != NULL ? fmuGUID : "(null)",
                  SMC_GUID);
        return NULL;
    }
    if (fmuType != fmi2ModelExchange && fmuType != fmi2CoSimulation) {
        smc_error(&tmp, "fmi2Instantiate: unknown fmuType %d", (int)fmuType);
        return NULL;
    }
    m = (Model *)smc_alloc(&tmp, 1, sizeof(Model));
    if (m == NULL) return NULL;
    memset(m, 0, sizeof(Model));
    m->cb = tmp.cb;
    m->logging_on = tmp.logging_on;
    m->type = fmuType;
    m->name = (char *)smc_alloc(m, strlen(tmp.name) + 1, 1);
    if (m->name != NULL) strcpy(m->name, tmp.name);
    smc_fd_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
    m->arg = (const casadi_real **)smc_alloc(m, (size_t)(sz_arg > 3 ? sz_arg : 3), sizeof(void *));
    m->res = (casadi_real **)smc_alloc(m, (size_t)(sz_res > 1 ? sz_res : 1), sizeof(void *));
    m->iw = (casadi_int *)smc_alloc(m, (size_t)(sz_iw > 0 ? sz_iw : 1), sizeof(casadi_int));
    m->w = (casadi_real *)smc_alloc(m, (size_t)(sz_w > 0 ? sz_w : 1), sizeof(casadi_real));
    if (m->name == NULL || m->arg == NULL || m->res == NULL || m->iw == NULL || m->w == NULL) {
        smc_error(m, "fmi2Instantiate: out of memory");
        smc_free(m, m->name);
        smc_free(m, (void *)m->arg);
        smc_free(m, m->res);
        smc_free(m, m->iw);
        smc_free(m, m->w);
        smc_free(m, m);
        return NULL;
    }
    smc_reset_values(m);
    m->s.mode = MODE_INSTANTIATED;
    smc_log(m, fmi2OK, "logAll", "instantiated (%s, n = %d joints)",
            fmuType == fmi2ModelExchange ? "model exchange" : "co-simulation", N);
    return m;
}

void fmi2FreeInstance(fmi2Component c) {
    Model *m = (Model *)c;
    if (m == NULL) return;
    smc_free(m, (void *)m->arg);
    smc_free(m, m->res);
    smc_free(m, m->iw);
    smc_free(m, m->w);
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

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Model *m = (Model *)c;
    SMC_CHECK(c, "fmi2ExitInitializationMode");
    if (m->s.mode != MODE_INIT)
        return smc_error(m, "fmi2ExitInitializationMode: not in initialization mode");
    memcpy(m->s.x, m->s.q0, N * sizeof(double));
    memcpy(m->s.x + N, m->s.qd0, N * sizeof(double));
    m->dirty = 1;
    m->s.mode = m->type == fmi2ModelExchange ? MODE_EVENT : MODE_STEP;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    Model *m = (Model *)c;
    SMC_CHECK(c, "fmi2Terminate");
    m->s.mode = MODE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    Model *m = (Model *)c;
    if (m == NULL) return fmi2Error;
    smc_reset_values(m);
    m->s.mode = MODE_INSTANTIATED;
    return fmi2OK;
}

/* ---------------------------------------------------------------------------------------- */
/* Getting and setting variables                                                             */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    Model *m = (Model *)c;
    size_t j;
    char nb[64];
    SMC_CHECK(c, "fmi2GetReal");
    for (j = 0; j < nvr; j++) {
        fmi2ValueReference r = vr[j];
        unsigned i = r % N;
        if (r >= VR_REAL_END) return smc_error(m, "fmi2GetReal: %s is not a Real variable",
                                               smc_var_name(r, nb, sizeof nb));
        switch (r / N) {
        case 0: value[j] = m->s.x[i]; break;
        case 1: value[j] = m->s.x[N + i]; break;
        case 2: value[j] = m->s.tau[i]; break;
        case 3: value[j] = m->s.x[N + i]; break;
        case 4:
            if (smc_update_derivatives(m) != fmi2OK) return fmi2Error;
            value[j] = m->qdd[i];
            break;
        case 5: value[j] = m->s.q0[i]; break;
        default: value[j] = m->s.qd0[i]; break;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    Model *m = (Model *)c;
    size_t j;
    char nb[64];
    SMC_CHECK(c, "fmi2GetInteger");
    for (j = 0; j < nvr; j++) {
        if (vr[j] != VR_SUBSTEPS)
            return smc_error(m, "fmi2GetInteger: %s is not an Integer variable",
                             smc_var_name(vr[j], nb, sizeof nb));
        value[j] = m->s.substeps;
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    (void)vr;
    (void)value;
    SMC_CHECK(c, "fmi2GetBoolean");
    if (nvr > 0) return smc_error((Model *)c, "fmi2GetBoolean: this FMU has no Boolean variables");
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    (void)vr;
    (void)value;
    SMC_CHECK(c, "fmi2GetString");
    if (nvr > 0) return smc_error((Model *)c, "fmi2GetString: this FMU has no String variables");
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    Model *m = (Model *)c;
    size_t j;
    char nb[64];
    int before_init;
    SMC_CHECK(c, "fmi2SetReal");
    before_init = m->s.mode == MODE_INSTANTIATED || m->s.mode == MODE_INIT;
    for (j = 0; j < nvr; j++) {
        fmi2ValueReference r = vr[j];
        unsigned i = r % N;
        if (r >= VR_REAL_END)
            return smc_error(m, "fmi2SetReal: %s is not a Real variable",
                             smc_var_name(r, nb, sizeof nb));
        switch (r / N) {
        case 2: m->s.tau[i] = value[j]; break;
        case 5:
        case 6:
            if (!before_init)
                return smc_error(m, "fmi2SetReal: parameter %s is fixed; set it before "
                                    "fmi2ExitInitializationMode", smc_var_name(r, nb, sizeof nb));
            if (r / N == 5) {
                m->s.q0[i] = value[j];
                m->s.x[i] = value[j];
            } else {
                m->s.qd0[i] = value[j];
                m->s.x[N + i] = value[j];
            }
            break;
        default:
            return smc_error(m, "fmi2SetReal: %s cannot be set (states are set through "
                                "fmi2SetContinuousStates, start values through q0 and qd0)",
                             smc_var_name(r, nb, sizeof nb));
        }
    }
    m->dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    Model *m = (Model *)c;
    size_t j;
    char nb[64];
    SMC_CHECK(c, "fmi2SetInteger");
    for (j = 0; j < nvr; j++) {
        if (vr[j] != VR_SUBSTEPS)
            return smc_error(m, "fmi2SetInteger: %s is not an Integer variable",
                             smc_var_name(vr[j], nb, sizeof nb));
        if (m->s.mode != MODE_INSTANTIATED && m->s.mode != MODE_INIT)
            return smc_error(m, "fmi2SetInteger: parameter substeps is fixed; set it before "
                                "fmi2ExitInitializationMode");
        if (value[j] < 1) return smc_error(m, "fmi2SetInteger: substeps must be >= 1, got %d",
                                           (int)value[j]);
        m->s.substeps = value[j];
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    (void)vr;
    (void)value;
    SMC_CHECK(c, "fmi2SetBoolean");
    if (nvr > 0) return smc_error((Model *)c, "fmi2SetBoolean: this FMU has no Boolean variables");
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    (void)vr;
    (void)value;
    SMC_CHECK(c, "fmi2SetString");
    if (nvr > 0) return smc_error((Model *)c, "fmi2SetString: this FMU has no String variables");
    return fmi2OK;
}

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
    m->dirty = 1;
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

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    (void)FMUstate;
    (void)size;
    return smc_error((Model *)c, "fmi2SerializedFMUstateSize: not supported");
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size) {
    (void)FMUstate;
    (void)serializedState;
    (void)size;
    return smc_error((Model *)c, "fmi2SerializeFMUstate: not supported");
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate) {
    (void)serializedState;
    (void)size;
    (void)FMUstate;
    return smc_error((Model *)c, "fmi2DeSerializeFMUstate: not supported");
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
/* Model exchange                                                                            */

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    SMC_CHECK(c, "fmi2EnterEventMode");
    ((Model *)c)->s.mode = MODE_EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo) {
    SMC_CHECK(c, "fmi2NewDiscreteStates");
    if (eventInfo == NULL) return smc_error((Model *)c, "fmi2NewDiscreteStates: eventInfo is NULL");
    eventInfo->newDiscreteStatesNeeded = fmi2False;
    eventInfo->terminateSimulation = fmi2False;
    eventInfo->nominalsOfContinuousStatesChanged = fmi2False;
    eventInfo->valuesOfContinuousStatesChanged = fmi2False;
    eventInfo->nextEventTimeDefined = fmi2False;
    eventInfo->nextEventTime = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    SMC_CHECK(c, "fmi2EnterContinuousTimeMode");
    ((Model *)c)->s.mode = MODE_CONTINUOUS;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c,
                                       fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode,
                                       fmi2Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    SMC_CHECK(c, "fmi2CompletedIntegratorStep");
    if (enterEventMode != NULL) *enterEventMode = fmi2False;
    if (terminateSimulation != NULL) *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    SMC_CHECK(c, "fmi2SetTime");
    ((Model *)c)->s.time = time;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    Model *m = (Model *)c;
    SMC_CHECK(c, "fmi2SetContinuousStates");
    if (nx != NX) return smc_error(m, "fmi2SetContinuousStates: nx = %u, expected %d",
                                   (unsigned)nx, NX);
    memcpy(m->s.x, x, NX * sizeof(double));
    m->dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    Model *m = (Model *)c;
    SMC_CHECK(c, "fmi2GetDerivatives");
    if (nx != NX) return smc_error(m, "fmi2GetDerivatives: nx = %u, expected %d", (unsigned)nx,
                                   NX);
    if (smc_update_derivatives(m) != fmi2OK) return fmi2Error;
    memcpy(derivatives, m->s.x + N, N * sizeof(double));
    memcpy(derivatives + N, m->qdd, N * sizeof(double));
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    (void)eventIndicators;
    SMC_CHECK(c, "fmi2GetEventIndicators");
    if (ni != 0) return smc_error((Model *)c, "fmi2GetEventIndicators: this FMU has none (ni = %u)",
                                  (unsigned)ni);
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    Model *m = (Model *)c;
    SMC_CHECK(c, "fmi2GetContinuousStates");
    if (nx != NX) return smc_error(m, "fmi2GetContinuousStates: nx = %u, expected %d",
                                   (unsigned)nx, NX);
    memcpy(x, m->s.x, NX * sizeof(double));
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    size_t i;
    SMC_CHECK(c, "fmi2GetNominalsOfContinuousStates");
    for (i = 0; i < nx; i++) x_nominal[i] = 1.0;
    return fmi2OK;
}

/* ---------------------------------------------------------------------------------------- */
/* Co-simulation                                                                             */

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

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Model *m = (Model *)c;
    double h, *y, *xs;
    int s, i, ns;
    (void)noSetFMUStatePriorToCurrentPoint;
    SMC_CHECK(c, "fmi2DoStep");
    if (m->s.mode != MODE_STEP)
        return smc_error(m, "fmi2DoStep: not in step mode (initialise the FMU first)");
    if (!(communicationStepSize >= 0.0))
        return smc_error(m, "fmi2DoStep: communication step size %g < 0", communicationStepSize);
    if (!smc_all_finite(m->s.tau, N))
        return smc_error(m, "fmi2DoStep: non-finite input tau at t=%g", currentCommunicationPoint);
    ns = m->s.substeps;
    h = communicationStepSize / ns;
    y = m->s.x;
    xs = m->xs;
    for (s = 0; s < ns && communicationStepSize > 0.0; s++) {
        if (smc_rhs(m, y, m->k[0]) != 0) goto fail;
        for (i = 0; i < NX; i++) xs[i] = y[i] + 0.5 * h * m->k[0][i];
        if (smc_rhs(m, xs, m->k[1]) != 0) goto fail;
        for (i = 0; i < NX; i++) xs[i] = y[i] + 0.5 * h * m->k[1][i];
        if (smc_rhs(m, xs, m->k[2]) != 0) goto fail;
        for (i = 0; i < NX; i++) xs[i] = y[i] + h * m->k[2][i];
        if (smc_rhs(m, xs, m->k[3]) != 0) goto fail;
        for (i = 0; i < NX; i++)
            y[i] += h / 6.0 * (m->k[0][i] + 2.0 * m->k[1][i] + 2.0 * m->k[2][i] + m->k[3][i]);
    }
    m->dirty = 1;
    if (!smc_all_finite(y, NX)) {
        m->s.mode = MODE_ERROR;
        smc_log(m, fmi2Error, "logStatusError",
                "fmi2DoStep: the state became non-finite in the step from t=%g to t=%g",
                currentCommunicationPoint, currentCommunicationPoint + communicationStepSize);
        return fmi2Error;
    }
    m->s.time = currentCommunicationPoint + communicationStepSize;
    return fmi2OK;
fail:
    m->s.mode = MODE_ERROR;
    smc_log(m, fmi2Error, "logStatusError", "fmi2DoStep: forward dynamics failed at t=%g",
            currentCommunicationPoint);
    return fmi2Error;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    return smc_error((Model *)c, "fmi2CancelStep: not supported (doStep is synchronous)");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s;
    (void)value;
    SMC_CHECK(c, "fmi2GetStatus");
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    SMC_CHECK(c, "fmi2GetRealStatus");
    if (s != fmi2LastSuccessfulTime || value == NULL) return fmi2Discard;
    *value = ((Model *)c)->s.time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s;
    (void)value;
    SMC_CHECK(c, "fmi2GetIntegerStatus");
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    SMC_CHECK(c, "fmi2GetBooleanStatus");
    if (s != fmi2Terminated || value == NULL) return fmi2Discard;
    *value = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s;
    (void)value;
    SMC_CHECK(c, "fmi2GetStringStatus");
    return fmi2Discard;
}
