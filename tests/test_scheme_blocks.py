"""The blocks of Figs 1-4, each against the paper's equations and pseudo-code."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from blocks import ParameterError
from blocks.scheme import (
    JointSpeedLaw,
    KinematicController,
    MotionParameter,
    NullSpace,
    PathGenerator,
    PCASwitchingLaw,
    RedundancyResolution,
    WorkspaceSpeedLaw,
)
from diagrams.cases.section7.constraints import pca_canvas
from diagrams.cases.section7.path import flower_path

T = 0.0005


def test_flower_path_is_eq40():
    path = PathGenerator(flower_path, period=T)
    for lam in (0.0, 0.3, 2.0, 5.9):
        r = 0.255 * np.sin(4 * lam)
        want = [0.7818, -0.1501 + r * np.cos(lam - np.pi / 8), 0.0266 + r * np.sin(lam - np.pi / 8)]
        np.testing.assert_allclose(path.v(lam), want, atol=1e-15)


def test_path_derivatives_chain_rule():
    path = PathGenerator(flower_path, period=T)
    lam, ld, ldd = 1.1, 0.7, -3.0
    u = path.input_tuple(np.array([lam]), np.array([ld]), np.array([ldd]))
    p, pd, pdd = path.output(0.0, None, u)
    h = 1e-5
    dv = (path.v(lam + h) - path.v(lam - h)) / (2 * h)
    ddv = (path.v(lam + h) - 2 * path.v(lam) + path.v(lam - h)) / h**2
    np.testing.assert_allclose(p, path.v(lam), atol=1e-15)
    np.testing.assert_allclose(pd, dv * ld, atol=1e-8)
    np.testing.assert_allclose(pdd, ddv * ld**2 + dv * ldd, atol=1e-4)


def test_non_differentiable_path_is_refused_with_the_parameter_named():
    with pytest.raises(ParameterError, match="'path' is not differentiable near lambda"):
        PathGenerator(lambda lam: ca.vertcat(ca.fabs(lam - 1.0), 0, 0), period=T)
    with pytest.raises(ParameterError, match="non-finite"):
        PathGenerator(lambda lam: ca.vertcat(1 / (lam - 1.0), 0, 0), lam_range=(0.0, 1.0), period=T)


def test_motion_parameter_is_forward_euler_with_rate_and_accel():
    lam = MotionParameter(period=T)
    x = lam.initial_state()
    rates = [0.0, 1.0, 1.0, 0.5]
    seen = []
    for r in rates:
        seen.append([float(v[0]) for v in lam.output(0.0, x, ())])
        x = lam.update(0.0, x, lam.input_tuple(np.array([r])))
    # lambda_{k+1} = lambda_k + T * rate_k (main loop line 3); outputs lag by one tick
    assert seen[1] == [0.0, 0.0, 0.0]
    assert seen[2] == pytest.approx([T * 1.0, 1.0, 1.0 / T])
    assert seen[3] == pytest.approx([2 * T, 1.0, 0.0])
    out = lam.output(0.0, x, ())
    assert out[0][0] == pytest.approx(2.5 * T) and out[2][0] == pytest.approx(-0.5 / T)


def test_saa_switching_laws_eq13():
    w = WorkspaceSpeedLaw(0.6, period=T)
    assert w.output(0, None, w.input_tuple(np.array([0.3, 0.4, 0.0])))[0][0] == 1.0  # 0.5 < 0.6
    u, s = w.output(0, None, w.input_tuple(np.array([0.6, 0.0, 0.0])))
    assert u[0] == 0.0 and s[0] == pytest.approx(0.0)  # sigma >= 0 -> 0 (boundary included)
    j = JointSpeedLaw([1.0, 1.0, 2.0, 1.0, 1.0], period=T)
    assert j.output(0, None, j.input_tuple(np.array([0.9, -0.9, 1.9, 0, 0])))[0][0] == 1.0
    u, s = j.output(0, None, j.input_tuple(np.array([0.0, -1.2, 0.0, 0, 0])))
    assert u[0] == 0.0 and s[0] == pytest.approx(0.2)
    with pytest.raises(ParameterError, match="qdot_max"):
        JointSpeedLaw([1.0, -1.0, 1, 1, 1], period=T)


def test_pca_law_is_the_pseudocode():
    cs = pca_canvas()
    law = PCASwitchingLaw(cs, amplitude=0.15, alpha=20.0, period=T)
    z = np.zeros(3)
    # inside, at rest: no action
    at_rest = law.input_tuple(np.array([0.78, -0.15, 0.0]), z, z, z, z)
    u, phi, bound, trans, gain, *_ = law.output(0, None, at_rest)
    assert not u.any() and (phi < 0).all() and bound[0] == 0 and trans[0] == 1
    assert gain[0] == 0.15  # the fixed amplitude is the gain applied
    # approaching plane a (y = 0.07) at 1 m/s from 1 cm: phi_a = -0.01 + 0.03*1 > 0
    p, pd = np.array([0.78, 0.06, 0.0]), np.array([0.0, 1.0, 0.0])
    u, phi, bound, trans, gain, *_ = law.output(0, None, law.input_tuple(p, pd, p, pd, z))
    assert phi[0] == pytest.approx(-0.01 + 0.03)
    np.testing.assert_allclose(u, [0.0, -0.15, 0.0])  # -k A/||k||, k = grad sigma_a = e_y
    assert trans[0] == 1 and bound[0] > 0
    # two active planes a and c: k = e_y + e_z, u = -k 0.15/sqrt(2)
    p, pd = np.array([0.78, 0.06, 0.17]), np.array([0.0, 1.0, 1.0])
    u, *_ = law.output(0, None, law.input_tuple(p, pd, p, pd, z))
    np.testing.assert_allclose(u, [0.0, -0.15 / np.sqrt(2), -0.15 / np.sqrt(2)])


def test_kinematic_controller_line8():
    kin = KinematicController(lambda q: np.array([q[0], q[1], 0.0]), 20.0, 2, 3, period=T)
    pd, e, p = kin.output(0, None, kin.input_tuple(np.array([1.0, 2.0, 3.0]),
                                                   np.array([0.1, 0.0, 0.0]),
                                                   np.array([0.5, 1.0])))
    np.testing.assert_allclose(e, [0.5, 1.0, 3.0])
    np.testing.assert_allclose(pd, [0.1 + 10.0, 20.0, 60.0])
    with pytest.raises(ParameterError, match="kp"):
        KinematicController(lambda q: q, -1.0, 2, 3, period=T)


def test_nullspace_block_and_eq5():
    rng = np.random.default_rng(1)
    J0 = rng.normal(size=(3, 5))
    Jdot = rng.normal(size=(3, 5)) * 0.01
    ns = NullSpace(lambda q: J0 + q[0] * Jdot, 5, 3, period=T)
    x = ns.initial_state()
    prev = None
    for k in range(20):
        q = np.array([float(k), 0, 0, 0, 0])
        jp, B = ns.output(0, x, ns.input_tuple(q))
        J = J0 + q[0] * Jdot
        np.testing.assert_allclose(J @ B, 0, atol=1e-12)
        np.testing.assert_allclose(B[:, :2].T @ B[:, :2], np.eye(2), atol=1e-12)
        assert not B[:, 2:].any()
        np.testing.assert_allclose(J @ jp, np.eye(3), atol=1e-12)
        if prev is not None:  # continuous: no sign flips between ticks
            assert np.abs(B - prev).max() < 0.05
        prev = B.copy()
        x = ns.update(0, x, ns.input_tuple(q))
    rr = RedundancyResolution(5, 3, period=T)
    pd, b = np.array([0.1, -0.2, 0.3]), rng.normal(size=5)
    qd = rr.output(0, None, rr.input_tuple(pd, b, jp, B))
    np.testing.assert_allclose(J @ qd, pd, atol=1e-12)  # eq (4): the main task is exact
    np.testing.assert_allclose(qd, jp @ pd + B @ b, atol=1e-15)
