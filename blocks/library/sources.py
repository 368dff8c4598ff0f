"""Signal sources: constants and functions of time."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ..core import Block, Output, check_array, check_callable, check_size
from ..symbolic import column, traced
from ..xp import NUMPY, Namespace, symbolic

__all__ = ["Constant", "TimeFunction"]


class Constant(Block):
    """y = value, at all times.

    Parameters
    ----------
    value : array_like
        The constant; the output has its shape (a scalar gives shape (1,), a matrix stays a
        matrix).
    period : optional, keyword-only
        Sample period, s; None (default) makes it a continuous source.
    """

    y = Output("shape", doc="the constant value")
    tunable = ("value",)

    def __init__(self, value: Any, *, period: Any = None) -> None:
        super().__init__(period=period)
        value = check_array("Constant", "value", value)
        self.value = value.reshape(1) if value.ndim == 0 else value
        self.shape = self.value.shape

    def output(self, t: float, x: None, u: Any, xp: Namespace = NUMPY, p: Any = None) -> Any:
        return self.value if p is None else p.value  # p: the compiled mode's (blocks.xp)

    symbolic_output = symbolic(output)


class TimeFunction(Block):
    """y = f(t) for a Python callable, e.g. the reference r = sin t.

    Parameters
    ----------
    fn : callable
        ``fn(t) -> array_like`` of shape ``(n,)`` (a float when n = 1).
    n : int
        Output size.
    period : optional, keyword-only
        Sample period, s; None (default) evaluates it at every tick (continuous source).
    """

    y = Output("n", doc="f(t)")

    def __init__(self, fn: Callable[[float], Any], n: int = 1, *, period: Any = None) -> None:
        super().__init__(period=period)
        self.fn = check_callable("TimeFunction", "fn", fn)
        self.n = check_size("TimeFunction", "n", n)

    def output(self, t: float, x: None, u: Any) -> np.ndarray:
        return np.asarray(self.fn(t), dtype=float).reshape(self.n)

    # a twin: the user's fn, called with a symbol (and its failure to trace named)
    def symbolic_output(self, t: Any, x: None, u: Any) -> Any:
        return column(traced(self, "fn", self.fn, t), self.n, f"block {self.name!r} fn(t)")
