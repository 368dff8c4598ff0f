"""Discrete integrator and backward-difference derivative (main loop lines 3 and 7)."""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from ..core import Block, Input, Output, check_broadcast, check_size
from ._state import StateOutput

__all__ = ["DiscreteIntegrator", "DiscreteDerivative"]


class DiscreteIntegrator(StateOutput, Block):
    """Forward-Euler integrator y_k = x_k, x_{k+1} = x_k + T u_k (main loop line 3).

    The output depends only on the state, so the integrator breaks loops (the λ integrator
    of Fig. 1 reads λ̇ computed at the previous tick, as the pseudo-code does).

    Parameters
    ----------
    n : int
        Signal size.
    period : float, keyword-only
        Sample period T, s.
    x0 : float or array_like, keyword-only
        Initial value of the integral (one value, or n).
    """

    u = Input("n", doc="rate")
    y = Output("n", doc="integral")

    def __init__(self, n: int = 1, *, period: Any, x0: Any = 0.0) -> None:
        super().__init__(n, period=period, x0=x0)
        self._T = float(self.period)

    def update(self, t: float, x: np.ndarray, u: list[np.ndarray]) -> np.ndarray:
        return x + self._T * u[0]

    symbolic_update = update  # plain arithmetic: the same code traces


class DiscreteDerivative(Block):
    """Backward difference y_k = (u_k - u_{k-1}) / T (main loop line 7).

    Parameters
    ----------
    n, period
        As in `DiscreteIntegrator`: signal size, sample period T (s).
    x0 : array_like or None, keyword-only
        u_{-1}, the state. None (default) takes u_{-1} = u_0, so the first output is zero.
    """

    u = Input("n", doc="signal")
    y = Output("n", feedthrough=True, doc="backward difference")

    def __init__(self, n: int = 1, *, period: Any, x0: Any = None) -> None:
        super().__init__(period=period)
        self.n = check_size("DiscreteDerivative", "n", n)
        self.x0 = None if x0 is None else check_broadcast("DiscreteDerivative", "x0", x0, self.n)
        self._T = float(self.period)

    def initial_state(self) -> np.ndarray | None:
        return None if self.x0 is None else self.x0.copy()

    def output(self, t: float, x: np.ndarray | None, u: list[np.ndarray]) -> np.ndarray:
        return np.zeros(self.n) if x is None else (u[0] - x) / self._T

    def symbolic_state(self) -> np.ndarray:
        # [started, u_{k-1}]: with x0=None the numeric state starts as None (no u_{-1})
        prev = np.zeros(self.n) if self.x0 is None else self.x0
        return np.concatenate([[0.0 if self.x0 is None else 1.0], prev])

    def symbolic_state_from(self, x: np.ndarray | None) -> np.ndarray:
        """A numeric state (as a run holds it) in the symbolic layout [started, u_{k-1}]."""
        return np.concatenate([[0.0], np.zeros(self.n)]) if x is None else \
            np.concatenate([[1.0], np.asarray(x, float).ravel()])

    def symbolic_output(self, t: Any, x: Any, u: list[Any]) -> Any:
        return ca.if_else(x[0] > 0, (u[0] - x[1:]) / self._T, ca.DM.zeros(self.n))

    def update(self, t: float, x: np.ndarray | None, u: list[np.ndarray]) -> np.ndarray:
        return u[0].copy()

    def symbolic_update(self, t: Any, x: Any, u: list[Any]) -> Any:
        return ca.vertcat(1.0, u[0])
