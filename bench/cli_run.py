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

``--base PATH`` also runs both modes from another checkout (e.g. main) in the same rounds,
interleaved with this one's (``base_*`` figures, and ``*_wall_vs_base``: base / this, per
mode), so a change is measured against its base on the same load.

    python bench/cli_run.py [--runs 3] [--json] [--cold] [--base PATH]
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


def one_run(mode: str, out: Path, env: dict[str, str], root: Path = ROOT
            ) -> tuple[float, dict, float]:
    """Wall time of one ``smcosim run --mode MODE`` process (of the checkout ``root``), its
    summary, and the CPU seconds of the process and the ones it forked (compilers and figure
    processes included)."""
    t0, c0 = time.perf_counter(), os.times()
    subprocess.run([sys.executable, "-m", "diagrams.cli", "run", "--out", str(out),
                    "--no-progress", "--mode", mode], cwd=root,
                   env={**env, "PYTHONPATH": str(root)}, check=True,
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


def _medians(out: dict, prefix: str, walls: dict, sims: dict, cpus: dict) -> None:
    for mode in walls:
        out[f"{prefix}{mode}_cpu_s"] = statistics.median(cpus[mode])
        out[f"{prefix}{mode}_wall_s"] = statistics.median(walls[mode])
        out[f"{prefix}{mode}_wall_best_s"] = min(walls[mode])
        out[f"{prefix}{mode}_sim_s"] = statistics.median(sims[mode])
        out[f"{prefix}{mode}_sim_best_s"] = min(sims[mode])
    out[f"{prefix}wall_ratio"] = out[f"{prefix}interpreted_wall_s"] / out[f"{prefix}auto_wall_s"]
    out[f"{prefix}sim_ratio"] = out[f"{prefix}interpreted_sim_s"] / out[f"{prefix}auto_sim_s"]
    out[f"{prefix}cpu_ratio"] = out[f"{prefix}interpreted_cpu_s"] / out[f"{prefix}auto_cpu_s"]


def measure(runs: int, cold: bool, base: Path | None = None) -> dict:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out: dict = {"uptime": uptime()}
    with tempfile.TemporaryDirectory() as tmp:
        if cold:
            cold_env = {**env, "SMCOSIM_CACHE": str(Path(tmp) / "cache")}
            out["cold_auto_wall_s"], s, out["cold_auto_cpu_s"] = one_run(
                "auto", Path(tmp) / "cold", cold_env)
            out["cold_auto_sim_s"] = s["wall_s_simulation"]
        roots = {"": ROOT, **({"base_": base.resolve()} if base is not None else {})}
        for root in roots.values():
            one_run("auto", Path(tmp) / "warm", env, root)  # warms the cache of this user
        got = {p: ({"auto": [], "interpreted": []}, {"auto": [], "interpreted": []},
                   {"auto": [], "interpreted": []}) for p in roots}
        last: dict[str, dict] = {}
        for _ in range(runs):
            for mode in ("auto", "interpreted"):
                for prefix, root in roots.items():
                    wall, s, cpu = one_run(mode, Path(tmp) / mode, env, root)
                    walls, sims, cpus = got[prefix]
                    walls[mode].append(wall)
                    sims[mode].append(s["wall_s_simulation"])
                    cpus[mode].append(cpu)
                    if not prefix:
                        last[mode] = s
    for prefix in roots:
        _medians(out, prefix, *got[prefix])
    if base is not None:
        out["base"] = str(base)
        for mode in ("auto", "interpreted"):
            out[f"{mode}_wall_vs_base"] = out[f"base_{mode}_wall_s"] / out[f"{mode}_wall_s"]
            out[f"{mode}_cpu_vs_base"] = out[f"base_{mode}_cpu_s"] / out[f"{mode}_cpu_s"]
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
    ap.add_argument("--base", type=Path, default=None,
                    help="another checkout, run interleaved with this one (e.g. main)")
    args = ap.parse_args()
    m = measure(max(1, args.runs), args.cold, args.base)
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
    if "base" in m:
        for mode in ("auto", "interpreted"):
            print(f"base {m['base']} --mode {mode:12s} whole process "
                  f"{m[f'base_{mode}_wall_s']:6.2f} s, {m[f'base_{mode}_cpu_s']:.2f} CPU-s; "
                  f"base / this: {m[f'{mode}_wall_vs_base']:.2f}x wall, "
                  f"{m[f'{mode}_cpu_vs_base']:.2f}x CPU")
        print(f"base: interpreted / auto {m['base_wall_ratio']:.2f}x wall "
              f"({m['base_cpu_ratio']:.2f}x CPU)")
    print(f"load after: {m['uptime_after']}")


if __name__ == "__main__":
    main()
