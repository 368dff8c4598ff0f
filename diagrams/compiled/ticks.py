"""The compiled mode off the hyperperiod grid: single ticks, the streams' rows, snapshots.

A chunk of the compiled mode (`diagrams.compiled.runner`) runs whole hyperperiods, so it
starts on a multiple of the hyperperiod. A run started from a snapshot taken at any other
tick first runs the ticks up to the next multiple one by one, each with the compiled
function of its tick pattern (`diagrams.compiled.fuse.tick_function`, generated as C like the
chunk, the same expressions); a snapshot at a tick inside a chunk is the fused vector ``S`` at
the hyperperiod boundary before it (a column of the chunk's ``mapaccum`` output) advanced by
the same single ticks. A snapshot of the compiled mode is ``S`` after the tick (``S[0]`` is
the next tick): the streams' position is that tick, their values a function of the firing
index (`blocks.symbolic.has_stream`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from blocks.compiled import CompiledFunction

from ..plan import Plan
from ..snapshot import Snapshot
from .fuse import Layout, tick_function

__all__ = ["StreamRows", "TickStepper", "compiled_snapshot"]


class StreamRows:
    """The per-firing values of every streaming block, drawn from the first firing (a stream
    is a function of the firing index: ``symbolic_stream(n)`` are the first ``n``)."""

    def __init__(self, lay: Layout) -> None:
        self.lay = lay
        self.drawn: dict[int, np.ndarray] = {}

    def rows(self, bi: int, j0: int, count: int) -> np.ndarray:
        """Block ``bi``'s values of firings ``j0 .. j0 + count - 1``, shape (count, m)."""
        from ..errors import DiagramError

        have = self.drawn.get(bi)
        if have is None or len(have) < j0 + count:
            e, m = self.lay.entries[bi], self.lay.streams[bi][1]
            n = max(j0 + count, 2 * len(have) if have is not None else 0)
            vals = np.asarray(e.block.symbolic_stream(n), dtype=float)
            if vals.shape != (n, m):
                raise DiagramError(f"block {e.name!r}: symbolic_stream({n}) has shape "
                                   f"{vals.shape}, expected {(n, m)}")
            self.drawn[bi] = have = vals
        return have[j0:j0 + count]

    def chunks(self, h0: int, calls: int, n_hyper: int) -> np.ndarray | None:
        """Row c: the stream input of chunk call c of a run whose first chunk starts at
        hyperperiod ``h0`` (column-major, one column per hyperperiod), or None."""
        lay = self.lay
        if not lay.streams:
            return None
        parts = []
        for bi, (_, m, firings) in lay.streams.items():
            vals = self.rows(bi, h0 * firings, calls * n_hyper * firings)
            parts.append(vals.reshape(calls, n_hyper, firings * m))
        return np.concatenate(parts, axis=2).reshape(calls, -1)

    def tick(self, k: int) -> np.ndarray:
        """The stream input of tick ``k`` alone: the due streaming blocks' values, in
        evaluation order (`diagrams.compiled.fuse.tick_function`)."""
        lay = self.lay
        parts = [self.rows(bi, k // lay.entries[bi].stride, 1)[0] for bi in lay.streams
                 if k % lay.entries[bi].stride == 0]
        return np.concatenate(parts) if parts else np.zeros(0)


class TickStepper:
    """One tick at a time: the compiled function of each tick pattern, made on first use.

    ``step(k, S, P, W) -> (S', stop flag, {slot: value})`` for the slots of ``log`` whose
    block is due at ``k``."""

    def __init__(self, lay: Layout, log: list[int], stop: Any = None) -> None:
        self.lay, self.log, self.stop = lay, list(log), stop
        self.fns: dict[tuple[int, ...], CompiledFunction] = {}

    def step(self, k: int, S: np.ndarray, P: np.ndarray, W: np.ndarray
             ) -> tuple[np.ndarray, float, dict[int, np.ndarray]]:
        lay = self.lay
        key = lay.plan.tick_pattern(k)
        fn = self.fns.get(key)
        if fn is None:
            fn = self.fns[key] = CompiledFunction(
                tick_function(lay, k, self.log, self.stop, f"tick_{len(self.fns)}"), jit=True)
        fn.args[0][:] = S
        fn.args[1][:] = P
        fn.args[2][:] = W
        fn.trigger()
        owner = lay.plan.owner
        due = [s for s in self.log if owner[s].block.is_continuous or owner[s].stride in key]
        logs = {s: np.array(fn.res[2 + i], float).reshape(-1) for i, s in enumerate(due)}
        return fn.res[0].copy().reshape(-1), float(np.asarray(fn.res[1]).ravel()[0]), logs

    def advance(self, k0: int, k1: int, S: np.ndarray, P: np.ndarray,
                streams: StreamRows) -> np.ndarray:
        """``S`` before tick ``k1`` from ``S`` before tick ``k0`` (ticks k0..k1-1 run)."""
        for k in range(k0, k1):
            S = self.step(k, S, P, streams.tick(k))[0]
        return S


def compiled_snapshot(plan: Plan, S: np.ndarray) -> Snapshot:
    """The snapshot of a compiled run whose fused vector before its next tick is ``S``."""
    return Snapshot({"diagram": plan.name, "fingerprint": plan.fingerprint, "mode": "compiled",
                     "tick": int(S[0]), "base": [plan.base.numerator, plan.base.denominator],
                     "state": {"dict": {"S": {"array": "S"}}}}, {"S": np.array(S, float)})
