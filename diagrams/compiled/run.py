"""One run of the compiled mode: single ticks up to the hyperperiod grid, the chunk loop, the
logs, the stop search and the snapshots (`diagrams.compiled.runner.CompiledSimulator.run`).

The chunk function runs ``N`` hyperperiods per call from a tick on the hyperperiod grid; a run
from a snapshot taken elsewhere first runs its ticks up to the grid one by one
(`diagrams.compiled.ticks.TickStepper`). The logs are preallocated for the run's ticks, the
``until`` condition is checked on each chunk and the run is cut at the first tick where it
holds, exactly as the interpreted run stops.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable, Sequence
from typing import Any, Protocol

import casadi as ca
import numpy as np

from blocks.compiled import CompiledFunction

from ..errors import NonFiniteValueError, SimulationInterrupted
from ..logs import first_firing, run_metadata, summarize_blocks
from ..plan import Plan
from ..progress import Progress
from ..results import Results
from ..snapshot import Snapshot
from .fuse import Layout
from .ticks import StreamRows, TickStepper, compiled_snapshot

__all__ = ["Chunk", "CompiledRun", "RunOwner", "non_finite_output"]


class RunOwner(Protocol):
    """What a run reads of its `~diagrams.compiled.runner.CompiledSimulator`."""

    plan: Plan
    layout: Layout
    progress: bool | None
    build_s: dict[str, float]
    log_slots: list[int]

    def start_vectors(self) -> tuple[np.ndarray, np.ndarray]: ...


class Chunk:
    """One compiled chunk function and what its outputs hold."""

    def __init__(self, fn: CompiledFunction, log: list[int], n_hyper: int,
                 stop_slot: int | None, stop_py: Callable[[np.ndarray], Any] | None,
                 stepper: TickStepper) -> None:
        self.fn, self.log, self.n_hyper = fn, log, n_hyper
        self.stop_slot, self.stop_py = stop_slot, stop_py
        self.stepper = stepper  # single ticks, off the hyperperiod grid (compiled on first use)



def non_finite_output(block: Any, name: str, port: str, t: float) -> NonFiniteValueError:
    """The compiled run's error for a non-finite value of output ``port`` (``"block.port"``)
    of ``block`` (named ``name``) at ``t``: its ``port``, and its ``symbolic_limit`` when the
    block declares that output in `blocks.core.Block.symbolic_limits`."""
    local = port[len(name) + 1:] if port.startswith(f"{name}.") else None
    limit = block.symbolic_limits.get(local) if local is not None else None
    why = block.symbolic_failure or limit
    err = NonFiniteValueError(f"non-finite value in output {port!r} of block {name!r} at "
                              f"t={t:.6g} s (compiled mode)" + (f": {why}" if why else ""),
                              name, t, {}, None)
    err.port, err.symbolic_limit = port, limit
    return err

class CompiledRun:
    """One run: single ticks up to the hyperperiod grid (a run from a snapshot), the chunk
    loop, the preallocated logs, the stop search and the snapshots."""

    def __init__(self, sim: RunOwner, chunk: Chunk, k_end: int,
                 prog: tuple[int, Callable[[np.ndarray], float]] | None,
                 S0: np.ndarray | None = None, marks: Sequence[int] = ()) -> None:
        self.sim, self.chunk, self.k_end, self.prog = sim, chunk, k_end, prog
        self.plan = plan = sim.plan
        self.S0, self.k0 = S0, 0 if S0 is None else int(S0[0])
        self.marks = list(marks)
        self.taken: list[Snapshot] = []
        self.end: Callable[[], np.ndarray] | None = None
        self.shapes = {s: plan.shapes[s] for s in chunk.log}
        self.strides = {s: plan.owner[s].stride for s in chunk.log}
        self.f0 = {s: first_firing(st, self.k0) for s, st in self.strides.items()}
        # only the samples written are ever read (results and errors cut to them): no fill
        self.bufs = {s: np.empty((max(0, k_end // self.strides[s] - self.f0[s] + 1),)
                                 + self.shapes[s]) for s in chunk.log}
        self.ticks_per_call = chunk.n_hyper * sim.layout.hyper
        self.rows = StreamRows(sim.layout)
        self.stored = self.k0  # every tick before this one is in the logs

    def execute(self, until_reason: str) -> Results:
        sim, fn, hyper = self.sim, self.chunk.fn, self.sim.layout.hyper
        h = float(sim.plan.base)
        bar = Progress(self.k_end * h, sim.progress)
        start = _time.perf_counter()
        S, P = sim.start_vectors()
        if self.S0 is not None:
            S = self.S0.copy()
        fn.args[1][:] = P
        k, reason, last = self.k0, "t_end", self.k_end
        try:
            while k % hyper and k <= self.k_end:  # up to the grid the chunks run on
                S, stop = self._single(k, S, P)
                self._take(k + 1, lambda S=S: S)
                if stop:
                    last, reason = k, until_reason
                    break
                k += 1
            else:
                last, reason = self._chunks(k, S, P, bar, until_reason)
        except NonFiniteValueError as exc:
            exc.results = self._results(exc.k, _time.perf_counter() - start, "error")
            raise
        except KeyboardInterrupt as exc:  # every tick before self.stored is stored: keep them
            done, t = self.stored, self.stored * h
            raise SimulationInterrupted(
                f"run interrupted at t={t:.6g} s; the results of the {done - self.k0} completed "
                "tick(s) are in .results", None, t, {},
                self._results(done, _time.perf_counter() - start, "interrupted")) from exc
        finally:
            bar.close()
        if self.end is None:  # the run ended on a single tick
            self.end = lambda S=S: S
        res = self._results(last + 1, _time.perf_counter() - start, reason)
        summarize_blocks(self.plan.entries, res)
        return res

    def _chunks(self, k0: int, S: np.ndarray, P: np.ndarray, bar: Progress,
                until_reason: str) -> tuple[int, str]:
        """The chunk loop from tick ``k0`` (a multiple of the hyperperiod): (last tick run,
        stop reason)."""
        fn, tpc, first = self.chunk.fn, self.ticks_per_call, k0
        streams = self.rows.chunks(k0 // self.sim.layout.hyper,
                                   max(0, self.k_end - k0) // tpc + 1, self.chunk.n_hyper)
        last, reason = self.k_end, "t_end"
        while k0 <= self.k_end:
            fn.args[0][:] = S
            if streams is not None:
                fn.args[2][:] = streams[(k0 - first) // tpc]
            fn.trigger()
            bounds = np.reshape(fn.res[0], (len(S), -1), order="F")  # S at each boundary
            S_in, S = S, bounds[:, -1].copy()
            stop = self._stop_tick(k0)
            last = min(self.k_end, k0 + tpc - 1, self.k_end if stop is None else stop)
            self._store(k0, last)
            final = (stop is not None and stop <= self.k_end) or last >= self.k_end
            if final or (self.marks and self.marks[0] <= last + 1):
                self._in_chunk(k0, S_in, bounds.copy(), P, last, final)
            if final:
                if stop is not None and stop <= self.k_end:
                    reason = until_reason
                break
            self._check_state(S, k0)
            k0 += tpc
            self._show(bar, last)
        return last, reason

    def _single(self, k: int, S: np.ndarray, P: np.ndarray) -> tuple[np.ndarray, bool]:
        """Tick ``k`` alone (`TickStepper`): (S after it, whether ``until`` holds at it);
        its samples logged and checked finite."""
        chunk = self.chunk
        S1, flag, logs = chunk.stepper.step(k, S, P, self.rows.tick(k))
        bad = None
        for s, v in logs.items():
            if s in self.bufs:
                self.bufs[s][k // self.strides[s] - self.f0[s]] = v.reshape(self.shapes[s])
                if bad is None and not np.isfinite(v).all():
                    bad = s
        if bad is not None:
            self._non_finite(bad, k, k + 1)
        self.stored = k + 1
        if chunk.stop_py is None:
            return S1, bool(flag)
        v = logs.get(chunk.stop_slot)
        return S1, v is not None and bool(chunk.stop_py(v.reshape(self.shapes[chunk.stop_slot])))

    def _take(self, m: int, state: Callable[[], np.ndarray]) -> None:
        """The snapshot asked for before tick ``m`` (the end of tick m - 1), if one is."""
        if self.marks and self.marks[0] == m:
            self.marks.pop(0)
            self.taken.append(compiled_snapshot(self.plan, state()))

    def _in_chunk(self, k0: int, S_in: np.ndarray, bounds: np.ndarray, P: np.ndarray,
                  last: int, final: bool) -> None:
        """The snapshots inside the chunk that started at ``k0`` with ``S_in`` (``bounds``:
        S at each of its hyperperiod boundaries), and, for the ``final`` chunk, the state
        after its last tick: each from the boundary before it advanced by single ticks."""
        hyper, stepper = self.sim.layout.hyper, self.chunk.stepper

        def at(m: int) -> np.ndarray:
            b = k0 + (m - k0) // hyper * hyper
            Sb = S_in if b == k0 else bounds[:, (b - k0) // hyper - 1]
            return stepper.advance(b, m, Sb.copy(), P, self.rows)

        while self.marks and self.marks[0] <= last + 1:
            self._take(self.marks[0], lambda m=self.marks[0]: at(m))
        if final:
            self.end = lambda: at(last + 1)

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
            self.bufs[s][c0 - self.f0[s]:c0 - self.f0[s] + count] = block
            if math.isfinite(np.add.reduce(block, axis=None)):  # a non-finite value makes
                continue  # the sum non-finite: the tick-by-tick test only then
            ok = np.isfinite(block.reshape(count, -1)).all(axis=1)
            if not ok.all():
                k_bad = (c0 + int(np.argmin(ok))) * st
                if first_bad is None or (k_bad, s) < first_bad:  # the first one computed
                    first_bad = (k_bad, s)
        if first_bad is not None:
            self._non_finite(first_bad[1], first_bad[0], last + 1)
        self.stored = last + 1

    def _non_finite(self, s: int, k_bad: int, k: int) -> None:
        """Raise for the non-finite sample of slot ``s`` at tick ``k_bad``; the results
        attached hold the ticks before ``k``."""
        owner = self.plan.owner[s]
        err = non_finite_output(owner.block, owner.name, self.plan.slot_names[s],
                                k_bad * float(self.sim.plan.base))
        err.k = k
        raise err

    def _check_state(self, S: np.ndarray, k0: int) -> None:
        if math.isfinite(S.dot(S)):
            return
        lay = self.sim.layout
        bad = [lay.entries[bi].name for bi, (a, n) in {**lay.cont, **lay.disc}.items()
               if not np.isfinite(S[a:a + n]).all()]
        t = (k0 + self.ticks_per_call) * float(self.sim.plan.base)
        err = NonFiniteValueError(f"non-finite state of block(s) {bad} by t={t:.6g} s "
                                  "(compiled mode)", bad[0] if bad else "<state>", t, {}, None)
        err.k = k0 + self.ticks_per_call
        raise err

    def _show(self, bar: Progress, last: int) -> None:
        h = float(self.sim.plan.base)
        if self.prog is None:
            bar.update(last * h)
            return
        s, frac = self.prog
        st = self.strides[s]
        bar.update(last * h, frac(self.bufs[s][last // st - self.f0[s]]))

    def _results(self, k: int, wall: float, reason: str) -> Results:
        sim, plan = self.sim, self.plan
        signals, strides = {}, {}
        for s in sim.log_slots:
            st = self.strides[s]
            n = max(0, first_firing(st, k) - self.f0[s])
            signals[plan.slot_names[s]] = self.bufs[s][:n]
            strides[plan.slot_names[s]] = st
        tunable = {t.name: np.asarray(getattr(sim.layout.block(t.block), t.attr), float).tolist()
                   for t in sim.layout.tunable}
        meta = run_metadata(plan, k, wall, reason, self.k0, mode="compiled",
                            chunk_ticks=self.ticks_per_call, build_s=dict(sim.build_s),
                            tunable=tunable, versions={"casadi_codegen": ca.__version__})
        return Results(signals, strides, plan.base, meta, aliases=dict(plan.aliases))
