"""Per-call cost of constraint evaluation and of the u+ bound checks.

Run: /work/venv/bin/python bench/constraints.py [--json]

* PCA: the 4 canvas planes of eqs (32)-(35) in R^3.
* RRS-sized: the 18 constraints of eqs (36)-(39) in R^5 on a stand-in kinematic chain
  (a standard-DH chain with PUMA-like lengths, built here; not the project's robot model).
* Bound functions (eqs 22-23, 30-31) with 1 and 2 active constraints, the compiled checks
  PCBoundCheck / RRBoundCheck, BoundMonitor.record and the SAA constraints (11)-(12).
* The exact bound (`blocks.constraints.exact`, the LP over the switched fields) for h = 1..6
  active constraints: the compiled closed form (h <= 3) or simplex (4 <= h <= 6,
  `blocks.constraints.exact_lp`) against HiGHS (`scipy.optimize.linprog`), eq (22)/(30)
  alone against the whole per-tick check (eq 22/30 and the exact bound), and the compiled
  mode's form over 18 constraints per tick for h = 0..7 active.

``--json`` prints the figures as one JSON object (label -> µs per call) instead.
"""

from __future__ import annotations

import json
import math
import sys
import timeit

import casadi as ca
import numpy as np

from blocks.constraints import BoundMonitor, PCBoundCheck, RRBoundCheck, pc_bound, rr_bound
from blocks.constraints.bounds import GRAD_TOL, RTOL, _gains, _paper_numeric
from blocks.constraints.exact import (
    CLOSED_FORM_MAX_H,
    exact_amplitude,
    exact_amplitude_highs,
    symbolic_exact,
)
from blocks.constraints.speed import sigma_SA_J, sigma_SA_W
from diagrams.cases.section7.constraints import pca_canvas, rrs_constraints


def per_call_us(fn, number: int) -> float:
    """Best of 3 repeats, µs per call."""
    return min(timeit.repeat(fn, number=number, repeat=3)) / number * 1e6


def stand_in_chain(q: ca.SX) -> tuple[ca.SX, ca.SX]:
    """Link end-points (3 x 6) and tool angle β of a 5-joint standard-DH chain (stand-in)."""
    a = [0.0, 0.4318, 0.0203, 0.0, 0.0]
    d = [0.0, 0.0, 0.15005, 0.4318, 0.0]
    al = [math.pi / 2, 0.0, -math.pi / 2, math.pi / 2, -math.pi / 2]
    T = ca.SX.eye(4)
    origins = []
    for i in range(5):
        ct, st = ca.cos(q[i]), ca.sin(q[i])
        ca_, sa = math.cos(al[i]), math.sin(al[i])
        A = ca.vertcat(
            ca.horzcat(ct, -st * ca_, st * sa, a[i] * ct),
            ca.horzcat(st, ct * ca_, -ct * sa, a[i] * st),
            ca.horzcat(0, sa, ca_, d[i]),
            ca.horzcat(0, 0, 0, 1),
        )
        T = ca.mtimes(T, A)
        origins.append(T[:3, 3])
    z6 = T[:3, 2]
    nozzle = T[:3, 3] + 0.2 * z6
    pts = ca.horzcat(*origins, nozzle)
    beta = ca.acos(ca.fmin(ca.fmax(z6[0], -1), 1))
    return pts, beta


FIGURES: dict[str, float] = {}
QUIET = "--json" in sys.argv


def say(text: str) -> None:
    if not QUIET:
        print(text)


def row(label: str, fn, number: int) -> None:
    """Time ``fn``; print one line (or keep it for --json)."""
    us = FIGURES[label] = per_call_us(fn, number)
    say(f"  {label:<58s} {us:7.2f}")


def exact_rows(rng: np.random.Generator) -> None:
    """The exact bound per h: closed form (h <= 3) or simplex (4 <= h <= 6), HiGHS; the
    paper's bound alone and the whole check; the compiled mode's symbolic form per tick."""
    say("Exact bound (LP over the switched fields), µs per call")
    for h in (1, 2, 3, 4, 5, 6):
        G = rng.normal(size=(3, h))  # rank 3: more active constraints than the redundancy
        gram, d = G.T @ G, np.abs(rng.normal(size=h))  # positive terms: a real LP
        names = tuple(map(str, range(h)))
        exact_amplitude(d, gram, GRAD_TOL)  # build (and cache) the compiled closed form
        how = "closed form" if h <= CLOSED_FORM_MAX_H else "simplex"
        row(f"exact h={h}: {how} (compiled CasADi)",
            lambda d=d, g=gram: exact_amplitude(d, g, GRAD_TOL), 5_000)
        row(f"exact h={h}: HiGHS (scipy linprog)",
            lambda d=d, g=gram: exact_amplitude_highs(d, g, GRAD_TOL), 100)
        row(f"eq (22)/(30) alone h={h}",
            lambda d=d, g=gram: _paper_numeric(d, g, GRAD_TOL, RTOL), 5_000)
        row(f"per-tick check h={h}: eq (22)/(30) + exact (_gains)",
            lambda d=d, g=gram, nm=names: _gains(d, g, nm, None, "", GRAD_TOL, RTOL, False),
            5_000)
    compiled_rows(rng)


def compiled_rows(rng: np.random.Generator) -> None:
    """The compiled mode's form (`symbolic_exact` over N = 18 constraints, generated as C):
    per tick with h = 0..7 active (h > 6: unavailable, nothing solved)."""
    from blocks.compiled import CompiledFunction

    N = 18
    t, g, a = ca.SX.sym("t", N), ca.SX.sym("g", N, N), ca.SX.sym("a", N)
    fn = CompiledFunction(ca.Function("exact_18", [t, g, a], list(
        symbolic_exact(t, g, a, GRAD_TOL))), jit=True)
    G = rng.normal(size=(3, N))
    fn.args[0][...] = np.abs(rng.normal(size=N))
    fn.args[1][...] = (G.T @ G).ravel(order="F")
    say("Exact bound in compiled form (N = 18, as the RRS law), µs per tick")
    for h in (0, 1, 2, 3, 4, 5, 6, 7):
        fn.args[2][...] = 0.0
        fn.args[2][:h] = 1.0
        row(f"compiled symbolic_exact, h={h} active", fn.trigger, 5_000)


def main() -> None:
    rng = np.random.default_rng(0)
    n, m = 50_000, 20_000
    say("ConstraintSet (compiled, bound buffers), µs per call")
    pca = pca_canvas()
    p, pd = np.array([0.78, 0.06, 0.1]), np.array([0.0, 0.5, 0.1])
    row("PCA 4 planes in R^3: evaluate (sigma, grad, phi, active, k)",
        lambda: pca.evaluate(p, pd), n)
    row("PCA: hessians", lambda: pca.hessians(p), n)
    row("PCA: curvature v^T H_i v", lambda: pca.curvature(p, pd), n)

    qs = ca.SX.sym("q", 5)
    pts, beta = stand_in_chain(qs)
    rrs = rrs_constraints(qs, pts, beta, y_e=0.3, y_f=-0.3)
    q = np.array([-0.316, 1.368, -3.821, -0.401, 0.923])
    qd = rng.normal(size=5) * 0.3
    row("RRS 18 constraints in R^5 (stand-in chain): evaluate", lambda: rrs.evaluate(q, qd), n)
    row("RRS: hessians", lambda: rrs.hessians(q), n)
    row("RRS: curvature v^T H_i v", lambda: rrs.curvature(q, qd), n)
    raw = rrs._eval.fn
    row("(RRS evaluate as a plain casadi call with numpy args)", lambda: raw(q, qd), 20_000)

    say("Bounds (eqs 22-23, 30-31), µs per call")
    z3 = np.zeros(3)
    g1 = np.array([[0.0], [1.0], [0.0]])
    g2 = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    h1 = np.zeros((1, 3, 3))
    pr, prd, prdd = np.array([0.78, 0.1, 0.2]), np.array([0, 0.5, 0.1]), z3
    row("pc_bound h=1 (Hessians)",
        lambda: pc_bound(g1, h1, 0.03, 20.0, pr, prd, prdd, p, pd), m)
    row("pc_bound h=2 (curvature)",
        lambda: pc_bound(g2, None, 0.03, 20.0, pr, prd, prdd, p, pd, curvature=z3[:2]), m)
    p_act = np.array([0.78, 0.08, 0.19])
    pc_check = PCBoundCheck(pca, 20.0)
    row("PCBoundCheck canvas, a+c active (compiled, all in)",
        lambda: pc_check(pr, prd, prdd, p_act, pd), m)
    row("PCBoundCheck canvas, none active", lambda: pc_check(pr, prd, prdd, p, 0 * pd), m)
    B = np.zeros((5, 5))
    B[:, :2] = np.linalg.qr(rng.normal(size=(5, 2)))[0]
    base = rng.normal(size=5) * 0.1
    G5 = rng.normal(size=(5, 2))
    h5 = np.zeros((1, 5, 5))
    row("rr_bound h=1 (Hessians)", lambda: rr_bound(G5[:, :1], h5, 0.1, 20.0, qd, B, base), m)
    row("rr_bound h=2 (curvature)",
        lambda: rr_bound(G5, None, 0.1, 20.0, qd, B, base, curvature=np.zeros(2)), m)
    rrs_t = rrs_constraints(qs, pts, beta)  # the paper's values: q3 is 0.45 % from its limit
    qd_t = np.array([0.3, 0.1, -0.3, 0.1, 0.0])
    names = rrs_t.active_names(rrs_t.evaluate(q, qd_t).active)
    rr_check = RRBoundCheck(rrs_t, 20.0)
    row(f"RRBoundCheck RRS, {'+'.join(names) or 'none'} active (compiled, all in)",
        lambda: rr_check(q, qd_t, B, base), m)
    mon = BoundMonitor("bench", period=0.0005)
    names_a = ("a",)
    k = iter(range(10**9))
    row("BoundMonitor.record", lambda: mon.record(next(k) * 5e-4, 0.1, 0.15, names_a), m)

    say("SAA constraints (eqs 11-12), µs per call")
    v3, v5 = np.array([0.3, 0.4, 0.1]), rng.normal(size=5)
    row("sigma_SA_W", lambda: sigma_SA_W(v3, 0.6), n)
    row("sigma_SA_J", lambda: sigma_SA_J(v5, 1.0), n)
    exact_rows(rng)
    if QUIET:
        print(json.dumps(FIGURES, indent=1))


if __name__ == "__main__":
    main()
