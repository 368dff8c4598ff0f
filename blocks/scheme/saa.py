"""Sliding-mode speed auto-regulation (SAA, Section 3, Fig. 2): λ̇ = f_SA λ̇_d.

The SAA is a sub-diagram (``diagrams.fig1.speed_autoregulation``) of blocks: a switching law
per constraint type (eq 13 on the constraints (11) and (12)) defined here, a unit-gain
first-order low-pass filter for each (eq 15, `blocks.FirstOrderLowPass`), and the product with
the desired rate (eq 14, `blocks.Product`). Following Section 7.1.1, the workspace-speed and the
joint-speed constraints have their own switching signal and filter, and
λ̇ = f_SA,W · f_SA,J · λ̇_d.
"""

from __future__ import annotations

import math
from typing import Any

import casadi as ca
import numpy as np

from ..core import Block, Input, Output, ParameterError, check_broadcast, check_positive, check_size

__all__ = ["WorkspaceSpeedLaw", "JointSpeedLaw"]

_ONE = np.ones(1)
_ZERO = np.zeros(1)


class WorkspaceSpeedLaw(Block):
    """u_SA,W = 0 if σ_SA,W = ‖ṗ_d‖ − ṗ_max ≥ 0 else 1 (eqs 11, 13).

    Parameters
    ----------
    pdot_max : float
        Largest workspace speed ṗ_max, m/s (> 0).
    m : int
        Task coordinates.
    period : float, keyword-only
        Sample period, s.
    """

    pd_dot = Input("m", doc="desired workspace velocity ṗ_d", unit="m/s")
    u = Output(1, feedthrough=True, doc="discontinuous signal u_SA,W")
    sigma = Output(1, feedthrough=True, doc="σ_SA,W", unit="m/s")
    tunable = ("pdot_max",)

    def __init__(self, pdot_max: float, m: int = 3, *, period: Any) -> None:
        super().__init__(period=period)
        self.pdot_max = check_positive("WorkspaceSpeedLaw", "pdot_max", pdot_max)
        self.m = check_size("WorkspaceSpeedLaw", "m", m)

    def output(self, t: float, x: None, u: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        v = u[0]
        s = math.sqrt(v.dot(v)) - self.pdot_max
        return (_ZERO if s >= 0 else _ONE), np.array([s])

    def symbolic_output(self, t: Any, x: None, u: list[Any]) -> tuple[Any, Any]:
        s = ca.sqrt(ca.dot(u[0], u[0])) - self.pdot_max
        return ca.if_else(s >= 0, 0.0, 1.0), s


class JointSpeedLaw(Block):
    """u_SA,J = 0 if max_i σ_SA,Ji = |q̇_d,i| − q̇_max,i ≥ 0 else 1 (eqs 12, 13).

    Parameters
    ----------
    qdot_max : float or array_like
        Largest joint speeds q̇_max (one, or one per joint), rad/s (> 0).
    n : int
        Joints.
    period : float, keyword-only
        Sample period, s.
    """

    qd_d = Input("n", doc="desired joint velocities q̇_d", unit="rad/s")
    u = Output(1, feedthrough=True, doc="discontinuous signal u_SA,J")
    sigma = Output(1, feedthrough=True, doc="max_i σ_SA,Ji", unit="rad/s")
    tunable = ("qdot_max",)

    def __init__(self, qdot_max: Any, n: int = 5, *, period: Any) -> None:
        super().__init__(period=period)
        self.n = check_size("JointSpeedLaw", "n", n)
        q = check_broadcast("JointSpeedLaw", "qdot_max", qdot_max, self.n)
        if not (q > 0).all():
            raise ParameterError(f"JointSpeedLaw: 'qdot_max' must be > 0, got {qdot_max!r}")
        self.qdot_max = q
        self._limits()

    def _limits(self) -> tuple[list[float], float | None]:
        """``qdot_max`` as a list, and its value when uniform (else None); recomputed when
        ``qdot_max`` has been assigned a new array (a tunable parameter)."""
        if getattr(self, "_limits_of", None) is not self.qdot_max:
            q = self.qdot_max
            self._cached = (q.tolist(), float(q[0]) if (q == q[0]).all() else None)
            self._limits_of = q
        return self._cached

    def output(self, t: float, x: None, u: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        v = u[0].tolist()
        qmax, uniform = self._limits()
        if uniform is not None:  # one limit for every joint (Section 7.3 v)
            s = max(max(v), -min(v)) - uniform
        else:
            s = max(abs(a) - b for a, b in zip(v, qmax, strict=True))
        return (_ZERO if s >= 0 else _ONE), np.array([s])

    def symbolic_output(self, t: Any, x: None, u: list[Any]) -> tuple[Any, Any]:
        v, q = u[0], self.qdot_max
        if not isinstance(q, (ca.SX, ca.MX)) and self._limits()[1] is not None:
            s = ca.fmax(ca.mmax(v), -ca.mmin(v)) - self._limits()[1]
        else:  # max_i (|v_i| - q_i): the same number as max_i |v_i| - q when uniform
            s = ca.mmax(ca.fabs(v) - (q if isinstance(q, (ca.SX, ca.MX)) else ca.DM(q)))
        return ca.if_else(s >= 0, 0.0, 1.0), s
