"""The precomputed multirate schedule and the tick functions the simulator's loop calls.

A flattened diagram becomes a list of `Entry` objects (one per leaf block, in evaluation
order) and one value slot per output port. For every phase of the hyperperiod the schedule
knows which blocks are due; each distinct pattern of due blocks is compiled once per run into
a straight-line Python function, `compile_tick`, whose source is registered with `linecache`
so that a traceback through it shows the real line (``y = out_ctrl(t, ...)``) of the block
that raised, and the line tells which block that was (no bookkeeping per call).
"""

from __future__ import annotations

import itertools
import linecache
import re
import weakref
from collections.abc import Callable
from fractions import Fraction
from math import gcd, lcm
from types import TracebackType
from typing import Any

import numpy as np

from blocks.core import Block, as_period
from blocks.named import input_type

from .errors import DiagramError
from .flat import FlatDiagram, LeafPort

__all__ = ["Entry", "Schedule", "Tick", "base_tick", "build_entries", "compile_tick",
           "continuous_feeders", "slot_owners", "timing_report"]

MAX_SCHEDULE = 1 << 20  # hyperperiods longer than this are scheduled by modulo tests
FINE_BASE = 100  # a base tick this many times below the smallest period is reported
_serial = itertools.count()


def _inputs_source(named: str, idx: tuple[int, ...], vals: str) -> str:
    """Source building the named tuple ``named`` from the slots ``idx`` of ``vals`` (the
    generated getters and ticks; ``new`` is `tuple.__new__`)."""
    return f"new({named}, ({', '.join(f'{vals}[{i}]' for i in idx)},))"


def _getter(idx: tuple[int, ...], named: type) -> Callable[[list[Any]], tuple[Any, ...]]:
    """vals -> the block's inputs as its named tuple (`blocks.named`): one generated lambda,
    the slots indexed inline (the integration stages and the event guards call it)."""
    if not idx:
        empty = named()
        return lambda v: empty
    return eval(f"lambda v: {_inputs_source('named', idx, 'v')}",
                {"new": tuple.__new__, "named": named})


class Entry:
    """One block as the hot loop sees it (plain attributes, no lookups per tick).

    Attributes
    ----------
    bi : int
        Index of the block in evaluation order (and of its state in ``Simulator.states``).
    name : str
        Full dotted name of the block.
    idx : tuple of int
        Value slots of the block's inputs, in port order.
    named : type
        The named tuple the block's inputs are handed in (`blocks.named.input_type`).
    o0, no : int
        First value slot of the block's outputs, and their number.
    stride : int
        Base ticks between firings (1 for a continuous block).
    out, upd, der : callables
        The block's bound ``output`` (None without outputs), ``update`` (None if it has no
        discrete state) and ``derivative``.
    reads_output : bool
        ``upd`` takes this tick's outputs as a fourth argument (`Block.update_reads_output`).
    """

    __slots__ = ("bi", "name", "block", "out", "upd", "der", "idx", "named", "get", "o0", "no",
                 "stride", "reads_output")

    def __init__(self, bi: int, name: str, block: Block, idx: tuple[int, ...], o0: int) -> None:
        self.bi, self.name, self.block, self.idx, self.o0 = bi, name, block, idx, o0
        self.named = input_type(block)
        self.get = _getter(idx, self.named)  # vals -> the block's inputs, no per-call list
        self.no = len(block.outputs)
        self.out = block.output if self.no else None
        self.upd = block.update if block.has_update else None
        self.der = block.derivative
        self.stride = 1
        self.reads_output = bool(block.update_reads_output and self.out is not None
                                 and self.upd is not None)

    def label(self) -> str:
        """``'name' (Type)`` for messages."""
        return f"{self.name!r} ({type(self.block).__name__})"


def exact_gcd(periods: list[Fraction]) -> Fraction:
    """The exact greatest common divisor of positive rational periods."""
    common = 1
    for p in periods:
        common = lcm(common, p.denominator)
    g = 0
    for p in periods:
        g = gcd(g, p.numerator * (common // p.denominator))
    return Fraction(g, common)


def base_tick(flat: FlatDiagram, dt: Any, diagram: str) -> Fraction:
    """The base tick: the exact GCD of every block's period, or ``dt`` if given (which must
    then divide every period: else `DiagramError` naming the blocks it does not divide)."""
    periods = [b.period for b in flat.blocks.values() if b.period is not None]
    if dt is not None:
        tick = as_period(dt, "Simulator dt")
        off = sorted(name for name, b in flat.blocks.items()
                     if b.period is not None and (b.period / tick).denominator != 1)
        if off:
            more = f" and {len(off) - 3} more" if len(off) > 3 else ""
            raise DiagramError(
                f"{diagram}: Simulator dt={float(tick):.9g} s does not divide the period of "
                f"block(s) {', '.join(repr(n) for n in off[:3])}{more} "
                f"({float(flat.blocks[off[0]].period):.9g} s); give a dt that divides every "
                f"period (e.g. {float(exact_gcd(periods)):.9g} s) or none")
        periods.append(tick)
    if not periods:
        raise DiagramError(f"{diagram}: no discrete block sets a period; give Simulator(dt=...)")
    return exact_gcd(periods)


def timing_report(flat: FlatDiagram, dt: Any, base: Fraction, hyper: int) -> str | None:
    """Why the base tick is far below the smallest period (more than `FINE_BASE` times) or
    the hyperperiod is too long to tabulate, naming the periods (and blocks) that cause it;
    None when neither holds."""
    by_period: dict[Fraction, list[str]] = {}
    for name, b in flat.blocks.items():
        if b.period is not None:
            by_period.setdefault(b.period, []).append(name)
    if dt is not None:
        by_period.setdefault(as_period(dt, "Simulator dt"), []).append("Simulator(dt=...)")
    smallest = min(by_period)
    if smallest / base <= FINE_BASE and hyper <= MAX_SCHEDULE:
        return None
    gain = {p: exact_gcd([q for q in by_period if q != p] or [p]) / base for p in by_period}
    worst = max(gain.values())
    culprits = [p for p, g in gain.items() if g == worst and g > 1] or [smallest]

    def who(p: Fraction) -> str:
        names = by_period[p]
        more = f" and {len(names) - 3} more" if len(names) > 3 else ""
        return f"{float(p):.9g} s ({', '.join(names[:3])}{more})"

    without = exact_gcd([q for q in by_period if q not in culprits] or culprits)
    return (f"base tick {float(base):.3g} s is {float(smallest / base):.0f}x below the smallest "
            f"period {who(smallest)}, hyperperiod {hyper} ticks: the period(s) "
            f"{'; '.join(who(p) for p in culprits)} share only this common divisor with the "
            f"others (without them the base tick would be {float(without):.6g} s). Every base "
            "tick costs a loop iteration whether anything is due or not; round the periods "
            "to a common grid")


def slot_owners(entries: list[Entry]) -> dict[int, Entry]:
    """The entry that produces each output slot."""
    return {e.o0 + j: e for e in entries for j in range(e.no)}


def continuous_feeders(seeds: list[Entry], owner: dict[int, Entry]) -> set[int]:
    """Indices of the continuous blocks whose outputs the ``seeds`` read, directly or through
    other continuous blocks: the outputs to recompute wherever the seeds are evaluated between
    ticks (RK4 stages, event guards)."""
    needed: set[int] = set()
    todo = list(seeds)
    while todo:
        e = todo.pop()
        for i in e.idx:
            src = owner[i]
            if src.block.is_continuous and src.bi not in needed:
                needed.add(src.bi)
                todo.append(src)
    return needed


def build_entries(
    flat: FlatDiagram, base: Fraction
) -> tuple[list[Entry], list[str], list[tuple[int, ...]]]:
    """Entries in evaluation order, the name (``"block.port"``) and shape of every slot."""
    slot: dict[LeafPort, int] = {}
    shapes: list[tuple[int, ...]] = []
    o0s = []
    for name in flat.order:
        blk = flat.blocks[name]
        o0s.append(len(shapes))
        for p in blk.outputs:
            slot[LeafPort(name, p.name)] = len(shapes)
            shapes.append(blk.port_shape(p))
    entries = []
    for bi, name in enumerate(flat.order):
        blk = flat.blocks[name]
        idx = tuple(slot[flat.drivers[LeafPort(name, p.name)]] for p in blk.inputs)
        e = Entry(bi, name, blk, idx, o0s[bi])
        if blk.period is not None:
            e.stride = int(blk.period / base)
        entries.append(e)
    return entries, [str(lp) for lp in slot], shapes


Pattern = tuple[list[Entry], list[Entry]]


class Schedule:
    """Which blocks are due at each phase of the hyperperiod (the LCM of the strides).

    ``patterns[phase[k % hyper]]`` is ``(outputs, updates)`` of tick ``k``: the blocks whose
    outputs are computed (every continuous block and the due discrete ones, in evaluation
    order) and the due discrete blocks with an update. Hyperperiods above `MAX_SCHEDULE` ticks
    are not tabulated (``phase`` is None): the pattern is looked up per tick by modulo tests.
    """

    def __init__(self, entries: list[Entry]) -> None:
        self.entries = entries
        self.strides = sorted({e.stride for e in entries})
        self.hyper = 1
        for s in self.strides:
            self.hyper = lcm(self.hyper, s)
        self.patterns: list[Pattern] = []
        self.keys: list[tuple[int, ...]] = []
        self.phase: list[int] | None = None
        if self.hyper <= MAX_SCHEDULE:
            keyed: dict[tuple[int, ...], int] = {}
            phase = np.zeros(self.hyper, dtype=np.int32)
            for k in range(self.hyper):
                key = self.due(k)
                if key not in keyed:
                    keyed[key] = len(self.patterns)
                    self.patterns.append(self.pattern(key))
                    self.keys.append(key)
                phase[k] = keyed[key]
            self.phase = phase.tolist()

    def due(self, k: int) -> tuple[int, ...]:
        """The strides due at tick ``k``."""
        return tuple(s for s in self.strides if k % s == 0)

    def pattern(self, key: tuple[int, ...]) -> Pattern:
        """(blocks whose outputs are computed, blocks updated) when the strides ``key`` fire."""
        due = [e for e in self.entries if e.block.is_continuous or e.stride in key]
        outs = [e for e in due if e.out is not None]
        upds = [e for e in due if e.upd is not None and not e.block.is_continuous]
        return outs, upds


class Tick:
    """A compiled schedule pattern: ``fn(t, vals, states, counts)`` runs one tick.

    ``lines[i]`` is the entry whose call is on line ``i + 1`` of the function's source, so the
    block that raised is read off the traceback (`failing`).
    """

    __slots__ = ("fn", "code", "lines", "__weakref__")

    def __init__(self, fn: Callable[..., None], lines: list[tuple[Entry, str] | None]) -> None:
        self.fn, self.code, self.lines = fn, fn.__code__, lines

    def failing(self, tb: TracebackType | None) -> tuple[Entry, str] | None:
        """(entry, "output" or "update") of the call that raised, read off the exception's
        traceback (None if the exception did not pass through this function)."""
        while tb is not None:
            if tb.tb_frame.f_code is self.code:
                return self.lines[tb.tb_lineno - 1]
            tb = tb.tb_next
        return None


def _ident(name: str) -> str:
    return re.sub(r"\W", "_", name)


def _shared_inputs(outs: list[Entry], upds: list[Entry]) -> set[int]:
    """The blocks whose update can take the very tuple of inputs their output got: none of
    their input slots is written by an output computed after theirs in this pattern."""
    pos = {e.bi: j for j, e in enumerate(outs)}
    written_at = {e.o0 + k: j for j, e in enumerate(outs) for k in range(e.no)}
    return {e.bi for e in upds if e.bi in pos and e.idx
            and all(written_at.get(i, -1) < pos[e.bi] for i in e.idx)}


def compile_tick(pattern: Pattern, refs: dict[int, list[Any]], freeze: frozenset[int],
                 label: str) -> Tick:
    """Compile a schedule pattern into one straight-line Python function.

    For every block of the pattern in order it does what a generic loop would: gather the
    inputs by fixed slot indices into the block's named tuple, call ``output``, store the
    outputs, mark the arrays that other blocks read as read-only (``freeze``: the output slots
    other blocks read), log one reference (``refs``: the reference lists of the logged
    blocks); then every ``update`` (given the block's outputs of the tick when it reads them,
    `Entry.reads_output`).
    Unrolled, there is no per-block loop or attribute lookup left. The source is registered
    with `linecache` under ``<smcosim tick NNN: label>`` (dropped with the function).
    """
    outs, upds = pattern
    env: dict[str, Any] = {"setflags": np.ndarray.setflags, "new": tuple.__new__}
    src = ["def tick(t, vals, states, counts):"]
    lines: list[tuple[Entry, str] | None] = [None]
    shared = _shared_inputs(outs, upds)
    kept = {e.bi for e in outs if e.reads_output}  # outputs their own update reads
    for j, e in enumerate(list(outs) + list(upds)):
        ins = f"in_{_ident(e.name)}"  # the block's named tuple of inputs (blocks.named)
        env[ins] = e.named() if not e.idx else e.named
        if e.idx:
            ins = _inputs_source(ins, e.idx, "vals")
        if e.bi in shared:  # built once for output and update: the very same values
            ins = f"(u_{_ident(e.name)} := {ins})" if j < len(outs) else f"u_{_ident(e.name)}"
        fn = f"{'out' if j < len(outs) else 'upd'}_{_ident(e.name)}"
        if j >= len(outs):
            env[fn] = e.upd
            ys = f", y_{_ident(e.name)}" if e.bi in kept else ", None" if e.reads_output else ""
            src.append(f"    states[{e.bi}] = {fn}(t, states[{e.bi}], {ins}{ys})")
            lines.append((e, "update"))
            continue
        env[fn] = e.out
        keep = f"y_{_ident(e.name)} = " if e.bi in kept else ""
        src.append(f"    y = {keep}{fn}(t, states[{e.bi}], {ins})")
        lines.append((e, "output"))
        if e.no == 1:
            body = [f"vals[{e.o0}] = y"] + (["setflags(y, False)"] if e.o0 in freeze else [])
        else:
            body = [f"vals[{e.o0}:{e.o0 + e.no}] = y"] + [
                f"setflags(y[{i}], False)" for i in range(e.no) if e.o0 + i in freeze]
        if e.bi in refs:
            env[f"log_{_ident(e.name)}"] = refs[e.bi]
            body.append(f"c = counts[{e.bi}]; log_{_ident(e.name)}[c] = y; counts[{e.bi}] = c + 1")
        src.extend(f"    {b}" for b in body)
        lines.extend([(e, "output")] * len(body))  # a failure there is the block's output's fault
    if len(src) == 1:
        src.append("    pass  # a tick at which nothing is due")
        lines.append(None)
    filename = f"<smcosim tick {next(_serial):03d}: {label}>"
    text = "\n".join(src) + "\n"
    exec(compile(text, filename, "exec"), env)
    tick = Tick(env["tick"], lines)
    linecache.cache[filename] = (len(text), None, text.splitlines(True), filename)
    weakref.finalize(tick, linecache.cache.pop, filename, None)
    return tick

