"""Sweep throughput on Dask: N Section 7 runs serially and on a LocalCluster, and whether the
client's memory grows with the number of points.

    python bench/sweep.py [--points 16] [--workers 2] [--mode compiled|interpreted] [--json]

The points run `GainStudy` in ``--mode`` (default compiled, what the study uses; docs/sweeps.md).
Serial: the points one after another in this process (target built and warmed first).
Dask: the same points through `run_sweep` on a LocalCluster of ``--workers`` processes whose
targets are built and warmed before the clock starts (what a long sweep amortises anyway).
``speedup`` = serial_s / dask_s; ``overhead_pct`` = how much longer the Dask sweep took than
the points' own run times (measured on the workers) divided over the workers: scheduling,
transfers, writing the table and load imbalance, in % of that ideal time.
``per_point_cpu_s_*``: the worker's CPU seconds per point (`cpu_s` of the table), and
``cores_used`` = the workers' CPU seconds / ``dask_s``: on a machine shared with other work
the points run as fast per CPU second as serially but get fewer cores than ``--workers``.

Memory: sweeps of many tiny points (the demo PD loop) through the same client; the client's
resident memory after each, and the growth per point between the small and the large one.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
import warnings
from typing import Any

import numpy as np
from printout import print_figures


def section7_spec(points: int, mode: str = "compiled"):
    from diagrams.sweep import SweepSpec

    return SweepSpec("diagrams.cases.section7.studies:GainStudy",
                     grid={"u_SMp": [round(float(u), 4) for u in np.linspace(0.12, 0.2, points)]},
                     fixed={"mode": mode}, metrics=["t_finish", "tracking_error_after.max"],
                     name="bench")


def warm(spec) -> None:
    """Build the target in this process and run one throw-away point (outside the clock)."""
    from diagrams.sweep.worker import target_instance

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        target_instance(spec)({"u_SMp": 0.15}, 0)


def serial(spec) -> tuple[float, Any]:
    from diagrams.sweep import read_table, run_sweep

    warm(spec)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        run_sweep(spec, tmp, workers=0, progress=False)
        wall = time.perf_counter() - t0
        return wall, read_table(tmp)


def on_dask(spec, client) -> tuple[float, Any]:
    from diagrams.sweep import read_table, run_sweep

    client.run(warm, spec)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        run_sweep(spec, tmp, client=client, progress=False)
        wall = time.perf_counter() - t0
        return wall, read_table(tmp)


def client_memory(client, sizes: tuple[int, ...]) -> dict[str, float]:
    """Client RSS (MB) after sweeps of ``sizes`` tiny points; growth per point (kB)."""
    import psutil

    from diagrams.sweep import SweepSpec, run_sweep

    proc = psutil.Process()
    rss = {}
    for n in sizes:
        spec = SweepSpec("diagrams.sweep.demo:PDLoop", fixed={"t_end": 0.02},
                         lhs={"kp": [1.0, 50.0]}, samples=n, metrics=["pd.final_error"],
                         name=f"memory-{n}")
        with tempfile.TemporaryDirectory() as tmp:
            run_sweep(spec, tmp, client=client, progress=False)
        rss[n] = proc.memory_info().rss / 1e6
    small, large = sizes[0], sizes[-1]
    return {**{f"client_rss_mb_after_{n}": round(v, 1) for n, v in rss.items()},
            "client_rss_growth_kb_per_point": round(
                1e3 * (rss[large] - rss[small]) / (large - small), 3)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--points", type=int, default=16)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--memory-sizes", type=int, nargs="+", default=[200, 1000])
    ap.add_argument("--mode", choices=("compiled", "interpreted"), default="compiled")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    from distributed import Client, LocalCluster

    spec = section7_spec(args.points, args.mode)
    serial_s, serial_rows = serial(spec)
    with LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                      dashboard_address=":0") as cluster, Client(cluster) as client:
        dask_s, rows = on_dask(spec, client)
        memory = client_memory(client, tuple(args.memory_sizes))
    ideal = rows.wall_s.sum() / args.workers
    out = {"points": args.points, "workers": args.workers, "mode": args.mode,
           "serial_s": round(serial_s, 2), "dask_s": round(dask_s, 2),
           "speedup": round(serial_s / dask_s, 3),
           "overhead_pct": round(100 * (dask_s - ideal) / ideal, 2),
           "per_point_s_serial": round(float(serial_rows.wall_s.mean()), 3),
           "per_point_s_on_workers": round(float(rows.wall_s.mean()), 3),
           "per_point_cpu_s_serial": round(float(serial_rows.cpu_s.mean()), 3),
           "per_point_cpu_s_on_workers": round(float(rows.cpu_s.mean()), 3),
           "cores_used": round(float(rows.cpu_s.sum()) / dask_s, 2),
           "load_average_1min": round(os.getloadavg()[0], 2), **memory}
    print_figures(out, args.json, indent=1)


if __name__ == "__main__":
    main()
