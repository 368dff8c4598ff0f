"""Port units: parsed into SI dimensions and a scale, compared when `Diagram.connect` wires two
ports (docs/blocks.md lists every block's units; docs/choices.md says why a table, not pint).

A unit string is a product of symbols with integer exponents: ``"N m"``, ``"N.m"``,
``"N*m"``, ``"rad/s"``, ``"rad/s^2"``, ``"rad/s2"`` (the FMI spelling), ``"rad/s²"``,
``"1/s"``. Two declared units connect when they are the same quantity in the same scale
(``"N m"`` and ``"J"``, ``"rad/s2"`` and ``"rad/s²"``); the value passes unchanged, so
``rad`` -> ``deg`` (same dimension, another scale) and ``N m`` -> ``m`` (another dimension)
are refused. The angle is a dimension of its own here (SI calls it dimensionless), so that
``rad`` -> ``m`` is refused too. A port with no unit (``""``) or a dimensionless one
(``"1"``, ``"-"``) connects to anything.
"""

from __future__ import annotations

import math
import re

from .errors import DiagramError

__all__ = ["UnitMismatchError", "parse_unit", "check_connection", "same_unit"]

# dimensions: m, kg, s, A, K, mol, cd, angle
_DIMS = ("m", "kg", "s", "A", "K", "mol", "cd", "rad")


def _d(**exps: int) -> tuple[int, ...]:
    return tuple(exps.get(k, 0) for k in _DIMS)


#: symbol -> (scale to SI, dimension exponents)
_SYMBOLS: dict[str, tuple[float, tuple[int, ...]]] = {
    "m": (1.0, _d(m=1)), "mm": (1e-3, _d(m=1)), "cm": (1e-2, _d(m=1)), "km": (1e3, _d(m=1)),
    "kg": (1.0, _d(kg=1)), "g": (1e-3, _d(kg=1)),
    "s": (1.0, _d(s=1)), "ms": (1e-3, _d(s=1)), "min": (60.0, _d(s=1)), "h": (3600.0, _d(s=1)),
    "Hz": (1.0, _d(s=-1)),
    "A": (1.0, _d(A=1)), "K": (1.0, _d(K=1)), "mol": (1.0, _d(mol=1)), "cd": (1.0, _d(cd=1)),
    "rad": (1.0, _d(rad=1)), "deg": (math.pi / 180.0, _d(rad=1)),
    "rev": (2.0 * math.pi, _d(rad=1)), "rpm": (2.0 * math.pi / 60.0, _d(rad=1, s=-1)),
    "N": (1.0, _d(kg=1, m=1, s=-2)), "J": (1.0, _d(kg=1, m=2, s=-2)),
    "W": (1.0, _d(kg=1, m=2, s=-3)), "Pa": (1.0, _d(kg=1, m=-1, s=-2)),
    "V": (1.0, _d(kg=1, m=2, s=-3, A=-1)),
}
_DIMENSIONLESS = {"", "1", "-"}
_SUPERSCRIPTS = str.maketrans("⁰¹²³⁴⁵⁶⁷⁸⁹⁻", "0123456789-")
_TERM = re.compile(r"^([A-Za-z]+)(?:\^|\*\*)?(-?\d+)?$")


class UnitMismatchError(DiagramError):
    """`Diagram.connect` refused two ports whose declared units differ (names both)."""


def parse_unit(unit: str) -> tuple[float, tuple[int, ...]] | None:
    """``(scale to SI, dimension exponents)`` of a unit string; None when a symbol is not in
    the table (such a unit connects only to the identical string).

    Examples
    --------
    >>> parse_unit("rad/s2") == parse_unit("rad/s²") == parse_unit("rad s^-2")
    True
    """
    text = unit.strip().translate(_SUPERSCRIPTS)
    if text in _DIMENSIONLESS:
        return 1.0, _d()
    scale, dims = 1.0, [0] * len(_DIMS)
    for i, chunk in enumerate(text.split("/")):
        if i > 1 or not chunk.strip():
            return None  # "a/b/c" is ambiguous: refuse to guess
        for term in re.split(r"[\s.*·]+", chunk.strip()):
            if term == "1" and i == 0:
                continue
            m = _TERM.match(term)
            if m is None or m.group(1) not in _SYMBOLS:
                return None
            exp = int(m.group(2) or 1) * (-1 if i else 1)
            s, d = _SYMBOLS[m.group(1)]
            scale *= s ** exp
            dims = [a + exp * b for a, b in zip(dims, d, strict=True)]
    return scale, tuple(dims)


def _free(unit: str) -> bool:
    return unit.strip() in _DIMENSIONLESS


def same_unit(a: str, b: str) -> bool:
    """True when a value in unit ``a`` may be read as unit ``b`` unchanged (or either is
    undeclared or dimensionless)."""
    if _free(a) or _free(b) or a.strip() == b.strip():
        return True
    pa, pb = parse_unit(a), parse_unit(b)
    if pa is None or pb is None:
        return False
    return pa[1] == pb[1] and math.isclose(pa[0], pb[0], rel_tol=1e-12)


def check_connection(diagram: str, src: str, src_unit: str, dst: str, dst_unit: str) -> None:
    """Refuse wiring output ``src`` (unit ``src_unit``) to input ``dst`` (``dst_unit``).

    Raises
    ------
    UnitMismatchError
        Naming the diagram, both ports and both units (and a unit the table does not know).
    """
    if same_unit(src_unit, dst_unit):
        return
    unknown = [u for u in (src_unit, dst_unit) if parse_unit(u) is None]
    why = (f"; unit {unknown[0]!r} is not in diagrams.units' table, so only the identical "
           "string connects" if unknown else "")
    raise UnitMismatchError(
        f"{diagram}: cannot connect output {src!r} [{src_unit}] to input {dst!r} "
        f"[{dst_unit}]: the units differ{why}; convert in between (a Gain) or fix the "
        "declaration")
