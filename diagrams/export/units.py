"""The units of an exported diagram's ports, read from the port declarations
(`blocks.core.Input` / `Output` ``unit``), for ``modelDescription.xml``.

An exposed output has the unit its inner source port declares (followed through
sub-diagrams); an exposed input the unit its inner targets declare (they must agree). What a
port does not declare (pass-through blocks such as `ZeroOrderHold` or `Gain` have no unit)
the exporter's ``units`` argument gives, by port name: one unit, or one per scalar. Units
are written the FMI way: ``N.m``, ``rad/s2`` (`fmi_unit`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from fmus.errors import FMUExportError

from ..diagram import Diagram

__all__ = ["fmi_unit", "scalar_units"]

_SUPERSCRIPTS = str.maketrans({"²": "2", "³": "3", "⁻": "-", "¹": "1"})


def fmi_unit(unit: str) -> str:
    """``unit`` as an FMI unit name: ``"N m"`` -> ``"N.m"``, ``"rad/s²"`` -> ``"rad/s2"``."""
    return ".".join(unit.translate(_SUPERSCRIPTS).split())


def _declared_unit(d: Diagram, name: str, kind: str) -> str:
    """The unit the leaf ports behind exposed ``name`` declare ("" if none); they must agree."""
    specs = [blk.input_port(port) if kind == "input" else blk.output_port(port)
             for blk, port in d.exposed_leaves(name, kind)]
    units = {fmi_unit(s.unit) for s in specs if s.unit}
    if len(units) > 1:
        raise FMUExportError(f"export_fmu({d.name!r}): exposed input {name!r} feeds ports "
                             f"declared in different units {sorted(units)}")
    return units.pop() if units else ""


def scalar_units(d: Diagram, kind: str, names: Mapping[str, int],
                 given: Mapping[str, str | Sequence[str]] | None = None) -> list[str]:
    """One FMI unit (or "") per scalar of the exposed ports ``names`` (name -> size) of
    ``kind`` ("input" or "output"), in order: ``given[name]`` if there, else declared."""
    given = dict(given or {})
    out: list[str] = []
    for name, size in names.items():
        u = given.get(name)
        if u is None:
            out += [_declared_unit(d, name, kind)] * size
        elif isinstance(u, str):
            out += [fmi_unit(u)] * size
        elif len(u) == size and all(isinstance(x, str) for x in u):
            out += [fmi_unit(x) for x in u]
        else:
            raise FMUExportError(f"export_fmu({d.name!r}): units[{name!r}] must be one unit "
                                 f"or {size} units, got {u!r}")
    return out
