r"""The least switching amplitude for which the sliding regime on the active constraints exists.

Derivation: docs/constraints.md ("The exact bound"). With the h active constraints A, their
terms d (D_i of eq 23 or F_i of eq 31) and Gram matrix Γ (GᵀG or GᵀBBᵀG), the switching law
applies in the region S ⊆ A (φ_i ≥ 0 exactly for i in S) the action u = −A k_S/‖k_S‖,
k_S = G_S 1_S (Bᵀ G_S 1_S), so that φ̇_i ∝ d_i − A c_{S,i} with

    c_S = Γ[:, S] 1_S / ‖k_S‖,     ‖k_S‖² = 1_Sᵀ Γ[S, S] 1_S.

The constraints can all be held at the corner where the h boundaries meet iff some Filippov
convex combination of the 2^h fields (S = ∅ included, c_∅ = 0) has every φ̇_i ≤ 0, i.e.
the least amplitude is the linear programme

    A_exact = min Σ_S ν_S   subject to   Σ_S ν_S c_S ≥ d,  ν ≥ 0.                     (X)

Regions whose ‖k_S‖ ≤ ``grad_tol`` get u = 0 from the law (pseudo-code lines 5-6): their
column is 0. An infeasible (X) means that no amplitude holds the constraints: ``inf``.

`exact_expr` writes the closed form of (X) for h ≤ 3 once, as a CasADi expression: the
minimum over the basic solutions of [C, −I] x = d (Cramer's rule on every choice of h of the
2^h − 1 + h columns), which is the LP's optimum whenever the LP is feasible (the cost is
bounded below by 0). For 4 ≤ h ≤ `LP_MAX_H` (6) the closed form would be too large
(C(19, 4) = 3 876 bases for h = 4); (X) is then solved by the simplex method of
`blocks.constraints.exact_lp`, also a CasADi Function. The numeric path evaluates either
compiled per h (`exact_amplitude`); the compiled mode and the exported FMU inline them on a
symbolic active set (`symbolic_exact`). Where the compiled form cannot answer — more than
`LP_MAX_H` active constraints, or a simplex that did not finish its steps — it says so: the
feasibility output is `UNAVAILABLE` (−1), never a number taken for the bound; the numeric
path answers those with HiGHS (`scipy.optimize.linprog`).
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import casadi as ca
import numpy as np

from blocks.compiled import CompiledFunction
from blocks.constraints.exact_lp import LP_MAX_H, lp_function, lp_when, subsets, switched_expr

__all__ = ["CLOSED_FORM_MAX_H", "LP_MAX_H", "UNAVAILABLE", "exact_expr", "exact_amplitude",
           "exact_amplitude_highs", "exact_function", "switched_columns", "symbolic_exact"]

#: Largest number of active constraints whose LP (X) is solved in closed form.
CLOSED_FORM_MAX_H = 3
#: The compiled form's feasibility output where it cannot answer (`symbolic_exact`).
UNAVAILABLE = -1.0
#: A basis counts as singular when |det| <= DET_RTOL times the product of its column norms.
DET_RTOL = 1e-12
#: A basic solution counts as feasible when every entry is >= −FEAS_RTOL (1 + Σ|x|).
FEAS_RTOL = 1e-10


def _det(m: list[list[Any]]) -> Any:
    """Determinant of a 1x1, 2x2 or 3x3 matrix given as rows (any scalar type)."""
    if len(m) == 1:
        return m[0][0]
    if len(m) == 2:
        return m[0][0] * m[1][1] - m[0][1] * m[1][0]
    return (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]))


def exact_expr(terms: Any, gram: Any, grad_tol: float, normalise: bool = True
               ) -> tuple[Any, Any]:
    """(A_exact, feasible) of the LP (X) as CasADi expressions, for h = len(terms) <= 3.

    With ``normalise=False`` the columns are Γ[:, S] 1_S (not divided by ‖k_S‖): the LP of the
    law as eqs (21)/(29) write it, u = −k_S u+, whose optimum is the least u+ (u+ form).

    Parameters
    ----------
    terms : casadi.SX (h,)
        D_i (eq 23) or F_i (eq 31) of the active constraints.
    gram : casadi.SX (h, h)
        Their Gram matrix GᵀG (eq 22) or GᵀBBᵀG (eq 30).
    grad_tol : float
        ‖k_S‖ at or below which the region's action is 0 (pseudo-code lines 5-6).

    Returns
    -------
    (amplitude, feasible)
        The least amplitude (0 when every term is <= 0; inf when infeasible) and 1/0.
    """
    h = terms.numel()
    if not 1 <= h <= CLOSED_FORM_MAX_H:
        raise ValueError(f"exact_expr: closed form for 1 <= h <= {CLOSED_FORM_MAX_H}, got {h}")
    cols: list[list[Any]] = switched_expr(gram, grad_tol, normalise)
    n_nu = len(cols)
    cols += [[-1.0 if r == j else 0.0 for r in range(h)] for j in range(h)]  # slacks
    norms = [ca.sqrt(sum(c[r] * c[r] for r in range(h))) if j < n_nu else 1.0
             for j, c in enumerate(cols)]
    d = [terms[i] for i in range(h)]
    best: Any = ca.inf
    for basis in itertools.combinations(range(len(cols)), h):
        rows = [[cols[j][r] for j in basis] for r in range(h)]
        det = _det(rows)
        scale = DET_RTOL
        for j in basis:
            scale = scale * norms[j]
        safe = ca.if_else(ca.fabs(det) > scale, det, 1.0)
        x = []
        for pos in range(h):
            rep = [[d[r] if c == pos else rows[r][c] for c in range(h)] for r in range(h)]
            x.append(_det(rep) / safe)
        size = 1.0 + sum(ca.fabs(xi) for xi in x)
        ok = ca.fabs(det) > scale
        for xi in x:
            ok = ca.logic_and(ok, xi >= -FEAS_RTOL * size)
        cost = sum((xi for xi, j in zip(x, basis, strict=True) if j < n_nu), ca.SX(0.0))
        best = ca.fmin(best, ca.if_else(ok, cost, ca.inf))
    feasible = best < ca.inf
    return ca.if_else(feasible, ca.fmax(best, 0.0), ca.inf), feasible


_compiled: dict[tuple[int, float, bool], CompiledFunction] = {}


def _function(h: int, grad_tol: float, normalise: bool) -> CompiledFunction:
    """(X) for h active constraints, compiled: the closed form (h <= 3), else the simplex."""
    key = (h, grad_tol, normalise)
    f = _compiled.get(key)
    if f is None:
        if h > CLOSED_FORM_MAX_H:
            f = _compiled[key] = CompiledFunction(lp_function(h, grad_tol, normalise), jit=True)
            return f
        t, g = ca.SX.sym("terms", h), ca.SX.sym("gram", h, h)
        amp, feas = exact_expr(t, g, grad_tol, normalise)
        f = _compiled[key] = CompiledFunction(
            ca.Function(f"exact_lp_h{h}{'' if normalise else '_u_plus'}", [t, g],
                        [amp, feas, ca.DM(1.0)], ["terms", "gram"],
                        ["amplitude", "feasible", "solved"]))
    return f


def switched_columns(gram: np.ndarray, grad_tol: float, normalise: bool = True) -> np.ndarray:
    """The columns c_S of (X), one per non-empty subset S (`subsets` order), as (h, 2^h − 1);
    not divided by ‖k_S‖ with ``normalise=False`` (`exact_expr`)."""
    gram = np.asarray(gram, dtype=float)
    h = gram.shape[0]
    out = np.zeros((h, 2**h - 1))
    for j, s in enumerate(subsets(h)):
        idx = list(s)
        kn = math.sqrt(max(float(gram[np.ix_(idx, idx)].sum()), 0.0))
        if kn > grad_tol:
            out[:, j] = gram[:, idx].sum(axis=1) / (kn if normalise else 1.0)
    return out


def exact_amplitude_highs(terms: np.ndarray, gram: np.ndarray, grad_tol: float,
                          normalise: bool = True) -> float:
    """A_exact of (X) by HiGHS (`scipy.optimize.linprog`), any h; inf when infeasible."""
    from scipy.optimize import linprog

    terms = np.asarray(terms, dtype=float).reshape(-1)
    if terms.size == 0 or (terms <= 0.0).all():
        return 0.0
    C = switched_columns(gram, grad_tol, normalise)
    res = linprog(np.ones(C.shape[1]), A_ub=-C, b_ub=-terms, bounds=(0, None), method="highs")
    if res.status == 2:
        return math.inf
    if res.status != 0:
        raise RuntimeError(f"exact bound: HiGHS failed ({res.message})")
    return max(float(res.fun), 0.0)


def exact_amplitude(terms: np.ndarray, gram: np.ndarray, grad_tol: float,
                    normalise: bool = True) -> float:
    """A_exact of (X) for the active set with these ``terms`` and ``gram`` (inf: infeasible);
    the least u+ with ``normalise=False`` (`exact_expr`).

    h <= `CLOSED_FORM_MAX_H`: the compiled closed form `exact_expr`; up to `LP_MAX_H`: the
    compiled simplex (`blocks.constraints.exact_lp`), HiGHS if it did not finish; larger h:
    HiGHS.
    """
    h = len(terms)
    if h == 0:
        return 0.0
    if h > LP_MAX_H:
        return exact_amplitude_highs(terms, gram, grad_tol, normalise)
    f = _function(h, grad_tol, normalise)
    f.args[0][...] = terms
    f.args[1][...] = np.asarray(gram).reshape(-1, order="F")
    f.trigger()
    if f.res[2][0] < 0.5:  # the simplex did not finish its steps (never seen: exact_lp)
        return exact_amplitude_highs(terms, gram, grad_tol, normalise)
    return float(f.res[0][0]) if f.res[1][0] > 0.5 else math.inf


def symbolic_exact(terms: Any, gram: Any, active: Any, grad_tol: float) -> tuple[Any, Any]:
    """(A_exact, feasible) over a symbolic 0/1 active set of all N constraints (compiled mode).

    The first h <= `LP_MAX_H` active rows are picked by 0/1 weights; h <= 3 takes
    `exact_expr`, 4 <= h <= `LP_MAX_H` the simplex (run only at a tick with that h,
    `blocks.constraints.exact_lp.lp_when`). With none active the amplitude is 0. ``feasible``
    is 1 or 0 (no amplitude holds), or `UNAVAILABLE` with more than `LP_MAX_H` active or a
    simplex that did not finish (the amplitude is then 0 and means nothing).

    The expressions are those of `exact_function` (N, ``grad_tol``) called on the arguments:
    built once, then loaded from the cache (`blocks.symbolic_cache`).
    """
    amp, feas = exact_function(active.numel(), grad_tol).call([terms, gram, active])
    return amp, feas


def exact_function(n: int, grad_tol: float) -> ca.Function:
    """``(terms (n,), gram (n, n), active (n,)) -> (A_exact, feasible)``: `symbolic_exact` as
    an SX Function of n constraints, kept on disk (`blocks.symbolic_cache.kept_function`: its
    building takes about 0.5 s of Python per law)."""
    from blocks.symbolic_cache import kept_function

    def build() -> ca.Function:
        t, g, a = ca.SX.sym("terms", n), ca.SX.sym("gram", n, n), ca.SX.sym("active", n)
        return ca.Function(f"exact_n{n}", [t, g, a], list(_symbolic_exact(t, g, a, grad_tol)),
                           ["terms", "gram", "active"], ["amplitude", "feasible"])
    return kept_function(f"exact_n{n}", [__name__, "blocks.constraints.exact_lp"],
                         (n, float(grad_tol)), build)


def _symbolic_exact(terms: Any, gram: Any, active: Any, grad_tol: float) -> tuple[Any, Any]:
    """`symbolic_exact` written out on the given expressions."""
    N = active.numel()
    count = ca.cumsum(active)
    h = ca.sum1(active)
    W = ca.horzcat(*[active * (count == r) for r in range(1, min(N, LP_MAX_H) + 1)]).T
    t_all, g_all = ca.mtimes(W, terms), ca.mtimes(ca.mtimes(W, gram), W.T)  # 0/1 picks: exact
    amp: Any = ca.DM(0.0)
    feas: Any = ca.DM(UNAVAILABLE)
    for size in range(W.shape[0], 0, -1):
        t, g = t_all[:size], g_all[:size, :size]
        if size <= CLOSED_FORM_MAX_H:
            a_s, f_s = exact_expr(t, g, grad_tol)
        else:
            a_s, f_s, done = lp_when(size, grad_tol).call([h == size, t, g], False, True)
            f_s = ca.if_else(done > 0.5, f_s, UNAVAILABLE)
            a_s = ca.if_else(done > 0.5, a_s, 0.0)
        amp = ca.if_else(h == size, a_s, amp)
        feas = ca.if_else(h == size, f_s, feas)
    return ca.if_else(h < 0.5, 0.0, amp), ca.if_else(h < 0.5, 1.0, feas)
