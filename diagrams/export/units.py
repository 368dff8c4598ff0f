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


def _declared(d: Diagram, path: str, kind: str) -> list[str]:
    """The units the leaf ports behind ``path`` ("block.port") declare ("" where none)."""
    name, port = path.split(".", 1)
    blk = d.blocks[name]
    if isinstance(blk, Diagram):
        exports = blk._in_exports if kind == "input" else blk._out_exports
        if port in exports:
            inner = exports[port]
            return [u for t in (inner if kind == "input" else [inner])
                    for u in _declared(blk, t, kind)]
        return _declared(blk, port, kind)
    spec = blk.input_port(port) if kind == "input" else blk.output_port(port)
    return [spec.unit]


def _declared_unit(d: Diagram, name: str, kind: str) -> str:
    targets = d._in_exports[name] if kind == "input" else [d._out_exports[name]]
    units = {fmi_unit(u) for t in targets for u in _declared(d, t, kind) if u}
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
