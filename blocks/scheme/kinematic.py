"""The kinematic controller of Fig. 1: ṗ_d = ṗ*_ref + K_p (p*_ref − l(q)) (main loop line 8).

The feedforward ṗ*_ref is the backward difference of p*_ref (line 7, `blocks.DiscreteDerivative`),
so the 2-DOF structure of Section 2.2 is two blocks in the diagram.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import casadi as ca
import numpy as np

from ..checks import held
from ..core import (
    Block,
    Input,
    Output,
    ParameterError,
    check_broadcast,
    check_callable,
    check_size,
    same_values,
)
from ..named import State
from ..symbolic import column, traced

__all__ = ["KinematicController"]


class KinematicController(Block):
    """ṗ_d = ṗ*_ref + K_p e_p,  e_p = p*_ref − l(q)  (C_p = K_p, Section 7.3 iii).

    Parameters
    ----------
    kinematics : callable
        ``kinematics(q) -> p``: the kinematic function l of eq (1).
    kp : float or array_like
        Position gain K_p, 1/s (a scalar or one per coordinate).
    n, m : int
        Joints and task coordinates.
    period : float, keyword-only
        Sample period, s.

    Notes
    -----
    l(q) changes only when the sensor delivers a new q (every T_R, not every T): the state
    holds the last ``(q, l(q))``, so ``output`` recomputes l only for a new q and stays a
    pure function of (x, u); ``update`` stores the pair.
    """

    p_star = Input("m", doc="modified reference p*_ref", unit="m")
    p_star_dot = Input("m", doc="ṗ*_ref (backward difference)", unit="m/s")
    q = Input("n", doc="joint positions (sensor)", unit="rad")
    pd_dot = Output("m", feedthrough=True, doc="desired workspace velocity ṗ_d", unit="m/s")
    e_p = Output("m", feedthrough=True, doc="position error p*_ref − l(q)", unit="m")
    p = Output("m", feedthrough=True, doc="tracked point l(q)", unit="m")

    def __init__(self, kinematics: Callable[[np.ndarray], np.ndarray], kp: Any, n: int, m: int,
                 *, period: Any) -> None:
        super().__init__(period=period)
        who = "KinematicController"
        self.kinematics = check_callable(who, "kinematics", kinematics)
        self.n, self.m = check_size(who, "n", n), check_size(who, "m", m)
        k = check_broadcast(who, "kp", kp, self.m)
        if not (k > 0).all():
            raise ParameterError(f"{who}: parameter 'kp' must be > 0, got {kp!r}")
        self.kp = k

    #: The numeric state: the last q seen and l(q) computed for it.
    X = State("q", "p")

    def initial_state(self) -> None:
        return None  # no q seen yet

    def _point(self, x: Any, q: np.ndarray) -> np.ndarray:
        """l(q): the state's copy when it was computed for these very values of q."""
        if x is not None and same_values(x.q, q):
            return x.p
        return np.array(self.kinematics(q), dtype=float)

    def output(self, t: float, x: Any, u: Any) -> tuple[np.ndarray, ...]:
        p = self._point(x, u.q)
        e = u.p_star - p
        return u.p_star_dot + self.kp * e, e, p

    # a twin: the numeric form keeps l(q) in its state while the sensor holds q (a Python
    # comparison CasADi cannot trace); the symbolic form computes l(q) every tick, no state
    # (tests/test_block_convention.py and tests/test_compiled_scheme.py check they agree)
    def symbolic_output(self, t: Any, x: None, u: Any) -> tuple[Any, ...]:
        p = column(traced(self, "kinematics", self.kinematics, u.q), self.m,
                   f"block {self.name!r} kinematics(q)")
        e = u.p_star - p
        return u.p_star_dot + ca.DM(self.kp) * e, e, p

    def symbolic_state(self) -> None:
        return None  # the symbolic form computes l(q) every tick: it needs no held copy

    def symbolic_update(self, t: Any, x: None, u: Any) -> None:
        return None

    def update(self, t: float, x: Any, u: Any) -> Any:
        q = u.q
        if x is not None and same_values(x.q, q):
            return x
        return self.X(held(q), self._point(None, q))
