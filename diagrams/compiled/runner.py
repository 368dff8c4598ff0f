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

from blocks.compiled import CompiledFunction, compile_jobs, is_cached
from blocks.core import Block
from blocks.symbolic import has_stream

from ..diagram import Diagram
from ..errors import BaseTickWarning, DiagramError, NonFiniteValueError, SimulationInterrupted
from ..logs import run_metadata, summarize_blocks
from ..plan import Plan
from ..progress import Progress, Status
from ..results import Results
from ..simulator import Simulator
from .fuse import Layout, hyperperiod_function, resolve_tunable, symbolic_predicate

__all__ = ["CompiledSimulator"]


class _Chunk:
    """One compiled chunk function and what its outputs hold."""

    def __init__(self, fn: CompiledFunction, log: list[int], n_hyper: int,
                 stop_slot: int | None, stop_py: Callable[[np.ndarray], Any] | None) -> None:
        self.fn, self.log, self.n_hyper = fn, log, n_hyper
        self.stop_slot, self.stop_py = stop_slot, stop_py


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
        self._chunks: dict[str, _Chunk] = {}  # by the chunk function's serialisation
        self._memo: dict[Any, _Chunk] = {}  # by (until port, predicate object, progress)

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
                progress_slot: int | None = None) -> _Chunk:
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
        key = chunk.serialize()
        if key not in self._chunks:
            t1 = _time.perf_counter()
            self.build_s["trace"] += t1 - t0
            note = None if is_cached(chunk) else Status(
                f"compiling the diagram to C ({compile_jobs()} process(es); cached for later "
                "runs)", self.progress)
            fn = CompiledFunction(chunk, jit=True)
            if note is not None:
                note.close()
            self.build_s["compile"] = _time.perf_counter() - t1
            self._chunks[key] = _Chunk(fn, log, self._n_hyper, stop_slot, stop_py)
        self._memo[memo] = self._chunks[key]
        return self._chunks[key]

    def run(self, t_end: float, until: tuple[str, Callable[[np.ndarray], Any]] | None = None,
            progress_of: tuple[str, Callable[[np.ndarray], float]] | None = None) -> Results:
        """Run from t = 0 until ``t_end`` or until ``until`` holds; as `Simulator.run`.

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
        chunk = self.prepare(until, None if prog is None else prog[0])
        k_end = int(Fraction(t_end).limit_denominator(10**12) / self.base)
        self.results = _Run(self, chunk, k_end, prog).execute(
            "t_end" if until is None else f"until {until[0]}")
        return self.results


def _chunk_function(hyper: ca.Function, lay: Layout, n_hyper: int) -> ca.Function:
    """``(S, P, W) -> outputs of n_hyper hyperperiods``: S carried, the same P in each, one
    column of W (the stream values) per hyperperiod.

    Only the non-empty ones of P and W are mapped: CasADi's ``mapaccum`` takes ~1 s more on
    the Section 7 diagram when a mapped input has no elements (measured: 1.07 s against
    0.05 s), and most diagrams have no tunable parameter and no stream.
    """
    s = ca.MX.sym("s", lay.size)
    p = ca.MX.sym("p", lay.n_tunable) if lay.n_tunable else ca.DM.zeros(0, 1)
    w = ca.MX.sym("w", lay.n_stream) if lay.n_stream else ca.DM.zeros(0, 1)
    mapped = [v for v in (p, w) if isinstance(v, ca.MX)]
    acc = ca.Function("step", [s, *mapped], hyper.call([s, p, w])).mapaccum("acc", n_hyper)
    S, P = ca.MX.sym("S", lay.size), ca.MX.sym("P", lay.n_tunable)
    W = ca.MX.sym("W", lay.n_stream, n_hyper)
    args = [S] + ([ca.repmat(P, 1, n_hyper)] if lay.n_tunable else []) + (
        [W] if lay.n_stream else [])
    return ca.Function("chunk", [S, P, W], acc.call(args))


class _Run:
    """One run: the chunk loop, the preallocated logs and the stop search."""

    def __init__(self, sim: CompiledSimulator, chunk: _Chunk, k_end: int,
                 prog: tuple[int, Callable[[np.ndarray], float]] | None) -> None:
        self.sim, self.chunk, self.k_end, self.prog = sim, chunk, k_end, prog
        self.plan = plan = sim.plan
        self.shapes = {s: plan.shapes[s] for s in chunk.log}
        self.strides = {s: plan.owner[s].stride for s in chunk.log}
        # only the samples written are ever read (results and errors cut to them): no fill
        self.bufs = {s: np.empty((k_end // self.strides[s] + 1,) + self.shapes[s])
                     for s in chunk.log}
        self.ticks_per_call = chunk.n_hyper * sim.layout.hyper

    def execute(self, until_reason: str) -> Results:
        sim, fn = self.sim, self.chunk.fn
        h = float(sim.base)
        bar = Progress(self.k_end * h, sim.progress)
        start = _time.perf_counter()
        S, P = sim.start_vectors()
        fn.args[1][:] = P
        streams = self._streams()
        k0, reason, last = 0, "t_end", self.k_end
        try:
            while k0 <= self.k_end:
                fn.args[0][:] = S
                if streams is not None:
                    fn.args[2][:] = streams[k0 // self.ticks_per_call]
                fn.trigger()
                S = fn.res[0][:, -1].copy()
                stop = self._stop_tick(k0)
                last = min(self.k_end, k0 + self.ticks_per_call - 1,
                           self.k_end if stop is None else stop)
                self._store(k0, last)
                if stop is not None and stop <= self.k_end:
                    reason = until_reason
                    break
                if last >= self.k_end:
                    break
                self._check_state(S, k0)
                k0 += self.ticks_per_call
                self._show(bar, last)
        except NonFiniteValueError as exc:
            exc.results = self._results(exc.k, _time.perf_counter() - start, "error")
            raise
        except KeyboardInterrupt as exc:  # every tick before k0 is stored: keep them
            t = k0 * float(sim.base)
            raise SimulationInterrupted(
                f"run interrupted at t={t:.6g} s; the results of the {k0} completed tick(s) "
                "are in .results", None, t, {},
                self._results(k0, _time.perf_counter() - start, "interrupted")) from exc
        finally:
            bar.close()
        res = self._results(last + 1, _time.perf_counter() - start, reason)
        summarize_blocks(self.plan.entries, res)
        return res

    def _streams(self) -> np.ndarray | None:
        """Row c: the stream input of call c (each streaming block's values,
        ``symbolic_stream``, drawn for the whole run; column-major, one column per
        hyperperiod)."""
        lay = self.sim.layout
        if not lay.streams:
            return None
        calls = self.k_end // self.ticks_per_call + 1
        n_hyper = self.chunk.n_hyper
        parts = []
        for bi, (_, m, firings) in lay.streams.items():
            count = calls * n_hyper * firings
            vals = np.asarray(lay.entries[bi].block.symbolic_stream(count), dtype=float)
            if vals.shape != (count, m):
                raise DiagramError(f"block {lay.entries[bi].name!r}: symbolic_stream({count}) "
                                   f"has shape "
                                   f"{vals.shape}, expected {(count, m)}")
            parts.append(vals.reshape(calls, n_hyper, firings * m))
        return np.concatenate(parts, axis=2).reshape(calls, -1)

    def _stop_tick(self, k0: int) -> int | None:
        """The first tick of this chunk where ``until`` holds, or None."""
        fn, chunk = self.chunk.fn, self.chunk
        if chunk.stop_py is None:
            hits = np.flatnonzero(fn.res[1].ravel())
            return None if not hits.size else k0 + int(hits[0])
        stop_slot = chunk.stop_slot
        i = chunk.log.index(stop_slot)
        st = self.strides[stop_slot]
        vals = fn.res[2 + i].T.reshape((-1,) + self.shapes[stop_slot])
        for j, v in enumerate(vals):
            if chunk.stop_py(v):
                return k0 + j * st
        return None

    def _store(self, k0: int, last: int) -> None:
        """Copy this chunk's samples at ticks k0..last into the logs; check them finite."""
        fn = self.chunk.fn
        first_bad = None
        for i, s in enumerate(self.chunk.log):
            st = self.strides[s]
            c0, count = k0 // st, (last - k0) // st + 1
            block = fn.res[2 + i].T[:count].reshape((count,) + self.shapes[s])
            self.bufs[s][c0:c0 + count] = block
            ok = np.isfinite(block.reshape(count, -1)).all(axis=1)
            if not ok.all():
                k_bad = (c0 + int(np.argmin(ok))) * st
                if first_bad is None or (k_bad, s) < first_bad:  # the first one computed
                    first_bad = (k_bad, s)
        if first_bad is not None:
            k_bad, s = first_bad
            name = self.plan.owner[s].name
            t_bad = k_bad * float(self.sim.base)
            why = self.plan.owner[s].block.symbolic_failure
            err = NonFiniteValueError(
                f"non-finite value in output {self.plan.slot_names[s]!r} of block {name!r} at "
                f"t={t_bad:.6g} s (compiled mode)" + (f": {why}" if why else ""),
                name, t_bad, {}, None)
            err.k = last + 1
            raise err

    def _check_state(self, S: np.ndarray, k0: int) -> None:
        if math.isfinite(S.dot(S)):
            return
        lay = self.sim.layout
        bad = [lay.entries[bi].name for bi, (a, n) in {**lay.cont, **lay.disc}.items()
               if not np.isfinite(S[a:a + n]).all()]
        t = (k0 + self.ticks_per_call) * float(self.sim.base)
        err = NonFiniteValueError(f"non-finite state of block(s) {bad} by t={t:.6g} s "
                                  "(compiled mode)", bad[0] if bad else "<state>", t, {}, None)
        err.k = k0 + self.ticks_per_call
        raise err

    def _show(self, bar: Progress, last: int) -> None:
        h = float(self.sim.base)
        if self.prog is None:
            bar.update(last * h)
            return
        s, frac = self.prog
        st = self.strides[s]
        bar.update(last * h, frac(self.bufs[s][last // st]))

    def _results(self, k: int, wall: float, reason: str) -> Results:
        sim, plan = self.sim, self.plan
        signals, strides = {}, {}
        for s in sim.log_slots:
            st = self.strides[s]
            n = (k - 1) // st + 1 if k > 0 else 0
            signals[plan.slot_names[s]] = self.bufs[s][:n]
            strides[plan.slot_names[s]] = st
        tunable = {t.name: np.asarray(getattr(sim.layout.block(t.block), t.attr), float).tolist()
                   for t in sim.layout.tunable}
        meta = run_metadata(plan, k, wall, reason, mode="compiled",
                            chunk_ticks=self.ticks_per_call, build_s=dict(sim.build_s),
                            tunable=tunable, versions={"casadi_codegen": ca.__version__})
        return Results(signals, strides, plan.base, meta, aliases=dict(plan.aliases))
