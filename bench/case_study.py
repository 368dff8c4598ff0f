"""Benchmark of the Section 7 case study run (simulation only, no figures).

Prints the whole-run wall time (median of several runs), the ticks, the per-tick cost and
the cost of each block per firing (measured in a separate, instrumented run: each block's
``output``/``update``/``derivative`` wrapped with a timer, whose own cost per call is
included: docs/performance.md). With ``--json``: one JSON object with ``wall_s`` (median),
``wall_best_s``, ``ticks``, ``per_tick_us`` and ``per_block_us`` (block name -> µs per
firing, output + update, and for continuous blocks the integration-stage calls as well). On
a shared machine the best run is the steadier figure.

The compiled mode (`diagrams.compiled.CompiledSimulator`) is timed in the same run, its runs
alternating with the interpreted ones: ``compiled_wall_s`` (median), ``compiled_wall_best_s``,
``compiled_per_tick_us``, and once ``compiled_trace_s`` and ``compiled_compile_s`` (C
generation, compilation and loading; only the load when the library is cached).

``--drake-python PATH`` also runs `bench/drake_reference.py` (bench/core.py's reference loop
built from Drake's C++ systems only) with that interpreter, once before and once after the
timed runs, and reports ``drake_cpp_per_tick_us`` (the median of both) and
``compiled_vs_drake_cpp_tick`` (this run's compiled µs per tick / Drake's); the same in
process CPU time (``compiled_cpu_per_tick_us``, ``drake_cpp_cpu_per_tick_us``,
``compiled_vs_drake_cpp_tick_cpu``), which a loaded machine inflates less than wall time.
``--compiled-only``: no interpreted runs and no per-block timing (the compiled figures and
Drake's alone, e.g. on a busy machine).

    python bench/case_study.py [--runs 3] [--json] [--drake-python PATH] [--compiled-only]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import time
import warnings
from pathlib import Path

from diagrams import Simulator
from diagrams.cases.section7 import build_section7
from diagrams.compiled import CompiledSimulator
from diagrams.profile import time_blocks


def _until(model):
    end = model.lam_end
    return ("lam.lam", lambda v: v[0] >= end)


def timed_runs(runs: int, interpreted: bool = True) -> dict[str, float]:
    """Interpreted and compiled runs, alternating; the compiled one's one-off costs."""
    model = build_section7()
    until = _until(model)
    sim = Simulator(model.diagram, progress=False)
    t0 = time.perf_counter()
    fast = CompiledSimulator(build_section7().diagram, progress=False)
    fast.prepare(until)
    trace_s = time.perf_counter() - t0 - fast.build_s["compile"]
    walls, fast_walls, fast_cpus = [], [], []
    ticks = 0
    for _ in range(runs):
        for s, w in ((sim, walls), (fast, fast_walls))[0 if interpreted else 1:]:
            t0, c0 = time.perf_counter(), time.process_time()
            res = s.run(60.0, until=until)
            w.append(time.perf_counter() - t0)
            if s is fast:
                fast_cpus.append(time.process_time() - c0)
            ticks = res.metadata["ticks"]
    fw = statistics.median(fast_walls)
    out = {"ticks": ticks, "compiled_wall_s": fw, "compiled_wall_best_s": min(fast_walls),
           "compiled_per_tick_us": fw / ticks * 1e6,
           "compiled_cpu_per_tick_us": statistics.median(fast_cpus) / ticks * 1e6,
           "compiled_trace_s": trace_s, "compiled_compile_s": fast.build_s["compile"]}
    if interpreted:
        out.update(wall_s=statistics.median(walls), wall_best_s=min(walls))
    return out


def drake_per_tick(python: str, runs: int = 5) -> tuple[float, float]:
    """µs per tick of Drake's all-C++ reference loop (bench/drake_reference.py): wall and
    process CPU time."""
    script = Path(__file__).with_name("drake_reference.py")
    done = subprocess.run([python, str(script), "--runs", str(runs)], capture_output=True,
                          text=True, check=True)
    out = json.loads(done.stdout)
    return out["wall_s"] / out["ticks"] * 1e6, out["cpu_s"] / out["ticks"] * 1e6


def per_block() -> dict[str, float]:
    model = build_section7()
    sim = Simulator(model.diagram, progress=False)
    costs = time_blocks(sim)
    sim.run(60.0, until=_until(model))
    return costs()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--drake-python", metavar="PATH",
                    help="an interpreter with pydrake: also time Drake's all-C++ loop")
    ap.add_argument("--compiled-only", action="store_true",
                    help="no interpreted runs, no per-block timing")
    args = ap.parse_args()
    warnings.simplefilter("ignore")  # the run's BoundWarning is a result, not a bench concern
    drake = [drake_per_tick(args.drake_python)] if args.drake_python else []
    out = timed_runs(args.runs, not args.compiled_only)
    out["uptime"] = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    if args.drake_python:
        drake.append(drake_per_tick(args.drake_python))
        out["drake_cpp_per_tick_us"] = statistics.median([d[0] for d in drake])
        out["drake_cpp_per_tick_us_each"] = [d[0] for d in drake]
        out["drake_cpp_cpu_per_tick_us"] = statistics.median([d[1] for d in drake])
        out["compiled_vs_drake_cpp_tick"] = (out["compiled_per_tick_us"]
                                             / out["drake_cpp_per_tick_us"])
        out["compiled_vs_drake_cpp_tick_cpu"] = (out["compiled_cpu_per_tick_us"]
                                                 / out["drake_cpp_cpu_per_tick_us"])
    if args.compiled_only:
        print(json.dumps(out) if args.json else "\n".join(f"{k}: {v}" for k, v in out.items()))
        return
    wall, best, ticks = out["wall_s"], out["wall_best_s"], out["ticks"]
    out["per_tick_us"] = wall / ticks * 1e6
    out["per_block_us"] = blocks = per_block()
    if args.json:
        print(json.dumps(out))
        return
    print(f"case study: {ticks} ticks of 0.5 ms, wall {wall:.3f} s (median of {args.runs}; "
          f"best {best:.3f} s), "
          f"{wall / ticks * 1e6:.1f} µs per tick, {ticks * 0.0005 / wall:.1f}x real time")
    print(f"compiled mode: wall {out['compiled_wall_s']:.3f} s (best "
          f"{out['compiled_wall_best_s']:.3f} s), {out['compiled_per_tick_us']:.1f} µs per tick; "
          f"trace {out['compiled_trace_s']:.2f} s, compile {out['compiled_compile_s']:.2f} s, once")
    if args.drake_python:
        print(f"Drake's all-C++ reference loop: {out['drake_cpp_per_tick_us']:.2f} µs per tick "
              f"(before/after: {', '.join(f'{d:.2f}' for d in out['drake_cpp_per_tick_us_each'])}"
              f"); compiled Section 7 / Drake = {out['compiled_vs_drake_cpp_tick']:.2f} "
              "(target <= 0.5)")
    print("per block, µs per firing (instrumented run):")
    for k, v in blocks.items():
        print(f"  {k:28s} {v:8.2f}")


if __name__ == "__main__":
    main()
