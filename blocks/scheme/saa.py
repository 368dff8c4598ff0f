"""Sliding-mode speed auto-regulation (SAA, Section 3, Fig. 2): λ̇ = f_SA λ̇_d.

The SAA is a sub-diagram (``diagrams.fig1.speed_autoregulation``) of blocks: a switching law
per constraint type (eq 13 on the constraints (11) and (12)) defined here, a unit-gain
first-order low-pass filter for each (eq 15, `blocks.FirstOrderLowPass`), and the product with
the desired rate (eq 14, `blocks.Product`). Following Section 7.1.1, the workspace-speed and the
joint-speed constraints have their own switching signal and filter, and
λ̇ = f_SA,W · f_SA,J · λ̇_d.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..core import Block, Input, Output, ParameterError, check_broadcast, check_positive, check_size
from ..xp import NUMPY, Namespace, symbolic

__all__ = ["WorkspaceSpeedLaw", "JointSpeedLaw"]

_ONE = np.ones(1)
_ZERO = np.zeros(1)
_ONE.setflags(write=False)
_ZERO.setflags(write=False)


class _SpeedLaw(Block):
    """The outputs both SAA laws declare: u_SA = 0 if σ_SA ≥ 0 else 1 (eq 13), and σ_SA."""

    u = Output(1, feedthrough=True, doc="discontinuous signal u_SA (eq 13)")
    sigma = Output(1, feedthrough=True, doc="σ_SA (each law's own declaration replaces this)")


class WorkspaceSpeedLaw(_SpeedLaw):
    """u_SA,W = 0 if σ_SA,W = ‖ṗ_d‖ − ṗ_max ≥ 0 else 1 (eqs 11, 13).

    Parameters
    ----------
    pdot_max : float
        Largest workspace speed ṗ_max, m/s (> 0); tunable.
    m : int
        Task coordinates.
    period : float, keyword-only
        Sample period, s.
    """

    pd_dot = Input("m", doc="desired workspace velocity ṗ_d", unit="m/s")
    sigma = Output(1, feedthrough=True, doc="σ_SA,W", unit="m/s")
    tunable = ("pdot_max",)

    def __init__(self, pdot_max: float, m: int = 3, *, period: Any) -> None:
        super().__init__(period=period)
        self.pdot_max = check_positive("WorkspaceSpeedLaw", "pdot_max", pdot_max)
        self.m = check_size("WorkspaceSpeedLaw", "m", m)

    def output(self, t: float, x: None, u: Any, xp: Namespace = NUMPY, p: Any = None
               ) -> tuple[Any, Any]:
        """σ_SA,W = ‖ṗ_d‖ − ṗ_max (eq 11) and u_SA,W; ṗ_max the compiled mode's ``p`` if given."""
        s = xp.length(u.pd_dot) - (self.pdot_max if p is None else p.pdot_max)
        return xp.select(s >= 0, _ZERO, _ONE), xp.vector(s)

    symbolic_output = symbolic(output)


class JointSpeedLaw(_SpeedLaw):
    """u_SA,J = 0 if max_i σ_SA,Ji = |q̇_d,i| − q̇_max,i ≥ 0 else 1 (eqs 12, 13).

    Parameters
    ----------
    qdot_max : float or array_like
        Largest joint speeds q̇_max (one, or one per joint), rad/s (> 0); tunable.
    n, period
        Joints, and the sample period (s, keyword-only).
    """

    tunable = ("qdot_max",)
    qd_d = Input("n", doc="desired joint velocities q̇_d", unit="rad/s")
    sigma = Output(1, feedthrough=True, doc="max_i σ_SA,Ji", unit="rad/s")

    def __init__(self, qdot_max: Any, n: int = 5, *, period: Any) -> None:
        super().__init__(period=period)
        self.n = check_size("JointSpeedLaw", "n", n)
        q = check_broadcast("JointSpeedLaw", "qdot_max", qdot_max, self.n)
        if not (q > 0).all():
            raise ParameterError(f"JointSpeedLaw: 'qdot_max' must be > 0, got {qdot_max!r}")
        self.qdot_max = q

    def _limits(self) -> float | list[float]:
        """``qdot_max`` as `blocks.xp`'s NumPy ``max_excess`` takes it fastest: one float when
        every joint has the same limit (Section 7.3 v), else a list; remade when ``qdot_max``
        has been assigned another array (a tunable parameter)."""
        if getattr(self, "_limits_of", None) is not self.qdot_max:
            q = self.qdot_max
            self._cached = float(q[0]) if (q == q[0]).all() else q.tolist()
            self._limits_of = q
        return self._cached

    def output(self, t: float, x: None, u: Any, xp: Namespace = NUMPY, p: Any = None
               ) -> tuple[Any, Any]:
        """max_i σ_SA,Ji = max_i (|q̇_d,i| − q̇_max,i) (eq 12) and u_SA,J; q̇_max the compiled
        mode's ``p`` when given."""
        s = xp.max_excess(u.qd_d, self._limits() if p is None else p.qdot_max)
        return xp.select(s >= 0, _ZERO, _ONE), xp.vector(s)

    symbolic_output = symbolic(output)
