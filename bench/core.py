"""Cost of the multirate simulator on the reference diagram (issue 2).

Run: /work/venv/bin/python bench/core.py [--json] [--runs N] [--profile]

The reference diagram, built with the public API only: a continuous double integrator
x'' = u (`blocks.StateSpace`, RK4 on the base tick), a zero-order-hold sensor sampling
(x, xdot) every 5 ms, a discrete PD controller u = -20 (x_s - r) - 5 xdot_s at 0.5 ms and the
reference r = sin t; 10 s, i.e. 20 001 ticks of the 0.5 ms base.

Printed figures (median of ``--runs`` runs, at least 5; runs of the two diagrams alternate so
that machine load affects both alike):

* ``wall_s``: wall time of ``Simulator.run(10.0)`` (logging every output);
* ``per_tick_us``: ``wall_s`` / ticks;
* ``per_extra_block_us``: the same diagram with 5 extra unit `Gain` blocks chained at 0.5 ms
  between controller and plant, ``(t5 - t0) / 5 / ticks`` (median of the paired differences).

The compiled mode (`diagrams.compiled.CompiledSimulator`) of the same diagram is timed alike:
``compiled_wall_s`` and ``compiled_per_tick_us`` (median of the runs), and separately
``compiled_trace_s`` (building the CasADi graph) and ``compiled_compile_s`` (C generation,
compilation and loading; a library already in the cache only costs the load).

``--drake-python PATH`` also runs `bench/drake_reference.py` (the same loop from Drake's C++
systems only) with that interpreter, in a subprocess of this same run, and reports
``drake_cpp_wall_s``, ``compiled_vs_drake_cpp`` (compiled wall / Drake wall; the target is
<= 1.0) and ``drake_max_abs_dx`` (largest |x| difference: Drake integrates with RK3).

Drake's Python LeafSystems on the same loop, the targets against them and the figures
measured: docs/performance.md.
With ``--json`` the only thing on stdout is one JSON object with those keys.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import pstats
import statistics
import subprocess
import time
from pathlib import Path

import numpy as np

from blocks import FunctionBlock, Gain, StateSpace, TimeFunction, ZeroOrderHold
from diagrams import Diagram, Simulator
from diagrams.compiled import CompiledSimulator

T_END = 10.0
N_EXTRA = 5


def reference_diagram(extra_gains: int = 0) -> Diagram:
    """The reference loop, with ``extra_gains`` unit gains between controller and plant."""
    d = Diagram("reference")
    d.add(
        plant=StateSpace(([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], np.eye(2), [[0.0], [0.0]])),
        sensor=ZeroOrderHold(n=2, period=0.005),
        ctrl=FunctionBlock(lambda t, xs, r: -20.0 * (xs[0] - r[0]) - 5.0 * xs[1],
                           inputs={"xs": 2, "r": 1}, outputs={"u": 1}, period=0.0005),
        ref=TimeFunction(np.sin),
    )
    d.connect("plant.y", "sensor.u")
    d.connect("sensor.y", "ctrl.xs")
    d.connect("ref.y", "ctrl.r")
    src = "ctrl.u"
    for i in range(extra_gains):
        d.add(Gain(1.0, period=0.0005), f"g{i}")
        d.connect(src, f"g{i}.u")
        src = f"g{i}.y"
    d.connect(src, "plant.u")
    return d


def _timed_run(sim: Simulator) -> float:
    t0 = time.perf_counter()
    sim.run(T_END)
    return time.perf_counter() - t0


def measure(runs: int) -> dict[str, float]:
    """Median wall time, per-tick and per-extra-block costs over ``runs`` paired runs."""
    sim0 = Simulator(reference_diagram(0), progress=False)
    sim5 = Simulator(reference_diagram(N_EXTRA), progress=False)
    ticks = sim0.run(T_END).metadata["ticks"]  # warm-up (imports, caches)
    sim5.run(T_END)
    w0, w5 = [], []
    for _ in range(runs):
        w0.append(_timed_run(sim0))
        w5.append(_timed_run(sim5))
    wall = statistics.median(w0)
    extra = statistics.median(b - a for a, b in zip(w0, w5, strict=True))
    return {
        "wall_s": wall,
        "per_tick_us": wall / ticks * 1e6,
        "per_extra_block_us": extra / N_EXTRA / ticks * 1e6,
        "_ticks": ticks,
        "_min_per_tick_us": min(w0) / ticks * 1e6,
        "_min_wall5_s": min(w5),
    }


def measure_compiled(runs: int) -> dict[str, float]:
    """Median wall time of the compiled mode, and its one-off trace and compile times."""
    t0 = time.perf_counter()
    sim = CompiledSimulator(reference_diagram(0), progress=False)
    sim.prepare()
    trace_s = time.perf_counter() - t0 - sim.build_s["compile"]
    res = sim.run(T_END)
    walls = [_timed_run(sim) for _ in range(runs)]
    ticks = res.metadata["ticks"]
    wall = statistics.median(walls)
    return {"compiled_wall_s": wall, "compiled_per_tick_us": wall / ticks * 1e6,
            "compiled_trace_s": trace_s, "compiled_compile_s": sim.build_s["compile"],
            "_compiled_x": res["plant.y"][:, 0], "_compiled_best_s": min(walls)}


def measure_drake(python: str, runs: int, x_ours: np.ndarray) -> dict[str, float]:
    """Run bench/drake_reference.py with ``python`` (a pydrake interpreter)."""
    script = Path(__file__).with_name("drake_reference.py")
    done = subprocess.run([python, str(script), "--runs", str(runs)], capture_output=True,
                          text=True, check=True)
    out = json.loads(done.stdout)
    x = np.asarray(out["x"])
    n = min(len(x), len(x_ours))
    return {"drake_cpp_wall_s": out["wall_s"], "drake_max_abs_dx":
            float(np.abs(x[:n] - x_ours[:n]).max()), "_drake_best_s": out["wall_best_s"]}


def profile(n: int = 25) -> str:
    """cProfile of one run of the reference diagram: the ``n`` costliest functions."""
    sim = Simulator(reference_diagram(0), progress=False)
    sim.run(0.1)
    prof = cProfile.Profile()
    prof.enable()
    sim.run(T_END)
    prof.disable()
    out = io.StringIO()
    pstats.Stats(prof, stream=out).sort_stats("tottime").print_stats(n)
    return out.getvalue()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--json", action="store_true", help="one JSON object on stdout")
    ap.add_argument("--runs", type=int, default=7, help="paired runs (>= 5)")
    ap.add_argument("--profile", action="store_true", help="also print a cProfile summary")
    ap.add_argument("--drake-python", metavar="PATH",
                    help="an interpreter with pydrake: also time Drake's all-C++ loop")
    args = ap.parse_args()
    runs = max(5, args.runs)
    m = measure(runs)
    m.update(measure_compiled(runs))
    if args.drake_python:
        m.update(measure_drake(args.drake_python, runs, m["_compiled_x"]))
        m["compiled_vs_drake_cpp"] = m["compiled_wall_s"] / m["drake_cpp_wall_s"]
    if args.json:
        print(json.dumps({k: v for k, v in m.items() if not k.startswith("_")}))
        return
    print(f"reference diagram, {m['_ticks']} ticks of 0.5 ms (t_end = {T_END} s), "
          f"median of {max(5, args.runs)} runs")
    print(f"  whole run               {m['wall_s']:8.3f} s")
    print(f"  per tick                {m['per_tick_us']:8.2f} µs   (best run "
          f"{m['_min_per_tick_us']:.2f}; Drake ~66, target <= 22)")
    print(f"  per extra block update  {m['per_extra_block_us']:8.2f} µs   "
          "(Drake ~10.6, target < 3)")
    print(f"compiled mode: whole run {m['compiled_wall_s']:.4f} s, "
          f"{m['compiled_per_tick_us']:.3f} µs per tick (trace {m['compiled_trace_s']:.3f} s, "
          f"compile {m['compiled_compile_s']:.3f} s, once)")
    if args.drake_python:
        print(f"Drake, all C++ (RK3, same run): {m['drake_cpp_wall_s']:.4f} s; compiled / Drake "
              f"= {m['compiled_vs_drake_cpp']:.3f} (max |dx| {m['drake_max_abs_dx']:.2e})")
    if args.profile:
        print(profile())


if __name__ == "__main__":
    main()
