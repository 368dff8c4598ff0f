"""Memoryless nonlinear blocks: saturation, relay (the switching law) and dead zone."""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from ..core import Block, Input, Output, ParameterError, check_broadcast, check_number, check_size
from ..xp import NUMPY, Namespace, symbolic

__all__ = ["Saturation", "Relay", "DeadZone"]


def _interval(block: str, lower: Any, upper: Any, n: int, allow_inf: bool
              ) -> tuple[np.ndarray, np.ndarray]:
    """The checked bounds ``lower <= upper`` of a saturation or a dead zone, n values each."""
    lo = check_broadcast(block, "lower", lower, n, allow_inf=allow_inf)
    hi = check_broadcast(block, "upper", upper, n, allow_inf=allow_inf)
    if (lo > hi).any():
        raise ParameterError(f"{block}: parameters 'lower', 'upper': need lower <= upper, "
                             f"got {lower!r}, {upper!r}")
    return lo, hi


class _Interval:
    """The (lower, upper, n, period) constructor of a Block limited by an interval."""

    #: Whether ±inf is an allowed bound (no limit on that side).
    _allow_inf = False

    def __init__(self, lower: Any, upper: Any, n: int = 1, *, period: Any = None) -> None:
        super().__init__(period=period)  # the Block's, next in the subclass's MRO
        kind = type(self).__name__
        self.n = check_size(kind, "n", n)
        self.lower, self.upper = _interval(kind, lower, upper, self.n,
                                           allow_inf=self._allow_inf)


class Saturation(_Interval, Block):
    """y = min(max(u, lower), upper): an explicit, visible limit.

    Parameters
    ----------
    lower, upper : float or array_like
        Limits, ``lower <= upper`` (one value, or one per element; ±inf for none).
    n : int
        Signal size.
    period : optional, keyword-only
        Sample period, s (None: continuous).
    """

    u = Input("n", doc="input")
    y = Output("n", feedthrough=True, doc="saturated input")

    _allow_inf = True

    def output(self, t: float, x: None, u: Any, xp: Namespace = NUMPY) -> Any:
        return xp.minimum(xp.maximum(u.u, xp.const(self.lower)), xp.const(self.upper))

    symbolic_output = symbolic(output)


class Relay(Block):
    """Switching law: y = on if u >= threshold else off, as in eqs (9), (13).

    Parameters
    ----------
    threshold, on, off : float
        Switching threshold and the two output levels.
    period : optional, keyword-only
        Sample period, s (None: continuous).
    """

    u = Input(1, doc="switching function (e.g. max_i sigma_i)")
    y = Output(1, feedthrough=True, doc="discontinuous signal")

    def __init__(self, threshold: float = 0.0, on: float = 1.0, off: float = 0.0, *,
                 period: Any = None) -> None:
        super().__init__(period=period)
        self.threshold = check_number("Relay", "threshold", threshold)
        self.on = check_number("Relay", "on", on)
        self.off = check_number("Relay", "off", off)
        self._on = np.array([self.on])
        self._off = np.array([self.off])

    def output(self, t: float, x: None, u: Any) -> np.ndarray:
        return self._on if u.u[0] >= self.threshold else self._off

    # a twin: the numeric branch returns the two held arrays (no allocation), a Python
    # `if` CasADi cannot trace (tests/test_compiled_library.py checks both modes agree)
    def symbolic_output(self, t: Any, x: None, u: Any) -> Any:
        return ca.if_else(u.u[0] >= self.threshold, self.on, self.off)


class DeadZone(_Interval, Block):
    """Dead zone: y = 0 for lower <= u <= upper, u − upper above, u − lower below.

    (Simulink's convention: the output is continuous and has slope 1 outside the zone.)

    Parameters
    ----------
    lower, upper : float or array_like
        The zone, ``lower <= upper`` (one value, or one per element).
    n, period
        As in `Saturation`: signal size, sample period (s; None: continuous).
    """

    u = Input("n", doc="input")
    y = Output("n", feedthrough=True, doc="input less the dead zone")

    def output(self, t: float, x: None, u: Any, xp: Namespace = NUMPY) -> Any:
        v, lo, hi = u.u, xp.const(self.lower), xp.const(self.upper)
        return xp.where(v > hi, v - hi, xp.where(v < lo, v - lo, 0.0))

    symbolic_output = symbolic(output)
