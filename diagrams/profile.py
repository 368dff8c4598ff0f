"""The cost of each block of a run: its ``output``/``update``/``derivative`` calls timed.

``costs = time_blocks(sim)`` wraps the simulator's per-block calls with a timer (its own
overhead is included: docs/performance.md) before ``sim.run``; afterwards ``costs()`` gives
µs per firing of each block (output + update; for continuous blocks the integration-stage
calls as well), most expensive first. The wall times of an instrumented run are inflated by
the timers; quote them as such.
"""

from __future__ import annotations

import time
from collections import defaultdict
from collections.abc import Callable
from typing import Any

__all__ = ["time_blocks"]


def time_blocks(sim: Any) -> Callable[[], dict[str, float]]:
    """Instrument ``sim`` (a `diagrams.Simulator`, before its run); return the cost reader."""
    spent: dict[str, float] = defaultdict(float)
    fired: dict[str, int] = defaultdict(int)
    clock = time.perf_counter

    def wrap(name: str, fn: Callable[..., Any], count: bool) -> Callable[..., Any]:
        def timed(*a: Any) -> Any:
            t0 = clock()
            r = fn(*a)
            spent[name] += clock() - t0
            if count:
                fired[name] += 1
            return r
        return timed

    for e in sim.entries:
        if e.out is not None:
            e.out = wrap(e.name, e.out, True)
        if e.upd is not None:
            e.upd = wrap(e.name, e.upd, e.out is None)
    for e in sim.entries:  # continuous derivatives (run() builds its stage lists from e.der)
        if e.block.is_continuous:
            e.der = wrap(e.name, e.der, False)

    def costs() -> dict[str, float]:
        """µs per firing of each block, most expensive first."""
        return {k: spent[k] / max(fired[k], 1) * 1e6
                for k in sorted(spent, key=lambda k: -spent[k])}

    return costs
