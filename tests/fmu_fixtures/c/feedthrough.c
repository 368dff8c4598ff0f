/*
 * Test FMU (FMI 2.0 / 3.0) with the variables of the Modelica Reference-FMUs "Feedthrough"
 * model (its numeric ones; written for these tests): every output is its input, at once.
 *   parameters Float64_fixed_parameter, Float64_tunable_parameter (start 0)
 *   inputs     Float64_continuous_input, Float64_discrete_input (discrete), Int32_input,
 *              Boolean_input (discrete), all starting at 0 / false
 *   outputs    Float64_continuous_output, Float64_discrete_output, Int32_output,
 *              Boolean_output: the inputs
 * Value references: 0, 1 parameters; 2/3 continuous in/out, 4/5 discrete, 6/7 Int32,
 * 8/9 Boolean.
 */
#define NV 10
#define VR_COUNT 10
#define MODEL_TOKEN "{feedthrough-0000-smcosim-test}"
#define M_OUTPUTS(m) m_outputs(m)
#include "fixture_model.h"

static const VarInfo VARS[VR_COUNT] = {
    {0, T_REAL, S_PARAM, -1}, {1, T_REAL, S_PARAM, -1}, {2, T_REAL, S_CONT, -1},
    {3, T_REAL, S_NO, -1}, {4, T_REAL, S_DISC, -1}, {5, T_REAL, S_NO, -1},
    {6, T_INT, S_DISC, -1}, {7, T_INT, S_NO, -1}, {8, T_BOOL, S_DISC, -1},
    {9, T_BOOL, S_NO, -1}};

static void m_outputs(Inst *m) {
    m->v[3] = m->v[2];
    m->v[5] = m->v[4];
    m->v[7] = m->v[6];
    m->v[9] = m->v[8];
}
static int m_nx(const Inst *m) { (void)m; return 0; }
static int m_nz(const Inst *m) { (void)m; return 0; }
static void m_defaults(Inst *m) { memset(m->v, 0, sizeof m->v); }
static void m_init(Inst *m) { m_outputs(m); }
static void m_get_x(const Inst *m, double *x) { (void)m; (void)x; }
static void m_set_x(Inst *m, const double *x) { (void)m; (void)x; }
static void m_der(const Inst *m, double *dx) { (void)m; (void)dx; }
static void m_z(const Inst *m, double *z) { (void)m; (void)z; }
static void m_event(Inst *m) { m_outputs(m); }

#ifdef FMI3
#include "fixture_fmi3.c"
#else
#include "fixture_fmi2.c"
#endif
