"""The multirate simulator: integer base ticks, a precomputed schedule, RK4 or solve_ivp.

Semantics (see docs/simulator.md for the full account and the comparison with Simulink and
Drake):

- Time is an integer count of base ticks; the base tick is the exact greatest common divisor
  of all sample periods (`fractions.Fraction`), so t_k = k * base has no drift.
- At tick k the *output phase* evaluates, in the order computed once from the feedthrough
  graph, every continuous block and every discrete block due at k (period divides t_k); a
  block that is not due holds its last outputs (zero-order hold). Then the *update phase*
  advances the discrete state of every due block with the inputs it saw in the output phase.
- Between t_k and t_{k+1} the continuous states are integrated with every discrete output
  held (`diagrams.integration`): classical RK4 with one step per base tick (default), or
  scipy's ``solve_ivp``.
- Continuous blocks with events (zero crossings, time and step events) are integrated by
  `diagrams.events`, which stops at each event inside the tick without moving the grid.
- The run stops after the tick where ``until`` holds, at ``t_end``, or when a block raises
  `~blocks.core.StopSimulation`.

The pieces live in their own modules: the schedule and the compiled tick functions
(`diagrams.schedule`), the logs (`diagrams.logs`), the continuous step
(`diagrams.integration`), tick 0 and its checks (`diagrams.firsttick`), the blame when a run
ends early (`diagrams.failures`), the snapshots a run continues from (`diagrams.snapshot`).
"""

from __future__ import annotations

import math
import sys
import warnings
from collections.abc import Callable, Sequence
from fractions import Fraction
from typing import Any

import numpy as np

from blocks.core import StopSimulation

from .context import Context
from .diagram import Diagram
from .errors import BaseTickWarning, SimulationError
from .events import EVENT_TOL, EventStepper
from .failures import (
    PredicateFailure,
    RunState,
    failure,
    finalize_all,
    listed,
    recorded_warnings,
    stopped,
)
from .firsttick import first_tick
from .logs import CHECK_EVERY, Log, check_log_size, summarize_blocks
from .plan import Plan
from .progress import Progress
from .results import Results
from .schedule import Entry, Tick, compile_tick
from .snapshot import Snapshot, SnapshotError, check_saveable

__all__ = ["Simulator"]

Probe = tuple[str, Callable[[np.ndarray], Any]]


class Simulator:
    """Run a diagram.

    Parameters
    ----------
    diagram : Diagram
        The diagram; it is validated here, before any time is spent.
    integrator : {"rk4", "solve_ivp"}
        Fixed-step RK4 on the base tick (default, deterministic), or scipy's adaptive
        ``solve_ivp`` over each base tick.
    method, rtol, atol : str, float, float
        ``solve_ivp`` options.
    dt : float, optional
        Base tick for a diagram with no discrete block (else it must divide every period).
    log : "all", list of str, or None
        Which outputs to log (``"block.port"``, or a sub-diagram's exposed output such as
        ``"pca.p_star"``); all by default.
    progress : bool or None
        Progress bar on stderr; None shows it only when stderr is a terminal.
    max_log_bytes : int, optional
        Memory the logs of one run may take; by default the memory available (Linux
        ``MemAvailable``). A run whose logs would need more is refused before it starts
        (`LogSizeError`, naming the biggest signals).

    Warns
    -----
    BaseTickWarning
        The base tick is more than 100x below the smallest period, or the hyperperiod is
        longer than 2**20 ticks (the run will be slow), naming the periods that cause it.

    Attributes
    ----------
    event_tol : float
        Width (s) of the time bracket zero crossings are located to (`diagrams.events`).
    """

    event_tol: float = EVENT_TOL

    def __init__(
        self,
        diagram: Diagram,
        integrator: str = "rk4",
        method: str = "RK45",
        rtol: float = 1e-8,
        atol: float = 1e-10,
        dt: Any = None,
        log: str | list[str] | None = "all",
        progress: bool | None = None,
        max_log_bytes: int | None = None,
    ) -> None:
        if integrator not in ("rk4", "solve_ivp"):
            raise ValueError(f"integrator must be 'rk4' or 'solve_ivp', got {integrator!r}")
        self.diagram = diagram
        #: the compiled schedule (`diagrams.plan.Plan`): immutable, shared by every run
        self.plan = Plan(diagram, dt)
        self.integrator, self.method, self.rtol, self.atol = integrator, method, rtol, atol
        self.progress, self.max_log_bytes = progress, max_log_bytes
        self.log_slots = self.plan.log_slots(log)
        report = self.plan.timing_report()
        if report is not None:
            warnings.warn(f"{diagram.name}: {report}", BaseTickWarning, stacklevel=2)
        #: the state of the last run (`diagrams.context.Context`); `reset` makes a fresh one
        self.context: Context | None = None
        #: the results of the last run (None before the first)
        self.results: Results | None = None
        #: the snapshots the last run took (``run(..., snapshot_at=[...])``), in time order
        self.snapshots: list[Snapshot] = []

    # -- the plan and the last run's context, by their old names --------------------------
    @property
    def base(self) -> Fraction:
        """The base tick, s."""
        return self.plan.base

    @property
    def entries(self) -> tuple[Entry, ...]:
        """The leaf blocks in evaluation order."""
        return self.plan.entries

    @property
    def hyper(self) -> int:
        """The hyperperiod, ticks."""
        return self.plan.hyper

    @property
    def k(self) -> int:
        """Ticks completed by the last run (0 before any)."""
        return 0 if self.context is None else self.context.k

    @property
    def vals(self) -> list[Any]:
        """The last run's output slot values (`Context.vals`)."""
        return self._context().vals

    @property
    def states(self) -> list[Any]:
        """The last run's block states (`Context.states`)."""
        return self._context().states

    @property
    def X(self) -> np.ndarray:  # noqa: N802 (the continuous state vector's name)
        """The last run's continuous state vector (`Context.X`)."""
        return self._context().X

    def _context(self) -> Context:
        if self.context is None:
            self.reset()
        assert self.context is not None
        return self.context

    def reset(self) -> Context:
        """Put every state back to its initial value (as a fresh simulator would): a new
        `Context`, returned."""
        ctx = Context(self.plan, self.integrator,
                      {"method": self.method, "rtol": self.rtol, "atol": self.atol})
        if any(e.block.has_events for e in self.plan.continuous):
            ctx.events = EventStepper(self.plan, ctx, self.event_tol)
        self.context = ctx
        return ctx

    # -- running ----------------------------------------------------------------------------
    def snapshot(self) -> Snapshot:
        """The complete state at the end of the last run (`diagrams.snapshot.Snapshot`), to
        continue it with ``run(t_end, start=snapshot)``.

        Raises
        ------
        SnapshotError
            No run yet, a run that ended inside a tick (an error, a block's stop), or a block
            whose state cannot be saved (named; an FMU is closed at the end of a run: take
            its snapshots during the run, ``run(..., snapshot_at=[t])``).
        """
        ctx = self.context
        if ctx is None or not ctx.between_ticks:
            raise SnapshotError(f"{self.plan.name}: no run ended between two ticks to take a "
                                "snapshot of (run first; a run that failed or that a block "
                                "stopped ends inside a tick)")
        return ctx.snapshot()

    def run(self, t_end: float, until: Probe | None = None,
            progress_of: Probe | None = None, *, start: Snapshot | None = None,
            snapshot_at: Sequence[float] = ()) -> Results:
        """Run from t = 0 (every state reset), or from the snapshot ``start``, until
        ``t_end`` or until ``until`` holds.

        Parameters
        ----------
        t_end : float
            Final time, s (the last tick is the last multiple of the base tick <= t_end).
        until : (str, callable), optional
            ``("block.port", pred)``: stop after the first tick where ``pred(value)`` is True.
        progress_of : (str, callable), optional
            ``("block.port", fraction)``: what the progress bar shows (default: t / t_end),
            e.g. ``("lam.lam", lambda v: v[0] / (2 * pi))`` for a run stopped by ``until``.
        start : Snapshot, optional
            Continue from it (a snapshot of this diagram, interpreted mode): the run goes on
            with the tick after the snapshot's, every state as saved, the blocks'
            parameters as they are now; its results hold the ticks it ran
            (``metadata["start_tick"]``).
        snapshot_at : sequence of float
            Times (s) at the end of whose ticks (the last tick <= t) to take a snapshot;
            kept in ``snapshots``.

        Returns
        -------
        Results
            Logged signals. If a block raises, a `SimulationError` is raised instead, naming
            the block, the time and its inputs, with the results up to that tick attached;
            on Ctrl-C a `SimulationInterrupted` with the results of the completed ticks.
            Every block's ``finalize`` is called once in every case.
        """
        k_end = self._last_tick(t_end)
        stop = self._probe("until", until)
        prog = self._probe("progress_of", progress_of)
        plan = self.plan
        k0 = 0 if start is None else start.tick
        if start is not None:
            start.check_for(plan.fingerprint, plan.name, "interpreted")
            if k_end < k0:
                raise ValueError(f"run({t_end!r}, start=...): t_end is before the tick after "
                                 f"the snapshot's (t = {start.time:.9g} s)")
        marks = sorted({self._last_tick(t) + 1 for t in snapshot_at})
        if marks and not k0 < marks[0] <= marks[-1] <= k_end + 1:
            raise ValueError(f"snapshot_at={list(snapshot_at)!r}: every time must lie within "
                             "the run (after its start, not after t_end)")
        if marks or start is not None:
            check_saveable(plan.entries)
        check_log_size(plan, self.log_slots, k_end, t_end, self.max_log_bytes)
        engine = {"integrator": self.integrator,
                  "options": {"method": self.method, "rtol": self.rtol, "atol": self.atol}}
        with recorded_warnings(sys._getframe(1)):
            ctx = self.reset()
            if start is not None:
                ctx.restore(start)
            ctx.log = Log(plan, self.log_slots, k_end, k0, engine=engine)
            r = RunState(ctx, k_end, Progress(float(k_end * plan.base), self.progress), stop,
                         prog, k0=k0, marks=marks)
            self.snapshots = r.taken
            try:
                res = self._execute(r)
            finally:
                r.bar.close()
            summarize_blocks(plan.entries, res)
        self.results = res
        return res

    def _last_tick(self, t_end: Any) -> int:
        if isinstance(t_end, (bool, np.bool_)) or not (
                isinstance(t_end, (int, float)) and math.isfinite(t_end) and t_end >= 0):
            raise ValueError(f"t_end must be a finite time >= 0, got {t_end!r}")
        return int(Fraction(t_end).limit_denominator(10**12) / self.plan.base)

    def _probe(self, what: str, probe: Probe | None) -> tuple[int, str, Callable] | None:
        if probe is None:
            return None
        name, fn = probe
        return self.plan.slot(name, what), name, fn

    def _execute(self, r: RunState) -> Results:
        """Tick 0, the loop, the last checks; on any exit every block is finalized."""
        err: BaseException | None = None
        ctx = r.ctx
        try:
            try:
                try:
                    if r.k0 == 0:
                        first_tick(self.plan, r)
                    self._loop(r)
                except StopSimulation as stop:  # a normal end: everything logged is kept
                    stopped(r, stop)
                r.log.check_finite()
            except BaseException as exc:
                err = failure(self.plan, r, exc)
                if err is exc:
                    raise
                raise err from exc
        finally:
            failed = finalize_all(list(self.plan.entries), ctx.states)
            if failed and err is not None:
                err.add_note(f"also failed in finalize(): {listed(failed)}")
        res = r.results(r.reason)
        if ctx.events is not None:
            res.metadata["events"] = ctx.events.log
        if failed:
            raise SimulationError(f"finalize() failed: {listed(failed)}", failed[0][0].name,
                                  r.t, {}, res) from failed[0][1]
        return res

    def _loop(self, r: RunState) -> None:
        """Ticks 1..k_end: stop test, integration, periodic log check, the next tick."""
        ctx = r.ctx
        vals, states, counts, log = ctx.vals, ctx.states, r.log.counts, r.log
        sched = self._tick_table(r.log)
        hyper, k_end, stop, prog = self.plan.hyper, r.k_end, r.stop, r.prog
        stop_slot, _, pred = stop if stop is not None else (0, "", None)
        base = self.plan.base
        num, den = base.numerator, base.denominator
        events = ctx.events
        step = ctx.continuous.step if ctx.derivs and events is None else None
        advance = ctx.advance
        h = float(base)
        k = max(r.k0, 1)
        t, tick = (k - 1) * num / den, None
        marks, taken = list(r.marks) + [-1], r.taken
        mark = marks.pop(0)
        try:
            while True:
                if k == mark:  # the end of tick k - 1: a snapshot asked for
                    ctx.k, ctx.t = k, t
                    taken.append(ctx.snapshot())
                    mark = marks.pop(0)
                if stop is not None:
                    try:
                        hit = pred(vals[stop_slot])
                    except Exception as exc:
                        raise PredicateFailure("until", stop[1], exc) from exc
                    if hit:
                        r.reason = f"until {stop[1]}"
                        ctx.between_ticks = True
                        break
                if ctx.stop_request is not None:  # a block stopped the run at this tick
                    stopped(r, ctx.stop_request)
                    break
                if k > k_end:
                    ctx.between_ticks = True
                    break
                if step is not None:
                    advance(step(t, ctx.X), t)
                elif events is not None:
                    events.integrate(t, h)
                if not k % CHECK_EVERY:
                    log.check_finite()
                    r.bar.update(k * num / den, self._progress(prog, vals))
                t = k * num / den
                tick = sched[k % hyper] if sched is not None else self._plan_at(k, log)
                tick.fn(t, vals, states, counts)
                tick = None
                k += 1
        except BaseException:
            r.tick = tick
            raise
        finally:
            r.k, r.t = k, t

    @staticmethod
    def _progress(prog: tuple[int, str, Callable] | None, vals: list[Any]) -> float | None:
        if prog is None:
            return None
        slot, name, fn = prog
        try:
            return float(fn(vals[slot]))
        except Exception as exc:
            raise PredicateFailure("progress_of", name, exc) from exc

    def _tick_table(self, log: Log) -> list[Tick] | None:
        """One compiled tick function per distinct pattern, one reference per phase."""
        self._by_key: dict[tuple[int, ...], Tick] = {}
        schedule = self.plan.schedule
        if schedule.phase is None:
            return None
        planned = [self._compile(p, log, i) for i, p in enumerate(schedule.patterns)]
        return [planned[i] for i in schedule.phase]

    def _compile(self, pattern: Any, log: Log, i: int) -> Tick:
        label = f"{self.plan.name}, pattern {i}, {len(pattern[0]) + len(pattern[1])} calls"
        return compile_tick(pattern, log.refs, self.plan.read_slots, label)

    def _plan_at(self, k: int, log: Log) -> Tick:
        """Hyperperiods too long to tabulate: compile each pattern on first use."""
        key = self.plan.tick_pattern(k)
        tick = self._by_key.get(key)
        if tick is None:
            tick = self._by_key[key] = self._compile(self.plan.schedule.pattern(key), log,
                                                     len(self._by_key))
        return tick
