"""Sliding-mode redundancy resolution (Section 5, Fig. 4): q̇_d = J†ṗ_d + B b, b = b_c + f_RR.

Fig. 4 is a sub-diagram (``diagrams.fig1.redundancy_supervisor``) of: `NullSpace` (J† and the
null-space basis B of eq 5), the supervisor's `RRSSwitchingLaw` (eqs 25, 28, 29; pseudo-code
lines 1-7), the first-order filter of eq (27) (`blocks.FirstOrderLowPass`), the sum of eq (26)
(`blocks.Sum`) and `RedundancyResolution` (eq 5, main loop line 10).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import casadi as ca
import numpy as np

from ..checks import held
from ..constraints.bounds import symbolic_paper
from ..constraints.checks import RRBoundCheck
from ..constraints.constraint import ConstraintSet
from ..constraints.exact import symbolic_exact
from ..core import (
    Block,
    Input,
    NotTraceableError,
    Output,
    check_callable,
    check_size,
    same_values,
)
from ..named import State
from ..robot.redundancy import NullSpaceBasis, svd_null_basis
from ..xp import NUMPY, Namespace, symbolic
from .switching import AdaptiveGain, BoundReporting, normalised_action

__all__ = ["NullSpace", "RRSSwitchingLaw", "RedundancyResolution"]


class NullSpace(Block):
    """J†(q) = Jᵀ(JJᵀ)⁻¹ and the n x n basis B(q) of eq (5), continuous from tick to tick.

    The first basis is the SVD's (Section 2.2); afterwards the orthonormal basis of null(J)
    closest to the previous one (`blocks.robot.redundancy.NullSpaceBasis`), so the filtered
    RRS signal f_RR, which lives in B's coordinates, is not scrambled by sign flips of the
    SVD. The state is the last ``(q, J†, B)``: the previous basis for the next q, and, while
    the sensor holds q (it delivers one every T_R, the block runs every T), the result
    itself, so ``output`` stays a pure function of (x, u) and computes once per new q.

    Parameters
    ----------
    jacobian : callable
        ``jacobian(q) -> J`` (m x n array), e.g. the spray task's compiled Jacobian.
    n, m : int
        Joints and task coordinates.
    sigma_min : float
        Threshold on J's smallest singular value for the near-singularity warning.
    period : float, keyword-only
        Sample period, s.
    """

    q = Input("n", doc="joint positions", unit="rad")
    jpinv = Output(("n", "m"), feedthrough=True, doc="right pseudo-inverse J†")
    B = Output(("n", "n"), feedthrough=True, doc="null-space basis (last m columns zero)")

    def __init__(self, jacobian: Callable[[np.ndarray], np.ndarray], n: int, m: int,
                 sigma_min: float = 1e-3, *, period: Any) -> None:
        super().__init__(period=period)
        self.jacobian = check_callable("NullSpace", "jacobian", jacobian)
        self.n, self.m = check_size("NullSpace", "n", n), check_size("NullSpace", "m", m)
        self._nsb = NullSpaceBasis(self.n, self.m, sigma_min=sigma_min)

    #: The numeric state: the last q, and J†(q), B(q) computed for it.
    X = State("q", "jpinv", "B")

    def initial_state(self) -> None:
        return None  # no previous basis: the first tick takes the SVD's

    def _basis(self, x: Any, q: np.ndarray) -> Any:
        """X(q, J†, B) at q: the state itself when it holds these very values of q."""
        if x is not None and same_values(x.q, q):
            return x
        previous = None if x is None else x.B[:, : self.n - self.m]
        jp, B = self._nsb.basis(self.jacobian(q), previous, q)
        return self.X(held(q), jp.copy(), B.copy())  # own arrays: the solver's are reused

    def output(self, t: float, x: Any, u: Any) -> tuple[np.ndarray, np.ndarray]:
        b = self._basis(x, u.q)
        return b.jpinv, b.B

    def update(self, t: float, x: Any, u: Any) -> Any:
        return self._basis(x, u.q)

    # a twin: the numeric state keeps (q, J†, B) while the sensor holds q (a Python comparison
    # CasADi cannot trace); the symbolic one is the previous basis (n, n - m), row by row
    # (tests/test_one_source_scheme.py checks they agree). The numeric
    # first tick tracks from the SVD basis of J(q_0); so does the symbolic one, from the
    # tick-0 input. Not in the symbolic form: the near-singularity warning, and the restart
    # from the SVD when null(J) turns by ~90 degrees within one tick.
    def symbolic_state(self) -> np.ndarray:
        raise NotTraceableError(f"block {self.name!r} (NullSpace): its first basis is the SVD "
                                "of J(q) at tick 0; use symbolic_state_at(u0)")

    def symbolic_state_at(self, u0: list[np.ndarray]) -> np.ndarray:
        return svd_null_basis(np.asarray(self.jacobian(u0[0]), float)).ravel()

    def symbolic_state_from(self, x: Any) -> np.ndarray | None:
        """A numeric state X(q, J†, B) as the symbolic one: B's first n - m columns, row by
        row (None before the first tick)."""
        return None if x is None else np.asarray(x.B, float)[:, : self.n - self.m].ravel()

    def _symbolic_step(self, x: Any, q: Any) -> tuple[Any, Any]:
        k = self.n - self.m
        J = ca.reshape(ca.reshape(self.jacobian(q), -1, 1), self.m, self.n)
        pinv, Bk, _ = self._nsb.symbolic_step(J, ca.reshape(x, k, self.n).T)
        return pinv, Bk

    def symbolic_output(self, t: Any, x: Any, u: Any) -> tuple[Any, Any]:
        pinv, Bk = self._symbolic_step(x, u.q)
        return pinv, ca.horzcat(Bk, ca.DM.zeros(self.n, self.m))

    def symbolic_update(self, t: Any, x: Any, u: Any) -> Any:
        return ca.reshape(self._symbolic_step(x, u.q)[1].T, -1, 1)


class RRSSwitchingLaw(BoundReporting, Block):
    """u_RR = -k ||u_SMb|| / ||k||, k = Bᵀ Σ_{φ_RR,i ≥ 0} ∇σ_RR,i(q) (eqs 28-29).

    Parameters
    ----------
    constraints : ConstraintSet
        The C-space constraints σ_RR,i(q) with their K_RR,i (eq 25).
    amplitude : float
        ||u_SMb||₂ (Section 7.3 vii: 5).
    alpha : float
        Cutoff α_RR of the RRS filter (for the u+ bound, eq 31), rad/s.
    m : int
        Task coordinates.
    check_bound : bool
        Evaluate the eq (30)-(31) bound and the exact one at active ticks.
    adaptive, check
        As for `PCASwitchingLaw`: an optional `AdaptiveGain`, and the bound ("exact" or
        "paper") the run's `BoundWarning` is about.
    period : float, keyword-only
        Sample period T_RR, s.

    Notes
    -----
    σ, φ and the action depend only on (q, q̇, B), which the sensor holds for T_R while the
    law runs every T. The state is ``(held, gain)``: ``held`` keeps the last ``(q, q̇, B)``
    with what they give, so ``output`` evaluates the constraints once per new sensor sample
    and stays pure; ``gain`` is the previous applied amplitude of an adaptive gain (else
    None). The bound (eq 31) reads ṗ_d and is evaluated at every active tick.
    """

    q = Input("n", doc="joint positions (sensor)", unit="rad")
    qd = Input("n", doc="joint velocities q̇ (sensor)", unit="rad/s")
    B = Input(("n", "n"), doc="null-space basis")
    jpinv = Input(("n", "m"), doc="J†")
    pd_dot = Input("m", doc="ṗ_d, for the bound (eq 31)", unit="m/s")
    b_c = Input("n", doc="classical performance vector, for the bound (eq 31)")
    u = Output("n", feedthrough=True, doc="discontinuous signal u_RR")
    phi = Output("N", feedthrough=True, doc="φ_RR,i (eq 25), active when >= 0")
    # bound, transversal, gain (||u_SMb||), exact_bound, exact_feasible: BoundReporting's
    gain_name = "u_RR+"
    bound_check = RRBoundCheck

    def __init__(self, constraints: ConstraintSet, amplitude: float, alpha: float, m: int = 3,
                 check_bound: bool = True, adaptive: AdaptiveGain | None = None,
                 check: str = "exact", *, period: Any) -> None:
        super().__init__(period=period)
        self._init_law(constraints, amplitude, alpha, check_bound, adaptive, check)
        self.n, self.m = self.cset.n, check_size("RRSSwitchingLaw", "m", m)

    #: The numeric state: the held sensor sample with what it gives, and the gain's state.
    X = State("held", "gain")

    def initial_state(self) -> Any:
        return self.X(None, super().initial_state())  # no sensor sample yet; the gain's state

    # a twin: the numeric law keeps its evaluation while the sensor holds (q, q̇, B) (a Python
    # comparison CasADi cannot trace) and skips the bounds where nothing is active; the
    # bounds are twins (blocks.constraints); the action and the gain are one source
    # (blocks.scheme.switching). tests/test_one_source_scheme.py checks the two agree.
    def symbolic_state(self) -> np.ndarray | None:
        """The symbolic form evaluates every tick: its state is the gain's alone."""
        g = super().initial_state()
        return None if g is None else np.asarray(g, dtype=float).ravel()

    def symbolic_state_from(self, x: Any) -> np.ndarray | None:
        """A numeric state as the symbolic one: the gain's part (None without one)."""
        return None if x.gain is None else np.asarray(x.gain, float).ravel()

    def _held(self, h: tuple[Any, ...] | None, u: Any) -> tuple[Any, ...]:
        """(q, q̇, B, action, φ, any active, Bᵀk): ``h`` when it holds these very inputs."""
        q, qd, B = u.q, u.qd, u.B
        if h is not None and same_values(h[0], q) and same_values(h[1], qd) and same_values(
                h[2], B):
            if h[0] is q and h[1] is qd and h[2] is B:
                return h
            return (held(q), held(qd), held(B)) + h[3:]  # the next ticks compare by identity
        _, _, phi, active, k = self.cset.evaluate(q, qd)
        any_active = bool(active.any())
        k = B.T.dot(k) if any_active else None
        action = normalised_action(k, self.amplitude, self._u0) if any_active else self._u0
        return held(q), held(qd), held(B), action, phi.copy(), any_active, k

    def update(self, t: float, x: Any, u: Any, y: tuple[np.ndarray, ...] | None = None
               ) -> Any:
        h = self._held(x.held, u)
        if self.adaptive is None:
            return x if h is x.held else self.X(h, x.gain)
        return self.X(h, self._from_held(h, x.gain, u)[4] if y is None else y[4])

    def _law(self, x: Any, u: Any) -> tuple[np.ndarray, ...]:
        return self._from_held(self._held(x.held, u), x.gain, u)

    def _from_held(self, h: tuple[Any, ...], x: Any, u: Any) -> tuple[np.ndarray, ...]:
        """The outputs from the held evaluation ``h`` and the gain state ``x``."""
        q, qd, B, action, phi, any_active, k = h
        if not any_active:
            return action, phi, self._zero, self._one, self._gain(x, 0.0), self._zero, self._one
        if not self.check_bound:
            return action, phi, self._zero, self._one, self._fixed_gain, self._zero, self._one
        bound, trans, gain, exact, feasible = self._bound_outputs(
            self._bound(q, qd, B, u.jpinv.dot(u.pd_dot), u.b_c), x)
        # the action recomputed with the applied amplitude, not the held one: `set_amplitude`
        # may change the amplitude within a sensor hold (e.g. after a snapshot's restart)
        return (normalised_action(k, float(gain[0]), self._u0), phi, bound, trans, gain, exact,
                feasible)

    def _symbolic_terms(self, u: Any) -> tuple[Any, ...]:
        """(B^T k, φ, amplitude bound, transversal, exact bound, feasible) in CasADi."""
        _, _, phi, active, k = self.cset.symbolic_evaluate(u.q, u.qd)  # the numeric path's
        if not self.check_bound:
            return ca.mtimes(u.B.T, k), phi, 0.0, 1.0, 0.0, 1.0
        return (ca.mtimes(u.B.T, k), phi,
                *self._symbolic_bounds(active, u, self._symbolic_bound_terms))

    def _symbolic_bound_terms(self, u: Any) -> tuple[Any, ...]:
        """(amplitude bound, transversal, exact bound, feasible) of eqs (30)-(31) and the
        exact bound, from the law's inputs."""
        F, gram, active = self._bound.symbolic_terms(u.q, u.qd, u.B, ca.mtimes(u.jpinv, u.pd_dot),
                                                     u.b_c)
        # rank B <= n - m (its columns beyond the degrees of redundancy are zero): with more
        # active constraints the projected Gram matrix is singular, and the numeric
        # eigenvalue test (eig_min <= rtol eig_max, rtol >> roundoff) always fails there
        bound, trans = symbolic_paper(F, gram, active, self.n - self.m, self._bound.grad_tol,
                                      self._bound.rtol)
        exact, feasible = symbolic_exact(F, gram, active, self._bound.grad_tol)
        return bound, trans, ca.if_else(feasible > 0.5, exact, 0.0), feasible


class RedundancyResolution(Block):
    """q̇_d = J†(q) ṗ_d + B(q) b (eq 5; main loop line 10)."""

    pd_dot = Input("m", doc="desired workspace velocity", unit="m/s")
    b = Input("n", doc="performance vector b = b_c + f_RR (eq 26)")
    jpinv = Input(("n", "m"), doc="J†")
    B = Input(("n", "n"), doc="null-space basis")
    qd_d = Output("n", feedthrough=True, doc="desired joint velocities", unit="rad/s")

    def __init__(self, n: int, m: int, *, period: Any) -> None:
        super().__init__(period=period)
        self.n = check_size("RedundancyResolution", "n", n)
        self.m = check_size("RedundancyResolution", "m", m)

    def output(self, t: float, x: None, u: Any, xp: Namespace = NUMPY) -> Any:
        return xp.matmul(u.jpinv, u.pd_dot) + xp.matmul(u.B, u.b)

    symbolic_output = symbolic(output)
