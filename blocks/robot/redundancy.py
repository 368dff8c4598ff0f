"""Eq (5) helpers: right pseudo-inverse ``J† = Jᵀ(J Jᵀ)⁻¹`` and a continuous null-space basis B.

``q̇_d = J†(q) ṗ_d + B(q) b`` (eq 5), where B is n x n: its first ``n − m`` columns are an
orthonormal basis of null(J), its last ``m`` columns are zero.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from typing import Any

import casadi as ca
import numpy as np

from ..checks import ParameterError, check_nonnegative, check_size
from ..compiled import CompiledFunction

__all__ = ["NullSpaceBasis", "pseudo_inverse", "svd_null_basis"]


def pseudo_inverse(J: np.ndarray) -> np.ndarray:
    """Right pseudo-inverse ``J† = Jᵀ (J Jᵀ)⁻¹`` of a full-row-rank m x n matrix (eq 5)."""
    J = np.asarray(J, dtype=float)
    return np.linalg.solve(J @ J.T, J).T


def svd_null_basis(J: np.ndarray) -> np.ndarray:
    """Orthonormal basis (n x (n−m)) of null(J) from the SVD: the last right singular vectors."""
    J = np.asarray(J, dtype=float)
    m = J.shape[0]
    return np.linalg.svd(J, full_matrices=True)[2][m:].T.copy()


def _fmt(q: Sequence[float] | np.ndarray | None) -> str:
    if q is None:
        return "q not given"
    return "q = " + np.array2string(np.asarray(q, dtype=float), precision=4, separator=", ")


#: Newton-Schulz steps of the general tick. One tick turns null(J) by an angle theta of
#: ~|q̇| T (5e-4 rad at 1 rad/s and T = 0.5 ms), so N B_prev has singular values
#: ~1 − theta²/2 and each step squares that error (x 3/2): three steps reach rounding from
#: any error below ~1e-3; beyond, the residual check hands the tick to the SVD.
NEWTON_SCHULZ_STEPS = 3
#: Largest |XᵀX − I| accepted from the Newton-Schulz steps (else: SVD polar factor).
NS_RESIDUAL = 1e-13


def _inv_sqrt_2x2(S: ca.SX) -> ca.SX:
    """``S^(-1/2)`` of a 2x2 SPD matrix in closed form."""
    det_s = S[0, 0] * S[1, 1] - S[0, 1] * S[1, 0]
    s = ca.sqrt(det_s)
    t = ca.sqrt(S[0, 0] + S[1, 1] + 2 * s)
    R = (S + s * ca.SX.eye(2)) / t  # sqrt(S)
    return ca.vertcat(ca.horzcat(R[1, 1], -R[0, 1]), ca.horzcat(-R[1, 0], R[0, 0])) / (
        R[0, 0] * R[1, 1] - R[0, 1] * R[1, 0]
    )


def _build_step(m: int, n: int, method: str = "closed") -> ca.Function:
    """One tick of the basis tracking as one CasADi function (see NullSpaceBasis).

    ``method`` "closed": the polar factor ``A (AᵀA)^(-1/2)`` in closed form (n − m in {1, 2});
    "newton_schulz": `NEWTON_SCHULZ_STEPS` steps ``X <- X (3I − XᵀX)/2`` from ``X = A``
    (any n − m), whose residual ``max|XᵀX − I|`` is the fourth diagnostic.
    """
    k = n - m
    J = ca.SX.sym("J", m, n)
    Bp = ca.SX.sym("B_prev", n, k)
    JJt = ca.mtimes(J, J.T)
    pinv = ca.mtimes(J.T, ca.inv(JJt))
    N = ca.SX.eye(n) - ca.mtimes(pinv, J)
    A = ca.mtimes(N, Bp)
    S = ca.mtimes(A.T, A)
    if k == 1:
        det_s = S[0, 0]
    elif k == 2:
        det_s = S[0, 0] * S[1, 1] - S[0, 1] * S[1, 0]
    else:
        det_s = ca.det(S)
    if method == "newton_schulz":
        B = A
        for _ in range(NEWTON_SCHULZ_STEPS):
            B = 0.5 * ca.mtimes(B, 3 * ca.SX.eye(k) - ca.mtimes(B.T, B))
        residual = ca.mmax(ca.fabs(ca.mtimes(B.T, B) - ca.SX.eye(k)))
    elif k == 1:
        B, residual = A / ca.sqrt(det_s), ca.SX(0.0)
    elif k == 2:
        B, residual = ca.mtimes(A, _inv_sqrt_2x2(S)), ca.SX(0.0)
    else:
        raise ValueError(f"_build_step: no closed form for n - m = {k}")
    # lower bound on lambda_min(J J^T) = sigma_min^2 from det and trace (AM-GM on the others)
    det_j = ca.det(JJt)
    tr = ca.trace(JJt)
    lam_lb = det_j * (m - 1) ** (m - 1) / tr ** (m - 1) if m > 1 else det_j
    # one scalar that is finite iff every entry of J† and B is (NaN/inf propagate)
    check = ca.sum1(ca.sum2(pinv)) + ca.sum1(ca.sum2(B))
    return ca.Function("nullbasis_step", [J, Bp],
                       [pinv, B, ca.vertcat(lam_lb, det_s, check, residual)],
                       ["J", "B_prev"], ["J_pinv", "B", "diag"])


class NullSpaceBasis:
    """The pseudo-inverse and a null-space basis B(q) of eq (5) that varies continuously.

    The paper (Section 2.2) takes the null-space basis from the SVD of J. That basis is only
    defined up to an orthogonal transformation inside null(J) (signs, and any rotation when
    ``n − m >= 2``), and LAPACK may return a different one at the next tick for a nearly
    equal J. The RRS (eqs 26-29) low-pass filters a signal ``f_RR`` expressed in B's
    coordinates (``q̇_d ∋ B f_RR``), so a basis that jumps between ticks would turn the
    filtered, continuous ``f_RR`` into a discontinuous joint velocity. Hence:

    - the first call (or after `reset`) returns the SVD basis;
    - each later call returns the orthonormal basis of null(J(q)) *closest* to the previous
      one in the Frobenius norm (orthogonal Procrustes): with ``N = I − J†J`` the projector
      on null(J) and ``A = N B_prev``, the answer is the polar factor
      ``A (AᵀA)^(-1/2)``. It spans null(J) exactly, is orthonormal to rounding, never
      accumulates drift (it is recomputed from J each tick), and equals ``B_prev`` when J
      has not changed.

    The tick is one CasADi function called through its bound buffers. For ``n − m`` in
    {1, 2} (the PUMA task has 2) the polar factor is in closed form (2x2 inverse square root;
    the cost per tick: docs/performance.md). For any ``n − m`` (the Panda task has
    3) it is `NEWTON_SCHULZ_STEPS` Newton-Schulz steps ``X <- X (3I − XᵀX)/2`` from
    ``X = A``, which converge quadratically to the same polar factor because ``A`` is within
    rounding-to-1e-7 of orthonormal from one tick to the next; if the residual
    ``max|XᵀX − I|`` is above `NS_RESIDUAL` (a large step, the first tick after a jump) that
    tick takes the SVD polar factor ``U Vᵀ`` of ``A = U S Vᵀ`` in NumPy (slower), which is
    also the ``backend="numpy"`` path.

    Singularity: ``J`` is near-singular when its smallest singular value is below
    ``sigma_min``. The tick computes a cheap lower bound ``λ_min(JJᵀ) ≥ det(JJᵀ)
    ((m−1)/tr(JJᵀ))^(m−1)``; only when it is below ``sigma_min²`` is the exact value
    computed, and if that is below too, `warnings.warn` names q and ``sigma_min``. A result
    that is not finite raises `numpy.linalg.LinAlgError` naming q (never a silent NaN). If
    null(J) turned by ~90° within one call (``AᵀA`` singular), the basis restarts from the
    SVD with a warning.

    Parameters
    ----------
    n, m : int
        Joints and task coordinates, ``n > m``.
    sigma_min : float
        Singular-value threshold for the near-singularity warning.
    backend : {"auto", "newton_schulz", "numpy"}
        "auto": the closed form when ``n − m <= 2``, else Newton-Schulz; "newton_schulz"
        for any ``n − m``; "numpy" the SVD polar factor (all agree to rounding).
    native : bool or None
        C-compile the CasADi tick (`blocks.compiled.jit_compile`).

    Attributes
    ----------
    previous : ndarray (n, n − m) or None
        The basis of the last stateful call (``__call__``), or None before the first.
    """

    def __init__(
        self, n: int, m: int, sigma_min: float = 1e-3, backend: str = "auto",
        native: bool | None = None,
    ) -> None:
        n, m = check_size("NullSpaceBasis", "n", n), check_size("NullSpaceBasis", "m", m)
        if not (0 < m < n):
            raise ParameterError(f"NullSpaceBasis: parameters 'n', 'm': needs 0 < m < n, "
                                 f"got n={n}, m={m}")
        sigma_min = check_nonnegative("NullSpaceBasis", "sigma_min", sigma_min)
        self.n, self.m, self.k = n, m, n - m
        self.sigma_min = sigma_min
        self.previous: np.ndarray | None = None
        if not isinstance(backend, str) or backend not in ("auto", "newton_schulz", "numpy"):
            raise ParameterError(f"NullSpaceBasis: parameter 'backend': backend must be 'auto', "
                                 f"'newton_schulz' or 'numpy', got {backend!r}")
        if backend == "auto":
            backend = "closed" if self.k <= 2 else "newton_schulz"
        self.backend = backend
        self._step = None
        if backend != "numpy":
            self._step = CompiledFunction(_build_step(m, n, backend), jit=native)
            # column-major views of the bound input buffers
            self._J_arg = self._step.args[0].reshape((m, n), order="F")
            self._B_arg = self._step.args[1].reshape((n, self.k), order="F")
        self._eye = np.eye(n)

    def symbolic_step(self, J: Any, previous: Any) -> tuple[Any, Any, Any]:
        """The tick's CasADi expressions (J†, B, diagnostics) of a symbolic J (m x n) and
        previous basis (n x (n − m)), from the same function as the numeric tick (the
        ``backend="numpy"`` basis has none: then the closed form or Newton-Schulz)."""
        if self._step is not None:
            return self._step(J, previous)
        return _build_step(self.m, self.n, "closed" if self.k <= 2 else "newton_schulz")(
            J, previous)

    def reset(self) -> None:
        """Forget the previous basis: the next call returns the SVD basis."""
        self.previous = None

    def _check_sigma(self, J: np.ndarray, lam_lb: float,
                     q: Sequence[float] | np.ndarray | None) -> float | None:
        if lam_lb >= self.sigma_min**2:  # also False for NaN: then the exact check runs
            return None
        smin = float(np.linalg.svd(J, compute_uv=False)[-1])
        if smin < self.sigma_min:
            warnings.warn(
                f"NullSpaceBasis: near-singular Jacobian at {_fmt(q)}: sigma_min = {smin:.3e} "
                f"< threshold {self.sigma_min:.3e}; J† and B are ill-conditioned",
                RuntimeWarning, stacklevel=4,
            )
        return smin

    def _turned(self, q: Sequence[float] | np.ndarray | None) -> None:
        warnings.warn(f"NullSpaceBasis: null(J) turned ~90 deg in one step at {_fmt(q)}; "
                      "restarting from the SVD basis", RuntimeWarning, stacklevel=4)

    def _compiled_tick(self, J: np.ndarray, previous: np.ndarray | None,
                       q: Sequence[float] | np.ndarray | None) -> tuple | None:
        """The CasADi tick; None when Newton-Schulz has not converged (then: `_numpy_tick`)."""
        restart = previous is None
        self._J_arg[:] = J
        self._B_arg[:] = svd_null_basis(J) if restart else previous
        self._step.trigger()
        pinv, Bk, diag = self._step.res
        lam_lb, det_s, check, residual = diag
        if not restart and not det_s > 1e-6:
            self._turned(q)
            return self._compiled_tick(J, None, q)
        if math.isfinite(check) and not residual <= NS_RESIDUAL:
            return None
        return pinv, Bk, self._check_sigma(J, lam_lb, q), math.isfinite(check)

    def _numpy_tick(self, J: np.ndarray, previous: np.ndarray | None,
                    q: Sequence[float] | np.ndarray | None) -> tuple:
        """The NumPy tick: J† by a linear solve, B as the SVD polar factor of N B_prev."""
        JJt = J @ J.T
        m = self.m
        lam_lb = np.linalg.det(JJt) * (m - 1) ** (m - 1) / np.trace(JJt) ** (m - 1)
        smin = self._check_sigma(J, float(lam_lb), q)
        try:
            pinv = np.linalg.solve(JJt, J).T
        except np.linalg.LinAlgError:
            pinv = np.full((self.n, self.m), np.nan)  # reported by the caller with q
        if previous is None:
            Bk = svd_null_basis(J)
        else:
            A = (self._eye - pinv @ J) @ previous
            if not math.isfinite(A.sum()):
                A = np.full_like(previous, np.nan)
            U, s, Vt = np.linalg.svd(A, full_matrices=False)
            if not s[-1] > 1e-3:
                self._turned(q)
                return self._numpy_tick(J, None, q)
            Bk = U @ Vt
        return pinv, Bk, smin, math.isfinite(pinv.sum() + Bk.sum())

    def basis(
        self,
        J: np.ndarray,
        previous: np.ndarray | None = None,
        q: Sequence[float] | np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Pure form: ``(J†, B)`` for Jacobian ``J`` given the previous basis.

        Parameters
        ----------
        J : ndarray (m, n)
            The task Jacobian at ``q``.
        previous : ndarray (n, n − m), optional
            The previous basis (first n − m columns of the previous B); None for the SVD basis.
        q : array_like, optional
            The configuration, only for messages.

        Returns
        -------
        J_pinv : ndarray (n, m)
        B : ndarray (n, n)
            First n − m columns: the basis; last m columns: zero.
        """
        J = np.asarray(J, dtype=float)
        if J.shape != (self.m, self.n):
            raise ValueError(f"NullSpaceBasis: J must be {self.m}x{self.n}, got {J.shape}")
        if previous is not None:
            previous = np.asarray(previous, dtype=float)
            if previous.shape != (self.n, self.k):
                raise ValueError(f"NullSpaceBasis: previous basis must be {self.n}x{self.k}, "
                                 f"got {previous.shape}")
        ticked = self._compiled_tick(J, previous, q) if self._step is not None else None
        pinv, Bk, smin, finite = ticked if ticked is not None else self._numpy_tick(J, previous, q)
        if not finite:
            if smin is None:
                smin = float(np.linalg.svd(J, compute_uv=False)[-1])
            raise np.linalg.LinAlgError(
                f"NullSpaceBasis: singular Jacobian at {_fmt(q)} (sigma_min = {smin:.3e}): "
                "J† and B are not finite"
            )
        B = np.zeros((self.n, self.n))
        B[:, : self.k] = Bk.reshape(self.n, self.k)
        return pinv.copy(), B

    def __call__(
        self, J: np.ndarray, q: Sequence[float] | np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Stateful form: `basis` with the previous call's basis, which it then remembers."""
        pinv, B = self.basis(J, self.previous, q)
        self.previous = B[:, : self.k].copy()
        return pinv, B
