"""Inverse kinematics within the joint limits: damped least squares, redundancy to mid-range.

`solve_within_limits(residual, q_guess, qlim)` finds q with ``r(q) = 0`` for a CasADi
residual ``r`` of the joints (e.g. the tracked point minus its target, and the tool axis
minus its direction) and every joint inside its range:

- each step is the damped least-squares (Levenberg-Marquardt) step
  ``Δq = Jᵀ (J Jᵀ + μ² I)⁻¹ (−r)``, plus, in the null space of J, a pull of every joint
  towards the middle of its range, ``(I − J⁺J) k (q_mid − q) / (Δq_max/2)²`` (the normalised
  distance of eq 38), so that the redundancy is spent away from the limits;
- after each step q is projected into the ranges shrunk by ``margin`` (a box projection:
  a joint that a step pushes past its limit stays at the limit while the others move);
- it starts from ``q_guess`` (if given), the middle of the ranges, and seeded random
  points in the ranges, and keeps the first that converges (‖r‖ ≤ ``tol``) with its
  redundancy settled; a start that stalls (‖r‖ > 1 mm and not 10 % smaller over 50 steps)
  gives way to the next.

When no start converges inside the limits it raises `IKError` naming the target, the best
residual found, and the joints that sat at a limit there: such a target is out of reach of
the robot as its limits allow, and no initial configuration is made up.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..core import ParameterError

__all__ = ["IKError", "IKSolution", "solve_within_limits"]


class IKError(ParameterError):
    """No joint configuration within the limits reaches the target (the message names it)."""


@dataclass(frozen=True)
class IKSolution:
    """A converged inverse kinematics.

    Attributes
    ----------
    q : ndarray (n,)
        The joints, each within its range less the margin.
    residual : float
        ‖r(q)‖ at the solution.
    iterations : int
        Steps taken from the start that converged.
    start : str
        Which start converged ("guess", "mid-range" or "random k").
    q_norm_max : float
        max |q_norm,i| of eq (38) at the solution (< 1: inside the limits).
    """

    q: np.ndarray
    residual: float
    iterations: int
    start: str
    q_norm_max: float


def _starts(q_guess: np.ndarray | None, lo: np.ndarray, hi: np.ndarray, n_random: int,
            seed: int) -> list[tuple[str, np.ndarray]]:
    out = [] if q_guess is None else [("guess", np.clip(q_guess, lo, hi))]
    out.append(("mid-range", (lo + hi) / 2))
    rng = np.random.default_rng(seed)
    out += [(f"random {k + 1}", rng.uniform(lo, hi)) for k in range(n_random)]
    return out


def solve_within_limits(residual: ca.Function, q_guess: Sequence[float] | None,
                        qlim: np.ndarray, *, target: str, tol: float = 1e-10,
                        damping: float = 1e-3, centre_gain: float = 0.2,
                        margin: float = 0.02, max_iter: int = 500, n_random: int = 12,
                        seed: int = 0, settle: float = 1e-6) -> IKSolution:
    """Solve ``residual(q) = 0`` with every joint within ``qlim`` (see the module docstring).

    Parameters
    ----------
    residual : casadi.Function
        ``q (n) -> r (k)``; its Jacobian is taken by CasADi.
    q_guess : sequence of n, optional
        The first start.
    qlim : ndarray (n, 2)
        Joint ranges [lower, upper] (finite), rad or m.
    target : str
        What is sought, for the error (e.g. "p = [0.9, -0.1, 0.8] m, gun along +x").
    tol : float
        Convergence: ‖r‖ ≤ tol.
    damping : float
        μ of the damped least-squares step.
    centre_gain : float
        k of the null-space pull to mid-range (0: none).
    margin : float
        Fraction of each range kept free at both ends (the solution is that far inside).
    max_iter, n_random, seed
        Steps per start; random starts after the guess and mid-range; their seed.
    settle : float
        The redundancy is settled when the null-space pull is at most this (rad).

    Raises
    ------
    IKError
        No start converges within the limits (names ``target`` and the best attempt).
    """
    qlim = np.asarray(qlim, dtype=float)
    n = residual.size1_in(0)
    if qlim.shape != (n, 2) or not np.isfinite(qlim).all() or not (qlim[:, 1] > qlim[:, 0]).all():
        raise ParameterError(f"solve_within_limits: 'qlim' must be {n} finite ranges "
                             f"[lower < upper], got {qlim.tolist()}")
    span = qlim[:, 1] - qlim[:, 0]
    lo, hi = qlim[:, 0] + margin * span, qlim[:, 1] - margin * span
    mid, half = (qlim[:, 0] + qlim[:, 1]) / 2, span / 2
    q_sym = ca.SX.sym("q", n)
    r_sym = residual(q_sym)
    f = ca.Function("ik_step", [q_sym], [r_sym, ca.jacobian(r_sym, q_sym)])
    guess = None if q_guess is None else np.asarray(q_guess, dtype=float).ravel()
    best: tuple[float, np.ndarray] | None = None
    starts = _starts(guess, lo, hi, n_random, seed)
    for label, q in starts:
        err_before = np.inf
        for it in range(1, max_iter + 1):
            r_dm, J_dm = f(q)
            r, J = np.asarray(r_dm).ravel(), np.asarray(J_dm)
            err = float(np.linalg.norm(r))
            JJt = J @ J.T + damping**2 * np.eye(len(r))
            step = -J.T @ np.linalg.solve(JJt, r)
            null = np.eye(n) - np.linalg.pinv(J, rcond=1e-9) @ J
            pull = null @ (centre_gain * (mid - q) / half**2)
            if err <= tol and np.linalg.norm(pull) <= settle:
                return IKSolution(q, err, it, label, float(np.abs((q - mid) / half).max()))
            if it % 50 == 0:  # stalled far from a solution: try the next start
                if err > 1e-3 and err > 0.9 * err_before:
                    break
                err_before = err
            q = np.clip(q + step + pull, lo, hi)
        if best is None or err < best[0]:
            best = (err, q)
    err, q = best
    at_limit = [i + 1 for i in range(n) if np.isclose(q[i], lo[i]) or np.isclose(q[i], hi[i])]
    raise IKError(f"inverse kinematics: no configuration within the joint limits reaches "
                  f"{target} (best residual {err:.3g} from {len(starts)} starts; there joints "
                  f"{at_limit or 'none'} sit at a limit, q = "
                  f"{np.round(q, 4).tolist()}): move the target or the task into the reachable "
                  "workspace")
