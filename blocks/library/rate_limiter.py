"""A discrete rate limiter: the output follows the input with bounded slopes."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..core import Block, Input, Output, check_broadcast, check_positive, check_size
from ..xp import NUMPY, Namespace, symbolic

__all__ = ["RateLimiter"]


class RateLimiter(Block):
    """y_k = y_{k-1} + clip(u_k − y_{k-1}, −falling T, rising T).

    Parameters
    ----------
    rising : float
        Largest upward slope dy/dt, units of u per second (> 0).
    falling : float, optional
        Largest downward slope |dy/dt| (> 0); default: ``rising``.
    n : int
        Signal size.
    period : float, keyword-only
        Sample period T, s.
    x0 : float or array_like, keyword-only
        y_{-1}, the value the output starts from.
    """

    u = Input("n", doc="signal to follow")
    y = Output("n", feedthrough=True, doc="rate-limited signal")

    def __init__(self, rising: float, falling: float | None = None, n: int = 1, *,
                 period: Any, x0: Any = 0.0) -> None:
        super().__init__(period=period)
        self.rising = check_positive("RateLimiter", "rising", rising)
        self.falling = self.rising if falling is None else check_positive(
            "RateLimiter", "falling", falling)
        self.n = check_size("RateLimiter", "n", n)
        self.x0 = check_broadcast("RateLimiter", "x0", x0, self.n)
        T = float(self.period)
        self._up, self._down = self.rising * T, -self.falling * T

    def initial_state(self) -> np.ndarray:
        return self.x0.copy()  # the state is y_{k-1}

    def output(self, t: float, x: Any, u: Any, xp: Namespace = NUMPY) -> Any:
        return x + xp.minimum(xp.maximum(u.u - x, self._down), self._up)  # np.clip's

    def update(self, t: float, x: Any, u: Any, xp: Namespace = NUMPY) -> Any:
        return self.output(t, x, u, xp)

    symbolic_output = symbolic(output)
    symbolic_update = symbolic(update)
