"""Parameter checks shared by every block: each refuses a bad value with a `ParameterError`
(or `PeriodError` for a sample period) whose message names the block and the parameter.

Type checks are strict: a bool is not a number, a string is not a bool or a number, and NaN or
inf is refused wherever a finite value is needed. `blocks.core` re-exports all of these.
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

import numpy as np

__all__ = [
    "PeriodError", "ParameterError", "as_period", "check_number", "check_positive",
    "check_nonnegative", "check_size", "check_flag", "check_choice", "check_callable",
    "check_array", "check_vector", "check_broadcast", "same_values", "held",
]

#: Periods are resolved to fractions of a second with at most this denominator (1 ns).
MAX_DENOMINATOR = 10**9


class PeriodError(ValueError):
    """A sample period that is not a positive exact decimal number of seconds."""


class ParameterError(ValueError):
    """A block parameter out of its range; the message names the block and parameter."""


def as_period(value: Any, what: str = "period") -> Fraction:
    """Return a sample period as an exact `Fraction` of seconds.

    Parameters
    ----------
    value : float, int, str, Fraction or Decimal
        The period in seconds. Floats are read as the decimal they were written as (the
        nearest fraction with denominator at most 1e9 that rounds to the same float), so
        ``0.0005`` is exactly 1/2000 s and ``0.1 + 0.2`` is exactly 3/10 s.
    what : str
        Name used in the error message.

    Raises
    ------
    PeriodError
        If the value is not finite, not positive, or not an exact decimal (e.g. 1/3 s).
    """
    if isinstance(value, bool):
        raise PeriodError(f"{what} must be a number of seconds, got {value!r}")
    if isinstance(value, float) and not math.isfinite(value):
        raise PeriodError(f"{what} must be finite, got {value!r}")
    try:
        if isinstance(value, float):
            frac = Fraction(value).limit_denominator(MAX_DENOMINATOR)
            if value == 0 or abs(float(frac) - value) > 1e-12 * abs(value):
                frac = Fraction(value)
        else:
            frac = Fraction(value)
    except (TypeError, ValueError, ZeroDivisionError) as exc:
        raise PeriodError(f"{what} must be a number of seconds, got {value!r}") from exc
    if frac <= 0:
        raise PeriodError(f"{what} must be positive, got {value!r}")
    den = frac.denominator
    for p in (2, 5):
        while den % p == 0:
            den //= p
    if den != 1 or frac.denominator > MAX_DENOMINATOR:
        raise PeriodError(
            f"{what} = {value!r} is not an exact decimal number of seconds with at most 9 "
            "decimals; multirate schedules need exact periods"
        )
    return frac


def _refuse(block: str, name: str, need: str, value: Any) -> ParameterError:
    return ParameterError(f"{block}: parameter {name!r} must be {need}, got {value!r}")


def check_number(block: str, name: str, value: Any) -> float:
    """Return ``value`` as a finite float; a bool, a string or NaN/inf is refused.

    Every scalar check below starts here, so ``Gain(True)``, ``Gain("2")`` and
    ``Gain(float("nan"))`` all raise `ParameterError` naming the block and the parameter.
    """
    if isinstance(value, (bool, np.bool_, str, bytes)) or not isinstance(
        value, (int, float, np.integer, np.floating, Fraction)
    ):
        raise _refuse(block, name, "a real number", value)
    v = float(value)
    if not math.isfinite(v):
        raise _refuse(block, name, "finite", value)
    return v


def check_positive(block: str, name: str, value: Any) -> float:
    """Return ``value`` as a float, refusing anything not a finite number > 0."""
    v = check_number(block, name, value)
    if not v > 0:
        raise _refuse(block, name, "finite and > 0", value)
    return v


def check_nonnegative(block: str, name: str, value: Any) -> float:
    """Return ``value`` as a float, refusing anything not a finite number >= 0."""
    v = check_number(block, name, value)
    if not v >= 0:
        raise _refuse(block, name, "finite and >= 0", value)
    return v


def check_size(block: str, name: str, value: Any) -> int:
    """Return ``value`` as an int, refusing anything that is not a whole number >= 1
    (``4.0`` is 4; ``True``, ``"4"`` and ``4.5`` are refused)."""
    whole = isinstance(value, (float, np.floating)) and math.isfinite(value) and value == int(value)
    ok = (isinstance(value, (int, np.integer)) or whole) and not isinstance(value, (bool, np.bool_))
    if not (ok and value >= 1):
        raise _refuse(block, name, "an integer >= 1", value)
    return int(value)


def check_flag(block: str, name: str, value: Any) -> bool:
    """Return ``value`` as a bool, refusing anything but True/False (a string is not a bool)."""
    if not isinstance(value, (bool, np.bool_)):
        raise _refuse(block, name, "True or False", value)
    return bool(value)


def check_choice(block: str, name: str, value: Any, choices: tuple[str, ...]) -> str:
    """Return ``value`` if it is one of the strings ``choices``."""
    if not isinstance(value, str) or value not in choices:
        raise _refuse(block, name, f"one of {list(choices)}", value)
    return value


def check_callable(block: str, name: str, value: Any) -> Any:
    """Return ``value`` if it can be called."""
    if not callable(value):
        raise _refuse(block, name, "callable", value)
    return value


def check_array(block: str, name: str, value: Any, shape: tuple[int, ...] | None = None,
                allow_inf: bool = False) -> np.ndarray:
    """Return ``value`` as a new float array of finite numbers (of ``shape`` if given).

    Booleans and strings are refused even inside arrays (``[True, 1]`` is not a vector).
    NaN is always refused; ±inf only unless ``allow_inf`` (a one-sided limit).
    """
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise _refuse(block, name, "an array of numbers", value) from exc
    if raw.dtype.kind not in "iuf" or raw.dtype == object:
        raise _refuse(block, name, "an array of real numbers (not bool or str)", value)
    arr = raw.astype(float)
    if shape is not None and arr.shape != shape:
        raise ParameterError(f"{block}: parameter {name!r} must have shape {shape}, "
                             f"got shape {arr.shape}")
    if np.isnan(arr).any() or not (allow_inf or np.isfinite(arr).all()):
        raise _refuse(block, name, "free of NaN" if allow_inf else "finite", value)
    return arr.copy()


def check_vector(block: str, name: str, value: Any, n: int) -> np.ndarray:
    """Return ``value`` as a new float array of exactly ``n`` finite values."""
    arr = check_array(block, name, value)
    if arr.shape != (n,):
        raise ParameterError(
            f"{block}: parameter {name!r} must have length {n}, got shape {np.shape(value)}"
        )
    return arr


def check_broadcast(block: str, name: str, value: Any, n: int, allow_inf: bool = False
                    ) -> np.ndarray:
    """Return a scalar or ``(n,)`` value as a new float array of ``n`` finite values."""
    arr = check_array(block, name, value, allow_inf=allow_inf)
    if arr.shape not in ((), (1,), (n,)):
        raise ParameterError(f"{block}: parameter {name!r} must be a number or {n} numbers, "
                             f"got shape {arr.shape}")
    return np.broadcast_to(arr, (n,)).copy()


def same_values(a: np.ndarray, b: np.ndarray) -> bool:
    """True when two arrays hold bit-identical values (for state-held results: an output
    may reuse what its state computed from the same input, and stay pure).

    The very same array holds the same values: the first test, without reading them. It is
    the common case when the state keeps its input with `held` (a sensor holding q gives the
    same read-only array tick after tick).
    """
    return a is b or (a.shape == b.shape and a.tobytes() == b.tobytes())


def held(a: np.ndarray) -> np.ndarray:
    """What a state keeps of an input array to compare the next ones with `same_values`: the
    array itself when it is read-only (the simulator hands every block read-only inputs,
    and nobody may write into them), else a read-only copy (a caller's own array, which it
    might change afterwards)."""
    if a.flags.writeable:
        a = a.copy()
        a.setflags(write=False)
    return a
