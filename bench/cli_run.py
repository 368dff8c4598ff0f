"""Whole-process benchmark of ``smcosim run``: the default (``--mode auto``) against
``--mode interpreted``, run alternately in one script run.

Each run is a fresh ``python -m diagrams.cli run --out DIR --no-progress`` process (imports,
building the diagram, the simulation, the figures, ``results.npz`` and ``summary.json``); a
first ``--mode auto`` run warms the compiled-function cache and is not counted (pass
``--cold`` to time it too, with ``SMCOSIM_CACHE`` pointing at an empty temporary folder).
Printed per mode: the whole process's wall time and the simulation phase
(``wall_s_simulation`` of ``summary.json``), median and best of ``--runs``, and the ratios
interpreted / auto; with ``--json`` one JSON object with ``auto_wall_s``,
``interpreted_wall_s``, ``auto_sim_s``, ``interpreted_sim_s`` (medians), their ``*_best_s``,
``wall_ratio``, ``sim_ratio``, ``mode_used`` and ``uptime`` (the machine's load before the
runs). The two summaries' claims are compared too (``same_claims``), and
``summary_differs_in`` lists the top-level keys of the two ``summary.json`` whose values
differ (mode and simulation wall time aside). ``*_cpu_s`` and ``cpu_ratio``: the CPU seconds
of each process with everything it forked (compilers, figure processes), which a loaded
machine inflates less than wall time.

    python bench/cli_run.py [--runs 3] [--json] [--cold]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def one_run(mode: str, out: Path, env: dict[str, str]) -> tuple[float, dict, float]:
    """Wall time of one ``smcosim run --mode MODE`` process, its summary, and the CPU seconds
    of the process and the ones it forked (compilers and figure processes included)."""
    t0, c0 = time.perf_counter(), os.times()
    subprocess.run([sys.executable, "-m", "diagrams.cli", "run", "--out", str(out),
                    "--no-progress", "--mode", mode], cwd=ROOT, env=env, check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall, c1 = time.perf_counter() - t0, os.times()
    cpu = c1.children_user + c1.children_system - c0.children_user - c0.children_system
    return wall, json.loads((out / "summary.json").read_text()), cpu


def summary_differences(a: dict, b: dict) -> list[str]:
    """The top-level keys of two summaries whose values differ (the mode and the wall time of
    the simulation aside)."""
    keys = (set(a) | set(b)) - {"mode", "wall_s_simulation"}
    return sorted(k for k in keys if a.get(k) != b.get(k))


def uptime() -> str:
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    except OSError:
        return "unknown"


def measure(runs: int, cold: bool) -> dict:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out: dict = {"uptime": uptime()}
    with tempfile.TemporaryDirectory() as tmp:
        if cold:
            cold_env = {**env, "SMCOSIM_CACHE": str(Path(tmp) / "cache")}
            out["cold_auto_wall_s"], s, out["cold_auto_cpu_s"] = one_run(
                "auto", Path(tmp) / "cold", cold_env)
            out["cold_auto_sim_s"] = s["wall_s_simulation"]
        one_run("auto", Path(tmp) / "warm", env)  # warms the cache of this user
        walls: dict[str, list[float]] = {"auto": [], "interpreted": []}
        sims: dict[str, list[float]] = {"auto": [], "interpreted": []}
        cpus: dict[str, list[float]] = {"auto": [], "interpreted": []}
        last: dict[str, dict] = {}
        for _ in range(runs):
            for mode in walls:
                wall, s, cpu = one_run(mode, Path(tmp) / mode, env)
                walls[mode].append(wall)
                sims[mode].append(s["wall_s_simulation"])
                cpus[mode].append(cpu)
                last[mode] = s
    for mode in walls:
        out[f"{mode}_cpu_s"] = statistics.median(cpus[mode])
        out[f"{mode}_wall_s"] = statistics.median(walls[mode])
        out[f"{mode}_wall_best_s"] = min(walls[mode])
        out[f"{mode}_sim_s"] = statistics.median(sims[mode])
        out[f"{mode}_sim_best_s"] = min(sims[mode])
    out["wall_ratio"] = out["interpreted_wall_s"] / out["auto_wall_s"]
    out["sim_ratio"] = out["interpreted_sim_s"] / out["auto_sim_s"]
    out["cpu_ratio"] = out["interpreted_cpu_s"] / out["auto_cpu_s"]
    out["summary_differs_in"] = summary_differences(last["auto"], last["interpreted"])
    out["uptime_after"] = uptime()
    out["mode_used"] = last["auto"].get("mode")
    out["same_claims"] = ([c["holds"] for c in last["auto"]["claims"]]
                          == [c["holds"] for c in last["interpreted"]["claims"]])
    out["runs"] = runs
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--cold", action="store_true", help="also time a first run, empty cache")
    args = ap.parse_args()
    m = measure(max(1, args.runs), args.cold)
    if args.json:
        print(json.dumps(m))
        return
    print(f"load before: {m['uptime']}")
    if "cold_auto_wall_s" in m:
        print(f"first run, empty cache (--mode auto): {m['cold_auto_wall_s']:.2f} s whole "
              f"process, {m['cold_auto_sim_s']:.2f} s simulation")
    for mode in ("auto", "interpreted"):
        print(f"--mode {mode:12s} whole process {m[f'{mode}_wall_s']:6.2f} s (best "
              f"{m[f'{mode}_wall_best_s']:.2f}), simulation {m[f'{mode}_sim_s']:6.2f} s (best "
              f"{m[f'{mode}_sim_best_s']:.2f}), median of {m['runs']}")
    print(f"auto ran {m['mode_used']}; interpreted / auto: whole process "
          f"{m['wall_ratio']:.2f}x ({m['cpu_ratio']:.2f}x in CPU seconds), simulation "
          f"{m['sim_ratio']:.2f}x; same claims: {m['same_claims']}; summaries differ in: "
          f"{m['summary_differs_in'] or 'nothing'}")
    print(f"load after: {m['uptime_after']}")


if __name__ == "__main__":
    main()
