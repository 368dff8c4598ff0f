"""A discrete PID controller in parallel form, with derivative filter and anti-windup."""

from __future__ import annotations

import math
from typing import Any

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
from ..named import State
from ..xp import NUMPY, Namespace, symbolic

__all__ = ["PID"]

#: The anti-windup schemes of `PID`.
ANTI_WINDUP = ("clamping", "back_calculation", "none")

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

    #: The state: the integral term i, the previous error e_{k-1} and derivative term d_{k-1}.
    X = State("i", "e_prev", "d_prev")

    def initial_state(self) -> Any:
        """(i_0, e_{-1} = 0, d_{-1} = 0): zero but the integral, the transfer function's
        initial rest."""
        return self.X(self.x0, np.zeros(self.n), np.zeros(self.n))

    # The law is written once (numeric: xp=NUMPY and the block's own gains; symbolic: xp =
    # CASADI and the gains p of the compiled mode, blocks.xp).
    def _terms(self, x: Any, e: Any, p: Any, xp: Namespace) -> tuple[Any, Any, Any]:
        """(d_k, v_k unsaturated sum, u_k saturated) from the state and the error."""
        d = self._dpole * x.d_prev + p.kd / (self.Tf + self.T) * (e - x.e_prev)
        v = p.kp * e + x.i + d
        return d, v, xp.minimum(xp.maximum(v, self.u_min), self.u_max)

    def _next(self, i: Any, e: Any, v: Any, y: Any, p: Any, xp: Namespace) -> Any:
        """i_{k+1}: the integral advanced by T ki e_k, with the anti-windup."""
        rate = p.ki * e
        if self.anti_windup == "clamping":
            pushing = xp.logical_and(xp.not_equal(y, v), xp.sign(rate) == xp.sign(v - y))
            rate = xp.where(pushing, 0.0, rate)
        elif self.anti_windup == "back_calculation":
            rate = rate + (y - v) / self.Tt
        return i + self.T * rate

    def output(self, t: float, x: Any, u: Any, xp: Namespace = NUMPY, p: Any = None
               ) -> tuple[Any, Any]:
        _, v, y = self._terms(x, u.e, self if p is None else p, xp)
        return y, xp.as_float(xp.not_equal(y, v))

    def update(self, t: float, x: Any, u: Any, xp: Namespace = NUMPY, p: Any = None) -> Any:
        p = self if p is None else p
        d, v, y = self._terms(x, u.e, p, xp)
        return self.X(self._next(x.i, u.e, v, y, p, xp), u.e, d)

    symbolic_output = symbolic(output)
    symbolic_update = symbolic(update)
