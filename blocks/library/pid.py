"""A discrete PID controller in parallel form, with derivative filter and anti-windup."""

from __future__ import annotations

import math
from typing import Any

import casadi as ca
import numpy as np

from ..core import (
    Block,
    Input,
    Output,
    ParameterError,
    check_broadcast,
    check_choice,
    check_nonnegative,
    check_positive,
    check_size,
)

__all__ = ["PID"]

#: The anti-windup schemes of `PID`.
ANTI_WINDUP = ("clamping", "back_calculation", "none")

#: The elementwise operations of the PID law, on arrays and on CasADi symbols: the law is
#: written once (`PID._terms`, `PID._next`) and serves the numeric and the symbolic form.
_NUMPY = {"min": np.minimum, "max": np.maximum, "where": np.where, "sign": np.sign,
          "and": np.logical_and, "ne": np.not_equal}
_CASADI = {"min": ca.fmin, "max": ca.fmax, "where": ca.if_else, "sign": ca.sign,
           "and": ca.logic_and, "ne": lambda a, b: a != b}


class PID(Block):
    r"""Discrete PID in parallel form, u = kp e + i + d, with output limits and anti-windup.

    The continuous law it discretises is the textbook (and python-control) parallel form
    ``C(s) = kp + ki / s + kd s / (Tf s + 1)``, whose derivative is filtered with time
    constant ``Tf = kd / (kp N)`` (give ``Tf`` or ``N``, not both; neither: no filter).
    With period ``T`` the block implements, for zero limits and zero initial state, exactly

    ``C(z) = kp + ki T / (z − 1) + kd (z − 1) / ((Tf + T) z − Tf)``

    — the integral by forward Euler (``i_{k+1} = i_k + T ki e_k``: i_k does not depend on
    e_k, so a pure I controller breaks loops), the filtered derivative by backward Euler
    (stable for every ``Tf >= 0``; ``Tf = 0`` is the backward difference). The tests check
    the block against ``scipy.signal.dlsim`` of this C(z).

    Output limits ``u_min <= u <= u_max`` are applied to the sum (a declared, visible limit,
    reported by the ``saturated`` output). Anti-windup while saturated:

    ``"clamping"`` (default)
        conditional integration: the integral is frozen at ticks where the output is
        saturated and ``ki e`` pushes further into the limit.
    ``"back_calculation"``
        ``i_{k+1} = i_k + T (ki e_k + (u_k − v_k) / Tt)`` with v the unsaturated sum and
        tracking time constant ``Tt`` (default sqrt(Ti Td), or Ti = kp/ki without a
        derivative, Åström and Hägglund).
    ``"none"``
        the integral runs on (windup), for comparison.

    Parameters
    ----------
    kp, ki, kd : float
        Proportional, integral (1/s) and derivative (s) gains, finite and >= 0.
    n : int
        Number of independent channels (same gains).
    period : float, keyword-only
        Sample period T, s.
    Tf : float, optional, keyword-only
        Derivative filter time constant, s (>= 0).
    N : float, optional, keyword-only
        Derivative filter coefficient, Tf = kd / (kp N) (> 0; needs kp > 0).
    u_min, u_max : float or array_like, keyword-only
        Output limits (±inf: none).
    anti_windup : str, keyword-only
        One of `ANTI_WINDUP`.
    Tt : float, optional, keyword-only
        Back-calculation tracking time constant, s (> 0).
    x0 : float or array_like, keyword-only
        Initial integral term i_0 (in units of u).
    """

    e = Input("n", doc="control error r − y")
    u = Output("n", feedthrough="direct", doc="control signal, within [u_min, u_max]")
    saturated = Output("n", feedthrough="direct", doc="1 where u is at a limit, else 0")
    #: The gains may change between runs (the compiled mode's tunable parameters); Tf and
    #: Tt stay as constructed, and a PID built with kp = kd = 0 has no feedthrough to tune.
    tunable = ("kp", "ki", "kd")

    def __init__(self, kp: float, ki: float = 0.0, kd: float = 0.0, n: int = 1, *,
                 period: Any, Tf: float | None = None, N: float | None = None,
                 u_min: Any = -math.inf, u_max: Any = math.inf, anti_windup: str = "clamping",
                 Tt: float | None = None, x0: Any = 0.0) -> None:
        super().__init__(period=period)
        self.kp, self.ki, self.kd = (check_nonnegative("PID", k, v)
                                     for k, v in (("kp", kp), ("ki", ki), ("kd", kd)))
        self.n = check_size("PID", "n", n)
        self.T = float(self.period)
        self.Tf = self._filter_constant(Tf, N)
        self.u_min = check_broadcast("PID", "u_min", u_min, self.n, allow_inf=True)
        self.u_max = check_broadcast("PID", "u_max", u_max, self.n, allow_inf=True)
        if (self.u_min > self.u_max).any():
            raise ParameterError(f"PID: parameters 'u_min', 'u_max': need u_min <= u_max, "
                                 f"got {u_min!r}, {u_max!r}")
        self.anti_windup = check_choice("PID", "anti_windup", anti_windup, ANTI_WINDUP)
        self.Tt = self._tracking_constant(Tt)
        self.x0 = check_broadcast("PID", "x0", x0, self.n)
        self.direct = self.kp > 0 or self.kd > 0
        self._dpole = self.Tf / (self.Tf + self.T)

    def _filter_constant(self, Tf: float | None, N: float | None) -> float:
        if Tf is not None and N is not None:
            raise ParameterError("PID: parameters 'Tf', 'N': give one of them, not both")
        if N is not None:
            N = check_positive("PID", "N", N)
            if self.kp == 0:
                raise ParameterError("PID: parameter 'N' needs kp > 0 (Tf = kd / (kp N)); "
                                     "give 'Tf' instead")
            return self.kd / (self.kp * N)
        return 0.0 if Tf is None else check_nonnegative("PID", "Tf", Tf)

    def _tracking_constant(self, Tt: float | None) -> float:
        if Tt is not None:
            return check_positive("PID", "Tt", Tt)
        if self.anti_windup != "back_calculation":
            return math.nan  # unused
        if self.ki == 0 or self.kp == 0:
            raise ParameterError("PID: parameter 'Tt' is needed for back-calculation "
                                 "without both kp and ki (no Ti = kp/ki to default to)")
        Ti = self.kp / self.ki
        return math.sqrt(Ti * self.kd / self.kp) if self.kd > 0 else Ti

    def initial_state(self) -> np.ndarray:
        """Rows: the integral term i, the previous error e_{k-1} and derivative term d_{k-1}
        (zero: the transfer function's initial rest)."""
        return np.vstack([self.x0, np.zeros(self.n), np.zeros(self.n)])

    def _terms(self, i: Any, e_prev: Any, d_prev: Any, e: Any, op: dict[str, Any]
               ) -> tuple[Any, Any, Any]:
        """(d_k, v_k unsaturated sum, u_k saturated) from the state rows and the error."""
        d = self._dpole * d_prev + self.kd / (self.Tf + self.T) * (e - e_prev)
        v = self.kp * e + i + d
        return d, v, op["min"](op["max"](v, self.u_min), self.u_max)

    def _next(self, i: Any, e: Any, v: Any, y: Any, op: dict[str, Any]) -> Any:
        """i_{k+1}: the integral advanced by T ki e_k, with the anti-windup."""
        rate = self.ki * e
        if self.anti_windup == "clamping":
            pushing = op["and"](op["ne"](y, v), op["sign"](rate) == op["sign"](v - y))
            rate = op["where"](pushing, 0.0, rate)
        elif self.anti_windup == "back_calculation":
            rate = rate + (y - v) / self.Tt
        return i + self.T * rate

    def output(self, t: float, x: np.ndarray, u: list[np.ndarray]
               ) -> tuple[np.ndarray, np.ndarray]:
        _, v, y = self._terms(x[0], x[1], x[2], u[0], _NUMPY)
        return y, (y != v).astype(float)

    def update(self, t: float, x: np.ndarray, u: list[np.ndarray]) -> np.ndarray:
        e = u[0]
        d, v, y = self._terms(x[0], x[1], x[2], e, _NUMPY)
        return np.vstack([self._next(x[0], e, v, y, _NUMPY), e, d])

    # symbolic form: the state rows (i, e_{k-1}, d_{k-1}) flattened, n values each
    def _rows(self, x: Any) -> tuple[Any, Any, Any]:
        n = self.n
        return x[:n], x[n:2 * n], x[2 * n:]

    def symbolic_output(self, t: Any, x: Any, u: list[Any]) -> tuple[Any, Any]:
        _, v, y = self._terms(*self._rows(x), u[0], _CASADI)
        return y, ca.if_else(y != v, 1.0, 0.0)

    def symbolic_update(self, t: Any, x: Any, u: list[Any]) -> Any:
        i, e_prev, d_prev = self._rows(x)
        d, v, y = self._terms(i, e_prev, d_prev, u[0], _CASADI)
        return ca.vertcat(self._next(i, u[0], v, y, _CASADI), u[0], d)
