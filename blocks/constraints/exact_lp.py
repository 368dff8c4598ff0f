r"""The exact bound's LP (X) for 4 <= h <= `LP_MAX_H` active constraints: a simplex method
written as CasADi Functions, so that it generates as C (the compiled mode, the exported FMU)
and the numeric path evaluates the very same function compiled.

(X) is ``min 1ᵀν s.t. Cν ≥ d, ν ≥ 0`` (`blocks.constraints.exact`, docs/constraints.md). Its
dual

    max dᵀy   subject to   Cᵀy ≤ 1,  y ≥ 0                                              (Xᴰ)

has h variables and starts feasible at y = 0 with the slack basis (no phase 1). Each step is
the exchange on the compact (Tucker) tableau of (Xᴰ): 2^h − 1 rows (the basic variables, the
slacks of the columns c_S at first) and h columns (the non-basic ones). The first
`IMPROVEMENT_PIVOTS` steps enter the column of largest gain c_j θ_j (few steps), the next
`BLAND_PIVOTS` the non-basic variable of smallest label with a positive reduced cost (Bland's
rule: no cycling, also on the repeated columns of duplicated gradients); the leaving row is,
among the rows of least ratio, the basic variable of smallest label. Once optimal (no positive
reduced cost) or unbounded (an entering column with no positive entry) a step holds the
tableau. By LP duality the optimum of (Xᴰ) is A_exact, and an unbounded (Xᴰ) means an
infeasible (X): ``inf``, no amplitude holds.

The steps are one small Function repeated by ``fold`` (a loop in the generated C), and the
whole solve is a ``conditional`` that runs only when exactly h constraints are active, so a
tick with fewer costs nothing. The rows of (X) are scaled to unit largest entry first (a dual
variable's scale: the optimum is unchanged), so that the tolerance is relative. A tableau that
is neither optimal nor unbounded after every step is reported *unsolved* (``solved = 0``),
never as a number: the law then reports the exact bound unavailable
(`blocks.scheme.switching`).
"""

from __future__ import annotations

import itertools
from functools import cache
from typing import Any

import casadi as ca

__all__ = ["BLAND_PIVOTS", "IMPROVEMENT_PIVOTS", "LP_MAX_H", "lp_function", "lp_parts", "lp_when",
           "subsets", "switched_expr"]

#: Largest number of active constraints whose LP (X) the simplex solves; above it the
#: compiled mode reports the exact bound unavailable (the numeric path uses HiGHS).
LP_MAX_H = 6
#: Exchange steps by the largest gain, then by Bland's rule (docs/constraints.md: the steps
#: needed, measured on random active sets).
IMPROVEMENT_PIVOTS = 12
BLAND_PIVOTS = 116
#: A reduced cost or a pivot entry counts as positive above this (rows scaled to unit size).
TOL = 1e-9


def subsets(h: int) -> list[tuple[int, ...]]:
    """The non-empty subsets of range(h), by size then lexicographically."""
    return [s for r in range(1, h + 1) for s in itertools.combinations(range(h), r)]


def switched_expr(gram: Any, grad_tol: float, normalise: bool = True) -> list[list[Any]]:
    """The columns c_S = Γ[:, S] 1_S / ‖k_S‖ of (X) as CasADi expressions, one list of h
    entries per non-empty subset S (`subsets` order); a region with ‖k_S‖ <= ``grad_tol``
    has the column 0 (the law's u = 0, pseudo-code lines 5-6); not divided by ‖k_S‖ with
    ``normalise=False`` (the u+ form)."""
    h = gram.shape[0]
    cols: list[list[Any]] = []
    for s in subsets(h):
        k2 = sum(gram[i, j] for i in s for j in s)
        kn = ca.sqrt(ca.fmax(k2, 0.0))
        live = kn > grad_tol
        scale = ca.fmax(kn, grad_tol) if normalise else 1.0
        cols.append([ca.if_else(live, sum(gram[r, j] for j in s) / scale, 0.0)
                     for r in range(h)])
    return cols


def _onehot_min(key: Any) -> Any:
    """0/1 vector marking the least entry of ``key`` (distinct finite labels)."""
    return key == ca.mmin(key)


def _choose(T: Any, b: Any, c: Any, lab_n: Any, lab_b: Any, rule: str
            ) -> tuple[Any, Any, Any, Any, Any]:
    """The rule's choice on the tableau: (entering one-hot E, leaving one-hot W, the entering
    column, whether to pivot, whether (Xᴰ) is unbounded)."""
    M, h = T.shape
    big_label = float(M + h + 1)
    enter_ok = c > TOL
    any_enter = ca.mmax(enter_ok)
    if rule == "improvement":  # the largest gain c_j θ_j, ties to the smallest label
        pos = T > TOL
        steps = ca.if_else(pos, ca.repmat(b, 1, h) / ca.if_else(pos, T, 1.0), ca.inf)
        theta = ca.vertcat(*[ca.mmin(steps[:, j]) for j in range(h)])
        gain = ca.if_else(enter_ok, c * theta, -1.0)
        best = ca.mmax(gain)
        pick = ca.logic_and(enter_ok, gain >= best)
    else:
        pick = enter_ok
    E = _onehot_min(ca.if_else(pick, lab_n, big_label)) * enter_ok
    col = ca.mtimes(T, E)
    ok_row = col > TOL
    any_row = ca.mmax(ok_row)
    ratio = ca.if_else(ok_row, b / ca.if_else(ok_row, col, 1.0), ca.inf)
    rmin = ca.mmin(ratio)
    tie = ca.logic_and(ok_row, ratio <= rmin + TOL * (1.0 + rmin))
    W = _onehot_min(ca.if_else(tie, lab_b, big_label)) * tie
    return E, W, col, ca.logic_and(any_enter, any_row), ca.logic_and(any_enter, 1 - any_row)


def _unpack(v: Any, M: int, h: int) -> tuple[Any, ...]:
    """(T, b, c, z, lab_n, lab_b) from the flat tableau state."""
    sizes = [M * h, M, h, 1, h, M]
    at = list(itertools.accumulate([0, *sizes]))
    T, b, c, z, lab_n, lab_b = (v[at[i]:at[i + 1]] for i in range(len(sizes)))
    return ca.reshape(T, M, h), b, c, z, lab_n, lab_b


def _step(M: int, h: int, rule: str) -> ca.Function:
    """One exchange of the tableau state (held once optimal or unbounded)."""
    v = ca.SX.sym("v", M * h + 2 * M + 2 * h + 1)
    T, b, c, z, lab_n, lab_b = _unpack(v, M, h)
    E, W, col, go, _ = _choose(T, b, c, lab_n, lab_b, rule)
    E, W, col = E * go, W * go, col * go  # no pivot: every update below is zero
    row = ca.mtimes(W.T, T).T
    p = ca.dot(W, col) + (1 - go)
    ce, br = ca.dot(E, c), ca.dot(W, b)
    # the exchange in one rank-1 update: with row_e + 1 the entering column becomes the
    # leaving slack's (-col_i / p, and 1 / p in the pivot row)
    step = (row + E) / p
    T = T - ca.mtimes(col - W, step.T)
    b = ca.fmax(b - (col - W) * (br / p), 0.0)  # degenerate rows: no -0 round-off
    c = c - ce * step
    z = z + ce * br / p
    lab_n, lab_b = (lab_n + E * (ca.dot(W, lab_b) - lab_n),
                    lab_b + W * (ca.dot(E, lab_n) - lab_b))
    return ca.Function(f"lp_step_{rule}_h{h}", [v],
                       [ca.vertcat(ca.vec(T), b, c, z, lab_n, lab_b)])


def lp_parts(h: int, grad_tol: float, normalise: bool = True
             ) -> tuple[ca.Function, ca.Function, ca.Function, ca.Function]:
    """(start, improvement step, Bland step, finish) of `lp_function`: ``start(terms, gram)``
    is the first tableau state, a step maps a state to the next, ``finish(state)`` gives
    (amplitude, feasible, solved)."""
    if not 2 <= h <= LP_MAX_H:
        raise ValueError(f"lp_function: 2 <= h <= {LP_MAX_H}, got {h}")
    t, g = ca.SX.sym("terms", h), ca.SX.sym("gram", h, h)
    C = ca.horzcat(*[ca.vertcat(*col) for col in switched_expr(g, grad_tol, normalise)])
    M = C.shape[1]
    big = ca.fmax(ca.fabs(t), ca.vertcat(*[ca.mmax(ca.fabs(C[i, :])) for i in range(h)]))
    r = 1.0 / ca.if_else(big > 0, big, 1.0)  # row scaling of (X): y_i -> y_i / r_i
    T0 = ca.mtimes(ca.diag(r), C).T  # M x h: row S holds the scaled c_Sᵀ
    v0 = ca.vertcat(ca.vec(T0), ca.DM.ones(M), r * t, 0.0, ca.DM(list(range(h))),
                    ca.DM(list(range(h, h + M))))
    start = ca.Function(f"lp_start_h{h}", [t, g], [v0])
    w = ca.SX.sym("w", v0.numel())
    T, b, c, z, lab_n, lab_b = _unpack(w, M, h)
    _, _, _, go, unbounded = _choose(T, b, c, lab_n, lab_b, "bland")
    amp = ca.if_else(unbounded, ca.inf, ca.fmax(z, 0.0))
    finish = ca.Function(f"lp_finish_h{h}", [w],
                         [amp, ca.logic_not(unbounded), ca.logic_not(go)])
    return start, _step(M, h, "improvement"), _step(M, h, "bland"), finish


@cache
def lp_function(h: int, grad_tol: float, normalise: bool = True) -> ca.Function:
    """``(terms (h,), gram (h, h)) -> (amplitude, feasible, solved)``: (X) by the simplex of
    the module docstring; amplitude 0 when every term is <= 0, inf when (X) is infeasible;
    ``solved`` 0 when the steps did not reach an optimal or unbounded tableau."""
    start, improve, bland, finish = lp_parts(h, grad_tol, normalise)
    tm, gm = ca.MX.sym("terms", h), ca.MX.sym("gram", h, h)
    v = start(tm, gm)
    v = improve.fold(IMPROVEMENT_PIVOTS)(v)
    v = bland.fold(BLAND_PIVOTS)(v)
    kind = "" if normalise else "_u_plus"
    return ca.Function(f"exact_lp_h{h}{kind}", [tm, gm], list(finish(v)),
                       ["terms", "gram"], ["amplitude", "feasible", "solved"])


@cache
def lp_when(h: int, grad_tol: float) -> ca.Function:
    """``(run, terms, gram) -> (amplitude, feasible, solved)``: `lp_function` when ``run`` is
    1, else (0, 0, 0) without evaluating it (a ``conditional``: nothing to pay for a tick
    with another number of active constraints)."""
    t, g = ca.MX.sym("terms", h), ca.MX.sym("gram", h, h)
    skip = ca.Function(f"lp_skip_h{h}", [t, g], [ca.MX(0.0), ca.MX(0.0), ca.MX(0.0)])
    switch = ca.Function.conditional(f"exact_lp_switch_h{h}", [skip], lp_function(h, grad_tol))
    run = ca.MX.sym("run")
    # an MX Function around the switch: an SX graph calls it (never inlined) instead of
    # expanding both branches into scalar instructions
    return ca.Function(f"exact_lp_when_h{h}", [run, t, g], switch.call([run, t, g]),
                       ["run", "terms", "gram"], ["amplitude", "feasible", "solved"])
