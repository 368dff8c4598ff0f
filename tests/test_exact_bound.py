"""The exact least gain of the sliding regime (blocks.constraints.exact; docs/constraints.md)."""

from __future__ import annotations

import itertools
import math

import casadi as ca
import numpy as np
import pytest

from blocks.constraints import pc_bound, rr_bound
from blocks.constraints.bounds import GRAD_TOL, RTOL, _gains
from blocks.constraints.exact import (
    LP_MAX_H,
    UNAVAILABLE,
    exact_amplitude,
    exact_amplitude_highs,
    switched_columns,
    symbolic_exact,
)
from blocks.constraints.exact_lp import lp_function, lp_parts

TOL = GRAD_TOL
#: An amplitude above this holds nothing in practice (1e6 times the Section 7 gains).
HUGE = 1e6


def _case(rng, h, m=None, parallel=False):
    m = m or int(rng.integers(h, 7))
    G = rng.normal(size=(m, h)) * rng.uniform(0.05, 5.0, size=h)
    if parallel and h > 1:  # nearly parallel (or opposite) gradients
        G[:, 1] = G[:, 0] * rng.choice([-1.0, 1.0]) * rng.uniform(0.3, 3) + 1e-3 * G[:, 1]
    return G, rng.normal(size=h)


def _paper(G, d):
    h = G.shape[1]
    return _gains(d, G.T @ G, tuple(map(str, range(h))), None, "", GRAD_TOL, RTOL)


def test_one_constraint_is_eq_22_and_eq_30():
    rng = np.random.default_rng(0)
    for _ in range(200):
        g, pr, pd, ps, psd = (rng.normal(size=3) for _ in range(5))
        r = pc_bound(g[:, None], np.zeros((1, 3, 3)), 0.03, 20.0, pr, pd, 0 * pd, ps, psd)
        assert r.transversal
        assert abs(r.exact - r.amplitude_bound) <= 1e-12 * max(1.0, r.amplitude_bound)
        assert abs(r.exact_u_plus - r.bound) <= 1e-12 * max(1.0, r.bound)
        B = np.zeros((6, 6))
        B[:, :2] = np.linalg.qr(rng.normal(size=(6, 2)))[0]
        q, qd, base = (rng.normal(size=6) for _ in range(3))
        r = rr_bound(q[:, None], None, 0.05, 50.0, qd, B, base, curvature=[0.3])
        assert r.transversal
        assert abs(r.exact - r.amplitude_bound) <= 1e-12 * max(1.0, r.amplitude_bound)
        assert abs(r.exact_u_plus - r.bound) <= 1e-12 * max(1.0, r.bound)


def test_u_plus_form_never_above_eq_22():
    """The law as eqs (21)/(29) write it: the exact least u+ never exceeds eq (22)/(30)."""
    rng = np.random.default_rng(1)
    n = 0
    for k in range(1500):
        G, d = _case(rng, int(rng.integers(2, 5)), parallel=k % 3 == 0)
        r = _paper(G, d)
        if not r.transversal:
            continue
        n += 1
        assert r.exact_u_plus <= r.bound * (1 + 1e-9) + 1e-12, (G, d)
    assert n > 1000


def test_amplitude_form_never_above_for_two_but_can_be_for_three():
    """The pseudo-code's fixed amplitude: for h <= 2 the exact amplitude never exceeds eq
    (22)/(30) times ||k||; for h = 3 it can, because the regions with fewer constraints apply
    the same amplitude along their own k_S (docs/constraints.md). The counter-case below:
    g2 ≈ −(g1 + g3), so ||k|| = ||g1 + g2 + g3|| is small and eq (22)'s amplitude with it."""
    rng = np.random.default_rng(2)
    for k in range(1500):
        G, d = _case(rng, int(rng.integers(1, 3)), parallel=k % 3 == 0)
        r = _paper(G, d)
        if r.transversal:
            assert r.exact <= r.amplitude_bound * (1 + 1e-9) + 1e-12, (G, d)
    G = np.array([[7.625, -14.806, 7.33], [0.0, 0.495, -0.681], [0.0, 0.0, 0.037]])
    d = np.array([0.7199, -0.0158, -0.1255])  # found by a random search
    r = _paper(G, d)
    assert r.transversal and r.exact_u_plus <= r.bound
    assert r.exact > 5.0 * r.amplitude_bound  # the counter-case: 4432 against 740
    assert r.exact == pytest.approx(exact_amplitude_highs(d, G.T @ G, TOL), rel=1e-9)


def test_invariant_under_common_scaling_not_under_one():
    """σ_i -> cσ_i for every i leaves the amplitude unchanged (u+ scales by 1/c); scaling one
    constraint changes the law itself (k_S sums the raw gradients) and with it the bound;
    for h = 1 any scaling leaves it unchanged."""
    rng = np.random.default_rng(3)
    changed = 0
    for _ in range(300):
        h = int(rng.integers(1, 4))
        G, d = _case(rng, h)
        a = exact_amplitude(d, G.T @ G, TOL)
        c = rng.uniform(0.1, 10.0)
        assert exact_amplitude(c * d, (c * G).T @ (c * G), TOL) == pytest.approx(a, rel=1e-9,
                                                                                 abs=1e-12)
        u = exact_amplitude(d, G.T @ G, TOL, normalise=False)
        assert exact_amplitude(c * d, (c * G).T @ (c * G), TOL, normalise=False) == \
            pytest.approx(u / c, rel=1e-9, abs=1e-12)
        G1, d1 = G.copy(), d.copy()
        G1[:, 0] *= c
        d1[0] *= c
        a1 = exact_amplitude(d1, G1.T @ G1, TOL)
        if h == 1:
            assert a1 == pytest.approx(a, rel=1e-9, abs=1e-12)
        elif math.isfinite(a) and abs(a1 - a) > 1e-6 * (1 + a):
            changed += 1
    assert changed > 20


def _least_amplitudes(mu, C, d):
    """For each row μ of ``mu`` (convex weights of the switched fields): the least A with
    A·(Cμ) >= d, or inf."""
    Y = mu @ C.T
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = d / Y
    lo = np.where(Y > 1e-15, ratio, 0.0).max(axis=1).clip(min=0.0)
    hi = np.where(Y < -1e-15, ratio, np.inf).min(axis=1)
    ok = ~((np.abs(Y) <= 1e-15) & (d > 0)).any(axis=1) & (lo <= hi)
    return np.where(ok, lo, np.inf)


def _brute_force(d, gram, steps, rng):
    """min over convex combinations μ of the 2^h − 1 switched fields of the least A with
    A·(Cμ) >= d: a grid over every support of up to h fields (Carathéodory), then a random
    local search around the best point; inf if none is found."""
    C = switched_columns(gram, TOL)
    h, ns = C.shape
    mus = []
    for size in range(1, h + 1):
        grid = [c for c in itertools.product(range(steps + 1), repeat=size) if sum(c) == steps]
        for support in itertools.combinations(range(ns), size):
            m = np.zeros((len(grid), ns))
            m[:, list(support)] = np.array(grid, float) / steps
            mus.append(m)
    mu = np.vstack(mus)
    amps = _least_amplitudes(mu, C, d)
    best, best_mu = float(amps.min()), mu[int(amps.argmin())]
    if not math.isfinite(best):
        return best
    for scale in np.geomspace(0.2, 1e-5, 30):
        trial = np.clip(best_mu + scale * rng.normal(size=(4000, ns)) * (best_mu > 0), 0, None)
        trial = trial[trial.sum(axis=1) > 0]
        trial /= trial.sum(axis=1, keepdims=True)
        amps = _least_amplitudes(trial, C, d)
        if amps.min() < best:
            best, best_mu = float(amps.min()), trial[int(amps.argmin())]
    return best


@pytest.mark.parametrize("h,steps", [(1, 1), (2, 100), (3, 20), (4, 8)])
def test_random_gram_matrices_against_brute_force(h, steps):
    rng = np.random.default_rng(4 + h)
    for k in range(25):
        G, d = _case(rng, h, parallel=k % 4 == 0)
        gram = G.T @ G
        a = exact_amplitude(d, gram, TOL)
        brute = _brute_force(d, gram, steps, rng)
        assert a <= brute * (1 + 1e-9) + 1e-12  # no convex combination beats the LP
        if not math.isfinite(a):
            assert brute == math.inf
        elif k % 4:  # the search comes close to it (not always for nearly parallel pairs,
            # whose optimum lies in a thin cone of weights)
            assert brute <= a * (1 + 1e-2) + 1e-9, (a, brute)
        if k % 4:  # HiGHS: primal feasibility tolerance 1e-7; on nearly parallel pairs it
            # may end with status "unknown" (the closed form does not)
            assert a == pytest.approx(exact_amplitude_highs(d, gram, TOL), rel=1e-6, abs=1e-12)


def test_dependent_gradients_get_a_bound_or_infeasible():
    """Identical gradients (Section 7's p4f, p5f) fail eq (30)'s transversality, not the LP;
    opposite ones pushed outwards by the drift really cannot be held."""
    g = np.array([[0.0, 0.0], [1.0, 1.0], [0.0, 0.0]])
    r = _paper(g, np.array([0.3, 0.1]))
    assert not r.transversal and r.exact == pytest.approx(0.3, rel=1e-12)
    g = np.array([[1.0, -1.0], [0.0, 0.0], [0.0, 0.0]])
    r = _paper(g, np.array([0.3, 0.1]))
    assert not r.transversal and r.exact == math.inf
    assert exact_amplitude_highs(np.array([0.3, 0.1]), g.T @ g, TOL) == math.inf
    assert _paper(g, np.array([0.3, -0.4])).exact == pytest.approx(0.3, rel=1e-12)


def test_the_closed_form_and_the_simplex_agree_with_highs():
    """h <= 3: the closed form; 4 <= h <= LP_MAX_H: the simplex (exact_lp), also on low-rank
    Gram matrices (more active constraints than the redundancy, as for the RRS) and
    duplicated gradients; above: HiGHS itself."""
    rng = np.random.default_rng(9)
    for h in (1, 2, 3):
        for _ in range(40):
            G, d = _case(rng, h, parallel=True)
            assert exact_amplitude(d, G.T @ G, TOL) == pytest.approx(
                exact_amplitude_highs(d, G.T @ G, TOL), rel=1e-6, abs=1e-12)
    kinds = {"finite": 0, "huge": 0}
    for k in range(300):
        h = 4 + k % (LP_MAX_H - 3)
        G, d = _case(rng, h, m=int(rng.integers(1, 8)), parallel=k % 5 == 0)
        if k % 7 == 0:
            G[:, 2] = G[:, 0]  # a duplicated gradient: repeated columns, ties
        a, ref = (f(d, G.T @ G, TOL) for f in (exact_amplitude, exact_amplitude_highs))
        if max(a, ref) > HUGE:  # nearly infeasible: where inf begins is each solver's
            kinds["huge"] += 1  # tolerance (1e-9 here, 1e-7 in HiGHS); both say no gain
            assert min(a, ref) > HUGE, (h, a, ref)
            continue
        kinds["finite"] += 1
        assert a == pytest.approx(ref, rel=1e-7, abs=1e-12), (h, a, ref)
    assert kinds["finite"] > 100 and kinds["huge"] > 30  # both outcomes are exercised
    G, d = _case(rng, LP_MAX_H + 1, m=8)
    assert exact_amplitude(d, G.T @ G, TOL) == exact_amplitude_highs(d, G.T @ G, TOL)


def test_the_simplex_says_when_it_did_not_finish():
    """A tableau neither optimal nor unbounded is 'unsolved', never a bound: one step is too
    few for this case, every step of `lp_function` is enough."""
    rng = np.random.default_rng(3)
    start, improve, _, finish = lp_parts(5, TOL)
    for _ in range(200):
        G, d = _case(rng, 5, m=3)
        d = np.abs(d)
        v = improve(start(d, G.T @ G))
        if float(finish(v)[2]) < 0.5:
            break
    else:
        pytest.fail("no case needed more than one step")
    amp, feas, solved = (float(x) for x in lp_function(5, TOL)(d, G.T @ G))
    assert solved == 1.0 and amp == pytest.approx(exact_amplitude_highs(d, G.T @ G, TOL),
                                                  rel=1e-7)


def test_symbolic_over_an_active_set_equals_numeric():
    """The compiled mode's form: the first h <= LP_MAX_H active rows of N = 8, the very
    numbers of the numeric path; above, UNAVAILABLE (never a bound)."""
    N = 8
    t, g, a = ca.SX.sym("t", N), ca.SX.sym("g", N, N), ca.SX.sym("a", N)
    f = ca.Function("f", [t, g, a], list(symbolic_exact(t, g, a, TOL)))
    rng = np.random.default_rng(11)
    seen = set()
    for k in range(90):
        G, d = _case(rng, N, m=int(rng.integers(2, 7)), parallel=True)
        gram = G.T @ G
        mask = np.zeros(N, bool)
        mask[rng.choice(N, k % (N + 1), replace=False)] = True
        amp, feas = (float(v) for v in f(d, gram, mask.astype(float)))
        idx = np.flatnonzero(mask)
        seen.add(idx.size)
        if idx.size > LP_MAX_H:
            assert feas == UNAVAILABLE and amp == 0.0
            continue
        want = exact_amplitude(d[idx], gram[np.ix_(idx, idx)], TOL)
        assert (feas == 1.0) == math.isfinite(want)
        if math.isfinite(want):
            assert amp == pytest.approx(want, rel=1e-12, abs=1e-14)
        else:
            assert feas == 0.0
    assert seen == set(range(N + 1))
