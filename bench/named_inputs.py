"""What the named input tuples cost in the interpreted Section 7 run, measured in one process.

Two simulators of the same diagram alternate, run after run: one as shipped, one whose
compiled ticks build every block's named tuple of inputs twice (``new(In, (...)) and
new(In, (...))``: the same blocks, the same numbers, one more construction per firing; the
integration stages' calls, outside the ticks, are not doubled). The difference of their CPU
times is the cost of one named-tuple construction per firing over the whole run; it is
reported per run, per call and as a share of the run, beside the run's own per-tick time
and the machine load (``os.getloadavg``) before and after. CPU time (``time.process_time``)
and the best of ``--runs`` are the steadier figures on a shared machine.

    python bench/named_inputs.py [--runs 5] [--json]
"""

from __future__ import annotations

import argparse
import json
import linecache
import os
import re
import statistics
import time
import warnings
from typing import Any

import diagrams.simulator as simulator_module
from diagrams import Simulator
from diagrams.cases.section7 import build_section7
from diagrams.schedule import Tick

_SHIPPED = simulator_module.compile_tick
_NAMED = re.compile(r"new\((in_\w+), \((.*?),\)\)")


def _twice(pattern: Any, refs: Any, freeze: Any, label: str) -> Tick:
    """`compile_tick`, its named tuples each built twice (same lines, same results)."""
    tick = _SHIPPED(pattern, refs, freeze, label)
    src = "".join(linecache.getlines(tick.code.co_filename))
    env = dict(tick.fn.__globals__)
    doubled = _NAMED.sub(r"(new(\1, (\2,)) and new(\1, (\2,)))", src)
    exec(compile(doubled, tick.code.co_filename, "exec"), env)
    return Tick(env["tick"], tick.lines)


def _run(sim: Simulator, until: Any, twice: bool) -> tuple[float, int]:
    """(CPU seconds, ticks) of one run, its ticks compiled as shipped or ``twice``."""
    simulator_module.compile_tick = _twice if twice else _SHIPPED
    try:
        c0 = time.process_time()
        res = sim.run(60.0, until=until)
        return time.process_time() - c0, res.metadata["ticks"]
    finally:
        simulator_module.compile_tick = _SHIPPED


def firings_per_run(sim: Simulator, ticks: int) -> int:
    """Output and update calls of one run (each builds one named tuple)."""
    plan = sim.plan
    sched = plan.schedule
    calls = 0
    for k in range(ticks):
        outs, upds = sched.patterns[sched.phase[k % sched.hyper]]
        calls += len(outs) + len(upds)
    return calls


def tick_only(rounds: int = 5) -> dict[str, float]:
    """µs per call of the Section 7 run's longest tick pattern with every block stubbed (each
    returns what it returned the first time): as compiled, against the same source with
    plain tuples (``(vals[i], ...)``): the named tuples' cost in the tick itself."""
    ticks: list[Tick] = []

    def grab(*args: Any) -> Tick:
        ticks.append(_SHIPPED(*args))
        return ticks[-1]

    model = build_section7()
    sim = Simulator(model.diagram, progress=False)
    simulator_module.compile_tick = grab
    try:
        sim.run(0.01)
    finally:
        simulator_module.compile_tick = _SHIPPED
    tick = max(ticks, key=lambda tk: len(tk.lines))
    src = "".join(linecache.getlines(tick.code.co_filename))
    env = dict(tick.fn.__globals__)
    for key, fn in list(env.items()):
        if key.startswith(("out_", "upd_")):
            env[key] = _stub(fn)
        elif key.startswith("log_"):
            env[key] = _Sink()
    fns = {}
    for name, text in (("named", src), ("plain", _NAMED.sub(r"(\2,)", src))):
        scope = dict(env)
        exec(compile(text, f"<{name}>", "exec"), scope)
        fns[name] = scope["tick"]
    vals, states = list(sim.context.vals), list(sim.context.states)
    counts = [0] * len(states)
    for fn in fns.values():
        fn(0.0, vals, states, counts)
    best = dict.fromkeys(fns, float("inf"))
    for _ in range(rounds):
        for name, fn in fns.items():
            t0 = time.process_time()
            for _ in range(2000):
                fn(0.0, vals, states, counts)
            best[name] = min(best[name], (time.process_time() - t0) / 2000 * 1e6)
    calls = len([ln for ln in tick.lines if ln is not None and ln[1] == "update"]) + len(
        {ln[0].bi for ln in tick.lines if ln is not None and ln[1] == "output"})
    return {"tick_named_us": best["named"], "tick_plain_us": best["plain"],
            "tick_calls": calls,
            "tick_named_cost_per_call_us": (best["named"] - best["plain"]) / calls}


def _stub(fn: Any) -> Any:
    """``fn`` answering every call with its first answer (the tick's own cost remains)."""
    first: list[Any] = []

    def stub(t: float, x: Any, u: Any) -> Any:
        if not first:
            first.append(fn(t, x, u))
        return first[0]

    return stub


class _Sink:
    """A log that takes any index."""

    def __setitem__(self, key: int, value: Any) -> None:
        pass


def measure(runs: int) -> dict[str, Any]:
    warnings.simplefilter("ignore")  # the run's BoundWarning is a result, not a bench concern
    load0 = os.getloadavg()
    model = build_section7()
    end = model.lam_end
    until = ("lam.lam", lambda v: v[0] >= end)
    shipped = Simulator(model.diagram, progress=False)
    twice = Simulator(build_section7().diagram, progress=False)
    _run(shipped, until, False)  # warm-up: imports, caches
    _run(twice, until, True)
    cpu: dict[str, list[float]] = {"shipped": [], "twice": []}
    ticks = 0
    for _ in range(runs):
        for key, sim in (("shipped", shipped), ("twice", twice)):
            c, ticks = _run(sim, until, key == "twice")
            cpu[key].append(c)
    calls = firings_per_run(shipped, ticks)
    diff_med = statistics.median(b - a for a, b in zip(cpu["shipped"], cpu["twice"],
                                                        strict=True))
    diff_best = min(cpu["twice"]) - min(cpu["shipped"])
    return {
        "ticks": ticks, "calls_per_run": calls,
        "shipped_cpu_s": statistics.median(cpu["shipped"]),
        "shipped_cpu_best_s": min(cpu["shipped"]),
        "twice_cpu_s": statistics.median(cpu["twice"]), "twice_cpu_best_s": min(cpu["twice"]),
        "shipped_per_tick_us": min(cpu["shipped"]) / ticks * 1e6,
        "named_tuple_cost_per_run_s": diff_med,
        "named_tuple_cost_per_run_best_s": diff_best,
        "named_tuple_cost_per_call_us": diff_med / calls * 1e6,
        "named_tuple_share_of_run": diff_med / statistics.median(cpu["shipped"]),
        "load_before": load0[0], "load_after": os.getloadavg()[0],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    out = measure(args.runs)
    out.update(tick_only())
    if args.json:
        print(json.dumps(out))
        return
    for key, val in out.items():
        print(f"{key:34s} {val:.6g}" if isinstance(val, float) else f"{key:34s} {val}")


if __name__ == "__main__":
    main()
