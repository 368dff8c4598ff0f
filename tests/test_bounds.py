"""u+ lower bounds (eqs 22-23, 30-31), their amplitude form, and BoundMonitor."""

from __future__ import annotations

import doctest
import json
import math
import warnings

import casadi as ca
import numpy as np
import pytest

import blocks.constraints.checks as bounds_mod
import blocks.constraints.monitor as monitor_mod
from blocks.constraints import (
    BoundMonitor,
    BoundWarning,
    Constraint,
    ConstraintSet,
    PCBoundCheck,
    RRBoundCheck,
    pc_bound,
    rr_bound,
)
from blocks.core import ParameterError
from diagrams.cases.section7.constraints import pca_canvas

ALPHA = 20.0
S2A = math.sqrt(2) / ALPHA  # 0.0707107
A2 = 1 / ALPHA**2  # 0.0025

# The PCA point used below (m = 3):
P_REF = np.array([0.78, 0.10, 0.0])
P_REF_DOT = np.array([0.0, 0.5, 0.0])
P_REF_DDOT = np.zeros(3)
P_STAR = np.array([0.78, 0.06, 0.0])
P_STAR_DOT = np.array([0.0, 0.2, 0.0])


def test_docstring_examples():
    for mod in (monitor_mod, bounds_mod):
        res = doctest.testmod(mod)
        assert res.attempted >= 3 and res.failed == 0


# --------------------------------------------------------------------------------- PCA
def test_pca_one_plane_by_hand():
    # sigma_a = y - 0.07: grad = e_y, H = 0, K = 0.03, alpha = 20.
    # eq (23): D = e_y.(p_ref + sqrt2/a p_ref_dot + p_ref_ddot/a^2)
    #            + p*_dot^T H p*_dot / a^2 - e_y.(p* + (sqrt2/a - 1/(a^2 K)) p*_dot)
    #          = (0.10 + 0.0707107*0.5) + 0 - (0.06 + (0.0707107 - 0.0833333)*0.2)
    #          = 0.1353553 - 0.0574755 = 0.0778798
    # eq (22): u+ > D / eig_min(G^T G) = D / 1;  k = e_y, ||k|| = 1 -> amplitude bound = D
    D = (0.10 + S2A * 0.5) - (0.06 + (S2A - A2 / 0.03) * 0.2)
    assert D == pytest.approx(0.0778798, abs=1e-7)
    r = pc_bound(np.array([[0.0], [1.0], [0.0]]), np.zeros((1, 3, 3)), 0.03, ALPHA, P_REF,
                 P_REF_DOT, P_REF_DDOT, P_STAR, P_STAR_DOT, names=["a"])
    assert r.transversal and r.names == ("a",) and r.reason == ""
    assert r.terms[0] == pytest.approx(D, rel=1e-12)
    assert r.bound == pytest.approx(D, rel=1e-12)
    assert r.amplitude_bound == pytest.approx(D, rel=1e-12)
    assert r.eig_min == 1.0 and r.k_norm == 1.0
    # the paper's amplitude 0.15 holds here, 0.05 does not
    assert r.holds(amplitude=0.15) and not r.holds(amplitude=0.05)
    assert r.holds(u_plus=0.08) and not r.holds(u_plus=0.0778)


def test_pca_amplitude_form_scaled_plane():
    # sigma = 2 (y - 0.07): grad = 2 e_y, so D doubles (0.1557596), eig_min = 4:
    # u+ > 0.1557596 / 4 = 0.0389399, but k = 2 e_y, u+ = A/||k|| = A/2, so
    # A > 0.0389399 * 2 = 0.0778798 — the amplitude bound does not depend on the scaling.
    D1 = (0.10 + S2A * 0.5) - (0.06 + (S2A - A2 / 0.03) * 0.2)
    r = pc_bound(np.array([0.0, 2.0, 0.0]), np.zeros((1, 3, 3)), 0.03, ALPHA, P_REF,
                 P_REF_DOT, P_REF_DDOT, P_STAR, P_STAR_DOT)
    assert r.terms[0] == pytest.approx(2 * D1, rel=1e-12)
    assert r.eig_min == 4.0 and r.k_norm == 2.0
    assert r.bound == pytest.approx(2 * D1 / 4, rel=1e-12)
    assert r.amplitude_bound == pytest.approx(D1, rel=1e-12)


def test_pca_sphere_with_hessian_by_hand():
    # sigma = |p|^2 - 0.25 at p* = [0.5, 0, 0] (on the boundary): grad = [1, 0, 0], H = 2 I.
    # p*_dot = [0.1, 0.2, 0]: p*_dot^T H p*_dot / a^2 = 2*0.05*0.0025 = 0.00025
    # p_ref = [0.6, 0, 0], p_ref_dot = [0.1, 0, 0], p_ref_ddot = [0.4, 0, 0], K = 0.03:
    # D = (0.6 + 0.0707107*0.1 + 0.0025*0.4) + 0.00025 - (0.5 + (0.0707107 - 0.0833333)*0.1)
    #   = 0.6080711 + 0.00025 - 0.4987377 = 0.1095834
    D = (0.6 + S2A * 0.1 + A2 * 0.4) + 2 * 0.05 * A2 - (0.5 + (S2A - A2 / 0.03) * 0.1)
    assert D == pytest.approx(0.1095834, abs=1e-7)
    args = (0.03, ALPHA, [0.6, 0, 0], [0.1, 0, 0], [0.4, 0, 0], [0.5, 0, 0], [0.1, 0.2, 0])
    r = pc_bound(np.array([1.0, 0, 0]), 2 * np.eye(3), *args)
    assert r.bound == pytest.approx(D, rel=1e-12)
    # same via precomputed curvature, and via a ConstraintSet
    r2 = pc_bound(np.array([1.0, 0, 0]), None, *args, curvature=[0.1])
    assert r2.bound == pytest.approx(D, rel=1e-12)
    p = ca.SX.sym("p", 3)
    cs = ConstraintSet([Constraint("ball", ca.sumsqr(p) - 0.25, p, K=0.03)], p)
    r3 = PCBoundCheck(cs, ALPHA)(*args[2:])
    assert r3.names == ("ball",) and r3.bound == pytest.approx(D, rel=1e-12)


def test_pca_negative_terms_give_zero_bound_and_two_planes():
    # a and c active with p*_dot moving away fast: both D_i < 0 -> bound 0 (max(D_i, 0))
    G = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    r = pc_bound(G, np.zeros((2, 3, 3)), [0.03, 0.03], ALPHA, [0.78, 0.07, 0.177],
                 np.zeros(3), np.zeros(3), [0.78, 0.07, 0.177], [0.0, -1.0, -1.0])
    # D_i = 0 + 0 - (sqrt2/a - 1/(a^2 K)) * (-1) = 0.0707107 - 0.0833333 = -0.0126227
    np.testing.assert_allclose(r.terms, [S2A - A2 / 0.03] * 2)
    assert r.terms[0] == pytest.approx(-0.0126227, abs=1e-7)
    assert r.terms[0] < 0 and r.bound == 0.0 and r.amplitude_bound == 0.0
    # orthogonal unit gradients: eig_min = 1, ||k|| = sqrt 2; positive D's add up
    r = pc_bound(G, np.zeros((2, 3, 3)), 0.03, ALPHA, [0.78, 0.17, 0.277], np.zeros(3),
                 np.zeros(3), [0.78, 0.07, 0.177], np.zeros(3))
    np.testing.assert_allclose(r.terms, [0.1, 0.1])
    assert r.bound == pytest.approx(0.2) and r.k_norm == pytest.approx(math.sqrt(2))
    assert r.amplitude_bound == pytest.approx(0.2 * math.sqrt(2))


def test_pca_dependent_pair_is_a_transversality_failure():
    # two planes with parallel normals (y <= 0.07 and 2y <= 0.2): G^T G singular
    G = np.array([[0.0, 0.0], [1.0, 2.0], [0.0, 0.0]])
    r = pc_bound(G, np.zeros((2, 3, 3)), 0.03, ALPHA, P_REF, P_REF_DOT, P_REF_DDOT, P_STAR,
                 P_STAR_DOT, names=["a", "a2"])
    assert not r.transversal and math.isnan(r.bound) and math.isnan(r.amplitude_bound)
    assert r.dependent == ("a", "a2") and "dependent" in r.reason
    assert not r.holds(amplitude=1e9)
    # nearly parallel (angle 1e-6 rad) also fails; at 1e-2 rad the bound is finite
    for ang, ok in ((1e-6, False), (1e-2, True)):
        Gn = np.array([[0.0, 0.0], [1.0, math.cos(ang)], [0.0, math.sin(ang)]])
        rn = pc_bound(Gn, np.zeros((2, 3, 3)), 0.03, ALPHA, P_REF, P_REF_DOT, P_REF_DDOT,
                      P_STAR, P_STAR_DOT, names=["a", "x"])
        assert rn.transversal is ok
        if ok:  # eig_min = 1 - cos(ang) ~ 5e-5: large but finite
            assert rn.eig_min == pytest.approx(1 - math.cos(ang), rel=1e-6)
            assert np.isfinite(rn.bound) and rn.bound > 1e3


def test_pca_h_greater_than_m_and_opposite_planes():
    G = np.array([[1.0, 0, 0, 1], [0, 1.0, 0, 1], [0, 0, 1.0, 1]])
    r = pc_bound(G, np.zeros((4, 3, 3)), 0.03, ALPHA, P_REF, P_REF_DOT, P_REF_DDOT, P_STAR,
                 P_STAR_DOT, names=["a", "b", "c", "d"])
    assert not r.transversal and "h = 4" in r.reason and r.dependent == ("a", "b", "c", "d")
    # opposite normals (a and b of the canvas both active): dependent, k = 0
    Gab = np.array([[0.0, 0.0], [1.0, -1.0], [0.0, 0.0]])
    r = pc_bound(Gab, np.zeros((2, 3, 3)), 0.03, ALPHA, P_REF, P_REF_DOT, P_REF_DDOT, P_STAR,
                 P_STAR_DOT, names=["a", "b"])
    assert not r.transversal and r.dependent == ("a", "b") and r.k_norm == 0.0


def test_pca_zero_gradient_and_no_active():
    G = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]])
    r = pc_bound(G, np.zeros((2, 3, 3)), 0.03, ALPHA, P_REF, P_REF_DOT, P_REF_DDOT, P_STAR,
                 P_STAR_DOT, names=["a", "static"])
    assert not r.transversal and r.dependent == ("static",) and "vanishing" in r.reason
    r = pc_bound(np.zeros((3, 0)), np.zeros((0, 3, 3)), 0.03, ALPHA, P_REF, P_REF_DOT,
                 P_REF_DDOT, P_STAR, P_STAR_DOT)
    assert r.transversal and r.bound == 0.0 and r.names == ()
    # nothing active in the canvas at its centre
    r = PCBoundCheck(pca_canvas(), ALPHA)(P_REF, P_REF_DOT, P_REF_DDOT, [0.78, -0.15, 0.0],
                     np.zeros(3))
    assert r.names == () and r.bound == 0.0


def test_pca_bound_for_canvas_matches_hand_value():
    # p*_ref just inside a (y = 0.06) approaching it: phi_a = -0.01 + 0.03*0.2 = -0.004 < 0;
    # at 0.5 m/s: phi_a = -0.01 + 0.015 > 0 -> a active and D as in the one-plane case
    r = PCBoundCheck(pca_canvas(), ALPHA)(P_REF, P_REF_DOT, P_REF_DDOT, P_STAR, [0, 0.2, 0])
    assert r.names == ()
    r = PCBoundCheck(pca_canvas(), ALPHA)(P_REF, P_REF_DOT, P_REF_DDOT, P_STAR, [0, 0.5, 0])
    D = (0.10 + S2A * 0.5) - (0.06 + (S2A - A2 / 0.03) * 0.5)
    assert r.names == ("a",) and r.bound == pytest.approx(D, rel=1e-12)


# --------------------------------------------------------------------------------- RRS
# n = 3, m = 1, J = [0 0 1]: null space span(e1, e2); B = [e1 e2 0].
B3 = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 0]])


def test_rrs_one_constraint_by_hand():
    # sigma = q1 - 1: grad e1, H = 0, K = 0.1, alpha = 20 -> 1/(alpha K) - 1 = -0.5
    # qd = [-0.5, 0, 0.2], J+ pd_dot = [0, 0, 0.3], b_c = [0.1, 0, 0] (B b_c = [0.1, 0, 0])
    # eq (31): F = -0.5 * (-0.5) + 0 + e1.([0, 0, 0.3] + [0.1, 0, 0]) = 0.25 + 0.1 = 0.35
    # eq (30): B^T e1 = e1, eig_min = 1 -> u+ > 0.35, ||k|| = 1 -> A > 0.35
    r = rr_bound(np.array([1.0, 0, 0]), np.zeros((1, 3, 3)), 0.1, ALPHA, [-0.5, 0, 0.2], B3,
                 [0, 0, 0.3], [0.1, 0, 0], names=["q1"])
    assert r.transversal and r.terms[0] == pytest.approx(0.35)
    assert r.bound == pytest.approx(0.35) and r.amplitude_bound == pytest.approx(0.35)
    # b_c = 0 (Section 7.3 ii): F = 0.25
    r = rr_bound(np.array([1.0, 0, 0]), np.zeros((1, 3, 3)), 0.1, ALPHA, [-0.5, 0, 0.2], B3,
                 [0, 0, 0.3])
    assert r.bound == pytest.approx(0.25)


def test_rrs_hessian_and_amplitude_form():
    # sigma = q1^2 + q2^2 - 1 at q = [1, 0, 0]: grad [2, 0, 0], H = diag(2, 2, 0)
    # qd = [0, 0.5, 0.2]: grad.qd = 0, qd^T H qd / alpha = 0.5/20 = 0.025 = F
    # B^T grad = [2, 0, 0]: eig_min = 4 -> u+ > 0.00625; ||k|| = 2 -> A > 0.0125
    H = np.diag([2.0, 2.0, 0.0])
    r = rr_bound(np.array([2.0, 0, 0]), H, 0.1, ALPHA, [0, 0.5, 0.2], B3, [0, 0, 0.3])
    assert r.terms[0] == pytest.approx(0.025)
    assert r.bound == pytest.approx(0.00625) and r.amplitude_bound == pytest.approx(0.0125)
    q = ca.SX.sym("q", 3)
    cs = ConstraintSet([Constraint("ring", q[0] ** 2 + q[1] ** 2 - 1, q, K=0.1)], q)
    r2 = RRBoundCheck(cs, ALPHA)([1.0, 0, 0], [0, 0.5, 0.2], B3, [0, 0, 0.3])
    assert r2.names == ("ring",) and r2.bound == pytest.approx(0.00625)


def test_rrs_projected_gradients_dependent():
    # grads [1, 0, 1] and [1, 0, -1] are independent in R^3, but their projections on the
    # null space, B^T g = [1, 0, 0] for both, are not: transversality fails for the RRS.
    G = np.array([[1.0, 1.0], [0.0, 0.0], [1.0, -1.0]])
    r = rr_bound(G, np.zeros((2, 3, 3)), 0.1, ALPHA, np.zeros(3), B3, np.zeros(3),
                 names=["p4e", "q3"])
    assert not r.transversal and r.dependent == ("p4e", "q3")
    assert math.isnan(r.bound)
    # a gradient orthogonal to the null space (only along J): vanishing projection
    r = rr_bound(np.array([0.0, 0, 1.0]), np.zeros((1, 3, 3)), 0.1, ALPHA, np.zeros(3), B3,
                 np.zeros(3), names=["or"])
    assert not r.transversal and r.dependent == ("or",) and "vanishing" in r.reason
    # three active constraints but only n - m = 2 redundant directions
    r = rr_bound(np.eye(3), np.zeros((3, 3, 3)), 0.1, ALPHA, np.zeros(3), B3, np.zeros(3),
                 names=["x", "y", "z"])
    assert not r.transversal and "h = 3" in r.reason and "rank B" in r.reason


# ------------------------------------------------------------------------------ monitor
def test_monitor_reports_interval_below_with_warning():
    T = 0.0005
    mon = BoundMonitor("PCA", period=T, capacity=4)  # grows past 4 records
    # ticks 0..9 active; bound 0.1 except ticks 3-5 (0.2, 0.3, 0.16) with gain 0.15;
    # then inactive for a while; ticks 100-101 active with bound 0.2 again.
    bounds = [0.1, 0.1, 0.1, 0.2, 0.3, 0.16, 0.1, 0.1, 0.1, 0.1]
    for i, b in enumerate(bounds):
        mon.record(i * T, b, 0.15, ("a",))
    mon.record(100 * T, 0.2, 0.15, ("a", "c"))
    mon.record(101 * T, 0.25, 0.15, ("a", "c"))
    assert len(mon) == 12
    np.testing.assert_allclose(mon.margin[:6], [0.05, 0.05, 0.05, -0.05, -0.15, -0.01])
    iv = mon.intervals_below()
    assert len(iv) == 2
    assert iv[0][:2] == pytest.approx((3 * T, 5 * T)) and iv[0][2] == pytest.approx(-0.15)
    assert iv[1][:2] == pytest.approx((100 * T, 101 * T)) and iv[1][2] == pytest.approx(-0.1)
    assert mon.active_names(10) == ("a", "c")
    with pytest.warns(BoundWarning, match=r"PCA: gain below its lower bound in 2 interval"):
        summary = mon.report()
    assert summary["n_records"] == 12
    assert summary["min_margin"] == pytest.approx(-0.15)
    assert summary["transversality_failures"] == []
    assert len(summary["intervals_below"]) == 2
    # smallest gain over the run with 10 % margin: 0.3 * 1.1
    assert summary["smallest_gain"] == pytest.approx(0.33)
    assert mon.smallest_gain(margin=0.0) == pytest.approx(0.3)
    assert mon.smallest_gain(margin=0.5) == pytest.approx(0.45)
    json.dumps(summary)  # JSON-able


def test_monitor_above_bound_is_silent():
    mon = BoundMonitor("RRS", period=0.0005)
    for i in range(2000):
        mon.record(i * 0.0005, 3.0 + math.sin(i / 50), 5.0, ("q3",))
    assert mon.intervals_below() == []
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        summary = mon.report()
    assert summary["intervals_below"] == [] and summary["n_records"] == 2000
    assert summary["min_margin"] == pytest.approx(1.0, abs=1e-4)
    assert mon.smallest_gain(0.1) == pytest.approx(4.0 * 1.1, rel=1e-4)


def test_monitor_transversality_failures_named():
    mon = BoundMonitor("PCA")  # period inferred: 0.001
    G = np.array([[0.0, 0.0], [1.0, 2.0], [0.0, 0.0]])
    good = pc_bound(np.array([0.0, 1.0, 0.0]), np.zeros((1, 3, 3)), 0.03, ALPHA, P_REF,
                    P_REF_DOT, P_REF_DDOT, P_STAR, P_STAR_DOT, names=["a"])
    bad = pc_bound(G, np.zeros((2, 3, 3)), 0.03, ALPHA, P_REF, P_REF_DOT, P_REF_DDOT, P_STAR,
                   P_STAR_DOT, names=["a", "a2"])
    for i in range(6):
        mon.record_result(i * 0.001, bad if i in (2, 3) else good, 0.15)
    assert mon.transversal.tolist() == [True, True, False, False, True, True]
    assert np.isnan(mon.bound[2]) and mon.bound[0] == pytest.approx(good.amplitude_bound)
    fails = mon.transversality_failures()
    assert fails == [{"t0": pytest.approx(0.002), "t1": pytest.approx(0.003),
                      "names": ["a", "a2"]}]
    assert mon.intervals_below() == []  # 0.15 > 0.0779 where the bound is defined
    with pytest.warns(BoundWarning, match=r"transversality failed in 1 interval.*\(a, a2\)"):
        summary = mon.report()
    assert summary["transversality_failures"][0]["names"] == ["a", "a2"]
    assert summary["min_margin"] == pytest.approx(0.15 - good.amplitude_bound)
    assert mon.smallest_gain(0.1) == pytest.approx(good.amplitude_bound * 1.1)
    json.dumps(summary)
    # u+ form: compare u+ = A/||k|| = 0.15 with good.bound (= amplitude bound here, ||k|| = 1)
    mon_u = BoundMonitor("PCA u+")
    mon_u.record_result(0.0, good, 0.07, amplitude=False)
    assert mon_u.bound[0] == good.bound and mon_u.margin[0] == pytest.approx(0.07 - good.bound)


def test_monitor_record_many_equals_record_one_by_one():
    rng = np.random.default_rng(3)
    n, names = 700, ["a", "b", "c", "d"]
    t = np.arange(n) * 0.001
    bound, gain = rng.uniform(0.0, 0.3, n), rng.uniform(0.1, 0.2, n)
    active = rng.random((n, 4)) < 0.4
    trans = rng.random(n) < 0.9
    one, many = BoundMonitor("one", capacity=8), BoundMonitor("many", capacity=8)
    one.record(-0.001, 0.1, 0.15, ("c",), True)  # a set known before the bulk call
    many.record(-0.001, 0.1, 0.15, ("c",), True)
    for i in range(n):
        one.record(float(t[i]), float(bound[i]), float(gain[i]),
                   tuple(x for x, a in zip(names, active[i], strict=True) if a), bool(trans[i]))
    many.record_many(t, bound, gain, active, names, trans)
    many.record_many(t[:0], bound[:0], gain[:0], active[:0], names, trans[:0])  # nothing
    assert len(one) == len(many) == n + 1
    for key, value in one.arrays().items():
        np.testing.assert_array_equal(many.arrays()[key], value, err_msg=key)
    assert [one.active_names(i) for i in range(n + 1)] == [
        many.active_names(i) for i in range(n + 1)]
    assert one._sets == many._sets  # the sets numbered in the same order
    assert one.report(warn=False) | {"name": ""} == many.report(warn=False) | {"name": ""}


def test_monitor_empty_and_bad_margin():
    mon = BoundMonitor()
    assert mon.intervals_below() == [] and mon.smallest_gain() == 0.0
    assert mon.report() == {"name": "gain", "min_margin": None, "intervals_below": [],
                            "transversality_failures": [], "n_records": 0, "smallest_gain": 0.0}
    with pytest.raises(ValueError, match="margin"):
        mon.smallest_gain(-0.1)
    with pytest.raises(ValueError, match="period"):
        BoundMonitor(period=0.0)


# ------------------------------------------------------------- compiled checks vs numpy
def _compare(r_check, r_ref):
    assert r_check.names == r_ref.names and r_check.transversal == r_ref.transversal
    assert r_check.reason == r_ref.reason and r_check.dependent == r_ref.dependent
    np.testing.assert_allclose(r_check.terms, r_ref.terms, rtol=1e-10, atol=1e-12)
    if r_ref.transversal:
        assert r_check.bound == pytest.approx(r_ref.bound, rel=1e-9, abs=1e-12)
        assert r_check.amplitude_bound == pytest.approx(r_ref.amplitude_bound, rel=1e-9,
                                                        abs=1e-12)


def test_pc_check_matches_pc_bound_on_random_states():
    rng = np.random.default_rng(3)
    p = ca.SX.sym("p", 3)
    cs = ConstraintSet([*pca_canvas(p).constraints,
                        Constraint("ball", 0.1**2 - ca.sumsqr(p - ca.DM([0.78, 0.0, 0.1])), p,
                                   K=0.05)], p)
    check = PCBoundCheck(cs, ALPHA)
    seen = set()
    for _ in range(300):
        ps = np.array([0.78, 0.0, 0.1]) + rng.normal(size=3) * [0.01, 0.2, 0.15]
        psd, pr, prd, prdd = rng.normal(size=(4, 3)) * [[0.3], [0.2], [0.5], [2.0]]
        pr = pr + ps
        vals = cs.evaluate(ps, psd)
        act = vals.active.copy()
        ref = pc_bound(vals.grad[:, act].copy(), cs.hessians(ps)[act], cs.K[act], ALPHA, pr,
                       prd, prdd, ps, psd, names=cs.active_names(act))
        _compare(check(pr, prd, prdd, ps, psd), ref)
        seen.add((len(ref.names), ref.transversal))
    # exercised: nothing active, one, two, three active, and failures (a with b, or h = 4)
    assert {(0, True), (1, True), (2, True)} <= seen


def test_rr_check_matches_rr_bound_and_names_rank_failures():
    rng = np.random.default_rng(4)
    q = ca.SX.sym("q", 4)
    cons = [Constraint("lin", q[0] + 0.5 * q[2] - 0.2, q, 0.1),
            Constraint("ring", q[0] ** 2 + q[1] ** 2 - 0.3, q, 0.1),
            Constraint("wave", ca.sin(q[1] + q[3]) * q[2] - 0.05, q, 0.03),
            Constraint("static", ca.SX(-0.5), q, 0.1)]
    cs = ConstraintSet(cons, q)
    check = RRBoundCheck(cs, ALPHA)
    seen = set()
    for _ in range(300):
        q0, qd, jp, bc = rng.normal(size=(4, 4)) * [[0.5], [1.0], [0.3], [0.2]]
        B = np.zeros((4, 4))
        B[:, :2] = np.linalg.qr(rng.normal(size=(4, 2)))[0]
        vals = cs.evaluate(q0, qd)
        act = vals.active.copy()
        ref = rr_bound(vals.grad[:, act].copy(), cs.hessians(q0)[act], cs.K[act], ALPHA, qd,
                       B, jp, bc, names=cs.active_names(act))
        _compare(check(q0, qd, B, jp, bc), ref)
        seen.add((len(ref.names), ref.transversal))
    assert {(0, True), (1, True), (2, True), (3, False)} <= seen
    # three active with 2 redundant directions: named as a rank failure
    q0 = np.array([0.6, 0.3, 0.5, 0.2])
    B = np.zeros((4, 4))
    B[:, :2] = np.eye(4)[:, :2]
    r = check(q0, np.zeros(4), B, np.zeros(4))
    assert r.names == ("lin", "ring", "wave") and not r.transversal
    assert "h = 3 active constraints > 2 = rank B" in r.reason
    with pytest.raises(ParameterError, match="RRBoundCheck: parameter 'alpha'"):
        RRBoundCheck(cs, alpha=0.0)
