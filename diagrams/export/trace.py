"""The schedule of a diagram with exposed ports, traced into the CasADi functions of an FMU.

`trace_export` wraps the diagram: every exposed input is fed by a `HeldInput` block (a
discrete block at the base tick whose output is its state, the value the FMU's input last
wrote there), and the schedule of the whole (its `diagrams.plan.Plan`) is fused by
`diagrams.compiled.fuse` exactly as the compiled mode fuses it. Each distinct tick pattern
becomes one function ``tick_p(S) -> (S', y)`` of the fused vector ``S = [k, X, Xd, V]``,
where ``y`` are the exposed outputs' values at that tick; the C wrapper
(``fmus/c/smc_fmi2_export.c``) runs the ticks of a communication step, writing the FMU's
inputs into the `HeldInput` states between them (see `diagrams.export.fmu`).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import casadi as ca
import numpy as np

from blocks.core import Block, Output, as_period
from fmus.errors import FMUExportError

from ..compiled.fuse import Layout, tick_function, tick_pattern
from ..diagram import Diagram
from ..plan import Plan
from ..schedule import base_tick
from ..simulator import Simulator

__all__ = ["HeldInput", "Traced", "base_of", "trace_export", "variable_names"]


class HeldInput(Block):
    """The value an FMU input last wrote, held: output = state, update keeps it.

    Parameters
    ----------
    shape : tuple of int
        The exposed input's shape.
    start : array_like
        Its value before the first write (the FMU input's start value).
    period : period
        The base tick of the exported diagram (the block is due at every tick).
    """

    def __init__(self, shape: tuple[int, ...], start: Any, *, period: Any) -> None:
        super().__init__(period=period)
        self.shape = tuple(int(s) for s in shape)
        self.start = np.asarray(start, float).reshape(self.shape)
        self.inputs = ()
        self.outputs = (Output(self.shape, feedthrough=False, name="y"),)

    def initial_state(self) -> np.ndarray:
        return self.start.copy()

    def output(self, t: float, x: np.ndarray, u: list[np.ndarray]) -> np.ndarray:
        return np.asarray(x, float).reshape(self.shape).copy()

    def update(self, t: float, x: np.ndarray, u: list[np.ndarray]) -> np.ndarray:
        return np.asarray(x, float).copy()

    def symbolic_output(self, t: Any, x: Any, u: list[Any]) -> Any:
        return x

    def symbolic_update(self, t: Any, x: Any, u: list[Any]) -> Any:
        return x


@dataclass
class Traced:
    """What the FMU is made of: the tick functions and the tables the C wrapper needs."""

    base: Fraction
    step_ticks: int
    hyper: int
    s0: np.ndarray
    functions: list[ca.Function]  # one per distinct tick pattern: (S, P) -> (S', y)
    pattern_of_tick: list[int]  # tick k mod hyper -> index into functions
    input_offsets: list[int]  # S index of each input scalar
    inputs: dict[str, tuple[int, ...]] = field(default_factory=dict)  # name -> shape
    outputs: dict[str, tuple[int, ...]] = field(default_factory=dict)
    input_start: np.ndarray = field(default_factory=lambda: np.zeros(0))
    parameters: dict[str, tuple[int, ...]] = field(default_factory=dict)  # tunable: shape
    parameter_start: np.ndarray = field(default_factory=lambda: np.zeros(0))


def variable_names(name: str, shape: tuple[int, ...]) -> list[str]:
    """The FMU's scalar variable names of a port: ``name`` for a scalar, else ``name[i]``
    (i = 1.., the port flattened row by row)."""
    size = int(np.prod(shape)) if shape else 1
    return [name] if shape in ((), (1,)) else [f"{name}[{i + 1}]" for i in range(size)]


def _ports(diagram: Diagram) -> tuple[dict[str, tuple[int, ...]], dict[str, tuple[int, ...]]]:
    ins = {p.name: tuple(np.atleast_1d(p.shape)) for p in diagram.inputs}
    outs = {p.name: tuple(np.atleast_1d(p.shape)) for p in diagram.outputs}
    if not outs:
        raise FMUExportError(f"export_fmu: diagram {diagram.name!r} exposes no outputs "
                             "(Diagram.expose_output); an FMU needs at least one")
    return ins, outs


def _starts(ins: dict[str, tuple[int, ...]], start: dict[str, Any] | None,
            where: str) -> dict[str, np.ndarray]:
    start = dict(start or {})
    unknown = sorted(set(start) - set(ins))
    if unknown:
        raise FMUExportError(f"{where}: input_start names {unknown}, which are not exposed "
                             f"inputs; inputs: {sorted(ins)}")
    out = {}
    for name, shape in ins.items():
        v = np.broadcast_to(np.asarray(start.get(name, 0.0), float), shape) \
            if np.size(start.get(name, 0.0)) in (1, int(np.prod(shape))) else None
        if v is None or not np.isfinite(v).all():
            raise FMUExportError(f"{where}: input_start[{name!r}] must be finite, a scalar or "
                                 f"{int(np.prod(shape))} values, got {start.get(name)!r}")
        out[name] = np.array(v, float).reshape(shape)
    return out


def _step_ticks(step: Any, base: Fraction, where: str) -> int:
    h = as_period(step, f"{where}: step")
    ratio = Fraction(h) / base
    if ratio.denominator != 1 or ratio < 1:
        raise FMUExportError(
            f"{where}: the communication step {float(h):g} s is not a whole multiple of the "
            f"diagram's base tick {float(base):g} s (= {base} s); choose step = N x "
            f"{float(base):g} s")
    return int(ratio)


def trace_export(diagram: Diagram, step: Any, dt: Any = None,
                 input_start: dict[str, Any] | None = None,
                 tunable: tuple[str, ...] | list[str] = ()) -> Traced:
    """Wrap ``diagram``, fuse its schedule and return the tick functions (module docstring).

    ``tunable`` names ``"<block path>.<attribute>"`` in ``diagram`` (attributes its block
    class declares `blocks.core.Block.tunable`): traced as the parameter vector ``P``
    (`diagrams.compiled.fuse.Layout`), their current values the FMU parameters' start values.

    Raises
    ------
    FMUExportError
        No exposed output, a step that is not a whole multiple of the base tick, bad start
        values (each message names the port, the step and the base tick).
    blocks.core.NotTraceableError
        A block without a symbolic form (named).
    """
    where = f"export_fmu({diagram.name!r})"
    if not isinstance(diagram, Diagram):
        raise FMUExportError(f"export_fmu: expected a Diagram, got {type(diagram).__name__}")
    ins, outs = _ports(diagram)
    starts = _starts(ins, input_start, where)
    base = base_of(diagram, dt, default=step)
    n_step = _step_ticks(step, base, where)
    wrap = _wrapped(diagram, ins, starts, base)
    plan = Plan(wrap, dt=base)  # its base-tick report is not issued: the FMU keeps the schedule
    inner = _inner_name(diagram)
    lay = Layout(plan, lambda: _tick0(wrap, base), [f"{inner}.{n}" for n in tunable])
    if lay.streams:
        names = [lay.entries[bi].name for bi in lay.streams]
        raise FMUExportError(f"{where}: block(s) {names} draw per-firing values (a stream, "
                             "e.g. sensor noise), which an exported FMU has no source for")
    out_slots = [plan.slot(f"{inner}.{n}", where) for n in outs]
    offsets = []
    for name in ins:
        bi = next(e.bi for e in plan.entries if e.name == f"input_{name}")
        a, n = lay.disc[bi]
        offsets += list(range(a, a + n))
    functions, pattern_of, seen = [], [], {}
    for k in range(lay.hyper):
        key = tick_pattern(lay, k)
        if key not in seen:
            seen[key] = len(functions)
            functions.append(_with_outputs(lay, tick_function(lay, k, _logged(lay, out_slots)),
                                           out_slots, len(functions)))
        pattern_of.append(seen[key])
    start = np.concatenate([starts[n].ravel() for n in ins]) if ins else np.zeros(0)
    params = {t.name[len(inner) + 1:]: t.shape for t in lay.tunable}
    return Traced(base, n_step, lay.hyper, lay.s0.copy(), functions, pattern_of, offsets,
                  ins, outs, start, params, lay.tunable_values())


def base_of(diagram: Diagram, dt: Any = None, default: Any = None) -> Fraction:
    """The base tick the exported ``diagram`` runs on: the GCD of its blocks' periods (and of
    ``dt``); ``default`` (else an `FMUExportError`) when no block has a period."""
    ins, _ = _ports(diagram)
    probe = _wrapped(diagram, ins, {n: np.zeros(s) for n, s in ins.items()}, None)
    flat = probe.flatten()
    if dt is None and all(b.period is None for b in flat.blocks.values()):
        if default is None:
            raise FMUExportError(f"export_fmu({diagram.name!r}): no block has a period; give "
                                 "the base tick (dt) or the step")
        dt = default
    return base_tick(flat, dt, diagram.name)


def _wrapped(diagram: Diagram, ins: dict[str, tuple[int, ...]], starts: dict[str, np.ndarray],
             period: Fraction | None) -> Diagram:
    """``diagram`` with each exposed input fed by a `HeldInput` (period None: a probe)."""
    wrap = Diagram(f"{diagram.name}_fmu")
    inner = _inner_name(diagram)
    wrap.add(diagram, name=inner)
    for name, shape in ins.items():
        wrap.add(HeldInput(shape, starts[name], period=period), name=f"input_{name}")
        wrap.connect(f"input_{name}.y", f"{inner}.{name}")
    return wrap


def _inner_name(diagram: Diagram) -> str:
    """The exported diagram's name inside the wrapper (its own, so errors name its blocks as
    the user knows them)."""
    name = diagram.name
    return name if name.isidentifier() and not name.startswith("input_") else "model"


def _tick0(wrap: Diagram, base: Fraction) -> list[np.ndarray]:
    """Every output slot's value at tick 0 from one interpreted tick (the inputs at their
    start values), for the blocks whose initial state derives from their first inputs."""
    first = Simulator(wrap, dt=base, log=None, progress=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        first.run(0.0)
    return list(first.vals)


def _logged(lay: Layout, slots: list[int]) -> list[int]:
    """The exposed output slots of continuous blocks (always due: read from the tick's logs);
    a discrete block's output is read from its held value in S'."""
    return [s for s in slots if s not in lay.held]


def _with_outputs(lay: Layout, tick: ca.Function, slots: list[int], p: int) -> ca.Function:
    """``(S, P) -> (S', y)``: the tick with the exposed outputs gathered into one column."""
    S, P = ca.MX.sym("S", lay.size), ca.MX.sym("P", lay.n_tunable)
    res = tick.call([S, P, ca.MX(0, 1)])  # no streams (refused by trace_export)
    S1, logs = res[0], dict(zip(_logged(lay, slots), res[2:], strict=True))
    parts = [S1[lay.held[s][0]:lay.held[s][0] + lay.held[s][1]] if s in lay.held
             else ca.vec(logs[s]) for s in slots]
    fn = ca.Function(f"smc_tick{p}", [S, P], [S1, ca.vertcat(*parts)], ["S", "P"],
                     ["S_next", "y"])
    return fn.expand() if lay.inline() else fn
