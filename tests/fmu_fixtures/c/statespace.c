/*
 * Test FMU (FMI 2.0) with the interface of the Modelica Reference-FMUs "StateSpace" model
 * (scalarised, fixed sizes m = n = r = 3; written for these tests):
 *   der(x) = A x + B u, y = C x + D u with A = diag(-1, -2, -3), B = C = I, D = 0,
 *   inputs u[1..3] (start 1, 2, 3), outputs y[1..3], states x[1..3] (start 0).
 * Value references: 0-2 u, 3-5 y, 6-8 x, 9-11 der(x).
 */
#define NV 12
#define VR_COUNT 12
#define MODEL_TOKEN "{statespace-0000-smcosim-test}"
#include "fixture_model.h"

static const VarInfo VARS[VR_COUNT] = {
    {0, T_REAL, S_CONT, -1}, {1, T_REAL, S_CONT, -1}, {2, T_REAL, S_CONT, -1},
    {3, T_REAL, S_NO, -1}, {4, T_REAL, S_NO, -1}, {5, T_REAL, S_NO, -1},
    {6, T_REAL, S_NO, -1}, {7, T_REAL, S_NO, -1}, {8, T_REAL, S_NO, -1},
    {9, T_REAL, S_NO, -1}, {10, T_REAL, S_NO, -1}, {11, T_REAL, S_NO, -1}};

static void outs(Inst *m) {
    int i;
    for (i = 0; i < 3; i++) {
        m->v[3 + i] = m->v[6 + i];
        m->v[9 + i] = -(i + 1.0) * m->v[6 + i] + m->v[i];
    }
}
static int m_nx(const Inst *m) { (void)m; return 3; }
static int m_nz(const Inst *m) { (void)m; return 0; }
static void m_defaults(Inst *m) {
    memset(m->v, 0, sizeof m->v);
    m->v[0] = 1.0; m->v[1] = 2.0; m->v[2] = 3.0;
}
static void m_init(Inst *m) { outs(m); }
static void m_get_x(const Inst *m, double *x) { x[0] = m->v[6]; x[1] = m->v[7]; x[2] = m->v[8]; }
static void m_set_x(Inst *m, const double *x) {
    m->v[6] = x[0]; m->v[7] = x[1]; m->v[8] = x[2];
    outs(m);
}
static void m_der(const Inst *m, double *dx) {
    int i;
    for (i = 0; i < 3; i++) dx[i] = -(i + 1.0) * m->v[6 + i] + m->v[i];
}
static void m_z(const Inst *m, double *z) { (void)m; (void)z; }
static void m_event(Inst *m) { outs(m); }

#ifdef FMI3
#include "fixture_fmi3.c"
#else
#include "fixture_fmi2.c"
#endif
