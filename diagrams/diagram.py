"""Diagram: named blocks, wired port to port, validated before any run.

A diagram is built like the figure it implements::

    d = Diagram("loop")
    d.add(ctrl=PD(...), plant=DoubleIntegrator(), sensor=ZeroOrderHold(n=2, period=0.005))
    d.connect("plant.x", "sensor.u")
    d.connect("sensor.y", "ctrl.x")
    d.connect("ctrl.u", "plant.u")

A diagram can stand as a block inside another one: ``expose_input``/``expose_output`` give it
ports, and the simulator flattens the hierarchy (inner blocks are named ``"sub.inner"``). The
exposed names survive flattening (`FlatDiagram.aliases`, `FlatDiagram.exposed_inputs`): they
can be logged and read from the results, and errors name them.
"""

from __future__ import annotations

import re

from blocks.core import Block, Input, Output, as_period

from .drawing import DrawingMethods
from .errors import (
    DiagramError,
    MultipleDriversError,
    ShapeMismatchError,
    UnknownPortError,
)
from .flat import FlatDiagram, LeafPort
from .order import evaluation_order
from .units import check_connection
from .wiring import hold_start_values

__all__ = ["Diagram"]


class Diagram(DrawingMethods):
    """A set of named blocks and the connections between their ports (`diagrams.drawing`).

    Parameters
    ----------
    name : str
        Name used in messages and in the results' metadata.
    """

    def __init__(self, name: str = "diagram") -> None:
        self.name = name
        self.blocks: dict[str, Block | Diagram] = {}
        self.connections: list[tuple[str, str]] = []
        self.input_exports: dict[str, list[str]] = {}
        self.output_exports: dict[str, str] = {}
        #: Refuse unconnected inputs that would hold their start values (docs/fmu.md).
        self.strict_wiring = False

    # -- building ---------------------------------------------------------------------------
    def add(self, block: Block | Diagram | None = None, name: str | None = None,
            **named: Block | Diagram) -> Block | Diagram | None:
        """Add blocks: ``d.add(blk, "name")`` or ``d.add(a=blk1, b=blk2)``.

        Returns the block (or the last one) so that ``g = d.add(Gain(2), "g")`` reads well.
        """
        if block is not None:
            if name is None:
                raise DiagramError(f"{self.name}: d.add(block) needs a name")
            named = {name: block, **named}
        last = None
        for key, blk in named.items():
            if not isinstance(blk, (Block, Diagram)):
                raise DiagramError(f"{self.name}: {key!r} is not a Block or Diagram: {blk!r}")
            if not key.isidentifier():
                raise DiagramError(f"{self.name}: block name {key!r} must be an identifier")
            if key in self.blocks:
                raise DiagramError(f"{self.name}: a block named {key!r} exists already")
            if any(b is blk for b in self.blocks.values()):
                raise DiagramError(f"{self.name}: the same block instance is added twice ({key!r})")
            if isinstance(blk, Diagram) and (blk is self or blk._contains(self)):
                raise DiagramError(
                    f"{self.name}: cannot add diagram {blk.name!r} as {key!r}: it "
                    + ("is this diagram" if blk is self else f"contains {self.name!r}")
                    + " (a diagram cannot be inside itself)")
            if isinstance(blk, Block):
                blk.name = key
            self.blocks[key] = blk
            last = blk
        return last

    def replace(self, name: str, block: Block | Diagram) -> Block | Diagram:
        """Swap the block ``name`` for another with the same ports (names and shapes), keeping
        every connection: e.g. the native robot for an FMU of it. Returns the old block.

        Raises
        ------
        UnknownPortError
            No block ``name``.
        ShapeMismatchError
            The new block lacks a port of the old one, or has it with another shape.
        UnitMismatchError
            A port of the new block declares a unit its connection refuses.
        """
        if name not in self.blocks:
            raise UnknownPortError(f"{self.name}: no block {name!r}; blocks: {sorted(self.blocks)}")
        old = self.blocks[name]
        for kind in ("input", "output"):
            for port in (old.inputs if kind == "input" else old.outputs):
                self.blocks[name] = old
                want = self.shape_of(f"{name}.{port.name}", kind)
                self.blocks[name] = block
                try:
                    got = self.shape_of(f"{name}.{port.name}", kind)
                except UnknownPortError:
                    self.blocks[name] = old
                    raise ShapeMismatchError(
                        f"{self.name}: cannot replace {name!r}: the new block has no {kind} "
                        f"{port.name!r}"
                    ) from None
                if got != want:
                    self.blocks[name] = old
                    raise ShapeMismatchError(
                        f"{self.name}: cannot replace {name!r}: {kind} {port.name!r} has shape "
                        f"{got}, the old block's has {want}"
                    )
        for src, dst in self.connections:  # the new ports' units, as connect checks them
            if name in (src.partition(".")[0], dst.partition(".")[0]):
                try:
                    check_connection(self.name, src, self._unit(src, "output"), dst,
                                     self._unit(dst, "input"))
                except DiagramError:
                    self.blocks[name] = old
                    raise
        if isinstance(block, Block):
            block.name = name
        return old

    def connect(self, src: str, *dsts: str) -> None:
        """Wire output ``src`` ("block.port") to one or more inputs; shapes must agree, and
        declared units (`diagrams.units`: a `UnitMismatchError` names both ports and units)."""
        if not dsts:
            raise DiagramError(f"{self.name}: connect({src!r}) needs at least one destination")
        src_shape = self.shape_of(src, "output")
        for dst in dsts:
            dst_shape = self.shape_of(dst, "input")
            if src_shape != dst_shape:
                raise ShapeMismatchError(
                    f"{self.name}: cannot connect output {src!r} of shape {src_shape} to input "
                    f"{dst!r} of shape {dst_shape}"
                )
            check_connection(self.name, src, self._unit(src, "output"), dst,
                             self._unit(dst, "input"))
            self.connections.append((src, dst))

    def wire(self, arrows: str) -> None:
        """`connect` each arrow ``"src -> dst [dst ...]"`` (an output to one or more inputs) of
        ``arrows``, separated by ``;`` or new lines."""
        for arrow in filter(None, (a.strip() for a in re.split(r"[;\n]", arrows))):
            src, _, dsts = arrow.partition("->")
            self.connect(src.strip(), *dsts.split())

    def expose_input(self, name: str, *targets: str) -> None:
        """Give the diagram an input ``name`` that feeds the inner inputs ``targets``."""
        shapes = {self.shape_of(t, "input") for t in targets}
        if len(shapes) != 1:
            raise ShapeMismatchError(f"{self.name}: exposed input {name!r} feeds shapes {shapes}")
        self.input_exports[name] = list(targets)

    def expose_output(self, name: str, source: str) -> None:
        """Give the diagram an output ``name`` taken from the inner output ``source``."""
        self.shape_of(source, "output")
        self.output_exports[name] = source

    def _contains(self, other: Diagram) -> bool:
        """True if ``other`` is a sub-diagram of this one, at any depth."""
        return any(b is other or (isinstance(b, Diagram) and b._contains(other))
                   for b in self.blocks.values())

    # -- port lookup (also what a parent diagram uses) --------------------------------------
    @property
    def inputs(self) -> tuple[Input, ...]:
        """Exposed inputs as port declarations."""
        return tuple(Input(self.shape_of(t[0], "input"), unit=self._unit(t[0], "input"), name=n)
                     for n, t in self.input_exports.items())

    @property
    def outputs(self) -> tuple[Output, ...]:
        """Exposed outputs as port declarations."""
        return tuple(Output(self.shape_of(s, "output"), unit=self._unit(s, "output"), name=n)
                     for n, s in self.output_exports.items())

    def exposed_leaves(self, name: str, kind: str) -> list[tuple[Block, str]]:
        """The leaf blocks and their ports behind exposed ``kind`` ("input" or "output")
        ``name``, through sub-diagrams (e.g. to read their declared units)."""
        leaves = ([lp for t in self.input_exports[name] for lp in self.resolve_input(t, "")]
                  if kind == "input" else [self.resolve_output(self.output_exports[name], "")])
        blocks = self.leaves("")
        return [(blocks[lp.block], lp.port) for lp in leaves]

    def split_path(self, path: str) -> tuple[str, str]:
        """``"block.port"`` -> ``("block", "port")``; `UnknownPortError` if no such block."""
        blk, sep, port = path.partition(".")
        if not sep or not port:
            raise UnknownPortError(f"{self.name}: {path!r} is not of the form 'block.port'")
        if blk not in self.blocks:
            raise UnknownPortError(
                f"{self.name}: no block {blk!r} (in {path!r}); blocks: {sorted(self.blocks)}"
            )
        return blk, port

    def shape_of(self, path: str, kind: str) -> tuple[int, ...]:
        """Shape of the ``kind`` ("input"/"output") port ``path`` (a sub-diagram's too)."""
        blk, spec = self._spec(path, kind)
        return blk.port_shape(spec)

    def _unit(self, path: str, kind: str) -> str:
        """The declared unit of a port ("" when none), through sub-diagrams."""
        return self._spec(path, kind)[1].unit

    def _spec(self, path: str, kind: str) -> tuple[Block, Input | Output]:
        """The leaf block and port declaration that ``path`` names (through exposures)."""
        blk_name, port = self.split_path(path)
        blk = self.blocks[blk_name]
        if isinstance(blk, Diagram):
            exports = blk.input_exports if kind == "input" else blk.output_exports
            if port in exports:
                inner = exports[port]
                return blk._spec(inner[0] if kind == "input" else inner, kind)
            if "." in port:
                return blk._spec(port, kind)
            raise UnknownPortError(
                f"{self.name}: sub-diagram {blk_name!r} exposes no {kind} {port!r}; "
                f"it exposes {sorted(exports)}"
            )
        try:
            spec = blk.input_port(port) if kind == "input" else blk.output_port(port)
        except KeyError as exc:
            raise UnknownPortError(f"{self.name}: {exc.args[0]}") from None
        return blk, spec

    def port_leaves(self, path: str, kind: str) -> tuple[list[LeafPort], tuple[int, ...], str]:
        """The leaf ports (several for an input fed to many), shape and unit of the ``kind``
        ("input" or "output") port ``path``: "block.port" or a name this diagram exposes."""
        targets = [path]
        if "." not in path:
            exports = self.input_exports if kind == "input" else self.output_exports
            if path not in exports:
                raise UnknownPortError(f"{self.name}: exposes no {kind} {path!r}; it exposes "
                                       f"{sorted(exports)}")
            targets = list(exports[path]) if kind == "input" else [exports[path]]
        leaves = [lp for t in targets for lp in (
            self.resolve_input(t, "") if kind == "input" else [self.resolve_output(t, "")])]
        return leaves, self.shape_of(targets[0], kind), self._unit(targets[0], kind)

    # -- flattening and validation ----------------------------------------------------------
    def leaves(self, prefix: str) -> dict[str, Block]:
        """Leaf blocks below, by full name (``prefix`` + dotted path)."""
        out: dict[str, Block] = {}
        for key, blk in self.blocks.items():
            full = prefix + key
            if isinstance(blk, Diagram):
                out.update(blk.leaves(full + "."))
            else:
                out[full] = blk
        return out

    def _exposed(self, prefix: str, aliases: dict[str, LeafPort],
                 inputs: dict[LeafPort, list[str]]) -> None:
        """Collect the exposed ports of every sub-diagram below, by full name."""
        for key, blk in self.blocks.items():
            if not isinstance(blk, Diagram):
                continue
            full = prefix + key
            for name, src in blk.output_exports.items():
                aliases[f"{full}.{name}"] = blk.resolve_output(src, full + ".")
            for name, targets in blk.input_exports.items():
                for t in targets:
                    for lp in blk.resolve_input(t, full + "."):
                        inputs.setdefault(lp, []).append(f"{full}.{name}")
            blk._exposed(full + ".", aliases, inputs)

    def resolve_output(self, path: str, prefix: str) -> LeafPort:
        """The leaf output that output ``path`` is."""
        blk_name, port = self.split_path(path)
        blk = self.blocks[blk_name]
        if isinstance(blk, Diagram):
            inner = blk.output_exports.get(port, port)
            return blk.resolve_output(inner, prefix + blk_name + ".")
        return LeafPort(prefix + blk_name, port)

    def resolve_input(self, path: str, prefix: str) -> list[LeafPort]:
        """The leaf inputs that input ``path`` feeds."""
        blk_name, port = self.split_path(path)
        blk = self.blocks[blk_name]
        if isinstance(blk, Diagram):
            targets = blk.input_exports.get(port, [port])
            return [lp for t in targets for lp in blk.resolve_input(t, prefix + blk_name + ".")]
        return [LeafPort(prefix + blk_name, port)]

    def _edges(self, prefix: str) -> list[tuple[LeafPort, LeafPort]]:
        edges = []
        for src, dst in self.connections:
            s = self.resolve_output(src, prefix)
            for d in self.resolve_input(dst, prefix):
                edges.append((s, d))
        for key, blk in self.blocks.items():
            if isinstance(blk, Diagram):
                edges.extend(blk._edges(prefix + key + "."))
        return edges

    def flatten(self, open_inputs: tuple[LeafPort, ...] = ()) -> FlatDiagram:
        """Validate and flatten the diagram; the leaf inputs ``open_inputs`` may stay
        undriven (a linearisation's inputs, `diagrams.linear`).

        Raises
        ------
        UnconnectedInputError, MultipleDriversError, AlgebraicLoopError, PeriodError
            Each with a message naming the ports or blocks concerned.
        """
        blocks = self.leaves("")
        seen: dict[int, str] = {}
        for full, blk in blocks.items():
            if id(blk) in seen:
                raise DiagramError(f"{self.name}: one block instance appears twice, as "
                                   f"{seen[id(blk)]!r} and {full!r}; use two instances")
            seen[id(blk)] = full
            blk.name = full
            if blk.period is not None:
                blk.period = as_period(blk.period, f"period of block {full!r}")
        aliases: dict[str, LeafPort] = {}
        exposed: dict[LeafPort, list[str]] = {}
        self._exposed("", aliases, exposed)
        names = FlatDiagram(blocks, {}, [], aliases, exposed)
        drivers: dict[LeafPort, LeafPort] = {}
        for src, dst in self._edges(""):
            if dst in drivers:
                raise MultipleDriversError(
                    f"{self.name}: input {names.input_name(dst)} is driven twice, by "
                    f"{names.output_name(drivers[dst])} and by {names.output_name(src)}"
                )
            drivers[dst] = src
        missing = [LeafPort(full, p.name) for full, blk in blocks.items() for p in blk.inputs
                   if LeafPort(full, p.name) not in drivers
                   and LeafPort(full, p.name) not in open_inputs]
        if missing:  # FMU inputs may hold their start values (`diagrams.wiring`)
            for lp, (src, blk) in hold_start_values(self, blocks, missing,
                                                    names.input_name).items():
                blocks[src] = blk
                blk.name = src
                drivers[lp] = LeafPort(src, "y")
        order = evaluation_order(self.name, blocks, drivers, names)
        return FlatDiagram(blocks, drivers, order, aliases, exposed)
