r"""Lower bounds on the sliding-mode gains u_PC+ (eqs 22-23) and u_RR+ (eqs 30-31), and the
exact least amplitude beside them (`blocks.constraints.exact`).

PCA (Section 4.2). With G = [∇σ_PC,i]_active (m x h),

    u_PC+ > Σ_i max(D_i, 0) / eig_min(GᵀG)                                          (22)
    D_i = ∇σ_iᵀ(p_ref + √2/α ṗ_ref + p̈_ref/α²) + ṗ*ᵀ H_i ṗ*/α²
          − ∇σ_iᵀ(p* + (√2/α − 1/(α² K_i)) ṗ*)                                      (23)

(p* = p*_ref, α = α_PC). It follows from φ̇_i/(K_i α²) = D_i + ∇σ_iᵀ u_PC with the filter (19):
the sliding mode holds when φ̇_i < 0 for every active i.

RRS (Section 5.2). With P = Bᵀ G (n x h),

    u_RR+ > Σ_i max(F_i, 0) / eig_min(GᵀBBᵀG)                                       (30)
    F_i = (1/(α K_i) − 1) ∇σ_iᵀ q̇ + q̇ᵀ H_i q̇ / α + ∇σ_iᵀ(J†ṗ_d + B b_c)             (31)

(α = α_RR), from φ̇_i/(K_i α) = F_i + ∇σ_iᵀ B u_RR with the filter (27), in the kinematic
framework q̇ ≈ q̇_d and with J†ṗ_d, B, b_c frozen over the step, as in the paper.

Each formula is written once: `pc_terms` / `rr_terms` (eqs 23, 31) and `gram_of` act on NumPy
arrays and on CasADi symbols alike (the compiled checks of `blocks.constraints.checks` call
them on the symbols of a `ConstraintSet`), and the closed form of eqs (22)/(30) for h <= 2 is
one CasADi expression, `paper_expr`, evaluated compiled here and inlined by the compiled mode
(`symbolic_paper`). For h >= 3 the numeric path takes eig_min from LAPACK and the compiled
mode gives inf (a non-finite logged value naming the output).

Amplitude form (the pseudo-code)
--------------------------------
Eqs (21) and (29) write the action as u_SM = −k u+ with k = G 1_h (PCA) or k = Bᵀ G 1_h
(RRS, pseudo-code line 5). The pseudo-code instead applies a fixed amplitude A = ||u_SMp||₂
(||u_SMb||₂): u = −k A/||k||₂ (lines 6-7). Both are the same vector when u+ = A / ||k||₂, so
the condition u+ > bound reads

    A > bound · ||k||₂   (=: `BoundResult.amplitude_bound`).

Every result carries both: ``bound`` (on u+) and ``amplitude_bound`` (on A), and the exact
least gains of `blocks.constraints.exact`: ``exact`` (A, the pseudo-code's law) and
``exact_u_plus`` (u+, the law u = −k_S u+ of eqs 21/29). Converting by ||k|| holds only in
the region where all h are active: the other regions of the pseudo-code's law apply the same A
along their own k_S, so eq (22)/(30) in amplitude form can be below ``exact`` for h >= 3
(docs/constraints.md).
(Scaling every constraint, σ_i -> cσ_i, scales u+'s bounds by 1/c and leaves the amplitude
bounds unchanged.)

Transversality
--------------
Eqs (22)/(30) are defined only when GᵀG (GᵀBBᵀG) is nonsingular: the active gradients (their
projections on the null space of J) must be linearly independent, so h ≤ m for the PCA and
h ≤ rank B = n − m for the RRS. When that fails — h too large, an active gradient that vanishes
(||·|| ≤ ``grad_tol``), eig_min ≤ ``rtol``·eig_max (nearly dependent), or ||k|| ≤ ``grad_tol``
(the pseudo-code then switches u off, line 5/6) — the result has ``transversal=False``,
``bound = amplitude_bound = nan``, a ``reason`` and the names of the constraints involved
(``dependent``: those with a non-negligible weight in the eigenvector of eig_min), never a
huge number. The exact bound needs no inverse: it stays defined there (inf when no amplitude
holds the constraints).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import casadi as ca
import numpy as np

from blocks.compiled import CompiledFunction
from blocks.constraints.exact import exact_amplitude

__all__ = [
    "BoundResult",
    "pc_terms",
    "rr_terms",
    "gram_of",
    "paper_expr",
    "symbolic_paper",
    "GRAD_TOL",
    "RTOL",
]

#: Norm below which an active gradient, projected gradient or k counts as zero (the
#: pseudo-code's 1e-6 threshold on ||k||, lines 5/6).
GRAD_TOL = 1e-6
#: eig_min(GᵀG) <= RTOL * eig_max(GᵀG) counts as linearly dependent (angle ~ 1.4e-4 rad for
#: two unit gradients).
RTOL = 1e-8
_SQRT2 = math.sqrt(2.0)
_NAN = float("nan")


class BoundResult(NamedTuple):
    """The u+ lower bound at one instant.

    Attributes
    ----------
    bound : float
        Lower bound on u+ (eq 22 or 30); 0 with no active constraint; nan if not transversal.
    amplitude_bound : float
        Lower bound on the amplitude A = ||u_SM||₂: ``bound * k_norm`` (module docstring).
    transversal : bool
        Whether the transversality condition holds.
    names : tuple of str
        Active constraints (in the order of the gradients given).
    terms : ndarray (h,)
        D_i (eq 23) or F_i (eq 31).
    eig_min : float
        Smallest eigenvalue of GᵀG (GᵀBBᵀG); 0 with no active constraint.
    k_norm : float
        ||k||₂, k = G 1_h (Bᵀ G 1_h).
    reason : str
        Why transversality fails ("" when it holds).
    dependent : tuple of str
        Constraints involved in the failure (empty when transversal).
    exact : float
        The exact least amplitude A_exact (`blocks.constraints.exact`) of the pseudo-code's
        law: 0 with no active constraint, inf when no amplitude holds the active constraints.
    exact_u_plus : float
        The exact least u+ of the law as eqs (21)/(29) write it (u = −k_S u+), likewise;
        nan where not asked for (`PCBoundCheck` / `RRBoundCheck` without ``u_plus_form``).
    """

    bound: float
    amplitude_bound: float
    transversal: bool
    names: tuple[str, ...]
    terms: np.ndarray
    eig_min: float
    k_norm: float
    reason: str = ""
    dependent: tuple[str, ...] = ()
    exact: float = 0.0
    exact_u_plus: float = 0.0

    def holds(self, *, u_plus: float | None = None, amplitude: float | None = None,
              exact: bool = False) -> bool:
        """True if the gain exceeds its bound (u+ > bound, or A > amplitude_bound); with
        ``exact=True`` the exact bound instead (A >= exact, u+ >= exact_u_plus).

        Eqs (22)/(30): False when transversality fails. Give exactly one of ``u_plus`` and
        ``amplitude``.
        """
        if (u_plus is None) == (amplitude is None):
            raise ValueError("holds: give exactly one of u_plus and amplitude")
        if exact:
            return (u_plus >= self.exact_u_plus) if u_plus is not None else (
                amplitude >= self.exact)  # the least gain that holds: equality holds
        if not self.transversal:
            return False
        if u_plus is not None:
            return u_plus > self.bound
        return amplitude > self.amplitude_bound


def pc_terms(G: Any, curv: Any, K: Any, alpha: float, p_ref: Any, p_ref_dot: Any,
             p_ref_ddot: Any, p_star: Any, p_star_dot: Any) -> Any:
    """D_i of eq (23) for the gradient columns ``G`` (NumPy arrays or CasADi symbols).

    ``curv`` holds ṗ*ᵀ H_i ṗ*; ``K`` the K_PC,i (a scalar or one per column).
    """
    a1 = 1.0 / alpha
    a2 = a1 * a1
    w = p_ref + _SQRT2 * a1 * p_ref_dot + a2 * p_ref_ddot - p_star - _SQRT2 * a1 * p_star_dot
    return G.T @ w + a2 * (curv + (G.T @ p_star_dot) / K)


def rr_terms(G: Any, curv: Any, K: Any, alpha: float, qd: Any, base: Any) -> Any:
    """F_i of eq (31) for the gradient columns ``G`` (NumPy arrays or CasADi symbols).

    ``curv`` holds q̇ᵀ H_i q̇; ``base`` is J†ṗ_d + B b_c; ``K`` the K_RR,i.
    """
    return (1.0 / (alpha * K) - 1.0) * (G.T @ qd) + curv / alpha + G.T @ base


def gram_of(G: Any, B: Any = None) -> Any:
    """GᵀG (eq 22), or GᵀBBᵀG with the null-space basis ``B`` (eq 30)."""
    P = G if B is None else B.T @ G
    return P.T @ P


#: Failure codes of `paper_expr`, by the reason `BoundResult.reason` gives.
_REASONS = {1: "vanishing (projected) gradient", 2: "linearly dependent (projected) gradients",
            3: "||k|| <= grad_tol: the switching law outputs 0"}


def eig_closed(gram: Any) -> tuple[Any, Any]:
    """(eig_min, eig_max) of a 1x1 or 2x2 symmetric CasADi matrix in closed form."""
    a = gram[0, 0]
    if gram.shape[0] == 1:
        return a, a
    b, d = gram[0, 1], gram[1, 1]
    eig_max = 0.5 * (a + d) + ca.hypot(0.5 * (a - d), b)
    return (a * d - b * b) / eig_max, eig_max  # det / larger eigenvalue: no cancellation


def paper_expr(terms: Any, gram: Any, eig_min: Any, eig_max: Any, grad_tol: float,
               rtol: float) -> tuple[Any, Any, Any]:
    """Eq (22)/(30) as CasADi expressions: (bound on u+, failure code, ||k||).

    The failure code is 0 when transversality holds, else a key of `_REASONS` (checked in
    that order); the bound is 0 on failure.
    """
    k_norm = ca.sqrt(ca.fmax(ca.sum1(ca.sum2(gram)), 0.0))  # ||G 1||^2 = 1ᵀ GᵀG 1
    code = ca.if_else(ca.mmin(ca.diag(gram)) <= grad_tol * grad_tol, 1, ca.if_else(
        eig_min <= rtol * eig_max, 2, ca.if_else(k_norm <= grad_tol, 3, 0)))
    bound = ca.if_else(code == 0, ca.sum1(ca.fmax(terms, 0.0)) / eig_min, 0.0)
    return bound, code, k_norm


def symbolic_paper(terms: Any, gram: Any, active: Any, rank_limit: int | None,
                   grad_tol: float, rtol: float) -> tuple[Any, Any]:
    """(amplitude bound, transversal) of eqs (22)/(30) over a symbolic 0/1 active set.

    The first two active rows are picked exactly by 0/1 weights and `paper_expr` applied to
    them with `eig_closed`; with h >= 3 (and h <= ``rank_limit``) the bound is inf, which the
    compiled run reports as a non-finite logged value naming this output.
    """
    count, h = ca.cumsum(active), ca.sum1(active)
    w = [active * (count == r) for r in (1, 2)][: active.numel()]
    out: list[Any] = [ca.inf, ca.DM(0.0)]
    for size in range(len(w), 0, -1):
        t = ca.vertcat(*[ca.dot(wi, terms) for wi in w[:size]])
        g = ca.vertcat(*[ca.horzcat(*[ca.mtimes(ca.mtimes(wi.T, gram), wj) for wj in w[:size]])
                         for wi in w[:size]])
        bound, code, k_norm = paper_expr(t, g, *eig_closed(g), grad_tol, rtol)
        out = [ca.if_else(h == size, bound * k_norm, out[0]),
               ca.if_else(h == size, code == 0, out[1])]
    over = h > rank_limit if rank_limit is not None else ca.DM(0)
    return (ca.if_else(ca.logic_or(h < 0.5, over), 0.0, out[0]),
            ca.if_else(h < 0.5, 1.0, ca.if_else(over, 0.0, out[1])))


_paper_fns: dict[tuple[int, float, float], CompiledFunction] = {}


def _paper_numeric(terms: np.ndarray, gram: np.ndarray, grad_tol: float, rtol: float
                   ) -> tuple[float, int, float, float]:
    """`paper_expr` compiled for this h: (bound, code, ||k||, eig_min); eig_min and eig_max
    in closed form for h <= 2, from LAPACK above."""
    h = gram.shape[0]
    key = (h, grad_tol, rtol)
    f = _paper_fns.get(key)
    if f is None:
        t, g, e = ca.SX.sym("terms", h), ca.SX.sym("gram", h, h), ca.SX.sym("eig", 2)
        eig = eig_closed(g) if h <= 2 else (e[0], e[1])
        bound, code, k_norm = paper_expr(t, g, *eig, grad_tol, rtol)
        f = _paper_fns[key] = CompiledFunction(ca.Function(
            f"paper_bound_h{h}", [t, g, e], [bound, code, k_norm, eig[0]]))
    f.args[0][...] = terms
    f.args[1][...] = gram.reshape(-1, order="F")
    if h > 2:
        ev = np.linalg.eigvalsh(gram)
        f.args[2][...] = (ev[0], ev[-1])
    f.trigger()
    r = f.res
    return float(r[0][0]), int(r[1][0]), float(r[2][0]), float(r[3][0])


def _gains(terms: np.ndarray, gram: np.ndarray, names: tuple[str, ...], rank_limit: int | None,
           space: str, grad_tol: float, rtol: float, u_plus_form: bool = True) -> BoundResult:
    """Eqs (22)/(30) and the exact bounds from the terms D_i/F_i and the Gram matrix GᵀG
    (GᵀBBᵀG) of the active set.

    ``rank_limit`` None skips the explicit h > rank test (the eigenvalue test catches it).
    ``u_plus_form`` False leaves ``exact_u_plus`` nan (one LP less per call).
    """
    h = gram.shape[0]
    exact = exact_amplitude(terms, gram, grad_tol), (
        exact_amplitude(terms, gram, grad_tol, normalise=False) if u_plus_form else _NAN)
    if rank_limit is not None and h > rank_limit:
        k_norm = math.sqrt(max(float(gram.sum()), 0.0))
        return BoundResult(_NAN, _NAN, False, names, terms, 0.0, k_norm,
                           f"h = {h} active constraints > {rank_limit} = {space}", names, *exact)
    bound, code, k_norm, eig_min = _paper_numeric(terms, gram, grad_tol, rtol)
    if code == 0:
        return BoundResult(bound, bound * k_norm, True, names, terms, eig_min, k_norm, "", (),
                           *exact)
    bad = names
    if code == 1:
        bad = tuple(nm for i, nm in enumerate(names) if gram[i, i] <= grad_tol * grad_tol)
        eig_min = 0.0
    elif code == 2:
        w = np.abs(np.linalg.eigh(gram)[1][:, 0])
        bad = tuple(nm for nm, wi in zip(names, w, strict=True) if wi > 1e-3)
        eig_min = max(eig_min, 0.0)
    return BoundResult(_NAN, _NAN, False, names, terms, eig_min, k_norm, _REASONS[code], bad,
                       *exact)


def _rank_reason(res: BoundResult, B: np.ndarray, grad_tol: float) -> BoundResult:
    """On an RRS failure, say so when h exceeds rank B (= n − m, the degrees of redundancy)."""
    h = len(res.names)
    rank = int(np.count_nonzero(np.abs(B).sum(axis=0) > grad_tol))
    if h > rank:
        return res._replace(
            reason=f"h = {h} active constraints > {rank} = rank B (degrees of redundancy)",
            dependent=res.names)
    return res


def _empty() -> BoundResult:
    return BoundResult(0.0, 0.0, True, (), np.zeros(0), 0.0, 0.0)
