"""The two ways in to the bounds of `blocks.constraints.bounds`: arrays, and a compiled
`ConstraintSet`.

`pc_bound` / `rr_bound` take the active gradients and Hessians as arrays; `PCBoundCheck` /
`RRBoundCheck` compile the terms (eqs 23, 31) and the Gram matrix of a whole `ConstraintSet`
into one CasADi call and select the active set themselves, for the per-tick check in the PCA
and RRS switching laws (costs: docs/performance.md). Both end in the same
`blocks.constraints.bounds._gains`, and the compiled mode reads the same CasADi function
symbolically (`symbolic_terms`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import casadi as ca
import numpy as np

from blocks.compiled import CompiledFunction
from blocks.constraints.bounds import (
    GRAD_TOL,
    RTOL,
    BoundResult,
    _empty,
    _gains,
    _rank_reason,
    gram_of,
    pc_terms,
    rr_terms,
)
from blocks.constraints.constraint import ConstraintSet
from blocks.core import ParameterError

__all__ = ["pc_bound", "rr_bound", "PCBoundCheck", "RRBoundCheck"]


def _names(names: Sequence[str] | None, h: int) -> tuple[str, ...]:
    if names is None:
        return tuple(str(i) for i in range(h))
    names = tuple(names)
    if len(names) != h:
        raise ValueError(f"names has {len(names)} entries for {h} active gradients")
    return names


def _columns(grads: np.ndarray, dim: int, what: str) -> np.ndarray:
    G = np.asarray(grads, dtype=float)
    if G.ndim == 1:
        G = G.reshape(-1, 1) if G.size == dim else G.reshape(dim, -1)
    if G.ndim != 2 or G.shape[0] != dim:
        raise ValueError(f"{what}: grads must be ({dim}, h), got shape {np.shape(grads)}")
    return G


def _curv(hessians: np.ndarray | None, curvature: np.ndarray | None, v: np.ndarray, h: int,
          what: str) -> np.ndarray:
    if (hessians is None) == (curvature is None):
        raise ValueError(f"{what}: give exactly one of hessians and curvature")
    if curvature is not None:
        c = np.asarray(curvature, dtype=float).reshape(-1)
        if c.size != h:
            raise ValueError(f"{what}: curvature has {c.size} entries for {h} active gradients")
        return c
    H = np.asarray(hessians, dtype=float)
    if H.ndim == 2:
        H = H[None]
    if H.shape != (h, v.size, v.size):
        raise ValueError(f"{what}: hessians must be ({h}, {v.size}, {v.size}), got {H.shape}")
    return (H @ v) @ v


def _active(grads: np.ndarray, dim: int, names: Sequence[str] | None,
            hessians: np.ndarray | None, curvature: np.ndarray | None, v: np.ndarray,
            what: str) -> tuple[np.ndarray, tuple[str, ...], np.ndarray] | None:
    """(G, names, vᵀ H_i v) of the active constraints, checked; None when none is active."""
    G = _columns(grads, dim, what)
    h = G.shape[1]
    if h == 0:
        return None
    return G, _names(names, h), _curv(hessians, curvature, v, h, what)


def pc_bound(
    grads: np.ndarray,
    hessians: np.ndarray | None,
    K: float | np.ndarray,
    alpha: float,
    p_ref: np.ndarray,
    p_ref_dot: np.ndarray,
    p_ref_ddot: np.ndarray,
    p_star: np.ndarray,
    p_star_dot: np.ndarray,
    *,
    names: Sequence[str] | None = None,
    curvature: np.ndarray | None = None,
    grad_tol: float = GRAD_TOL,
    rtol: float = RTOL,
) -> BoundResult:
    """Lower bound on u_PC+ for the active PCA constraints, eqs (22)-(23).

    Parameters
    ----------
    grads : ndarray (m, h)
        Gradients ∇σ_PC,i(p*_ref) of the h active constraints as columns.
    hessians : ndarray (h, m, m) or None
        Their Hessians H_PC,i(p*_ref); or None and give ``curvature``.
    K : float or ndarray (h,)
        Approaching parameters K_PC,i, s.
    alpha : float
        PCA filter cutoff α_PC, rad/s (eq 19).
    p_ref, p_ref_dot, p_ref_ddot : ndarray (m,)
        Original reference and its first two time derivatives.
    p_star, p_star_dot : ndarray (m,)
        Modified reference p*_ref and its rate ṗ*_ref.
    names : sequence of str, optional
        Names of the active constraints (for reports).
    curvature : ndarray (h,), optional
        ṗ*ᵀ H_i ṗ* precomputed (`ConstraintSet.curvature`), instead of ``hessians``.
    grad_tol, rtol : float
        Transversality tolerances (`blocks.constraints.bounds`).

    Returns
    -------
    BoundResult
        ``bound`` on u_PC+ and ``amplitude_bound`` on ||u_SMp||₂; with h = 0 both are 0.
    """
    p_ref = np.asarray(p_ref, dtype=float)
    m = p_ref.size
    ps_dot = np.asarray(p_star_dot, dtype=float)
    active = _active(grads, m, names, hessians, curvature, ps_dot, "pc_bound")
    if active is None:
        return _empty()
    G, nm, curv = active
    Kf = K if isinstance(K, float) else np.asarray(K, dtype=float)
    D = pc_terms(G, curv, Kf, alpha, p_ref, *(np.asarray(v, dtype=float) for v in (
        p_ref_dot, p_ref_ddot, p_star)), ps_dot)
    return _gains(D, gram_of(G), nm, m, "m (workspace dimension)", grad_tol, rtol)


def rr_bound(
    grads: np.ndarray,
    hessians: np.ndarray | None,
    K: float | np.ndarray,
    alpha: float,
    qd: np.ndarray,
    B: np.ndarray,
    jpinv_pd_dot: np.ndarray,
    b_c: np.ndarray | None = None,
    *,
    names: Sequence[str] | None = None,
    curvature: np.ndarray | None = None,
    grad_tol: float = GRAD_TOL,
    rtol: float = RTOL,
) -> BoundResult:
    """Lower bound on u_RR+ for the active RRS constraints, eqs (30)-(31).

    Parameters
    ----------
    grads : ndarray (n, h)
        Gradients ∇σ_RR,i(q) of the h active constraints as columns (q enters only
        through them and the Hessians).
    hessians : ndarray (h, n, n) or None
        Their Hessians H_RR,i(q); or None and give ``curvature``.
    K : float or ndarray (h,)
        Approaching parameters K_RR,i, s.
    alpha : float
        RRS filter cutoff α_RR, rad/s (eq 27).
    qd : ndarray (n,)
        Joint velocities q̇.
    B : ndarray (n, n)
        Null-space basis of J (eq 5): first n − m columns orthonormal, the rest zero.
    jpinv_pd_dot : ndarray (n,)
        The base solution J†(q) ṗ_d.
    b_c : ndarray (n,), optional
        Classical RRS performance vector (zero in Section 7.3 ii).
    names, curvature, grad_tol, rtol
        As in `pc_bound`; ``curvature`` = q̇ᵀ H_i q̇.

    Returns
    -------
    BoundResult
        ``bound`` on u_RR+ and ``amplitude_bound`` on ||u_SMb||₂; with h = 0 both are 0.
    """
    qd = np.asarray(qd, dtype=float)
    n = qd.size
    active = _active(grads, n, names, hessians, curvature, qd, "rr_bound")
    if active is None:
        return _empty()
    G, nm, curv = active
    B = np.asarray(B, dtype=float)
    if B.shape != (n, n):
        raise ValueError(f"rr_bound: B must be ({n}, {n}), got {B.shape}")
    base = np.asarray(jpinv_pd_dot, dtype=float)
    if b_c is not None:
        base = base + B @ np.asarray(b_c, dtype=float)
    Kf = K if isinstance(K, float) else np.asarray(K, dtype=float)
    F = rr_terms(G, curv, Kf, alpha, qd, base)
    res = _gains(F, gram_of(G, B), nm, None, "", grad_tol, rtol)
    return res if res.transversal else _rank_reason(res, B, grad_tol)


# ------------------------------------------------------------- compiled, from a ConstraintSet
class _SetCheck:
    """Shared part of the compiled checks: active-set selection with cached names/indices."""

    def __init__(self, cset: ConstraintSet, alpha: float, what: str, grad_tol: float,
                 rtol: float, u_plus_form: bool) -> None:
        alpha = float(alpha)
        if not (math.isfinite(alpha) and alpha > 0):
            raise ParameterError(f"{what}: parameter 'alpha' must be finite and > 0, got {alpha}")
        self.cset, self.alpha = cset, alpha
        self.grad_tol, self.rtol = float(grad_tol), float(rtol)
        self.u_plus_form = bool(u_plus_form)
        self._cache: dict[bytes, tuple[np.ndarray, tuple[str, ...]]] = {}
        self._f: CompiledFunction

    def _compile(self, kind: str, rate: ca.SX, args: dict[str, ca.SX],
                 terms: Callable[[ca.SX], ca.SX], gram: ca.SX, term_name: str) -> None:
        """Compile ``[terms(curvature), gram, φ(x, rate) >= 0]`` of the set's constraints into
        one CasADi function of ``args`` (name -> symbol, in call order), curvature = rateᵀ H_i
        rate."""
        cset = self.cset
        curv = ca.vertcat(*[ca.bilin(H, rate, rate) for H in cset.hessians_sx])
        self._f = CompiledFunction(ca.Function(
            f"{cset.name}_{kind}_bound", list(args.values()),
            [terms(curv), gram, cset.phi_sx(rate) >= 0],
            list(args), [term_name, "gram", "active"],
        ))
        g = self._f.res[1]
        N = cset.N
        self._gram = g.reshape((N, N)) if g.ndim == 1 else g  # N = 1: a 1-vector

    def symbolic_terms(self, *args: Any) -> tuple[Any, ...]:
        """The compiled function's CasADi expressions (the terms, the Gram matrix, φ) of
        symbolic arguments, in the order of the compiled function's inputs: (q, q̇, B,
        J†ṗ_d, b_c) for `RRBoundCheck`, as its ``__call__``; (p*, ṗ*, p_ref, ṗ_ref, p̈_ref)
        for `PCBoundCheck`, p* first, unlike its ``__call__``. The switching laws' symbolic
        forms call this, so both paths evaluate one function."""
        return self._f(*args)

    def _select(self, active01: np.ndarray) -> tuple[np.ndarray, tuple[str, ...]] | None:
        """(indices, names) of the active constraints from the 0/1 output, cached per set."""
        key = active01.tobytes()
        hit = self._cache.get(key)
        if hit is None:
            mask = active01 > 0.5
            hit = self._cache[key] = (np.flatnonzero(mask), self.cset.active_names(mask))
        return hit if hit[0].size else None

    def _bound(self, m: int | None, what: str) -> BoundResult:
        """`_gains` of the constraints the last call found active (from its terms and Gram
        matrix); ``m``, ``what``: the bound on the number of active constraints, if any."""
        terms, _, act = self._f.res
        sel = self._select(act)
        if sel is None:
            return _empty()
        idx, names = sel
        gram = self._gram
        gsub = gram.take(idx, 0).take(idx, 1) if idx.size < self.cset.N else gram
        return _gains(terms.take(idx), gsub, names, m, what, self.grad_tol, self.rtol,
                      self.u_plus_form)


class PCBoundCheck(_SetCheck):
    """Eqs (22)-(23) for the PCA constraints of a `ConstraintSet`, compiled once.

    One CasADi call gives D_i, the Gram matrix ∇σᵀ∇σ and φ for all N constraints; the active
    set (φ_i(p*, ṗ*) ≥ 0, as the switching law (20) sees it) is then selected.

    Parameters
    ----------
    cset : ConstraintSet
        PCA constraints on p*_ref (e.g. `diagrams.cases.section7.constraints.pca_canvas`).
    alpha : float
        α_PC, rad/s.
    grad_tol, rtol : float
        Transversality tolerances (`blocks.constraints.bounds`).
    u_plus_form : bool
        Also solve the exact bound's u+ form (``exact_u_plus``; else nan): one LP more.

    Examples
    --------
    >>> from diagrams.cases.section7.constraints import pca_canvas
    >>> check = PCBoundCheck(pca_canvas(), alpha=20.0)
    >>> r = check([0.78, 0.1, 0], [0, 0.5, 0], [0, 0, 0], [0.78, 0.06, 0], [0, 0.5, 0])
    >>> r.names, round(r.amplitude_bound, 6), r.holds(amplitude=0.15)
    (('a',), 0.081667, True)
    """

    def __init__(self, cset: ConstraintSet, alpha: float, grad_tol: float = GRAD_TOL,
                 rtol: float = RTOL, u_plus_form: bool = False) -> None:
        super().__init__(cset, alpha, "PCBoundCheck", grad_tol, rtol, u_plus_form)
        n = cset.n
        ps, psd = cset.x, ca.SX.sym("p_star_dot", n)
        pr, prd, prdd = (ca.SX.sym(nm, n) for nm in ("p_ref", "p_ref_dot", "p_ref_ddot"))
        G = cset.grad_sx
        self._compile(
            "pc", psd,
            {"p_star": ps, "p_star_dot": psd, "p_ref": pr, "p_ref_dot": prd, "p_ref_ddot": prdd},
            lambda curv: pc_terms(G, curv, ca.DM(cset.K), self.alpha, pr, prd, prdd, ps, psd),
            gram_of(G), "D")

    def __call__(self, p_ref: np.ndarray, p_ref_dot: np.ndarray, p_ref_ddot: np.ndarray,
                 p_star: np.ndarray, p_star_dot: np.ndarray) -> BoundResult:
        """The bound for the constraints active at (p*_ref, ṗ*_ref); see `pc_bound`."""
        f = self._f
        args = f.args
        args[0][...] = p_star
        args[1][...] = p_star_dot
        args[2][...] = p_ref
        args[3][...] = p_ref_dot
        args[4][...] = p_ref_ddot
        f.trigger()
        return self._bound(self.cset.n, "m (workspace dimension)")


class RRBoundCheck(_SetCheck):
    """Eqs (30)-(31) for the RRS constraints of a `ConstraintSet`, compiled once.

    One CasADi call gives F_i, the Gram matrix ∇σᵀBBᵀ∇σ and φ for all N constraints; the
    active set is φ_i(q, q̇) ≥ 0, as the switching law (28) sees it.

    Parameters
    ----------
    cset : ConstraintSet
        RRS constraints on q (e.g. `diagrams.cases.section7.constraints.rrs_constraints`).
    alpha : float
        α_RR, rad/s.
    grad_tol, rtol, u_plus_form
        As in `PCBoundCheck`.
    """

    def __init__(self, cset: ConstraintSet, alpha: float, grad_tol: float = GRAD_TOL,
                 rtol: float = RTOL, u_plus_form: bool = False) -> None:
        super().__init__(cset, alpha, "RRBoundCheck", grad_tol, rtol, u_plus_form)
        n = cset.n
        q, qd = cset.x, ca.SX.sym("qd", n)
        B = ca.SX.sym("B", n, n)
        jp, bc = ca.SX.sym("jpinv_pd_dot", n), ca.SX.sym("b_c", n)
        G = cset.grad_sx
        self._compile(
            "rr", qd, {"q": q, "qd": qd, "B": B, "jpinv_pd_dot": jp, "b_c": bc},
            lambda curv: rr_terms(G, curv, ca.DM(cset.K), self.alpha, qd, jp + B @ bc),
            gram_of(G, B), "F")
        self._B = self._f.args[2].reshape((n, n), order="F")  # view: write B in place

    def __call__(self, q: np.ndarray, qd: np.ndarray, B: np.ndarray,
                 jpinv_pd_dot: np.ndarray, b_c: np.ndarray | None = None) -> BoundResult:
        """The bound for the constraints active at (q, q̇); see `rr_bound`."""
        f = self._f
        args = f.args
        args[0][...] = q
        args[1][...] = qd
        self._B[...] = B
        args[3][...] = jpinv_pd_dot
        args[4][...] = 0.0 if b_c is None else b_c
        f.trigger()
        res = self._bound(None, "")
        return res if res.transversal else _rank_reason(res, np.asarray(B), self.grad_tol)
