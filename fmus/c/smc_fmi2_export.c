/*
 * smcosim: FMI 2.0 co-simulation wrapper around a diagram fused by the compiled mode
 * (diagrams/export/fmu.py generates the two files included below and compiles this one translation
 * unit against the FMI 2.0 headers that fmpy ships).
 *
 *   smc_ticks.c         : CasADi C code of one function per tick pattern,
 *                         smc_tick<p>(S[, P]) -> (S', y)  (S the fused state vector of the
 *                         diagram, P the tunable parameters, y its exposed outputs)
 *   smc_export_model.h  : sizes, GUID, base tick, the tick-pattern table, where each input
 *                         sits in S, start values, variable names (for messages)
 *
 * Semantics (docs/compiled.md, "Exporting an FMU"): the diagram's schedule runs unchanged on its
 * base tick h0 inside the FMU. doStep(t, N h0) runs the N ticks of the step, the first with
 * the inputs of the previous communication point and the other N-1 with those set for this
 * step (held over the step), then evaluates the outputs of the tick at t + N h0 with these
 * inputs: the outputs at a communication point depend on the inputs of earlier points only
 * (no direct feedthrough), so a Jacobi master (inputs and outputs exchanged at the
 * communication points) runs the diagram with its inputs delayed by one base tick.
 *
 * With SMC_FEEDTHROUGH 1 (export_fmu(..., feedthrough=True)) the outputs at a communication
 * point are those of the tick there computed with the inputs set there: fmi2GetReal of an
 * output after fmi2SetReal of an input evaluates the tick (without advancing the state), and
 * doStep(t, N h0) runs all N ticks with the inputs set at t. A master that sets the inputs,
 * then reads the outputs (ours: FMUBlock(..., feedthrough=True)) runs the diagram exactly.
 *
 * Status outputs (export_fmu(..., status=...), SMC_NSTATUS > 0): outputs holding a diagnostic
 * code (0: nothing to report). Each change of a code at a communication point to a non-zero
 * value is logged as a warning (category logStatusWarning, at most SMC_STATUS_LOG_MAX times
 * per output, then once that further changes go unlogged); the step goes on (fmi2OK).
 *
 * Value references (Real): 0..NY-1 outputs, NY..NY+NU-1 inputs, NY+NU..NY+NU+NP-1 tunable
 * parameters.
 */

#include "smc_fmi2_types.h"

/* The CasADi symbols stay private to the shared library (compiled with -fvisibility=hidden). */
#define CASADI_SYMBOL_EXPORT
#include "smc_ticks.c"

#include "smc_export_model.h"

#define VR_U SMC_NY
#define VR_P (SMC_NY + SMC_NU)
#define VR_END (SMC_NY + SMC_NU + SMC_NP)

/* Everything an FMU state snapshot (fmi2GetFMUstate) must restore. */
typedef struct {
    Mode mode;
    double time;
    double S[SMC_NS];
    double u[SMC_NU_1];
    double y[SMC_NY];
    double p[SMC_NP_1];
    int stale; /* feedthrough: an input or parameter was set since the outputs were computed */
    int status_last[SMC_NSTATUS_1];   /* the code of each status output last reported */
    int status_logged[SMC_NSTATUS_1]; /* how many of its changes were logged */
} Snapshot;

typedef struct {
    Snapshot s;
    SMC_INSTANCE_FIELDS /* work memory sized for the largest tick function */
    double S_next[SMC_NS];
    double y_tick[SMC_NY];
} Model;

#define SMC_ME_SUPPORTED 0
#define SMC_START_AT_ZERO 1
#include "smc_fmi2_shared.h"

static void smc_state_restored(Model *m) { (void)m; }

static const char *smc_var_name(fmi2ValueReference vr) {
    if (vr < VR_U) return smc_y_names[vr];
    if (vr < VR_P) return smc_u_names[vr - VR_U];
    if (vr < VR_END) return smc_p_names[vr - VR_P];
    return "<unknown value reference>";
}

/* One tick of pattern smc_pattern[k mod hyper] on m->s.S: S' into m->S_next, y into m->y_tick. */
static int smc_tick(Model *m) {
    long k = (long)m->s.S[0];
    int p = smc_pattern[k % SMC_HYPER];
    m->arg[0] = m->s.S;
    m->arg[1] = m->s.p;
    m->res[0] = m->S_next;
    m->res[1] = m->y_tick;
    return smc_tick_fns[p](m->arg, m->res, m->iw, m->w, 0);
}

static void smc_write_inputs(Model *m) {
    int i;
    for (i = 0; i < SMC_NU; i++) m->s.S[smc_in_offset[i]] = m->s.u[i];
}

#define SMC_STATUS_LOG_MAX 20

/* Log each status output whose code changed to a non-zero value (a warning; the run goes on). */
static void smc_report_status(Model *m, const double *y, double t) {
    int i;
    for (i = 0; i < SMC_NSTATUS; i++) {
        double v = y[smc_status_y[i]];
        int code = (v >= 0.0 && v < (double)SMC_NCODES) ? (int)v : SMC_NCODES;
        const char *what = code < SMC_NCODES ? smc_status_text[i * SMC_NCODES + code] : "";
        if (code == m->s.status_last[i]) continue;
        m->s.status_last[i] = code;
        if (code == 0 || m->s.status_logged[i] > SMC_STATUS_LOG_MAX) continue;
        if (m->s.status_logged[i]++ == SMC_STATUS_LOG_MAX) {
            smc_log(m, fmi2Warning, "logStatusWarning",
                    "%s: further changes after t=%g are not logged (%d logged)",
                    smc_y_names[smc_status_y[i]], t, SMC_STATUS_LOG_MAX);
            continue;
        }
        smc_log(m, fmi2Warning, "logStatusWarning", "%s = %g at t=%g: %s; the outputs go on",
                smc_y_names[smc_status_y[i]], v, t, what[0] ? what : "unknown code");
    }
}

/* The outputs of the tick m->s.S is at (the state is not advanced); fmi2Error naming the
   first non-finite output; with ``report``, the status outputs' changes are logged. */
static fmi2Status smc_outputs(Model *m, const char *fname, int report) {
    int i;
    if (smc_tick(m) != 0) {
        m->s.mode = MODE_ERROR;
        return smc_error(m, "%s: the diagram's tick function failed at t=%g", fname, m->s.time);
    }
    for (i = 0; i < SMC_NY; i++) {
        if (!isfinite(m->y_tick[i])) {
            m->s.mode = MODE_ERROR;
            return smc_error(m, "%s: output %s is not finite (%g) at t=%g", fname, smc_y_names[i],
                             m->y_tick[i], m->s.time);
        }
    }
    memcpy(m->s.y, m->y_tick, sizeof m->s.y);
    if (report) smc_report_status(m, m->s.y, m->s.time);
    return fmi2OK;
}

static void smc_reset_values(Model *m) {
    m->s.time = 0.0;
    memcpy(m->s.S, smc_s0, sizeof m->s.S);
    memcpy(m->s.u, smc_u_start, sizeof m->s.u);
    memcpy(m->s.p, smc_p_start, sizeof m->s.p);
    memset(m->s.y, 0, sizeof m->s.y);
    memset(m->s.status_last, 0, sizeof m->s.status_last);
    memset(m->s.status_logged, 0, sizeof m->s.status_logged);
    m->s.stale = 0;
}

static void smc_free_work(Model *m) {
    smc_free(m, (void *)m->arg);
    smc_free(m, m->res);
    smc_free(m, m->iw);
    smc_free(m, m->w);
}

static int smc_alloc_work(Model *m) {
    casadi_int sz_arg, sz_res, sz_iw, sz_w, a = 2, r = 2, iw = 1, w = 1;
    int p;
    for (p = 0; p < SMC_NPAT; p++) {
        smc_tick_work_fns[p](&sz_arg, &sz_res, &sz_iw, &sz_w);
        if (sz_arg > a) a = sz_arg;
        if (sz_res > r) r = sz_res;
        if (sz_iw > iw) iw = sz_iw;
        if (sz_w > w) w = sz_w;
    }
    m->arg = (const casadi_real **)smc_alloc(m, (size_t)a, sizeof(void *));
    m->res = (casadi_real **)smc_alloc(m, (size_t)r, sizeof(void *));
    m->iw = (casadi_int *)smc_alloc(m, (size_t)iw, sizeof(casadi_int));
    m->w = (casadi_real *)smc_alloc(m, (size_t)w, sizeof(casadi_real));
    return m->arg != NULL && m->res != NULL && m->iw != NULL && m->w != NULL;
}

/* ---------------------------------------------------------------------------------------- */
/* Life cycle (fmi2Instantiate, fmi2FreeInstance, fmi2Terminate, fmi2Reset: shared)          */

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Model *m = (Model *)c;
    SMC_CHECK(c, "fmi2ExitInitializationMode");
    if (m->s.mode != MODE_INIT)
        return smc_error(m, "fmi2ExitInitializationMode: not in initialization mode");
    smc_write_inputs(m);
    if (smc_outputs(m, "fmi2ExitInitializationMode", 1) != fmi2OK) return fmi2Error;
    m->s.stale = 0;
    m->s.mode = MODE_STEP;
    return fmi2OK;
}

/* ---------------------------------------------------------------------------------------- */
/* Getting and setting variables                                                             */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    Model *m = (Model *)c;
    size_t j;
    SMC_CHECK(c, "fmi2GetReal");
    /* initialization mode: the outputs at the start time, from the inputs set so far (their
       start values otherwise), as fmi2ExitInitializationMode computes them */
    if (m->s.mode == MODE_INIT || (SMC_FEEDTHROUGH && m->s.stale && m->s.mode == MODE_STEP)) {
        smc_write_inputs(m);
        /* the status is reported from the outputs of a communication point: in step mode
           (feedthrough) those computed from the inputs set there */
        if (smc_outputs(m, "fmi2GetReal", m->s.mode == MODE_STEP) != fmi2OK) return fmi2Error;
        if (m->s.mode == MODE_STEP) m->s.stale = 0;
    }
    for (j = 0; j < nvr; j++) {
        fmi2ValueReference r = vr[j];
        if (r < VR_U) value[j] = m->s.y[r];
        else if (r < VR_P) value[j] = m->s.u[r - VR_U];
        else if (r < VR_END) value[j] = m->s.p[r - VR_P];
        else return smc_error(m, "fmi2GetReal: no variable has value reference %u", (unsigned)r);
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    Model *m = (Model *)c;
    size_t j;
    SMC_CHECK(c, "fmi2SetReal");
    for (j = 0; j < nvr; j++) {
        fmi2ValueReference r = vr[j];
        if (r >= VR_U && r < VR_P) m->s.u[r - VR_U] = value[j];
        else if (r >= VR_P && r < VR_END) m->s.p[r - VR_P] = value[j];
        else if (r < VR_U)
            return smc_error(m, "fmi2SetReal: %s is an output; it cannot be set",
                             smc_var_name(r));
        else return smc_error(m, "fmi2SetReal: no variable has value reference %u", (unsigned)r);
    }
    if (nvr > 0) m->s.stale = 1;
    return fmi2OK;
}

SMC_NO_VARIABLES(fmi2GetInteger, fmi2Integer, "Integer")
SMC_NO_VARIABLES(fmi2SetInteger, const fmi2Integer, "Integer")

/* ---------------------------------------------------------------------------------------- */
/* Co-simulation                                                                             */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Model *m = (Model *)c;
    double t = currentCommunicationPoint, h = communicationStepSize, ticks, tk;
    long n, j;
    int i;
    (void)noSetFMUStatePriorToCurrentPoint;
    SMC_CHECK(c, "fmi2DoStep");
    if (m->s.mode != MODE_STEP)
        return smc_error(m, "fmi2DoStep: not in step mode (initialise the FMU first)");
    ticks = h / SMC_BASE;
    n = (long)floor(ticks + 0.5);
    if (n < 1 || fabs(ticks - (double)n) > 1e-9 * (double)n)
        return smc_error(m, "fmi2DoStep: the communication step %.17g s is not a whole multiple "
                            "of the base tick %.17g s", h, SMC_BASE);
    tk = m->s.S[0] * SMC_BASE;
    if (fabs(t - tk) > 1e-9 * (fabs(t) > 1.0 ? fabs(t) : 1.0) + 1e-12)
        return smc_error(m, "fmi2DoStep: currentCommunicationPoint %.17g s, but the FMU is at "
                            "t = %.17g s", t, tk);
    for (i = 0; i < SMC_NU; i++)
        if (!isfinite(m->s.u[i]))
            return smc_error(m, "fmi2DoStep: input %s is not finite (%g) at t=%g",
                             smc_u_names[i], m->s.u[i], t);
    if (SMC_FEEDTHROUGH) smc_write_inputs(m); /* every tick of the step sees these inputs */
    for (j = 0; j < n; j++) {
        if (smc_tick(m) != 0) {
            m->s.mode = MODE_ERROR;
            return smc_error(m, "fmi2DoStep: the diagram's tick function failed at t=%g",
                             (m->s.S[0]) * SMC_BASE);
        }
        memcpy(m->s.S, m->S_next, sizeof m->s.S);
        if (j == 0 && !SMC_FEEDTHROUGH) smc_write_inputs(m); /* tick 0 saw the previous inputs */
        /* feedthrough: tick 0's outputs are the final outputs of the point t */
        if (j == 0 && SMC_FEEDTHROUGH) smc_report_status(m, m->y_tick, t);
    }
    m->s.time = t + h;
    m->s.stale = 0;
    /* feedthrough: these outputs are provisional until the inputs of t + h are set: their
       status is reported from fmi2GetReal or the next step's first tick */
    return smc_outputs(m, "fmi2DoStep", !SMC_FEEDTHROUGH);
}
