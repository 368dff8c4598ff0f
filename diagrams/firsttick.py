"""Tick 0 of a run, evaluated once with the checks that later ticks do not repeat.

Every output is checked to be a numeric NumPy array of the declared shape and finite (a NaN
parameter or initial state is named here, with its block and port, before any reader sees
it); an output declared state-only (``feedthrough=False``) is probed with shifted inputs, to
catch a wrong declaration. Then the outputs are made read-only and logged, and the updates are
done, exactly as at any other tick: ``output()`` runs once per firing, so blocks need no
caches to make tick 0 cheap.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .context import Context
from .errors import DiagramError, NonFiniteValueError, OutputShapeError
from .failures import RunState
from .logs import check_output_value
from .plan import Plan

if TYPE_CHECKING:
    from .schedule import Entry

__all__ = ["first_tick"]


def first_tick(plan: Plan, r: RunState) -> None:
    """Outputs (checked, read-only, logged) and updates of tick 0 of the run ``r``;
    ``r.entry`` tells which block is running, for the failure report."""
    ctx = r.ctx
    vals, states, log = ctx.vals, ctx.states, r.log
    outs, upds = plan.schedule.pattern(plan.tick_pattern(0))
    kept: dict[int, Any] = {}  # the outputs of the blocks whose update reads them
    for e in outs:
        r.entry = (e, "output")
        y = e.out(0.0, states[e.bi], e.get(vals))
        if e.reads_output:
            kept[e.bi] = y
        ys = _checked_outputs(plan, e, y)
        for j, v in enumerate(ys):
            vals[e.o0 + j] = v
            v.setflags(write=False)
        _check_declared_feedthrough(ctx, e, ys)
        if e.bi in log.refs:
            log.refs[e.bi][0] = y
            log.counts[e.bi] = 1
    for e in ctx.derivs:  # one derivative per state, checked once (RK4 would broadcast it)
        r.entry = (e, "derivative")
        sl = ctx.cslices[e.bi]
        _check_derivative(e, e.der(0.0, ctx.X[sl], e.get(vals)), sl.stop - sl.start)
    for e in upds:
        r.entry = (e, "update")
        ys = (kept.get(e.bi),) if e.reads_output else ()
        states[e.bi] = e.upd(0.0, states[e.bi], e.get(vals), *ys)
    r.entry = None


def _check_derivative(e: Entry, d: Any, n: int) -> None:
    """`OutputShapeError` naming the block unless ``d`` holds one real number per state."""
    shape = np.shape(d)
    if shape != (n,) and not (n == 1 and np.size(d) == 1):
        raise OutputShapeError(f"block {e.label()} derivative() at t=0 s returned shape {shape} "
                               f"for its {n} continuous state(s); return {n} values (shape "
                               f"({n},))", e.name, 0.0, {}, None)
    if np.asarray(d).dtype.kind not in "fiu":
        raise OutputShapeError(f"block {e.label()} derivative() at t=0 s returned dtype "
                               f"{np.asarray(d).dtype}, not real numbers", e.name, 0.0, {}, None)


def _checked_outputs(plan: Plan, e: Entry, y: Any) -> tuple[np.ndarray, ...]:
    ys = (y,) if e.no == 1 else tuple(y)
    if len(ys) != e.no:
        raise DiagramError(f"block {e.name!r} returned {len(ys)} outputs, it declares {e.no}")
    for j, v in enumerate(ys):
        want = plan.shapes[e.o0 + j]
        if isinstance(v, np.ndarray) and v.shape != want:  # the historical message
            raise DiagramError(f"block {e.name!r} output {e.block.outputs[j].name!r} has "
                               f"shape {v.shape}, declared {want}")
        check_output_value(e, j, v, want, 0.0, plan.exposed_as(e.o0 + j))
        if not np.isfinite(v).all():
            raise NonFiniteValueError(
                f"non-finite value in output {plan.port_label(e.o0 + j)!r} of block "
                f"{e.label()} at t=0 s: {np.array2string(v, precision=6)} (a NaN or inf "
                "parameter, initial state or input?)", e.name, 0.0, {}, None)
    return ys


def _check_declared_feedthrough(ctx: Context, e: Entry, ys: tuple[Any, ...]) -> None:
    """An output declared state-only (feedthrough=False) must not change when the inputs
    do: probe it once with shifted inputs. A wrong declaration would otherwise let readers
    silently see a value computed before its inputs were (a one-tick lag). The inputs are
    finite here (their producers were checked), and NaN compares equal to NaN."""
    state_only = [j for j, p in enumerate(e.block.outputs) if not p.feedthrough]
    if not e.idx or not state_only:
        return
    shifted = e.named(*(np.asarray(ctx.vals[i], dtype=float) * 1.25 + 0.5 for i in e.idx))
    y2 = e.out(0.0, ctx.states[e.bi], shifted)
    y2s = (y2,) if e.no == 1 else tuple(y2)
    for j in state_only:
        if not np.array_equal(np.asarray(ys[j]), np.asarray(y2s[j]), equal_nan=True):
            name = e.block.outputs[j].name
            raise DiagramError(
                f"block {e.name!r}: output {name!r} changes with the block's inputs but "
                "is declared feedthrough=False; declare Output(..., feedthrough=True)"
            )
