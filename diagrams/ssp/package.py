"""SSP 1.0 packages (``.ssp``): FMUs, their connections and parameter values, for any
co-simulation master (docs/fmu.md, "SSP packages").

- `export_ssp` writes one: ``resources/<name>.fmu`` per component, ``SystemStructure.ssd``
  (the components with every input and output connector and its unit, the scalar
  connections, the step size and stop time the master reads) and one ``resources/<name>.ssv``
  per component with parameter values.
- `from_ssp` reads one (ours or any with FMU components and Real connectors) into a
  `Diagram` of `fmus.FMUBlock`s wired as its connections say, whatever their order.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import weakref
import zipfile
from collections.abc import Collection, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from blocks.library.routing import Mux, Selector
from fmus.block import FMUBlock

from ..diagram import Diagram
from .ssd import Component, Connection, SSPError, SystemSpec, parse_ssd, ssd_xml, ssv_xml

__all__ = ["export_ssp", "from_ssp", "read_ssp"]


def _model_description(fmu: Path) -> Any:
    from fmpy import read_model_description

    try:
        return read_model_description(str(fmu))
    except Exception as exc:  # fmpy raises bare Exceptions for a bad file
        raise SSPError(f"export_ssp: cannot read the FMU {str(fmu)!r}: {exc}") from exc


def _scalars(md: Any, port: str, kind: str, where: str) -> list[str]:
    """The scalar variables of an FMU port: ``port`` itself, or ``port[1]``, ``port[2]``..."""
    by_name = {v.name: v for v in md.modelVariables if v.causality == kind}
    if port in by_name:
        return [port]
    elems = sorted((int(n[len(port) + 1:-1]), n) for n in by_name
                   if n.startswith(port + "[") and n.endswith("]")
                   and n[len(port) + 1:-1].isdigit())
    if not elems:
        raise SSPError(f"{where}: the FMU has no {kind} {port!r}; its {kind}s: "
                       f"{sorted(by_name)[:12]}")
    return [n for _, n in elems]


def export_ssp(path: str | os.PathLike, components: Mapping[str, str | os.PathLike],
               connections: Sequence[tuple[str, str]], *, step: float,
               parameters: Mapping[str, Mapping[str, float]] | None = None,
               stop_time: float | None = None, name: str = "system",
               description: str = "") -> Path:
    """Write an SSP 1.0 package of FMU components.

    Parameters
    ----------
    path : path
        The ``.ssp`` file to write (a ZIP archive).
    components : mapping
        Component name -> its FMU file (copied to ``resources/<name>.fmu``).
    connections : sequence of (str, str)
        ``("robot.q", "controller.q")``: an output port of one component to an input port
        of another, by FMU variable name or array base name (``q`` is ``q[1]``..``q[n]``,
        connected element by element).
    step : float
        The communication step, s: the fixed-step master's base step (``osp:FixedStepAlgorithm
        baseStepSize``) and each component's step size hint.
    parameters : mapping, optional
        Component name -> {FMU parameter name: value}: written to ``resources/<name>.ssv``
        and bound to the component.
    stop_time : float, optional
        The ``DefaultExperiment``'s stop time.
    name, description : str
        The system's name and description.

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    SSPError
        A component whose FMU cannot be read, a port it does not have, a connection between
        ports of different sizes, a parameter that is not one of its parameters.
    """
    out = Path(path)
    spec = SystemSpec(name, step=float(step), stop_time=stop_time, description=description)
    mds = {}
    for cname, fmu in components.items():
        md = mds[cname] = _model_description(Path(fmu))
        comp = Component(cname, f"resources/{cname}.fmu", step_hint=float(step))
        for v in md.modelVariables:
            if v.causality in ("input", "output") and v.type == "Real":
                unit = v.unit or (v.declaredType.unit if v.declaredType else None) or ""
                comp.connectors[v.name] = (v.causality, unit)
        known = {v.name for v in md.modelVariables if v.causality == "parameter"}
        for pname in (parameters or {}).get(cname, {}):
            if pname not in known:
                raise SSPError(f"export_ssp: component {cname!r} has no parameter {pname!r}")
        comp.parameters = {k: float(v) for k, v in (parameters or {}).get(cname, {}).items()}
        spec.components.append(comp)
    for src, dst in connections:
        (a, pa), (b, pb) = (_split(src, mds), _split(dst, mds))
        outs = _scalars(mds[a], pa, "output", f"export_ssp: {src!r}")
        ins = _scalars(mds[b], pb, "input", f"export_ssp: {dst!r}")
        if len(outs) != len(ins):
            raise SSPError(f"export_ssp: {src!r} has {len(outs)} scalars, {dst!r} {len(ins)}")
        spec.connections += [Connection(a, o, b, i) for o, i in zip(outs, ins, strict=True)]
    ssv = {c.name: f"resources/{c.name}.ssv" for c in spec.components if c.parameters}
    part = out.with_name(f".{out.name}.part")
    with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("SystemStructure.ssd", ssd_xml(spec, ssv))
        for c in spec.components:
            zf.write(components[c.name], c.source)
            if c.name in ssv:
                zf.writestr(ssv[c.name], ssv_xml(f"{c.name} parameters", c.parameters))
    os.replace(part, out)
    return out


def _split(port: str, mds: Mapping[str, Any]) -> tuple[str, str]:
    comp, _, var = port.partition(".")
    if comp not in mds or not var:
        raise SSPError(f"export_ssp: connection end {port!r} is not COMPONENT.PORT with a "
                       f"component of {sorted(mds)}")
    return comp, var


def read_ssp(path: str | os.PathLike) -> tuple[SystemSpec, Path]:
    """The `SystemSpec` of a package (an ``.ssp`` archive, or a folder holding
    ``SystemStructure.ssd``) and the folder its files are in (a temporary extraction of an
    archive, which the caller removes)."""
    p = Path(path)
    if p.is_dir():
        root = p
    elif zipfile.is_zipfile(p):
        root = Path(tempfile.mkdtemp(prefix="smcosim_ssp_"))
        with zipfile.ZipFile(p) as zf:
            zf.extractall(root)
    else:
        raise SSPError(f"read_ssp: {str(p)!r} is neither an .ssp archive nor a folder")
    ssd = root / "SystemStructure.ssd"
    if not ssd.is_file():
        raise SSPError(f"read_ssp: {str(p)!r} has no SystemStructure.ssd")

    def read(rel: str) -> bytes:
        f = root / rel
        if not f.is_file():
            raise SSPError(f"read_ssp: {str(p)!r} has no {rel!r} (named by its SSD)")
        return f.read_bytes()

    try:
        return parse_ssd(ssd.read_bytes(), read, f"{p.name}/SystemStructure.ssd"), root
    except KeyError as exc:
        raise SSPError(f"read_ssp: {p.name}/SystemStructure.ssd: an element lacks the "
                       f"required attribute {exc.args[0]!r}") from None


def from_ssp(path: str | os.PathLike, *, step: float | None = None,
             feedthrough: bool | Collection[str] = False,
             strict_wiring: bool = False) -> Diagram:
    """The system of an SSP package as a `Diagram` of co-simulation `fmus.FMUBlock`s.

    Each component is ``FMUBlock(fmu, period=step, parameters=<its parameter values>)``
    with its default ports (every input and output, arrays grouped: ``q[1..6]`` -> ``q``),
    named as the component; the SSD's scalar connections are wired port to port where they
    connect whole ports element by element, else through `Selector` / `Mux` blocks (named
    ``ssp_<component>_<port>``). The connections' order in the SSD does not matter. An
    input no connection reaches holds its start value (reported once as a warning), as in
    any FMI master, unless ``strict_wiring`` (then it is an `UnconnectedInputError`).

    Parameters
    ----------
    path : path
        An ``.ssp`` archive or a folder with ``SystemStructure.ssd``.
    step : float, optional
        The communication step; default: the SSD's fixed-step hint, else each component's
        step size hint, else its FMU's default experiment step.
    feedthrough : bool or collection of str
        The components (True: all) read as direct feedthrough (`FMUBlock(...,
        feedthrough=True)`: the outputs after setting the inputs), e.g. ``{"controller"}``
        for the Section 7 package; the others as a Jacobi master reads them.
    strict_wiring : bool
        Refuse unconnected FMU inputs (`Diagram.strict_wiring`).

    Raises
    ------
    SSPError
        A malformed package, a component that is not an FMU, a connection to a connector or
        component that does not exist, no step size anywhere.
    """
    spec, root = read_ssp(path)
    unknown = set() if isinstance(feedthrough, bool) else \
        set(feedthrough) - {c.name for c in spec.components}
    if unknown:
        raise SSPError(f"from_ssp: feedthrough names {sorted(unknown)}, which are not "
                       f"components; components: {[c.name for c in spec.components]}")
    d = Diagram(spec.name if spec.name.isidentifier() else "ssp_system")
    d.strict_wiring = bool(strict_wiring)
    if not Path(path).is_dir():
        weakref.finalize(d, shutil.rmtree, root, True)
    blocks = {}
    for c in spec.components:
        fmu = root / c.source
        if not fmu.is_file():
            raise SSPError(f"from_ssp: component {c.name!r}: no FMU at {c.source!r}")
        period = step or spec.step or c.step_hint or _default_step(fmu, c.name)
        through = feedthrough if isinstance(feedthrough, bool) else c.name in feedthrough
        blocks[c.name] = FMUBlock(fmu, period=period, parameters=c.parameters or None,
                                  feedthrough=through)
        d.add(blocks[c.name], name=c.name)
    _wire(d, spec, blocks)
    return d


def _default_step(fmu: Path, name: str) -> float:
    md = _model_description(fmu)
    if md.defaultExperiment is not None and md.defaultExperiment.stepSize:
        return float(md.defaultExperiment.stepSize)
    raise SSPError(f"from_ssp: no step size for component {name!r}: the SSD has no "
                   "osp:FixedStepAlgorithm or osp:StepSizeHint and the FMU no default "
                   "stepSize; pass from_ssp(..., step=...)")


def _wire(d: Diagram, spec: SystemSpec, blocks: Mapping[str, Any]) -> None:
    """Connect the SSD's scalar connections port to port (module docstring)."""
    where: dict[str, dict[str, tuple[str, int]]] = {
        n: {**b.variable_ports("input"), **b.variable_ports("output")}
        for n, b in blocks.items()}
    feeds: dict[tuple[str, str], dict[int, tuple[str, str, int]]] = {}
    for k in spec.connections:
        for comp, con in ((k.start_element, k.start_connector),
                          (k.end_element, k.end_connector)):
            if comp not in where or con not in where[comp]:
                raise SSPError(f"from_ssp: connection {k.start_element}.{k.start_connector}"
                               f" -> {k.end_element}.{k.end_connector}: {comp!r} has no "
                               f"port variable {con!r}")
        sport, si = where[k.start_element][k.start_connector]
        dport, di = where[k.end_element][k.end_connector]
        feeds.setdefault((k.end_element, dport), {})[di] = (k.start_element, sport, si)
    for (comp, port), by_index in sorted(feeds.items()):
        size = int(np.prod(blocks[comp].port_shape(blocks[comp].input_port(port))) or 1)
        srcs = [by_index.get(i) for i in range(size)]
        if None in srcs:
            raise SSPError(f"from_ssp: input {comp}.{port} is connected in part only "
                           f"(elements {[i + 1 for i, s in enumerate(srcs) if s is None]} "
                           "have no connection)")
        whole = {(s[0], s[1]) for s in srcs}
        if len(whole) == 1 and [s[2] for s in srcs] == list(range(size)) and size == int(
                np.prod(_shape_of(blocks, *srcs[0][:2])) or 1):
            d.connect(f"{srcs[0][0]}.{srcs[0][1]}", f"{comp}.{port}")
            continue
        mux = f"ssp_{comp}_{port}"
        d.add(Mux([1] * size), name=mux)
        for i, (sc, sp, si) in enumerate(srcs):
            sel = f"{mux}_{i + 1}"
            d.add(Selector([si], int(np.prod(_shape_of(blocks, sc, sp)) or 1)), name=sel)
            d.connect(f"{sc}.{sp}", f"{sel}.u")
            d.connect(f"{sel}.y", f"{mux}.u{i + 1}")
        d.connect(f"{mux}.y", f"{comp}.{port}")


def _shape_of(blocks: Mapping[str, Any], comp: str, port: str) -> tuple[int, ...]:
    b = blocks[comp]
    return b.port_shape(b.output_port(port))
