"""Discrete integrator and backward-difference derivative (main loop lines 3 and 7)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..core import Block, Input, Output, check_broadcast, check_size
from ..named import State
from ..xp import NUMPY, Namespace, symbolic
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

    def update(self, t: float, x: np.ndarray, u: Any) -> np.ndarray:
        return x + self._T * u.u

    symbolic_update = update  # plain arithmetic: the same code traces


class DiscreteDerivative(Block):
    """Backward difference y_k = (u_k - u_{k-1}) / T (main loop line 7).

    Parameters
    ----------
    n, period
        As in `DiscreteIntegrator`: signal size, sample period T (s).
    x0 : array_like or None, keyword-only
        u_{-1}. None (default) takes u_{-1} = u_0, so the first output is zero.
    """

    u = Input("n", doc="signal")
    y = Output("n", feedthrough=True, doc="backward difference")

    def __init__(self, n: int = 1, *, period: Any, x0: Any = None) -> None:
        super().__init__(period=period)
        self.n = check_size("DiscreteDerivative", "n", n)
        self.x0 = None if x0 is None else check_broadcast("DiscreteDerivative", "x0", x0, self.n)
        self._T = float(self.period)
        self._started = np.ones(1)  # the "started" flag of every state after the first
        self._started.setflags(write=False)

    #: The state: 1.0 once u_{k-1} is known (0.0 at the first tick when x0 is None), u_{k-1}.
    X = State("started", "prev")

    def initial_state(self) -> Any:
        if self.x0 is None:
            return self.X(np.zeros(1), np.zeros(self.n))
        return self.X(np.ones(1), self.x0.copy())

    def output(self, t: float, x: Any, u: Any, xp: Namespace = NUMPY) -> Any:
        # times 0 or 1: (u - 0) * 0 is the zero output of the first tick (u is finite)
        return (u.u - x.prev) / self._T * x.started

    def update(self, t: float, x: Any, u: Any, xp: Namespace = NUMPY) -> Any:
        return self.X(xp.const(self._started), u.u)

    symbolic_output = symbolic(output)
    symbolic_update = symbolic(update)
