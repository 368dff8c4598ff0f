"""A 1-D lookup table y = f(u) interpolated with scipy, refusing out-of-range queries.

Its symbolic (compiled-mode) form writes the same interpolant in closed form: for each kind
the interval is chosen by the comparisons scipy (or ``np.interp``) makes and the value by its
arithmetic, so the compiled values equal the interpreted ones (the cubic spline's piecewise
polynomial agrees with scipy's B-spline evaluation to rounding).
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from ..core import Block, Input, Output, ParameterError, check_array, check_choice, check_size

__all__ = ["LookupTable", "LookupRangeError"]

#: What `LookupTable` does with a query outside the breakpoints.
EXTRAPOLATION = ("error", "hold", "linear")


class LookupRangeError(ValueError):
    """A lookup-table query outside the breakpoints while ``extrapolate="error"``."""


class LookupTable(Block):
    """y = f(u), f interpolating the table (breakpoints, values), elementwise on u.

    Interpolation by ``scipy.interpolate.interp1d`` (``kind`` "linear", "nearest",
    "previous", "next" or "cubic"). A query outside ``[breakpoints[0], breakpoints[-1]]``
    is an error (`LookupRangeError`, reported by the simulator with the block, time and
    input) unless an extrapolation mode is chosen: ``"hold"`` keeps the end values,
    ``"linear"`` extends the end segments (refused for "previous" and "next", which have no
    value below, resp. above, the table). Nothing is clipped silently.

    The compiled mode evaluates the same interpolant in closed form (docs/compiled.md); a
    query the numeric block refuses gives +inf there, and the compiled run stops with a
    `NonFiniteValueError` naming the table's output and the query's range.

    Parameters
    ----------
    breakpoints : array_like (N,)
        Strictly increasing, finite, N >= 2 (N >= 4 for "cubic").
    values : array_like (N,)
        f at the breakpoints, finite.
    n : int
        Input (and output) size: n independent queries of the same table.
    kind : str
        Interpolation kind, as above.
    extrapolate : str
        One of `EXTRAPOLATION`.
    period : optional, keyword-only
        Sample period, s (None: continuous).
    """

    u = Input("n", doc="query points")
    y = Output("n", feedthrough=True, doc="interpolated values")

    def __init__(self, breakpoints: Any, values: Any, n: int = 1, kind: str = "linear",
                 extrapolate: str = "error", *, period: Any = None) -> None:
        super().__init__(period=period)
        self.breakpoints = check_array("LookupTable", "breakpoints", breakpoints)
        self.values = check_array("LookupTable", "values", values)
        bp = self.breakpoints
        if bp.ndim != 1 or bp.size < 2 or not (np.diff(bp) > 0).all():
            raise ParameterError(f"LookupTable: parameter 'breakpoints' must be >= 2 strictly "
                                 f"increasing numbers, got {breakpoints!r}")
        if self.values.shape != bp.shape:
            raise ParameterError(f"LookupTable: parameter 'values' must have the shape of "
                                 f"'breakpoints' {bp.shape}, got {self.values.shape}")
        self.n = check_size("LookupTable", "n", n)
        self.kind = check_choice("LookupTable", "kind", kind,
                                 ("linear", "nearest", "previous", "next", "cubic"))
        if kind == "cubic" and bp.size < 4:
            raise ParameterError("LookupTable: parameter 'kind' 'cubic' needs >= 4 breakpoints")
        self.extrapolate = check_choice("LookupTable", "extrapolate", extrapolate, EXTRAPOLATION)
        if extrapolate == "linear" and kind in ("previous", "next"):
            side = "below" if kind == "previous" else "above"
            raise ParameterError(
                f"LookupTable: parameter 'extrapolate' 'linear' is undefined for kind {kind!r}, "
                f"which has no value {side} the table (scipy returns NaN there); choose "
                "'hold' or 'error'")
        self._lo, self._hi = float(bp[0]), float(bp[-1])
        fill = "extrapolate" if extrapolate == "linear" else np.nan
        from scipy.interpolate import interp1d  # deferred: scipy.interpolate takes ~1 s

        self._f = interp1d(bp, self.values, kind=kind, bounds_error=False, fill_value=fill,
                           assume_sorted=True)

    def output(self, t: float, x: None, u: Any) -> np.ndarray:
        q = u.u
        outside = (q < self._lo) | (q > self._hi)
        if outside.any():
            if self.extrapolate == "error":
                raise LookupRangeError(
                    f"{self.name}: query {q[outside].tolist()} outside the table "
                    f"[{self._lo:g}, {self._hi:g}]; choose extrapolate='hold' or 'linear' "
                    "to allow it")
            if self.extrapolate == "hold":
                q = np.minimum(np.maximum(q, self._lo), self._hi)
        return np.asarray(self._f(q), dtype=float)

    # -- symbolic form (compiled mode) ----------------------------------------------------------
    @property
    def symbolic_failure(self) -> str | None:
        """What a non-finite output means in the compiled mode (see `symbolic_output`)."""
        rng = f"[{self._lo:g}, {self._hi:g}]"
        if self.extrapolate == "error":
            return (f"a query outside the table {rng} (extrapolate='error'; the interpreted "
                    "run raises LookupRangeError there)")
        return None

    # a twin: the numeric form is SciPy's interpolant and raises out of range, the symbolic
    # one the same pieces in closed form (test_compiled_library.py: equal everywhere)
    def symbolic_output(self, t: Any, x: None, u: Any) -> Any:
        """The interpolant in closed form; +inf where the numeric block refuses the query.

        A query outside the table with ``extrapolate="error"`` gives +inf: the compiled run
        then stops with a `NonFiniteValueError` naming this output and `symbolic_failure`.
        """
        q = u.u
        if self.extrapolate == "hold":
            q = ca.fmin(ca.fmax(q, self._lo), self._hi)
        y = _PIECEWISE[self.kind](self, q)
        if self.extrapolate != "error":
            return y
        return ca.if_else(ca.logic_or(q < self._lo, q > self._hi), ca.inf, y)


def _chain(q: Any, conds: list[tuple[float, Any]], last: Any, strict: bool) -> Any:
    """``value_j`` for the first (bound_j, value_j) with q < bound_j (q <= bound_j unless
    ``strict``), else ``last``: an interval search written as nested ``if_else``."""
    expr = last
    for bound, value in reversed(conds):
        expr = ca.if_else(q < bound if strict else q <= bound, value, expr)
    return expr


def _linear(table: LookupTable, q: Any) -> Any:
    """np.interp in range (interval x_j <= q < x_j+1, value s_j (q - x_j) + y_j); scipy's
    searchsorted form (x_j < q <= x_j+1, end segments extended) when extrapolating."""
    x, y = table.breakpoints.tolist(), table.values.tolist()
    s = (np.diff(table.values) / np.diff(table.breakpoints)).tolist()
    seg = [s[j] * (q - x[j]) + y[j] for j in range(len(s))]
    if table.extrapolate == "linear":
        return _chain(q, list(zip(x[1:-1], seg[:-1], strict=True)), seg[-1], strict=False)
    return _chain(q, list(zip(x[1:], seg, strict=True)), y[-1], strict=True)


def _nearest(table: LookupTable, q: Any) -> Any:
    half = table.breakpoints / 2.0
    bds = (half[1:] + half[:-1]).tolist()  # scipy's midpoints; a tie goes to the left
    y = table.values.tolist()
    return _chain(q, list(zip(bds, y[:-1], strict=True)), y[-1], strict=False)


def _previous(table: LookupTable, q: Any) -> Any:
    shift = np.nextafter(table.breakpoints, -np.inf).tolist()  # as scipy shifts them
    y = table.values.tolist()
    return _chain(q, list(zip(shift[1:], y[:-1], strict=True)), y[-1], strict=False)


def _next(table: LookupTable, q: Any) -> Any:
    shift = np.nextafter(table.breakpoints, np.inf).tolist()
    y = table.values.tolist()
    return _chain(q, list(zip(shift[:-1], y[:-1], strict=True)), y[-1], strict=True)


def _cubic(table: LookupTable, q: Any) -> Any:
    """scipy's not-a-knot cubic B-spline (``make_interp_spline(k=3)``) as its piecewise
    polynomial, each piece in Horner form; the end pieces extend beyond the table."""
    from scipy.interpolate import PPoly, make_interp_spline

    pp = PPoly.from_spline(make_interp_spline(table.breakpoints, table.values, k=3,
                                              check_finite=False))
    keep = np.flatnonzero(np.diff(pp.x) > 0)  # the spline's knots repeat at the ends
    pieces = []
    for i in keep:
        dx = q - float(pp.x[i])
        c = pp.c[:, i].tolist()
        pieces.append(((c[0] * dx + c[1]) * dx + c[2]) * dx + c[3])
    ends = [float(pp.x[i + 1]) for i in keep[:-1]]
    return _chain(q, list(zip(ends, pieces[:-1], strict=True)), pieces[-1], strict=True)


_PIECEWISE = {"linear": _linear, "nearest": _nearest, "previous": _previous, "next": _next,
              "cubic": _cubic}
