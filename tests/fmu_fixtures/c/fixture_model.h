/*
 * The interface between a test model (ball.c, stair.c, ...) and the generic FMI 2.0 / 3.0
 * code (fixture_fmi2.c, fixture_fmi3.c) that each model includes at its end. A model keeps
 * every variable in one array of doubles (Integer and Boolean values are exact in a double)
 * and defines, before including this header:
 *
 *   NV           number of value slots;  VR_COUNT  number of value references
 *   MODEL_TOKEN  GUID / instantiation token
 * and after it the tables and functions declared below.
 */
#ifndef FIXTURE_MODEL_H
#define FIXTURE_MODEL_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { T_REAL, T_INT, T_BOOL, T_F32, T_I64, T_U8, T_U64 };
/* how a variable may be set: never, continuous input, discrete input, parameter, structural */
enum { S_NO, S_CONT, S_DISC, S_PARAM, S_STRUCT };
enum { M_INST, M_INIT, M_EVENT, M_CT, M_STEP, M_TERM, M_CONFIG };

/* a model whose outputs follow its inputs at once defines M_OUTPUTS(m) (called before every
   get) before including this header */
#ifndef M_OUTPUTS
#define M_OUTPUTS(m) ((void)(m))
#endif

#define MAXX 16
#define MAXZ 4

typedef struct {
    double v[NV];
    double time, next_time, last_ok;
    int mode, cs, terminate, next_defined;
    void *cb; /* the logger (version-specific type) */
    void *env;
    char name[64];
} Inst;

typedef struct { int slot, type, set, dim_vr; } VarInfo; /* dim_vr >= 0: array sized by it */

static const VarInfo VARS[VR_COUNT];
static int m_nx(const Inst *m);
static int m_nz(const Inst *m);
static void m_defaults(Inst *m);            /* start values */
static void m_init(Inst *m);                /* at the end of initialisation */
static void m_get_x(const Inst *m, double *x);
static void m_set_x(Inst *m, const double *x);
static void m_der(const Inst *m, double *dx);
static void m_z(const Inst *m, double *z);
static void m_event(Inst *m);               /* one event at m->time: may set terminate, next_* */

static int var_size(const Inst *m, unsigned vr) {
    int d = VARS[vr].dim_vr;
    return d >= 0 ? (int)m->v[VARS[d].slot] : 1;
}

/* a fixed internal RK4 step with zero-crossing location: the co-simulation solver */
static void rk4(Inst *m, double h) {
    double x0[MAXX], k[4][MAXX], xs[MAXX];
    int n = m_nx(m), i, s;
    double t0 = m->time;
    static const double c[4] = {0.0, 0.5, 0.5, 1.0};
    m_get_x(m, x0);
    for (s = 0; s < 4; s++) {
        for (i = 0; i < n; i++) xs[i] = x0[i] + (s ? c[s] * h * k[s - 1][i] : 0.0);
        m_set_x(m, xs);
        m->time = t0 + c[s] * h;
        m_der(m, k[s]);
    }
    for (i = 0; i < n; i++) xs[i] = x0[i] + h / 6 * (k[0][i] + 2 * k[1][i] + 2 * k[2][i] + k[3][i]);
    m_set_x(m, xs);
    m->time = t0 + h;
}

static int crossed(const double *a, const double *b, int nz) {
    int i;
    for (i = 0; i < nz; i++) if ((a[i] > 0) != (b[i] > 0)) return 1;
    return 0;
}

/* integrate to t_end, handling state and time events; returns 1 when the model terminated */
static int cs_advance(Inst *m, double t_end) {
    double z0[MAXZ], z1[MAXZ], x0[MAXX];
    int nz = m_nz(m);
    while (m->time < t_end - 1e-13 && !m->terminate) {
        double t0 = m->time, h = t_end - t0, a, b;
        int timed = 0;
        if (h > 1e-3) h = 1e-3;
        if (m->next_defined && m->next_time <= t0 + h + 1e-13) { h = m->next_time - t0; timed = 1; }
        m_z(m, z0);
        m_get_x(m, x0);
        if (h > 0) rk4(m, h);
        m_z(m, z1);
        if (nz && crossed(z0, z1, nz)) {
            a = t0; b = t0 + h;
            while (b - a > 1e-13) {
                double mid = 0.5 * (a + b);
                m_set_x(m, x0); m->time = t0; rk4(m, mid - t0); m_z(m, z1);
                if (crossed(z0, z1, nz)) b = mid; else a = mid;
            }
            m_set_x(m, x0); m->time = t0; rk4(m, b - t0);
            m_event(m);
        } else if (timed) {
            m->time = m->next_time;
            m_event(m);
        }
        m->last_ok = m->time;
    }
    if (!m->terminate) { m->time = t_end; m->last_ok = t_end; }
    return m->terminate;
}

static int can_set(const Inst *m, unsigned vr) {
    int s = VARS[vr].set;
    switch (s) {
    case S_CONT: return m->mode != M_TERM;
    case S_DISC: return m->mode == M_INST || m->mode == M_INIT || m->mode == M_EVENT ||
                        m->mode == M_STEP;
    case S_PARAM: return m->mode == M_INST || m->mode == M_INIT;
    case S_STRUCT: return m->mode == M_INST || m->mode == M_CONFIG;
    default: return 0;
    }
}
#endif
