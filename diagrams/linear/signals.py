"""The signals a linearisation chooses, the operating point, and the part of the diagram
between the chosen inputs and outputs (docs/linear.md).

An *input* names where a perturbation ``δu`` enters:

- an output port (``"ctrl.u"``, or a sub-diagram's exposed output): ``δu`` is added to that
  signal, for every block that reads it (the loop stays closed);
- an input port that is driven (``"plant.u"``): ``δu`` is added to what that port reads;
- an input port that nothing drives, or an input the top diagram exposes (``"qd_cmd"``):
  the port reads its operating value (`OperatingPoint.inputs`, zeros by default) plus ``δu``.

An *output* names an output port (its value) or an input port (what it reads).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..diagram import Diagram
from ..errors import DiagramError, UnknownPortError
from ..flat import FlatDiagram, LeafPort

__all__ = ["LinearizationError", "OperatingPoint", "Signal", "label", "resolve", "part_between"]


class LinearizationError(DiagramError):
    """`linearize` or `trim` refused its arguments or found nothing; the message names the
    signal, block or state concerned."""


@dataclass
class OperatingPoint:
    """Where to linearise: the time, the blocks' states and the open inputs' values.

    Attributes
    ----------
    t : float
        Time (s). A model with discrete blocks needs every discrete block due at ``t``.
    states : dict
        Full block name -> its state in the symbolic layout (`blocks.core.Block.
        symbolic_state`: a flat float vector); a block not named keeps its initial state.
    inputs : dict
        Chosen open input (as named in ``inputs=[...]``) -> its value; zeros when not named.
    outputs : dict
        Leaf output port (``"sensor.y"``) -> the value it holds at ``t``: needed for the
        discrete blocks that do not fire at ``t`` (a snapshot between their firings gives
        them); in the model, a held output of the part is a state (``"sensor/y[0]:held"``).
    """

    t: float = 0.0
    states: dict[str, Any] = field(default_factory=dict)
    inputs: dict[str, Any] = field(default_factory=dict)
    outputs: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Signal:
    """A chosen input or output, resolved to the flattened diagram.

    ``kind`` is ``"output"`` (the value of ``leaf``, an output port) or ``"input"`` (the
    leaf input ports ``reads``); ``size`` its number of scalars, ``unit`` its declared unit.
    """

    name: str
    kind: str
    leaf: LeafPort | None
    reads: tuple[LeafPort, ...]
    size: int
    unit: str


def resolve(diagram: Diagram, name: str, what: str) -> Signal:
    """The chosen signal ``name`` (``what`` is "input" or "output", for messages).

    Raises
    ------
    LinearizationError
        When ``name`` is no port of the diagram.
    """
    if not isinstance(name, str):
        raise LinearizationError(f"linearize({diagram.name!r}): {what} {name!r} is not a "
                                 "port name")
    errors = []
    for kind in ("output", "input"):
        try:
            leaves, shape, unit = diagram.port_leaves(name, kind)
        except UnknownPortError as exc:
            errors.append(str(exc))
            continue
        size = int(np.prod(shape))
        if kind == "output":
            return Signal(name, kind, leaves[0], (), size, unit)
        return Signal(name, kind, None, tuple(leaves), size, unit)
    raise LinearizationError(f"linearize({diagram.name!r}): {what} {name!r} is no port of the "
                             f"diagram ({errors[0]})")


def graph(flat: FlatDiagram) -> tuple[dict[str, set[str]], dict[str, set[str]]]:
    """Block -> the blocks it drives, and block -> the blocks that drive it."""
    fwd: dict[str, set[str]] = {b: set() for b in flat.blocks}
    back: dict[str, set[str]] = {b: set() for b in flat.blocks}
    for dst, src in flat.drivers.items():
        fwd[src.block].add(dst.block)
        back[dst.block].add(src.block)
    return fwd, back


def reach(seeds: set[str], edges: Mapping[str, set[str]]) -> set[str]:
    seen, todo = set(seeds), list(seeds)
    while todo:
        for nxt in edges[todo.pop()]:
            if nxt not in seen:
                seen.add(nxt)
                todo.append(nxt)
    return seen


def entry_blocks(flat: FlatDiagram, sig: Signal) -> set[str]:
    """The blocks a perturbation at input ``sig`` reaches first."""
    if sig.kind == "input":
        return {lp.block for lp in sig.reads}
    return {dst.block for dst, src in flat.drivers.items() if src == sig.leaf}


def source_blocks(flat: FlatDiagram, sig: Signal) -> set[str]:
    """The blocks whose values output ``sig`` reads."""
    if sig.kind == "output":
        return {sig.leaf.block}
    return {flat.drivers[lp].block for lp in sig.reads if lp in flat.drivers}


def part_between(flat: FlatDiagram, ins: Sequence[Signal], outs: Sequence[Signal]) -> set[str]:
    """The blocks on a path from a chosen input to a chosen output (loops included): the
    blocks whose states the linear model has. The others keep their operating values."""
    fwd, back = graph(flat)
    reached = reach(set().union(*(entry_blocks(flat, s) for s in ins)), fwd)
    feeding = reach(set().union(*(source_blocks(flat, s) for s in outs)), back)
    return reached & feeding


def label(name: str) -> str:
    """A diagram name as python-control accepts it (it reserves the dot for its own
    subsystems): ``"robot.q"`` -> ``"robot/q"``."""
    return name.replace(".", "/")


def element_names(name: str, size: int) -> list[str]:
    """``["robot/q[0]", ...]`` for the signal or block ``name`` (one name for a scalar)."""
    return [label(name)] if size == 1 else [f"{label(name)}[{i}]" for i in range(size)]
