"""The QP alternative to the PCA and the RRS (`blocks.scheme.qp`), against an independent
solution of the same QP, and eq (5) when no constraint is active."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.optimize

from blocks import ParameterError
from blocks.scheme.qp import QPConditioning, QPResolution
from diagrams.cases.section7 import build_section7
from diagrams.fig1.variants import qp_conditioning, qp_supervisor

T = 0.0005
EPS = 1e-6


@pytest.fixture(scope="module")
def model():
    return build_section7()


@pytest.fixture(scope="module")
def kin(model):
    return model.task.compile().kinematics


def make_qp(model, qdot_limit=1.0, **kw) -> QPResolution:
    return QPResolution(model.task.q, model.task.p, model.rrs_constraints,
                        model.pca_constraints, qdot_limit, period=T, **kw)


def independent_qp(model, kin, q, pd, qdot_limit, eps=EPS):
    """The same QP assembled from the sets' own evaluate() and solved by SLSQP."""
    p, J = (np.array(a, dtype=float) for a in kin(q))
    rr = model.rrs_constraints.evaluate(q, np.zeros(5))
    s_rr, g_rr = rr[0].copy(), rr[1].copy()
    pc = model.pca_constraints.evaluate(p, np.zeros(3))
    s_pc, g_pc = pc[0].copy(), pc[1].copy()
    G = np.vstack([g_rr.T, g_pc.T @ J])
    h = -np.concatenate([s_rr / model.rrs_constraints.K, s_pc / model.pca_constraints.K])
    keep = np.abs(G).sum(axis=1) > 0  # p1e, p1f do not depend on q
    G, h = G[keep], h[keep]
    PN = np.eye(5) - np.linalg.pinv(J) @ J

    def cost(v):
        r = J @ v - pd
        return r @ r + eps * v @ PN @ v

    def grad(v):
        return 2 * J.T @ (J @ v - pd) + 2 * eps * PN @ v

    res = scipy.optimize.minimize(
        cost, np.zeros(5), jac=grad, method="SLSQP",
        bounds=[(-qdot_limit, qdot_limit)] * 5,
        constraints=[{"type": "ineq", "fun": lambda v: h - G @ v, "jac": lambda v: -G}],
        options={"ftol": 1e-15, "maxiter": 500})
    assert res.success, res.message
    return res.x, G, h


def test_qp_matches_slsqp_at_25_random_states(model, kin):
    rng = np.random.default_rng(14)
    qp = make_qp(model)
    q0 = np.asarray(model.params.q0)
    n_active, states = 0, []
    while len(states) < 25:  # states that violate nothing (else the QP may be infeasible)
        q = q0 + rng.uniform(-0.25, 0.25, 5)
        p = np.array(kin(q)[0], dtype=float)
        if (model.rrs_constraints.sigma(q) < 0).all() and (
                model.pca_constraints.sigma(p) < 0).all():
            states.append(q)
    for q in states:
        pd = rng.normal(size=3) * rng.choice([0.05, 0.5, 2.0])
        x = qp.initial_state()
        v, phi, phi_pc, active, resid, f_rr = qp.output(0.0, x, qp.input_tuple(q, np.zeros(5), pd))
        want, G, h = independent_qp(model, kin, q, pd, 1.0)
        np.testing.assert_allclose(v, want, atol=1e-6)
        assert (G @ v <= h + 1e-9).all() and (np.abs(v) <= 1.0 + 1e-9).all()
        np.testing.assert_allclose(resid, np.array(kin(q)[1]) @ v - pd, atol=1e-12)
        n_active += int(active.sum())
    assert n_active >= 10  # the random states do exercise active rows (count, not a constant)


def test_unconstrained_optimum_is_eq5_pseudo_inverse(model, kin):
    qp = make_qp(model, qdot_limit=10.0)
    q = np.asarray(model.params.q0) + np.array([0.05, -0.02, 0.1, 0.0, 0.03])
    pd = np.array([0.01, -0.02, 0.015])
    v, phi, phi_pc, active, resid, f_rr = qp.output(0.0, qp.initial_state(),
                                                    qp.input_tuple(q, np.zeros(5), pd))
    assert not active.any()
    J = np.array(kin(q)[1])
    np.testing.assert_allclose(v, np.linalg.pinv(J) @ pd, atol=1e-10, rtol=0)
    np.testing.assert_allclose(f_rr, 0.0, atol=1e-10)  # no null-space motion: b = 0 in eq (5)


def test_state_is_the_warm_start_and_output_is_pure(model):
    qp = make_qp(model)
    q = np.asarray(model.params.q0, float)
    u = qp.input_tuple(q, np.zeros(5), np.array([0.3, -0.2, 0.4]))
    x0 = qp.initial_state()
    a = qp.output(0.0, x0, u)
    b = qp.output(0.0, x0, qp.input_tuple(*(w.copy() for w in u)))  # new arrays: solved again
    np.testing.assert_allclose(a[0], b[0], atol=1e-12)
    x1 = qp.update(0.0, x0, u)
    np.testing.assert_array_equal(x1, a[0])  # the next tick starts from this solution


def test_default_rates_make_each_row_the_papers_phi(model):
    """γ_i = 1/K_i: the RRS output phi is σ + K ∇σᵀ q̇_d, the paper's φ at (q, q̇_d)."""
    qp = make_qp(model)
    q = np.asarray(model.params.q0, float)
    u = qp.input_tuple(q, np.zeros(5), np.array([0.2, 0.1, 0]))
    v, phi, *_ = qp.output(0.0, qp.initial_state(), u)
    want = model.rrs_constraints.evaluate(q, v)[2]
    np.testing.assert_allclose(phi, want, atol=1e-12)
    assert (phi <= 1e-9).all()


def test_phi_is_zero_exactly_on_the_active_rows(model, kin):
    qp = make_qp(model)
    q = np.asarray(model.params.q0, float)  # q3 is 0.5% from its range: active when pushed
    u = qp.input_tuple(q, np.zeros(5), np.array([0.0, 0.0, -0.5]))
    v, phi, phi_pc, active, *_ = qp.output(0.0, qp.initial_state(), u)
    on = active[: model.rrs_constraints.N] > 0
    assert on.any() and (phi[on] == 0).all() and (phi[~on] < 0).all()


def test_conditioning_projects_on_the_canvas(model):
    pc = QPConditioning(model.pca_constraints, period=T)
    inside = np.array([0.78, -0.15, 0.0])
    p, d, lin, act = pc.output(0.0, None, pc.input_tuple(inside))
    np.testing.assert_array_equal(p, inside) and not act.any()
    out = np.array([0.78, 0.12, 0.25])  # beyond y_a = 0.07 and z_c = 0.177
    p, d, lin, act = pc.output(0.0, None, pc.input_tuple(out))
    np.testing.assert_allclose(p, [0.78, 0.07, 0.177], atol=1e-9)
    assert act.tolist() == [1.0, 0.0, 1.0, 0.0]


def test_the_qp_replaces_the_pca_and_rrs_with_their_ports(model):
    fresh = build_section7()
    old_pca = fresh.diagram.replace("pca", qp_conditioning(fresh))
    old_rrs = fresh.diagram.replace("rrs", qp_supervisor(fresh))
    assert {p.name for p in old_pca.outputs} == {"p_star", "f_pc", "u", "phi", "bound",
                                                 "transversal"}
    assert {p.name for p in old_rrs.inputs} == {"q", "qd", "pd_dot"}


@pytest.mark.parametrize("kw, match", [
    ({"solver": "osqp"}, "'solver' must be one of"),
    ({"gamma_rrs": 5000.0}, "'gamma' = 5000 1/s is too fast for the period"),
    ({"gamma_pca": -1.0}, "'gamma' must be finite and > 0"),
    ({"qdot_limit": [1.0, 1.0]}, "'qdot_limit' must be > 0, a scalar or 5 values"),
    ({"regularisation": 0.0}, "'regularisation'"),
])
def test_bad_parameters_are_refused_by_name(model, kw, match):
    kw = {"qdot_limit": 1.0, **kw}
    with pytest.raises(ParameterError, match=match):
        make_qp(model, **kw)
