"""The compiled mode: a diagram's hyperperiod fused into C, run many hyperperiods per call.

`CompiledSimulator` has the interpreted `diagrams.Simulator`'s semantics (the schedule, the
evaluation order and the tick counting are the diagram's `diagrams.plan.Plan`, the one the
interpreted simulator runs, see `diagrams.compiled.fuse`) and returns the same `Results`.
What differs is how a run is executed: the hyperperiod function is repeated ``N`` times by
CasADi's ``mapaccum``, the result is generated as C, compiled once and cached on disk
(`blocks.compiled.jit_compile`), and each Python call runs ``N`` hyperperiods, writing the
logs into preallocated arrays. An
``until`` condition is checked on each chunk and the run is cut at the first tick where it
holds, exactly as the interpreted run stops.
"""

from __future__ import annotations

import math
import time as _time
import warnings
from collections.abc import Callable, Sequence
from fractions import Fraction
from typing import Any

import casadi as ca
import numpy as np

from blocks.compiled import CompiledFunction, compile_jobs, is_cached, serialized
from blocks.core import Block
from blocks.csplit import LOOP_MARK
from blocks.symbolic import has_stream

from ..diagram import Diagram
from ..errors import BaseTickWarning
from ..plan import Plan
from ..progress import Status
from ..results import Results
from ..simulator import Simulator
from ..snapshot import Snapshot, SnapshotError
from .fuse import Layout, hyperperiod_function, resolve_tunable, symbolic_predicate
from .run import Chunk, CompiledRun
from .ticks import TickStepper, compiled_snapshot

__all__ = ["CompiledSimulator"]


class CompiledSimulator:
    """Run a diagram as generated, compiled C (docs/compiled.md).

    Parameters
    ----------
    diagram : Diagram
        Every block must have a symbolic form (`blocks.core.Block.symbolic_output`, ...);
        a block without one is named in a `blocks.core.NotTraceableError`.
    dt : float, optional
        Base tick for a diagram with no discrete block, as for `Simulator`.
    log : "all", list of str, or None
        Which outputs to log (``"block.port"``).
    progress : bool or None
        Progress bar on stderr; None shows it only when stderr is a terminal.
    chunk_ticks : int
        Ticks per call of the compiled code (rounded down to whole hyperperiods, at least one).
    tunable : sequence of str
        ``"<block path>.<attribute>"`` of attributes in their block's `Block.tunable`
        declaration (e.g. ``"pca.law.amplitude"``): traced as symbols, one parameter input of
        the compiled code, read at each `run` (docs/compiled.md, "Tunable parameters"). A
        name that is not tunable raises `blocks.core.ParameterError` before any tracing.

    Attributes
    ----------
    build_s : dict
        Seconds spent tracing the blocks (``"trace"``) and generating, compiling and loading
        the C (``"compile"``; a cached library only costs the load) for each ``until``.
    layout : diagrams.compiled.fuse.Layout
        The fused vector's layout; ``layout.tunable`` lists the tunable parameters (name,
        block, attribute, shape, offset and size in the parameter vector).
    plan : diagrams.plan.Plan
        The diagram's plan (the interpreted simulator's schedule).
    results : Results or None
        The results of the last run (None before the first).
    snapshots : list of Snapshot
        The snapshots the last run took (``run(..., snapshot_at=[...])``).
    """

    def __init__(self, diagram: Diagram, dt: Any = None, log: str | list[str] | None = "all",
                 progress: bool | None = None, chunk_ticks: int = 4096,
                 tunable: Sequence[str] = ()) -> None:
        self.diagram = diagram
        self.plan = Plan(diagram, dt)
        report = self.plan.timing_report()
        if report is not None:
            warnings.warn(f"{diagram.name}: {report}", BaseTickWarning, stacklevel=2)
        self.base: Fraction = self.plan.base
        self.progress = progress
        self.results: Results | None = None
        self.snapshots: list[Snapshot] = []
        self._end: Callable[[], np.ndarray] | None = None  # S after the last run's last tick
        self._first: Simulator | None = None
        self._dt = dt
        self._tick0_memo: dict[bytes, list[np.ndarray]] = {}
        self._tunable = resolve_tunable(self.plan.entries, tunable)  # checked before tracing
        self.log_slots = list(self.plan.log_slots(log))
        t0 = _time.perf_counter()
        self.layout = Layout(self.plan, self._tick0, tunable)
        self.build_s: dict[str, float] = {"trace": _time.perf_counter() - t0}
        # outputs whose non-finite value is a block's failure (Block.symbolic_failure):
        # computed and checked at every firing even when not logged
        self._checked = [s for s, e in sorted(self.plan.owner.items())
                         if e.block.symbolic_failure]
        self._n_hyper = max(1, int(chunk_ticks) // self.layout.hyper)
        self._chunks: dict[str, Chunk] = {}  # by the chunk function's serialisation
        self._memo: dict[Any, Chunk] = {}  # by (until port, predicate object, progress)

    def _tick0(self) -> list[np.ndarray]:
        """Every output slot's value at tick 0, from one interpreted tick (what a block whose
        initial state derives from its first inputs needs, `Block.symbolic_state_at`).

        Memoised by what it can depend on between runs: the tunable values, the other
        blocks' initial states (e.g. a plant's q0) and the streams' first values."""
        entries = self.plan.entries
        blocks = {e.name: e.block for e in entries}
        parts = [getattr(blocks[t.block], t.attr) for t in self._tunable]
        parts += [e.block.symbolic_state() for e in entries
                  if type(e.block).symbolic_state_at is Block.symbolic_state_at]
        parts += [e.block.symbolic_stream(1) for e in entries  # e.g. a noise seed
                  if has_stream(e.block)]
        key = b"".join(np.asarray(v, float).tobytes() for v in parts if v is not None)
        if key not in self._tick0_memo:
            if self._first is None:
                self._first = Simulator(self.diagram, dt=self._dt, log=None, progress=False)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # its bound checks report again in the real run
                self._first.run(0.0)
            self._tick0_memo = {key: list(self._first.vals)}
        return self._tick0_memo[key]

    def start_vectors(self) -> tuple[np.ndarray, np.ndarray]:
        """(S at tick 0, P) from the blocks' current initial states and tunable values.

        Raises
        ------
        ParameterError
            Naming the block and attribute of a tunable value that is not finite or has
            changed shape, or a block whose initial state changed size.
        """
        P = self.layout.tunable_values()
        return self.layout.state_vector(self.layout.initial_states(self._tick0)), P

    def prepare(self, until: tuple[str, Callable[[np.ndarray], Any]] | None = None,
                progress_slot: int | None = None) -> Chunk:
        """Trace, generate and compile the chunk function for this ``until`` (memoised)."""
        memo = (None if until is None else (until[0], id(until[1])), progress_slot)
        if memo in self._memo:
            return self._memo[memo]
        t0 = _time.perf_counter()
        stop_slot = stop_fn = stop_py = None
        if until is not None:
            stop_slot = self.plan.slot(until[0], "until")
            n = self.layout.sizes[stop_slot]
            stop_fn = symbolic_predicate(until[0], until[1], n)
            stop_py = until[1] if stop_fn is None else None
        log = list(self.log_slots)
        for extra in (stop_slot if stop_py is not None else None, progress_slot,
                      *self._checked):
            if extra is not None and extra not in log:
                log.append(extra)
        hyper = hyperperiod_function(self.layout, log, stop_slot, stop_fn)
        chunk = _chunk_function(hyper, self.layout, self._n_hyper)
        key = serialized(chunk)
        if key not in self._chunks:
            t1 = _time.perf_counter()
            self.build_s["trace"] += t1 - t0
            note = None if is_cached(chunk) else Status(
                f"compiling the diagram to C (on {compile_jobs()} core(s); "
                "cached for later runs)", self.progress)
            fn = CompiledFunction(chunk, jit=True)
            if note is not None:
                note.close()
            self.build_s["compile"] = _time.perf_counter() - t1
            stop = None if stop_fn is None else (
                lambda vals, f=stop_fn, s=stop_slot: f.call([vals[s]])[0])
            self._chunks[key] = Chunk(fn, log, self._n_hyper, stop_slot, stop_py,
                                       TickStepper(self.layout, log, stop))
        self._memo[memo] = self._chunks[key]
        return self._chunks[key]

    def snapshot(self) -> Snapshot:
        """The state after the last run's last tick, to continue it with
        ``run(t_end, start=snapshot)`` (docs/compiled.md, "Snapshots").

        Raises
        ------
        SnapshotError
            No run has ended yet (a run that failed leaves none).
        """
        if self._end is None:
            raise SnapshotError(f"{self.plan.name}: no compiled run ended to take a snapshot of")
        return compiled_snapshot(self.plan, self._end())

    def run(self, t_end: float, until: tuple[str, Callable[[np.ndarray], Any]] | None = None,
            progress_of: tuple[str, Callable[[np.ndarray], float]] | None = None, *,
            start: Snapshot | None = None, snapshot_at: Sequence[float] = ()) -> Results:
        """Run from t = 0, or from the snapshot ``start`` (of this diagram, compiled mode),
        until ``t_end`` or until ``until`` holds; as `Simulator.run`. ``snapshot_at``: times
        at the end of whose ticks to take a snapshot, into ``snapshots``.

        Raises
        ------
        NonFiniteValueError
            At the first non-finite logged value (or continuous state), with the results up
            to that chunk attached.
        """
        if not (isinstance(t_end, (int, float)) and math.isfinite(t_end) and t_end >= 0):
            raise ValueError(f"t_end must be a finite time >= 0, got {t_end!r}")
        prog = None
        if progress_of is not None:
            prog = (self.plan.slot(progress_of[0], "progress_of"), progress_of[1])
        k_end = self._tick(t_end)
        S0 = None
        if start is not None:
            start.check_for(self.plan.fingerprint, self.plan.name, "compiled")
            S0 = np.array(start.state()["S"], float)
            if S0.shape != (self.layout.size,) or int(S0[0]) != start.tick:
                raise SnapshotError(f"{self.plan.name}: the snapshot's state has "
                                    f"{S0.size} values, the compiled layout {self.layout.size}")
            if k_end < start.tick:
                raise ValueError(f"run({t_end!r}, start=...): t_end is before the tick after "
                                 f"the snapshot's (t = {start.time:.9g} s)")
        k0 = 0 if start is None else start.tick
        marks = sorted({self._tick(t) + 1 for t in snapshot_at})
        if marks and not k0 < marks[0] <= marks[-1] <= k_end + 1:
            raise ValueError(f"snapshot_at={list(snapshot_at)!r}: every time must lie within "
                             "the run (after its start, not after t_end)")
        chunk = self.prepare(until, None if prog is None else prog[0])
        self._end, self.snapshots = None, []
        run = CompiledRun(self, chunk, k_end, prog, S0, marks)
        self.results = run.execute("t_end" if until is None else f"until {until[0]}")
        self.snapshots, self._end = run.taken, run.end
        return self.results

    def _tick(self, t: float) -> int:
        return int(Fraction(t).limit_denominator(10**12) / self.base)


def _chunk_function(hyper: ca.Function, lay: Layout, n_hyper: int) -> ca.Function:
    """``(S, P, W) -> outputs of n_hyper hyperperiods``: S carried, the same P in each, one
    column of W (the stream values) per hyperperiod.

    Only the non-empty ones of P and W are mapped: CasADi's ``mapaccum`` is much slower to
    build when a mapped input has no elements (docs/performance.md), and most diagrams have
    no tunable parameter and no stream.
    """
    s = ca.MX.sym("s", lay.size)
    p = ca.MX.sym("p", lay.n_tunable) if lay.n_tunable else ca.DM.zeros(0, 1)
    w = ca.MX.sym("w", lay.n_stream) if lay.n_stream else ca.DM.zeros(0, 1)
    mapped = [v for v in (p, w) if isinstance(v, ca.MX)]
    # named for blocks.csplit: the loop's copying code compiles at -O1 in units of its own
    acc = ca.Function(f"step{LOOP_MARK}", [s, *mapped], hyper.call([s, p, w])).mapaccum(
        f"acc{LOOP_MARK}", n_hyper)
    S, P = ca.MX.sym("S", lay.size), ca.MX.sym("P", lay.n_tunable)
    W = ca.MX.sym("W", lay.n_stream, n_hyper)
    args = [S] + ([ca.repmat(P, 1, n_hyper)] if lay.n_tunable else []) + (
        [W] if lay.n_stream else [])
    return ca.Function("chunk", [S, P, W], acc.call(args))
