"""The `Plan`: what compiling a flattened diagram gives, once, for every engine that runs it.

A `Plan` is immutable and holds no run's values: the leaf blocks in evaluation order (one
`~diagrams.schedule.Entry` each), the value slots of their outputs (names, shapes, owners),
the names sub-diagrams expose (aliases), the base tick, the rate groups and their tick
patterns (`~diagrams.schedule.Schedule`), and the feedthrough facts the loops need (which
blocks' outputs are read, which continuous blocks feed which). The interpreted simulator
(`diagrams.simulator`), its helpers (logs, events, failures, the first tick), the compiled
mode (`diagrams.compiled`) and the FMU export (`diagrams.export`) all read one `Plan`; a run's
mutable state lives in a `~diagrams.context.Context`.
"""

from __future__ import annotations

import hashlib
from fractions import Fraction
from types import MappingProxyType
from typing import Any

from .diagram import Diagram
from .errors import DiagramError
from .flat import FlatDiagram
from .schedule import (
    Entry,
    Schedule,
    base_tick,
    build_entries,
    continuous_feeders,
    slot_owners,
    timing_report,
)

__all__ = ["Plan"]


class Plan:
    """The compiled, immutable schedule of one diagram (module docstring).

    Parameters
    ----------
    diagram : Diagram
        Flattened and validated here.
    dt : float, optional
        Base tick for a diagram with no discrete block (else it must divide every period).

    Attributes
    ----------
    name : str
        The diagram's name.
    flat : FlatDiagram
        The flattened diagram.
    base : Fraction
        The base tick, s (the exact GCD of the periods).
    entries : tuple of Entry
        The leaf blocks in evaluation order (``entries[i].bi == i``).
    slot_names : tuple of str
        ``"block.port"`` of each output slot.
    shapes : tuple of tuple of int
        The declared shape of each output slot.
    owner : Mapping[int, Entry]
        Output slot -> the entry that produces it.
    aliases : Mapping[str, str]
        A sub-diagram's exposed output (``"pca.p_star"``) -> the leaf output it is.
    schedule : Schedule
        The rate groups (strides), the hyperperiod and its tick patterns.
    hyper : int
        The hyperperiod, ticks.
    continuous : tuple of Entry
        The continuous blocks, in evaluation order.
    read : frozenset of int
        The blocks whose outputs another block reads.
    read_slots : frozenset of int
        The output slots another block reads (their arrays are made read-only).
    fingerprint : str
        A digest of what a run's state is laid out by (blocks, types, periods, slots and
        shapes, base tick): equal for two plans of the same diagram, different otherwise.
    """

    def __init__(self, diagram: Diagram, dt: Any = None) -> None:
        flat = diagram.flatten()
        self.name: str = diagram.name
        self.flat: FlatDiagram = flat
        self.dt = dt
        self.base: Fraction = base_tick(flat, dt, diagram.name)
        entries, names, shapes = build_entries(flat, self.base)
        self.entries: tuple[Entry, ...] = tuple(entries)
        self.slot_names: tuple[str, ...] = tuple(names)
        self.shapes: tuple[tuple[int, ...], ...] = tuple(shapes)
        self.owner: MappingProxyType[int, Entry] = MappingProxyType(slot_owners(entries))
        self.aliases: MappingProxyType[str, str] = MappingProxyType(
            {a: str(lp) for a, lp in flat.aliases.items()})
        self.schedule = Schedule(entries)
        self.hyper: int = self.schedule.hyper
        self.continuous: tuple[Entry, ...] = tuple(e for e in entries if e.block.is_continuous)
        self.read_slots: frozenset[int] = frozenset(i for e in entries for i in e.idx)
        self.read: frozenset[int] = frozenset(self.owner[i].bi for i in self.read_slots)
        self._slot_of = {n: i for i, n in enumerate(names)}
        self.fingerprint: str = self._digest()

    def __setattr__(self, name: str, value: Any) -> None:
        if name in self.__dict__:
            raise AttributeError(f"Plan is immutable: cannot set {name!r}")
        super().__setattr__(name, value)

    def _digest(self) -> str:
        parts = [self.name, str(self.base)]
        parts += [f"{e.name}:{type(e.block).__qualname__}:{e.block.period}:{e.stride}"
                  for e in self.entries]
        parts += [f"{n}{s}" for n, s in zip(self.slot_names, self.shapes, strict=True)]
        return hashlib.sha256("\n".join(parts).encode()).hexdigest()[:16]

    # -- names ------------------------------------------------------------------------------
    def slot(self, name: str, what: str) -> int:
        """The output slot of ``name`` (a leaf ``"block.port"`` or an exposed name).

        Raises
        ------
        DiagramError
            Naming ``what`` asked for it and listing the outputs.
        """
        leaf = self.aliases.get(name, name)
        if leaf not in self._slot_of:
            raise DiagramError(f"{what}: no output {name!r}; outputs: {list(self.slot_names)}"
                               + (f"; exposed: {sorted(self.aliases)}" if self.aliases else ""))
        return self._slot_of[leaf]

    def log_slots(self, log: str | list[str] | None) -> tuple[int, ...]:
        """The slots ``log`` selects (``"all"``, None, or a list of names), in slot order."""
        if log == "all":
            return tuple(range(len(self.slot_names)))
        if log is None:
            return ()
        if isinstance(log, str):
            raise DiagramError(f"log must be 'all', None or a list of names, got {log!r}")
        unknown = sorted(n for n in log if self.aliases.get(n, n) not in self._slot_of)
        if unknown:
            raise DiagramError(f"cannot log unknown output(s): {unknown}")
        wanted = {self._slot_of[self.aliases.get(n, n)] for n in log}
        return tuple(sorted(wanted))

    def port_label(self, slot: int) -> str:
        """The name of an output slot for messages: ``"pca.p_star (= pca.add.y)"`` when a
        sub-diagram exposes it, else ``"block.port"``."""
        return self.flat.output_name(self.slot_names[slot])

    def exposed_as(self, slot: int) -> str:
        """``" (exposed as 'pca.p_star')"`` for an output a sub-diagram exposes, else ``""``."""
        leaf = self.slot_names[slot]
        names = sorted((a for a, lp in self.aliases.items() if lp == leaf), key=len)
        return f" (exposed as {names[0]!r})" if names else ""

    # -- schedule ---------------------------------------------------------------------------
    def tick_pattern(self, k: int) -> tuple[int, ...]:
        """The strides (rate groups) due at tick ``k``: what makes tick patterns differ."""
        return self.schedule.due(k)

    def stage_entries(self, derivs: set[int]) -> list[Entry]:
        """The continuous blocks whose outputs the derivative of a block in ``derivs`` (block
        indices) needs, directly or through other continuous blocks, in evaluation order:
        the outputs recomputed at integration stages."""
        needed = continuous_feeders([self.entries[bi] for bi in sorted(derivs)], self.owner)
        return [e for e in self.continuous if e.bi in needed and e.out is not None]

    def timing_report(self) -> str | None:
        """Why the base tick is far below the smallest period or the hyperperiod too long
        (`diagrams.schedule.timing_report`), or None."""
        return timing_report(self.flat, self.dt, self.base, self.hyper)

    def block_metadata(self) -> dict[str, dict[str, Any]]:
        """Every block's type, period and parameters, for a run's results metadata."""
        return {e.name: {"type": type(e.block).__name__,
                         "period": None if e.block.period is None else str(e.block.period),
                         "parameters": e.block.parameters()}
                for e in self.entries}
