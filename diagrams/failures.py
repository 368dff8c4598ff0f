"""What the simulator does when a run ends other than at ``t_end``: which place to blame,
the message, the results to attach; and the warnings of block methods, attributed to the
caller of `Simulator.run`."""

from __future__ import annotations

import contextlib
import threading
import time
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from types import FrameType
from typing import Any

import numpy as np

from blocks.core import StopSimulation

from .context import Context
from .errors import (
    DiagramError,
    NonFiniteValueError,
    OutputShapeError,
    SimulationError,
    SimulationInterrupted,
)
from .integration import BlockFailure
from .logs import Log, check_output_value
from .plan import Plan
from .progress import Progress
from .schedule import Entry, Tick
from .snapshot import SnapshotError

__all__ = ["PredicateFailure", "RunState", "block_failure", "failure", "finalize_all", "listed",
           "recorded_warnings", "stopped"]

Probe = tuple[int, str, Callable[[np.ndarray], Any]]


def _of_context(name: str, doc: str) -> property:
    """A property of `RunState` that reads and writes the attribute ``name`` of its ``ctx``."""
    return property(lambda self: getattr(self.ctx, name),
                    lambda self, value: setattr(self.ctx, name, value), doc=doc)


@dataclass
class RunState:
    """The bookkeeping of one run of ``ctx``: where it is, for the report when it ends
    early (the tick counter, time and logs are the context's)."""

    ctx: Context
    k_end: int
    bar: Progress
    stop: Probe | None
    prog: Probe | None
    wall0: float = field(default_factory=time.perf_counter)
    tick: Tick | None = None  # the tick function that raised
    entry: tuple[Entry, str] | None = None  # the block and method running at tick 0
    reason: str = "t_end"
    k0: int = 0  # the first tick (a run from a snapshot starts after tick 0)
    marks: list[int] = field(default_factory=list)  # snapshot at the start of these ticks
    taken: list[Any] = field(default_factory=list)  # the snapshots taken

    @property
    def log(self) -> Log:
        """The run's logs."""
        assert self.ctx.log is not None
        return self.ctx.log

    k = _of_context("k", "Ticks completed (the context's tick counter).")
    t = _of_context("t", "The time of the last tick started, s.")

    def results(self, reason: str, complete: bool = False) -> Any:
        """The results logged so far (see `Log.results`)."""
        return self.log.results(self.k, time.perf_counter() - self.wall0, reason, complete)

    def at(self, exc: BaseException) -> tuple[Entry, str] | None:
        """(block, method) that raised ``exc`` in a tick, if it was a block."""
        return self.tick.failing(exc.__traceback__) if self.tick is not None else self.entry


def finalize_all(entries: list[Entry], states: list[Any]) -> list[tuple[Entry, Exception]]:
    """Call every block's ``finalize`` (all of them, even if one raises); returns the blocks
    whose finalize raised, with the exception. A second Ctrl-C during the clean-up does not
    skip the remaining blocks: it is raised once all were called."""
    failed: list[tuple[Entry, Exception]] = []
    pending: BaseException | None = None
    for e in entries:
        try:
            e.block.finalize(states[e.bi])
        except Exception as exc:
            failed.append((e, exc))
        except BaseException as exc:  # KeyboardInterrupt, SystemExit
            pending = pending or exc
    if pending is not None:
        raise pending
    return failed


def listed(failed: list[tuple[Entry, Exception]]) -> str:
    """``block 'a' (Type): OSError: ...; ...`` for a message."""
    return "; ".join(f"block {e.label()}: {type(x).__name__}: {x}" for e, x in failed)


def stopped(r: RunState, stop: StopSimulation) -> None:
    """A block's `StopSimulation`: a normal end. Raised inside tick k, that tick's outputs
    so far are logged; the stop reason names the block and the time."""
    at = r.at(stop)
    if at is not None:
        stop.block = getattr(stop, "block", None) or at[0].name
        r.k += 1
    who = getattr(stop, "block", None)
    when = getattr(stop, "time", None)
    when = r.t if when is None else when
    r.reason = (f"stopped by block {who!r}" if who else "stopped by a block") + \
        f" at t={when:.9g} s" + (f": {stop.reason}" if stop.reason else "")


def failure(plan: Plan, r: RunState, exc: BaseException) -> BaseException:
    """What to raise for ``exc``: a `SimulationError` naming the place, with the results;
    a `SimulationInterrupted` on Ctrl-C; ``exc`` itself when it is not a run failure."""
    if isinstance(exc, (DiagramError, SnapshotError)):
        return exc
    if isinstance(exc, KeyboardInterrupt):
        return SimulationInterrupted(
            f"run interrupted at t={r.t:.6g} s; the results of the {r.k} completed tick(s) "
            "are in .results", None, r.t, {}, r.results("interrupted", complete=True))
    if not isinstance(exc, Exception):
        return exc  # SystemExit, GeneratorExit: not ours to translate
    if isinstance(exc, NonFiniteValueError) and exc.block in r.ctx.cstate_names:
        try:  # a non-finite state: a logged non-finite input is the real culprit
            r.log.check_finite()
        except SimulationError as first:
            exc = first
    res = r.results("error")
    if isinstance(exc, SimulationError):
        err = exc
    elif isinstance(exc, BlockFailure):
        err = block_failure(plan, r.ctx.vals, exc.entry, exc.method, r.t, exc.exc)
        err.add_note(f"while integrating the continuous states from t={r.t:.6g} s")
    elif isinstance(exc, PredicateFailure):
        err = predicate_failure(exc, r.t)
    else:
        at = r.at(exc)
        if at is None:
            err = SimulationError(f"run failed at t={r.t:.6g} s: {type(exc).__name__}: {exc}",
                                  None, r.t, {}, None)
        else:
            err = block_failure(plan, r.ctx.vals, at[0], at[1], r.t, exc)
    err.results = res
    return err


class PredicateFailure(Exception):
    """Internal: the ``until`` or ``progress_of`` function raised."""

    def __init__(self, what: str, port: str, exc: BaseException) -> None:
        super().__init__(f"{what} {port}: {exc}")
        self.what, self.port, self.exc = what, port, exc


def _fmt_inputs(ins: dict[str, Any]) -> str:
    return ", ".join(f"{n}={np.array2string(np.asarray(v), precision=6)}" for n, v in ins.items())


def _bad_value(plan: Plan, vals: list[Any], slot: int, t: float) -> OutputShapeError | None:
    """The shape/type error of the value in ``slot`` (None if it is as declared)."""
    owner = plan.owner[slot]
    try:
        check_output_value(owner, slot - owner.o0, vals[slot], plan.shapes[slot], t,
                           plan.exposed_as(slot))
    except OutputShapeError as err:
        return err
    return None


def block_failure(plan: Plan, vals: list[Any], e: Entry, method: str, t: float,
                  exc: BaseException) -> SimulationError:
    """The `SimulationError` for block ``e`` raising ``exc`` in ``method`` at ``t`` (the
    run's output slots ``vals``).

    A malformed value is blamed on its producer: if one of ``e``'s inputs (or its own
    output, stored before it raised) is not a numeric array of the declared shape, the error
    is an `OutputShapeError` naming the block and port that produced it.
    """
    for i in (*e.idx, *range(e.o0, e.o0 + e.no)):
        bad = _bad_value(plan, vals, i, t)
        if bad is not None:
            if i in e.idx:
                bad.args = (f"{bad.args[0]}; its reader {e.label()} then failed: "
                            f"{type(exc).__name__}: {exc}",)
            return bad
    ins = {p.name: vals[i] for p, i in zip(e.block.inputs, e.idx, strict=True)}
    hint = ""
    if isinstance(exc, ValueError) and "read-only" in str(exc):
        hint = ("\n  the arrays a block receives (inputs and state) are read-only: the block "
                "must not write into them; copy first (u = u.copy())")
    where = "" if method == "output" else f" in {method}()"
    return SimulationError(
        f"block {e.label()} failed{where} at t={t:.6g} s: {type(exc).__name__}: {exc}"
        f"{hint}\n  inputs: {_fmt_inputs(ins)}",
        e.name, t, ins, None,
    )


def predicate_failure(f: PredicateFailure, t: float) -> SimulationError:
    """The `SimulationError` of an ``until``/``progress_of`` function that raised."""
    exc = f.exc
    return SimulationError(
        f"the {f.what} function on {f.port!r} failed at t={t:.6g} s: "
        f"{type(exc).__name__}: {exc}", f"{f.what} {f.port}", t, {}, None,
    )


@contextlib.contextmanager
def recorded_warnings(caller: FrameType | None) -> Iterator[None]:
    """Re-issue the warnings raised inside the block (with) as if raised at ``caller``.

    A block cannot know how deep inside the simulator its methods are called, so a
    ``warnings.warn(..., stacklevel=2)`` in ``summarize`` (or ``output``) would point into
    the simulator. Here they are recorded (the active filters still apply: an ``"error"``
    filter still raises inside the block) and issued again at the line of the user's call
    of ``run()``. `warnings.catch_warnings` is process-global and not thread-safe, so this is
    done in the main thread only; elsewhere warnings keep the block's own stack level.
    """
    if caller is None or threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[warnings.WarningMessage] = []
    failed = True
    try:
        with warnings.catch_warnings(record=True) as caught:
            yield
        failed = False
    finally:
        registry = caller.f_globals.setdefault("__warningregistry__", {})
        for w in caught:
            try:
                warnings.warn_explicit(w.message, w.category, caller.f_code.co_filename,
                                       caller.f_lineno, module=caller.f_globals.get("__name__"),
                                       registry=registry, module_globals=caller.f_globals)
            except Exception:
                if not failed:  # an "error" filter: raise it, unless the run failed already
                    raise
