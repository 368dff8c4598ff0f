"""Sampling and delays: zero-order hold (a sensor), unit delay and transport delay."""

from __future__ import annotations

from fractions import Fraction
from typing import Any

import casadi as ca
import numpy as np

from ..core import (
    Block,
    Input,
    NotTraceableError,
    Output,
    ParameterError,
    as_period,
    check_broadcast,
    check_size,
)
from ..xp import NUMPY, Namespace, symbolic
from ._state import StateOutput

__all__ = ["ZeroOrderHold", "NoisyZeroOrderHold", "UnitDelay", "TransportDelay"]


class ZeroOrderHold(Block):
    """Sample-and-hold: y = u sampled every ``period`` and held in between (a sensor).

    Parameters
    ----------
    n : int
        Signal size.
    period : float, keyword-only
        Sample period, s.
    """

    u = Input("n", doc="signal")
    y = Output("n", feedthrough=True, doc="sampled signal")

    def __init__(self, n: int = 1, *, period: Any) -> None:
        super().__init__(period=period)
        self.n = check_size("ZeroOrderHold", "n", n)

    def output(self, t: float, x: None, u: Any, xp: Namespace = NUMPY) -> Any:
        return xp.copy(u.u)

    symbolic_output = symbolic(output)


class NoisyZeroOrderHold(ZeroOrderHold):
    """A sensor with white Gaussian noise: y = u + e sampled every ``period``, e ~ N(0, std²).

    Parameters
    ----------
    n, period
        As in `ZeroOrderHold`.
    std : float or array_like (n,), keyword-only
        Standard deviation of the noise (>= 0), per component.
    seed : int, keyword-only
        Seed of the noise; every run restarts the same sequence (set ``seed`` between runs to
        draw another).

    Notes
    -----
    In the compiled mode the noise is a stream (`blocks.symbolic.has_stream`): the run's draws
    are made from ``seed`` before it starts, the same numbers in the same order as the
    numeric block draws them (one ``standard_normal(n)`` per sample), and sample k reads row
    k. So a seed gives the same run in both modes.
    """

    def __init__(self, n: int = 1, *, period: Any, std: Any = 0.0, seed: int = 0) -> None:
        super().__init__(n, period=period)
        self.std = check_broadcast("NoisyZeroOrderHold", "std", std, self.n)
        if (self.std < 0).any():
            raise ParameterError(f"NoisyZeroOrderHold: parameter 'std' must be >= 0, got {std!r}")
        self.seed = seed
        self._t_last = -1.0
        self._e = np.zeros(self.n)

    @property
    def seed(self) -> int:
        """The noise seed (an integer >= 0)."""
        return self._seed

    @seed.setter
    def seed(self, value: int) -> None:
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
            raise ParameterError(f"NoisyZeroOrderHold: parameter 'seed' must be an integer "
                                 f">= 0, got {value!r}")
        self._seed = int(value)

    def initial_state(self) -> None:
        self._rng = np.random.default_rng(self._seed)  # a run starts the sequence again
        self._t_last = -1.0
        return None

    def output(self, t: float, x: None, u: Any) -> np.ndarray:
        if t != self._t_last:  # one draw per sample, however often the output is read
            self._t_last = t
            self._e = self.std * self._rng.standard_normal(self.n)
        return u.u + self._e

    def snapshot_state(self) -> dict[str, Any]:
        """The noise generator's state and the last sample's noise (what a run depends on
        outside ``x``), for a snapshot (`diagrams.snapshot`)."""
        return {"rng": self._rng.bit_generator.state, "t_last": self._t_last,
                "e": self._e.copy()}

    def restore_snapshot_state(self, saved: dict[str, Any]) -> None:
        """Continue the noise sequence where `snapshot_state` saved it."""
        self._rng = np.random.default_rng(self._seed)
        self._rng.bit_generator.state = saved["rng"]
        self._t_last, self._e = float(saved["t_last"]), np.asarray(saved["e"], float)

    def symbolic_stream(self, count: int) -> np.ndarray:
        """The noise of the first ``count`` samples, shape (count, n): e_k = std · N(0, 1)
        from ``default_rng(seed)``, as `output` draws them (NumPy fills the array in the same
        order as ``count`` calls of ``standard_normal(n)``)."""
        return self.std * np.random.default_rng(self._seed).standard_normal((count, self.n))

    # a twin: the numeric form draws the noise, the symbolic one reads it from the stream
    def symbolic_output(self, t: Any, x: None, u: Any) -> Any:
        """u + e_k, e_k this sample's row of the stream (``stream_value``, set by the
        compiled mode while tracing)."""
        e = getattr(self, "stream_value", None)
        if e is None:
            raise NotTraceableError(
                f"block {self.name!r} (NoisyZeroOrderHold): its noise is a stream "
                "(symbolic_stream) that only the compiled mode feeds; trace it with "
                "check_traceable(block, stream=n)")
        return u.u + e


class UnitDelay(StateOutput, Block):
    """y_k = u_{k-1} (y_0 = ``x0``): state-only output, breaks algebraic loops.

    Parameters
    ----------
    n, period
        As in `ZeroOrderHold`: signal size, sample period (s).
    x0 : float or array_like, keyword-only
        The first output, u_{-1}.
    """

    u = Input("n", doc="signal")
    y = Output("n", doc="signal one period ago")

    def update(self, t: float, x: Any, u: Any, xp: Namespace = NUMPY) -> Any:
        return xp.copy(u.u)

    symbolic_update = symbolic(update)


class TransportDelay(Block):
    """y_k = u_{k−s}: the input ``delay`` seconds ago, s = delay / period whole periods.

    The first s outputs are ``x0``. The output depends on the state only, so the delay breaks
    loops. A delay that is not a whole number of periods is refused (no rounding): choose
    the period to resolve it.

    Parameters
    ----------
    delay : float
        The delay, s: a positive whole multiple of ``period``.
    n : int
        Signal size.
    period : float, keyword-only
        Sample period, s.
    x0 : float or array_like, keyword-only
        The output before the first input arrives (one value, or n).
    """

    u = Input("n", doc="signal")
    y = Output("n", doc="signal delay seconds ago")

    def __init__(self, delay: Any, n: int = 1, *, period: Any, x0: Any = 0.0) -> None:
        super().__init__(period=period)
        d = as_period(delay, "TransportDelay parameter 'delay'")
        steps = d / self.period
        if steps.denominator != 1:
            raise ParameterError(
                f"TransportDelay: parameter 'delay' = {delay!r} s is not a whole number of "
                f"periods ({float(self.period):g} s): {float(steps):g} periods"
            )
        self.delay: Fraction = d
        self.steps = int(steps)
        self.n = check_size("TransportDelay", "n", n)
        self.x0 = check_broadcast("TransportDelay", "x0", x0, self.n)

    def initial_state(self) -> np.ndarray:
        """The last s inputs, oldest first (row 0 is this tick's output)."""
        return np.tile(self.x0, (self.steps, 1))

    def output(self, t: float, x: np.ndarray, u: Any) -> np.ndarray:
        return x[0].copy()

    def update(self, t: float, x: np.ndarray, u: Any) -> np.ndarray:
        return np.vstack([x[1:], u.u[None, :]])

    # a twin: the numeric buffer is a (steps, n) array shifted by np.vstack, the symbolic one
    # that array flattened row by row (the same layout), shifted by ca.vertcat
    # (tests/test_one_source.py checks they agree)
    def symbolic_output(self, t: Any, x: Any, u: Any) -> Any:
        return x[:self.n]

    def symbolic_update(self, t: Any, x: Any, u: Any) -> Any:
        return ca.vertcat(x[self.n:], u.u)
