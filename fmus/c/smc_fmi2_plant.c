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
 * What does not depend on the model (logging, memory, FMU-state snapshots, status queries,
 * unsupported functions) is shared with the exported-diagram wrapper: smc_fmi2_types.h and
 * smc_fmi2_shared.h.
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

#include "smc_fmi2_types.h"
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
    SMC_INSTANCE_FIELDS
    /* derivative cache: valid while x, tau unchanged */
    int dirty;
    double qdd[N];
    /* RK4 scratch */
    double k[4][NX];
    double xs[NX];
} Model;

#define SMC_ME_SUPPORTED 1
#define SMC_START_AT_ZERO 0
#include "smc_fmi2_shared.h"

static void smc_state_restored(Model *m) { m->dirty = 1; }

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

/* ---------------------------------------------------------------------------------------- */
/* Work memory and life cycle (fmi2Instantiate, fmi2FreeInstance, ...: smc_fmi2_shared.h)    */

static int smc_alloc_work(Model *m) {
    casadi_int sz_arg, sz_res, sz_iw, sz_w;
    smc_fd_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
    m->arg = (const casadi_real **)smc_alloc(m, (size_t)(sz_arg > 3 ? sz_arg : 3), sizeof(void *));
    m->res = (casadi_real **)smc_alloc(m, (size_t)(sz_res > 1 ? sz_res : 1), sizeof(void *));
    m->iw = (casadi_int *)smc_alloc(m, (size_t)(sz_iw > 0 ? sz_iw : 1), sizeof(casadi_int));
    m->w = (casadi_real *)smc_alloc(m, (size_t)(sz_w > 0 ? sz_w : 1), sizeof(casadi_real));
    return m->arg != NULL && m->res != NULL && m->iw != NULL && m->w != NULL;
}

static void smc_free_work(Model *m) {
    smc_free(m, (void *)m->arg);
    smc_free(m, m->res);
    smc_free(m, m->iw);
    smc_free(m, m->w);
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
