"""Discrete LTI filters from python-control, and the paper's two low-pass filters."""

from __future__ import annotations

from typing import Any, NamedTuple

import casadi as ca
import numpy as np

from ..core import (
    Block,
    Input,
    Output,
    ParameterError,
    as_period,
    check_array,
    check_broadcast,
    check_choice,
    check_flag,
    check_positive,
    check_size,
)

__all__ = ["DiscreteLTI", "FirstOrderLowPass", "ButterworthLowPass2"]


def _control() -> Any:
    """python-control, imported on first use (its import takes ~2 s: scipy.signal, pyplot)."""
    import control

    return control


#: The discretisation methods of ``control.sample_system`` a `DiscreteLTI` accepts.
METHODS = ("zoh", "foh", "impulse", "tustin", "bilinear", "euler", "backward_diff", "matched")


class _Continuous(NamedTuple):
    """A continuous (A, B, C, D) of this module's own filters (no python-control object)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt: float | None = None


def _zoh(sys: _Continuous, T: float) -> _Continuous:
    """ZOH discretisation exactly as ``control.sample_system`` computes it (scipy's
    ``cont2discrete``: the exponential of [[A, B], [0, 0]] T), without importing control."""
    from scipy.linalg import expm

    A, B = (np.asarray(m, float) for m in (sys.A, sys.B))
    n, m = B.shape
    em = np.vstack((np.hstack((A, B)), np.zeros((m, n + m))))
    ms = expm(T * em)[:n, :]
    return _Continuous(ms[:, :n], ms[:, n:], np.asarray(sys.C, float),
                       np.asarray(sys.D, float), T)


def _discrete_ss(sys: Any, T: float, method: str) -> Any:
    """``sys`` as a discrete state space of period ``T`` (sampled if continuous)."""
    if isinstance(sys, _Continuous) and method == "zoh":
        return _zoh(sys, T)
    if isinstance(sys, _Continuous):
        sys = _control().ss(sys.A, sys.B, sys.C, sys.D)
    try:
        ss = _control().ss(sys)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"DiscreteLTI: parameter 'sys' is not a system: {exc}") from exc
    if ss.dt in (None, 0):
        return _control().sample_system(ss, T, method=method)
    if not np.isclose(ss.dt, T):
        raise ParameterError(f"DiscreteLTI: parameter 'sys': system dt={ss.dt} differs "
                             f"from period {T}")
    return ss


class DiscreteLTI(Block):
    """A linear filter from python-control, discretised for the block's period.

    A continuous ``TransferFunction``/``StateSpace`` is discretised with
    ``control.sample_system(sys, T, method)`` (ZOH by default: exact for inputs held over the
    period, as a switching signal is); a discrete one must have ``dt == period``. A SISO
    system can be applied to ``channels`` signals at once (the PCA filter of eq (19) acts on
    each workspace coordinate).

    Parameters
    ----------
    sys : control.TransferFunction or control.StateSpace
        The filter.
    period : float, keyword-only
        Sample period, s.
    channels : int
        Number of independent channels for a SISO ``sys`` (input/output size).
    method : str
        ``control.sample_system`` method (one of `METHODS`).
    updated_output : bool
        False: y_k = C x_k + D u_k (the textbook form). True: the output is computed from the
        state *after* this tick's update, y_k = C x_{k+1} + D u_k, which is what the paper's
        ``FiltFirstOrder`` returns (Appendix) — equivalent to the system (A, B, CA, CB + D).
    x0 : array_like, optional, keyword-only
        Initial state, (order,) or (order, channels); zero by default.
    """

    u = Input("n_in", doc="filter input")
    y = Output("n_out", feedthrough="direct", doc="filter output (feedthrough iff D ≠ 0)")

    def __init__(self, sys: Any, *, period: Any, channels: int = 1, method: str = "zoh",
                 updated_output: bool = False, x0: Any = None) -> None:
        super().__init__(period=period)
        check_choice("DiscreteLTI", "method", method, METHODS)
        self.updated_output = check_flag("DiscreteLTI", "updated_output", updated_output)
        self.channels = check_size("DiscreteLTI", "channels", channels)
        ss = _discrete_ss(sys, float(self.period), method)
        A, B, C, D = (np.asarray(m, dtype=float) for m in (ss.A, ss.B, ss.C, ss.D))
        self._C0, self._D0 = C, D
        self._c0, self._d0 = C[0], float(D[0, 0])
        if self.updated_output:  # the equivalent textbook system, for feedthrough and docs
            C, D = C @ A, C @ B + D
        if self.channels > 1 and (B.shape[1] != 1 or C.shape[0] != 1):
            raise ParameterError("DiscreteLTI: parameter 'channels' > 1 needs a SISO system")
        self.A, self.B, self.C, self.D = A, B, C, D
        self.order = A.shape[0]
        self.n_in = B.shape[1] * self.channels
        self.n_out = C.shape[0] * self.channels
        self.direct = bool(np.any(D != 0))
        self.x0 = self._initial(x0)
        self._plain = bool(self._C0.shape == (1, self.order) and self._C0[0, 0] == 1.0
                           and not self._C0[0, 1:].any() and not self._D0.any())
        self._siso = self.channels > 1 or (B.shape[1] == 1 and C.shape[0] == 1)
        if self._siso:
            self._a1, self._b1 = float(A[0, 0]), float(B[0, 0])
            self._b = B[:, 0][:, None]
            self._c = C[0]
            self._d = float(D[0, 0])
            self._a_row0 = A[0].copy()  # the first row of x_{k+1}: the plain updated output
        # which arithmetic `_next` and `output` take, chosen once: 1 a scalar filter (plain
        # floats), 2 first order per channel, 0 the general matrix form
        self._form = (1 if self.channels == 1 else 2) if self._siso and self.order == 1 else 0
        # a first-order filter that outputs its updated state: x_{k+1} is the output itself
        self.update_reads_output = self.updated_output and self._plain and self._form != 0

    def _initial(self, x0: Any) -> np.ndarray:
        shape = (self.order, self.channels)
        if x0 is None:
            return np.zeros(shape)
        arr = check_array(type(self).__name__, "x0", x0)
        if arr.size != self.order * self.channels:
            raise ParameterError(f"{type(self).__name__}: parameter 'x0' must be {shape} "
                                 f"values, got {x0!r}")
        return arr.reshape(shape)

    def initial_state(self) -> np.ndarray:
        return self.x0.copy()

    def _next(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """x_{k+1} = A x_k + B u_k (a new array)."""
        form = self._form
        if form == 1:  # scalar: plain floats
            return np.array([[self._a1 * x.item() + self._b1 * u.item()]])
        if form == 2:  # x_{k+1} = a x_k + b u_k per channel, (1, channels)
            return self._a1 * x + self._b1 * u
        return self.A.dot(x) + (self._b * u if self._siso else self.B.dot(u)[:, None])

    def output(self, t: float, x: np.ndarray, u: Any) -> np.ndarray:
        if self.updated_output:  # y = C_orig x_{k+1} + D_orig u
            if self._plain:  # y = the first row of x_{k+1}, computed alone
                form = self._form
                uu = u.u
                if form == 1:
                    return np.array([self._a1 * x.item() + self._b1 * uu.item()])
                if form == 2:
                    return self._a1 * x[0] + self._b1 * uu
                if self._siso:
                    return self._a_row0.dot(x) + self._b1 * uu
            xn = self._next(x, u.u)
            if self._plain:
                return xn[0]
            if self._siso:
                return self._c0.dot(xn) + self._d0 * u.u
            return self._C0.dot(xn[:, 0]) + self._D0.dot(u.u)
        if self._siso:
            return self._c.dot(x) + self._d * u.u
        return self.C.dot(x[:, 0]) + self.D.dot(u.u)

    def update(self, t: float, x: np.ndarray, u: Any, y: np.ndarray | None = None
               ) -> np.ndarray:
        if y is not None and self.update_reads_output:  # y is x_{k+1}, (channels,)
            return y[None]  # a view: the same values as `_next`, operation for operation
        return self._next(x, u.u)

    # a twin: the numeric form takes plain-float and per-channel fast paths, the symbolic
    # one the matrices; x is the (order, channels) state flattened row by row (the same
    # layout; tests/test_one_source.py checks they agree)
    def _symbolic_next(self, x: Any, u: Any) -> Any:
        X = ca.reshape(x, self.channels, self.order).T
        if self._siso:
            return ca.mtimes(ca.DM(self.A), X) + ca.mtimes(ca.DM(self._b), u.T)
        return ca.mtimes(ca.DM(self.A), X) + ca.mtimes(ca.DM(self.B), u)

    def symbolic_output(self, t: Any, x: Any, u: Any) -> Any:
        if self.updated_output:
            X, C, D = self._symbolic_next(x, u.u), self._C0, self._D0
        else:
            X, C, D = ca.reshape(x, self.channels, self.order).T, self.C, self.D
        if self._siso:
            return ca.mtimes(ca.DM(C[0]).T, X).T + float(D[0, 0]) * u.u
        return ca.mtimes(ca.DM(C), X) + ca.mtimes(ca.DM(D), u.u)

    def symbolic_update(self, t: Any, x: Any, u: Any) -> Any:
        return ca.reshape(self._symbolic_next(x, u.u).T, -1, 1)


def check_cutoff(block: str, alpha: float, period: Any, name: str = "alpha") -> float:
    """A filter cutoff α (rad/s) that a period T resolves: Section 6 asks T << π/α, we require
    T <= 0.1 π/α. The one α/T check: the filters and `diagrams.fig1.SchemeParams` call it."""
    a = check_positive(block, name, alpha)
    T = float(as_period(period, f"{block} period"))
    if T > 0.1 * np.pi / a:
        raise ParameterError(
            f"{block}: cutoff {name}={a} rad/s is too fast: it cannot be resolved with period "
            f"T={T} s; Section 6 asks T << pi/alpha (here pi/alpha = {np.pi / a:.4g} s; "
            "we require T <= 0.1 pi/alpha)"
        )
    return a


class FirstOrderLowPass(DiscreteLTI):
    """Unit-gain low-pass  ḟ = α(u − f): the SAA and RRS filters, eqs (15) and (27).

    Discretised exactly (ZOH) for the period; the output is the updated state, as the
    pseudo-code's ``FiltFirstOrder`` returns it.

    Parameters
    ----------
    alpha : float
        Cutoff α, rad/s (T <= 0.1 π/α is required, Section 6).
    n : int
        Number of channels.
    period : float, keyword-only
        Sample period, s.
    x0 : float or array_like, keyword-only
        Initial filter state f (one value, or n).
    """

    def __init__(self, alpha: float, n: int = 1, *, period: Any, x0: Any = 0.0) -> None:
        a = check_cutoff("FirstOrderLowPass", alpha, period)
        n = check_size("FirstOrderLowPass", "n", n)
        x0 = check_broadcast("FirstOrderLowPass", "x0", x0, n).reshape(1, n)
        sys = _Continuous(np.array([[-a]]), np.array([[a]]), np.array([[1.0]]),
                          np.array([[0.0]]))  # the state is f itself
        super().__init__(sys, period=period, channels=n, updated_output=True, x0=x0)
        self.alpha = a


class ButterworthLowPass2(DiscreteLTI):
    """Second-order Butterworth  f̈ = −√2 α ḟ − α² f + α² u: the PCA filter, eq (19).

    Discretised exactly (ZOH); output is the updated state's position, like
    ``FiltSecondOrderPC``. Applied to each of ``n`` channels.

    Parameters
    ----------
    alpha, n, period
        As in `FirstOrderLowPass`: cutoff α (rad/s), channels, sample period (s).
    x0 : array_like, optional, keyword-only
        Initial state (f, ḟ) per channel, shape (2, n); zero by default.
    """

    def __init__(self, alpha: float, n: int = 3, *, period: Any, x0: Any = None) -> None:
        a = check_cutoff("ButterworthLowPass2", alpha, period)
        n = check_size("ButterworthLowPass2", "n", n)
        sys = _Continuous(np.array([[0.0, 1.0], [-a * a, -np.sqrt(2) * a]]),
                          np.array([[0.0], [a * a]]), np.array([[1.0, 0.0]]), np.array([[0.0]]))
        super().__init__(sys, period=period, channels=n, updated_output=True, x0=x0)
        self.alpha = a
