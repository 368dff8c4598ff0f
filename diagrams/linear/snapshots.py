"""Operating points: given by hand (`OperatingPoint`), or read from a run (`from_simulator`:
the states a `diagrams.Simulator` holds after ``run``), checked against the blocks' symbolic
state layout (`blocks.core.Block.symbolic_state`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from blocks.named import flatten_state

from ..flat import FlatDiagram
from .evaluate import Equations
from .signals import LinearizationError, OperatingPoint

__all__ = ["operating_point", "from_simulator", "from_snapshot", "run_to", "symbolic_layout"]


def _state_size(fns: dict[str, Any]) -> int:
    fn = next(iter(fns.values()))
    return int(fn.size1_in(1))


def symbolic_layout(block: Any, x: Any, size: int) -> np.ndarray:
    """A block's numeric state ``x`` (as the simulator holds it) in its symbolic layout of
    ``size`` values: the block's own ``symbolic_state_from(x)`` when it defines one, a named
    state part after part (`blocks.named.flatten_state`), else ``x`` flattened when that has
    the size.

    Raises
    ------
    LinearizationError
        Naming the block, when neither applies.
    """
    conv = getattr(block, "symbolic_state_from", None)
    if callable(conv):
        v = np.asarray(conv(x), float).ravel()
    elif block.state_type is not None and isinstance(x, block.state_type):
        v = flatten_state(x)  # a named state: part after part, as the symbolic one
    else:
        try:
            v = np.asarray(x, float).ravel()
        except (TypeError, ValueError):
            v = None
    if v is None or v.size != size:
        raise LinearizationError(
            f"block {block.name!r} ({type(block).__name__}): its numeric state does not map "
            f"onto its symbolic state of {size} values; give that state in "
            "OperatingPoint.states")
    return v


def _at_tick(plan: Any, ctx: Any) -> OperatingPoint:
    """The operating point tick ``ctx.k`` starts at, from a run's context between ticks: the
    context holds the end of tick k - 1 before its continuous step (the run takes that step
    first when it goes on), so the step is taken here, with the run's own integrator, on
    copies (the context is left as it was)."""
    base = float(plan.base)
    t_next = float(ctx.k * plan.base.numerator / plan.base.denominator)
    X = ctx.X
    if ctx.derivs and ctx.k > 0:
        held = list(ctx.vals)
        try:
            X = ctx.continuous.step(t_next - base, np.array(X, copy=True))
        finally:
            ctx.vals[:] = held  # the stages wrote the continuous outputs
    states: dict[str, Any] = {}
    for e in plan.entries:
        x = X[ctx.cslices[e.bi]] if e.bi in ctx.cslices else ctx.states[e.bi]
        if x is not None:
            states[e.name] = np.array(x, copy=True) if isinstance(x, np.ndarray) else x
    outputs = {name: np.array(v, copy=True) for name, v in zip(plan.slot_names, ctx.vals,
                                                                 strict=True)}
    return OperatingPoint(t=t_next, states=states, inputs={}, outputs=outputs)


def from_snapshot(snapshot: Any, diagram: Any) -> OperatingPoint:
    """The operating point a `diagrams.snapshot.Snapshot` of an interpreted run of
    ``diagram`` holds: the time of the tick after it, every block's state there and every
    output's held value (so a window may start between a block's firings).

    Raises
    ------
    LinearizationError
        A snapshot of another diagram or of the compiled mode.
    """
    from ..context import Context
    from ..plan import Plan

    plan = Plan(diagram)
    try:
        snapshot.check_for(plan.fingerprint, plan.name, "interpreted")
    except ValueError as exc:
        raise LinearizationError(f"linearize({diagram.name!r}): {exc}") from exc
    ctx = Context(plan)
    ctx.restore(snapshot)
    ctx.k = snapshot.tick
    return _at_tick(plan, ctx)


def from_simulator(sim: Any) -> OperatingPoint:
    """The operating point a `diagrams.Simulator` holds after ``run(t_end)``: the tick after
    the last one run, every block's state there and every output's held value."""
    if callable(getattr(sim, "snapshot", None)):
        return from_snapshot(sim.snapshot(), sim.diagram)
    ctx = getattr(sim, "context", None)
    if ctx is None:
        raise LinearizationError(f"from_simulator: {type(sim).__name__} holds no run; run it "
                                 "first")
    return _at_tick(sim.plan, ctx)


def run_to(diagram: Any, t: float, **simulator: Any) -> OperatingPoint:
    """Run ``diagram`` in `diagrams.Simulator` (``simulator`` its options) up to the tick at
    ``t`` and return the operating point there: every state as the tick at ``t`` starts
    (the run computes the ticks before it).

    Raises
    ------
    LinearizationError
        ``t`` not after the first tick, or not on the base tick.
    """
    import warnings

    from ..simulator import Simulator

    sim = Simulator(diagram, **{"progress": False, "log": None, **simulator})
    base = float(sim.base)
    k = round(t / base)
    if k < 1 or abs(k * base - t) > 1e-9 * max(1.0, t):
        raise LinearizationError(f"run_to({diagram.name!r}, {t!r}): give a time after the first "
                                 f"tick and on the base tick ({base:g} s)")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the run's own warnings belong to `smcosim run`
        sim.run((k - 1) * base)
    op = from_simulator(sim)
    if sim.k != k:
        raise LinearizationError(f"run_to({diagram.name!r}, {t!r}): the run stopped at "
                                 f"t = {op.t:g} s")
    return op


def operating_point(at: Any, flat: FlatDiagram, eqs: Equations, diagram: Any) -> OperatingPoint:
    """``at`` (None, an `OperatingPoint`, a snapshot of ``diagram``'s run or a run
    `Simulator`) as an `OperatingPoint` whose states (every evaluated block with a state, in
    the symbolic layout) are complete and checked finite."""
    name = diagram.name
    if at is None:
        at = OperatingPoint()
    elif not isinstance(at, OperatingPoint) and callable(getattr(at, "check_for", None)):
        at = from_snapshot(at, diagram)
    elif not isinstance(at, OperatingPoint) and hasattr(at, "run"):
        at = from_simulator(at)
    if not isinstance(at, OperatingPoint):
        raise LinearizationError(f"linearize({name!r}): 'at' must be an OperatingPoint or a "
                                 f"run Simulator, got {type(at).__name__}")
    unknown = sorted(set(at.states) - set(flat.blocks))
    if unknown:
        raise LinearizationError(f"linearize({name!r}): the operating point names block(s) "
                                 f"{unknown} that the diagram does not have")
    ports = {str(lp) for lp in eqs.size}
    stray = sorted(set(at.outputs) - ports)
    if stray:
        raise LinearizationError(f"linearize({name!r}): the operating point holds output(s) "
                                 f"{stray}, which no evaluated block has")
    states: dict[str, np.ndarray | None] = {}
    for b in eqs.order:
        n = _state_size(eqs.fns[b]) if eqs.fns[b] else 0
        if n == 0:
            continue
        blk = flat.blocks[b]
        if b in at.states:
            x = symbolic_layout(blk, at.states[b], n)
        else:
            try:
                x0 = blk.symbolic_state()
            except Exception as exc:  # a state that starts from the first inputs
                raise LinearizationError(f"linearize({name!r}): block {b!r} has no initial "
                                         f"state of its own ({exc}); give it in "
                                         "OperatingPoint.states") from exc
            x = symbolic_layout(blk, x0, n)
        if not np.isfinite(x).all():
            raise LinearizationError(f"linearize({name!r}): the state of block {b!r} is not "
                                     f"finite: {x.tolist()}")
        states[b] = x
    return OperatingPoint(float(at.t), states, dict(at.inputs), dict(at.outputs))


def open_inputs(op: OperatingPoint, signals: list[Any], name: str) -> OperatingPoint:
    """``op`` with a value (zeros unless given) for every chosen input that nothing drives."""
    inputs = dict(op.inputs)
    unknown = sorted(set(inputs) - {s.name for s in signals})
    if unknown:
        raise LinearizationError(f"linearize({name!r}): the operating point gives values of "
                                 f"{unknown}, which are not among the chosen inputs")
    for s in signals:
        v = np.asarray(inputs.get(s.name, np.zeros(s.size)), float).ravel()
        if v.size != s.size or not np.isfinite(v).all():
            raise LinearizationError(f"linearize({name!r}): the operating value of input "
                                     f"{s.name!r} must be {s.size} finite values, got "
                                     f"{inputs.get(s.name)!r}")
        inputs[s.name] = v
    return OperatingPoint(op.t, op.states, inputs, op.outputs)
