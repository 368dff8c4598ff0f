"""Sliding-mode path conditioning (PCA, Section 4, Fig. 3): p*_ref = p_ref + f_PC.

Fig. 3 is a sub-diagram (``diagrams.fig1.path_conditioning``): the switching law defined here
(eqs 17, 20, 21; pseudo-code lines 1-6), the second-order Butterworth filter of eq (19)
(`blocks.ButterworthLowPass2`) and the sum of eq (18). The law reads p*_ref and ṗ*_ref of the
previous tick (through unit delays), as the pseudo-code's PCA is called with them.

At every tick where a constraint is active the block also evaluates the lower bound of eqs
(22)-(23) on the amplitude ||u_SMp|| (see `blocks.constraints.bounds`) and outputs it, so the
run logs bound, gain and transversality; `summarize` reports the intervals below the bound.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from ..constraints.bounds import symbolic_paper
from ..constraints.checks import PCBoundCheck
from ..constraints.constraint import ConstraintSet
from ..constraints.exact import symbolic_exact
from ..core import Block, Input, Output
from .switching import AdaptiveGain, BoundReporting, normalised_action

__all__ = ["PCASwitchingLaw"]


class PCASwitchingLaw(BoundReporting, Block):
    """u_PC = -k ||u_SMp|| / ||k||, k = Σ_{φ_PC,i ≥ 0} ∇σ_PC,i(p*_ref) (eqs 20-21).

    Parameters
    ----------
    constraints : ConstraintSet
        The workspace constraints σ_PC,i on p (e.g. the canvas planes of eqs 32-35) with their
        approaching parameters K_PC,i (eq 17).
    amplitude : float
        ||u_SMp||₂ (Section 7.3 vi: 0.15).
    alpha : float
        Cutoff α_PC of the PCA filter (for the u+ bound, eq 23), rad/s.
    check_bound : bool
        Evaluate the eq (22)-(23) bound (outputs ``bound``, ``transversal``) and the exact one
        (``exact_bound``, ``exact_feasible``) at active ticks.
    adaptive : AdaptiveGain, optional
        Follow a bound instead of the fixed ``amplitude`` (`blocks.scheme.switching`).
    check : str
        The bound the run's `BoundWarning` is about: "exact" (default) or "paper".
    period : float, keyword-only
        Sample period T_PC, s.
    """

    p_star = Input("m", doc="p*_ref of the previous tick", unit="m")
    p_star_dot = Input("m", doc="ṗ*_ref of the previous tick", unit="m/s")
    p_ref = Input("m", doc="original reference p_ref", unit="m")
    p_ref_dot = Input("m", doc="ṗ_ref", unit="m/s")
    p_ref_ddot = Input("m", doc="p̈_ref", unit="m/s²")
    u = Output("m", feedthrough=True, doc="discontinuous signal u_PC")
    phi = Output("N", feedthrough=True, doc="φ_PC,i (eq 17), active when >= 0", unit="m")
    # bound, transversal, gain (||u_SMp||), exact_bound, exact_feasible: BoundReporting's
    gain_name = "u_PC+"
    bound_check = PCBoundCheck

    def __init__(self, constraints: ConstraintSet, amplitude: float, alpha: float,
                 check_bound: bool = True, adaptive: AdaptiveGain | None = None,
                 check: str = "exact", *, period: Any) -> None:
        super().__init__(period=period)
        self._init_law(constraints, amplitude, alpha, check_bound, adaptive, check)
        self.m = self.cset.n

    @property
    def has_update(self) -> bool:
        """Only an adaptive gain has a state to advance (the previous applied amplitude)."""
        return self.adaptive is not None

    # a twin: the bounds are (eigenvalues and HiGHS numerically, closed forms and a simplex
    # symbolically, blocks.constraints), and the numeric law skips them in Python where
    # nothing is active; the action and the gain are one source (blocks.scheme.switching)
    def _law(self, x: Any, u: Any) -> tuple[np.ndarray, ...]:
        sigma, grad, phi, active, k = self.cset.evaluate(u.p_star, u.p_star_dot)
        phi = phi.copy()
        if max(phi.tolist()) < 0.0:  # nothing active (eq 20); cheaper than active.any()
            return (self._u0, phi, self._zero, self._one, self._gain(x, 0.0), self._zero,
                    self._one)
        if not self.check_bound:
            return (normalised_action(k, self.amplitude, self._u0), phi, self._zero,
                    self._one, self._fixed_gain, self._zero, self._one)
        bound, trans, gain, exact, feasible = self._bound_outputs(self._bound(
            u.p_ref, u.p_ref_dot, u.p_ref_ddot, u.p_star, u.p_star_dot), x)
        return (normalised_action(k, float(gain[0]), self._u0), phi, bound, trans, gain, exact,
                feasible)

    def _symbolic_terms(self, u: Any) -> tuple[Any, ...]:
        """(k, φ, amplitude bound, transversal, exact bound, feasible) in CasADi."""
        _, _, phi, active, k = self.cset.symbolic_evaluate(u.p_star, u.p_star_dot)
        if not self.check_bound:
            return k, phi, 0.0, 1.0, 0.0, 1.0
        return (k, phi, *self._symbolic_bounds(active, u, self._symbolic_bound_terms))

    def _symbolic_bound_terms(self, u: Any) -> tuple[Any, ...]:
        """(amplitude bound, transversal, exact bound, feasible) of eqs (22)-(23) and the
        exact bound, from the law's inputs."""
        D, gram, active = self._bound.symbolic_terms(u.p_star, u.p_star_dot, u.p_ref,
                                                     u.p_ref_dot, u.p_ref_ddot)
        bound, trans = symbolic_paper(D, gram, active, self.cset.n, self._bound.grad_tol,
                                      self._bound.rtol)
        exact, feasible = symbolic_exact(D, gram, active, self._bound.grad_tol)
        return bound, trans, ca.if_else(feasible > 0.5, exact, 0.0), feasible
