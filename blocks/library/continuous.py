"""Continuous-time blocks: LTI state space and a general ODE."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ..core import Block, Input, Output, ParameterError, check_array, check_callable, check_size
from ..symbolic import column, traced
from ..xp import NUMPY, Namespace, symbolic

__all__ = ["StateSpace", "ODE"]


class StateSpace(Block):
    """Continuous LTI  ẋ = A x + B u,  y = C x + D u (feedthrough iff D ≠ 0).

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction, or a tuple (A, B, C, D)
        A continuous-time system.
    x0 : array_like, optional, keyword-only
        Initial state (zero by default).
    """

    u = Input("n_in", doc="input")
    y = Output("n_out", feedthrough="direct", doc="C x + D u (feedthrough iff D ≠ 0)")

    def __init__(self, sys: Any, *, x0: Any = None) -> None:
        super().__init__(period=None)
        import control  # deferred: importing python-control takes ~2 s (scipy.signal, pyplot)

        try:
            ss = control.ss(*sys) if isinstance(sys, tuple) else control.ss(sys)
        except (TypeError, ValueError) as exc:
            raise ParameterError(f"StateSpace: parameter 'sys' is not a system: {exc}") from exc
        if ss.dt not in (None, 0):
            raise ParameterError(f"StateSpace: parameter 'sys' must be continuous, "
                                 f"got dt={ss.dt}")
        self.A, self.B, self.C, self.D = (np.asarray(m, float) for m in (ss.A, ss.B, ss.C, ss.D))
        self.n_x, self.n_in, self.n_out = self.A.shape[0], self.B.shape[1], self.C.shape[0]
        self.direct = bool(np.any(self.D != 0))
        self.x0 = (np.zeros(self.n_x) if x0 is None
                   else check_array("StateSpace", "x0", x0).reshape(-1))
        if self.x0.size != self.n_x:
            raise ParameterError(f"StateSpace: parameter 'x0' must be {self.n_x} values, "
                                 f"got {x0!r}")

    def initial_state(self) -> np.ndarray:
        return self.x0.copy()

    def output(self, t: float, x: Any, u: Any, xp: Namespace = NUMPY) -> Any:
        return xp.matmul(self.C, x) + xp.matmul(self.D, u.u)

    def derivative(self, t: float, x: Any, u: Any, xp: Namespace = NUMPY) -> Any:
        return xp.matmul(self.A, x) + xp.matmul(self.B, u.u)

    symbolic_output = symbolic(output)
    symbolic_derivative = symbolic(derivative)


class ODE(Block):
    """ẋ = f(t, x, u), y = x: a continuous plant given by a Python callable.

    Parameters
    ----------
    rhs : callable
        ``rhs(t, x, u) -> dx/dt`` with ``u`` the input array.
    x0 : array_like
        Initial state; its size is the state's and the output's.
    n_in : int
        Input size.
    """

    u = Input("n_in", doc="input")
    x = Output("n_x", doc="state (no feedthrough)")

    def __init__(self, rhs: Callable[[float, np.ndarray, np.ndarray], Any], x0: Any,
                 n_in: int = 1) -> None:
        super().__init__(period=None)
        self.rhs = check_callable("ODE", "rhs", rhs)
        self.x0 = check_array("ODE", "x0", x0).reshape(-1)
        self.n_x, self.n_in = self.x0.size, check_size("ODE", "n_in", n_in)

    def initial_state(self) -> np.ndarray:
        return self.x0.copy()

    def output(self, t: float, x: Any, u: Any, xp: Namespace = NUMPY) -> Any:
        return xp.copy(x)

    symbolic_output = symbolic(output)

    def derivative(self, t: float, x: np.ndarray, u: Any) -> np.ndarray:
        return np.asarray(self.rhs(t, x, u.u), float)

    # a twin: the user's rhs, called with symbols (and its failure to trace named)
    def symbolic_derivative(self, t: Any, x: Any, u: Any) -> Any:
        return column(traced(self, "rhs", self.rhs, t, x, u.u), self.n_x,
                      f"block {self.name!r} rhs(t, x, u)")
