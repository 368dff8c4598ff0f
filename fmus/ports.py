"""Ports of every scalar FMI type, carried as float64 arrays with exact conversion.

A port of an `~fmus.block.FMUBlock` is a float64 array; the FMU variables behind it may be of
any scalar type: FMI 2 ``Real``, ``Integer``, ``Boolean``, ``Enumeration``; FMI 3 ``Float64``,
``Float32``, ``Int8`` ... ``UInt64``, ``Boolean``, ``Enumeration``. `PortIO` reads and writes
the variables of a list of ports as one float vector:

- reading: every value converts exactly (Float32, integers and booleans are exact in a
  float64); a 64-bit integer beyond 2^53, which is not, raises `~fmus.errors.FMUValueError`;
- writing: a value for an integer variable must be a whole number within the type's range,
  for a Boolean 0 or 1, for a Float32 within its range (it is rounded to the nearest
  float32); anything else raises `~fmus.errors.FMUValueError` naming the port, the variable
  and the value (never a silent rounding or clipping).

``String`` and ``Binary`` variables cannot be ports (`check_port_type` refuses them with
`~fmus.errors.FMUUnsupportedError`); ``Real``/``Float64`` values take the fast path of raw
ctypes calls (`~fmus.value_refs.ValueRefs`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from .errors import FMUUnsupportedError, FMUValueError
from .instance import FMUInstance
from .value_refs import ValueRefs

__all__ = ["PortIO", "check_port_type", "REAL_TYPES", "INT_RANGES", "convert_value"]

REAL_TYPES = ("Real", "Float64")
#: Range of each integer type (FMI 2 Integer and Enumeration are 32-bit).
INT_RANGES = {
    "Integer": (-2**31, 2**31 - 1), "Enumeration": (-2**63, 2**63 - 1),
    "Int8": (-2**7, 2**7 - 1), "UInt8": (0, 2**8 - 1), "Int16": (-2**15, 2**15 - 1),
    "UInt16": (0, 2**16 - 1), "Int32": (-2**31, 2**31 - 1), "UInt32": (0, 2**32 - 1),
    "Int64": (-2**63, 2**63 - 1), "UInt64": (0, 2**64 - 1),
}
_F32_MAX = float(np.finfo(np.float32).max)
_EXACT = 2.0**53


def check_port_type(var: Any, kind: str, port: str, where: str) -> None:
    """Refuse a variable whose type cannot be a float port (String, Binary, Clock)."""
    if var.type in REAL_TYPES or var.type in INT_RANGES or var.type in ("Boolean", "Float32"):
        return
    raise FMUUnsupportedError(
        f"{where}: {kind} port {port!r}: variable {var.name!r} is of type {var.type}; ports "
        "carry numbers (Real/Float, Integer, Boolean, Enumeration), not strings, binaries or "
        "clocks"
    )


def convert_value(var: Any, value: Any, where: str) -> Any:
    """One Python value converted for ``var``'s type (parameters and start values).

    Raises
    ------
    FMUValueError
        A value that does not fit the type (NaN for a real, 1.5 for an integer...).
    """
    t = var.type
    try:
        if t in REAL_TYPES or t == "Float32":
            if isinstance(value, (bool, np.bool_, str)):
                raise ValueError
            v = float(value)
            if not np.isfinite(v) or (t == "Float32" and abs(v) > _F32_MAX):
                raise ValueError
            return v
        if t in INT_RANGES:
            if isinstance(value, (bool, np.bool_, str)) or float(value) != int(value):
                raise ValueError
            lo, hi = INT_RANGES[t]
            if not lo <= int(value) <= hi:
                raise ValueError
            return int(value)
        if t == "Boolean":
            if isinstance(value, str) or value not in (True, False, 0, 1):
                raise ValueError
            return bool(value)
        if t == "String":
            if not isinstance(value, str):
                raise ValueError
            return value
    except (TypeError, ValueError, OverflowError):
        raise FMUValueError(f"{where}: {value!r} is not a valid {t} value for {var.name!r}"
                            + (" (a finite number is required)" if t in REAL_TYPES else "")) \
            from None
    raise FMUUnsupportedError(f"{where}: variables of type {t} ({var.name!r}) cannot be set")


class _Group:
    """The variables of one non-real type, their positions in the port vector."""

    def __init__(self, vtype: str, variables: list, positions: np.ndarray,
                 labels: list[tuple[str, str]]) -> None:
        self.type = vtype
        self.vrs = [int(v.valueReference) for v in variables]
        self.pos = positions
        self.labels = labels  # (port, variable name) per position
        self.n = len(positions)


class PortIO:
    """Read / write the FMU variables of some ports as one float64 vector.

    Parameters
    ----------
    items : sequence of (port name, variable, size, first position)
        Every scalar variable (or FMI 3 array of ``size`` values) and where its values sit
        in the vector.
    n : int
        Length of the vector.
    where : str
        Prefix of error messages.
    """

    def __init__(self, items: Sequence[tuple[str, Any, int, int]], n: int, where: str) -> None:
        self.n = int(n)
        self.where = where
        real = [(p, v, s, k) for p, v, s, k in items if v.type in REAL_TYPES]
        self.real = ValueRefs([v.valueReference for _, v, _, _ in real],
                              sum(s for _, _, s, _ in real))
        self.real_pos = np.array([k + j for _, _, s, k in real for j in range(s)], dtype=int)
        self.real_all = len(real) == len(items) and np.array_equal(self.real_pos,
                                                                   np.arange(self.n))
        #: where to gather the port vector so that `write` needs no copy (real_all only)
        self.view = self.real.buf[:self.n] if self.real_all else np.zeros(self.n)
        by_type: dict[str, list] = {}
        for it in items:
            if it[1].type not in REAL_TYPES:
                by_type.setdefault(it[1].type, []).append(it)
        self.groups = [
            _Group(t, [v for _, v, _, _ in its],
                   np.array([k + j for _, _, s, k in its for j in range(s)], dtype=int),
                   [(p, v.name) for p, v, s, _ in its for _ in range(s)])
            for t, its in by_type.items()
        ]
        self.empty = not items
        self.positions = np.sort(np.concatenate([self.real_pos] + [g.pos for g in self.groups]))

    # -- reading ------------------------------------------------------------------------------
    def read(self, inst: FMUInstance, t: float, inputs: Any = None) -> np.ndarray:
        """The current values as a new float64 vector."""
        if self.real_all:
            return inst.get_real(self.real, t, inputs).copy()
        out = np.empty(self.n)
        if self.real.nvr:
            out[self.real_pos] = inst.get_real(self.real, t, inputs)[:self.real.n_values]
        for g in self.groups:
            vals = np.asarray(inst.get_typed(g.type, g.vrs, g.n, t), dtype=object)
            if g.type in ("Int64", "UInt64", "Enumeration") and any(abs(int(v)) > _EXACT
                                                                   for v in vals):
                j = next(i for i, v in enumerate(vals) if abs(int(v)) > _EXACT)
                p, name = g.labels[j]
                raise FMUValueError(
                    f"{self.where}: output port {p!r}: {g.type} variable {name!r} = {vals[j]} "
                    "does not fit a float64 exactly (|value| > 2^53)")
            out[g.pos] = vals.astype(float)
        return out

    # -- writing ------------------------------------------------------------------------------
    def write(self, inst: FMUInstance, values: np.ndarray, t: float, inputs: Any = None) -> None:
        """Set ``values`` (the whole vector) into the FMU, converted exactly (see module)."""
        if self.real_all:  # the common case (every port variable a real)
            if values is not self.view:  # (gathered straight into it: no copy)
                self.real.buf[:self.n] = values
            inst.set_real(self.real, t, inputs)
            return
        if self.real.nvr:
            self.real.buf[:self.real.n_values] = values[self.real_pos]
            inst.set_real(self.real, t, inputs)
        for g in self.groups:
            inst.set_typed(g.type, g.vrs, self._convert(g, values[g.pos]), t)

    def _convert(self, g: _Group, v: np.ndarray) -> list:
        t = g.type
        if t == "Float32":
            bad = ~np.isfinite(v) | (np.abs(v) > _F32_MAX)
            bad &= ~np.isnan(v)  # NaN is passed on as NaN (the FMU decides)
            need = f"a number within the Float32 range (|x| <= {_F32_MAX:.4g})"
            out = v.astype(np.float32).tolist()
        elif t == "Boolean":
            bad = (v != 0) & (v != 1)
            need = "0 or 1"
            out = [bool(x) for x in v]
        else:
            lo, hi = INT_RANGES[t]
            with np.errstate(invalid="ignore"):
                bad = ~np.isfinite(v) | (v != np.round(v)) | (v < lo) | (v > hi)
            need = f"a whole number in [{lo}, {hi}]"
            out = [int(x) for x in np.where(bad, 0, v)]
        if bad.any():
            j = int(np.argmax(bad))
            p, name = g.labels[j]
            raise FMUValueError(
                f"{self.where}: input port {p!r}: {float(v[j])!r} does not fit the {t} variable "
                f"{name!r} (needs {need})")
        return out
