"""Run a sweep on Dask (or serially): `run_sweep`.

The client submits at most a few points per worker at a time and takes each row as it
finishes (``distributed.as_completed``), writes it to the table (`TableWriter`) and forgets
it, so its memory does not grow with the number of points. A point that raises is a
``"failed"`` row with its exception and traceback; the sweep goes on. A rerun into the same
folder skips the points whose key (parameters, target, fixed parameters, project version) is
already recorded.

Where it runs: ``scheduler`` (or ``$SMCOSIM_SCHEDULER``) is the address of an existing Dask
scheduler (``dask scheduler`` + ``dask worker ADDRESS`` with the project importable); without
one, a `distributed.LocalCluster` of ``workers`` single-threaded processes (default: one per
core); ``workers=0`` runs every point in this process.
"""

from __future__ import annotations

import itertools
import json
import logging
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..progress import Progress
from .spec import Point, SweepSpec, project_version
from .table import TableWriter, finished_keys
from .worker import run_point

__all__ = ["SweepProgress", "SweepReport", "run_sweep"]


class SweepProgress(Progress):
    """Points done and failed, rate and ETA on stderr; only on a terminal by default."""

    def __init__(self, total: int, enabled: bool | None = None) -> None:
        super().__init__(float(total), enabled)
        self.done = self.failed = 0

    def update(self, ok: bool) -> None:  # type: ignore[override]
        """Count one finished point (``ok`` False: failed) and redraw."""
        self.done += 1
        self.failed += 0 if ok else 1
        if not self.enabled:
            return
        wall = time.perf_counter() - self._t0
        rate = self.done / wall if wall > 0 else 0.0
        eta = (self.total - self.done) / rate if rate > 0 else float("inf")
        n = int(30 * self.done / self.total) if self.total else 30
        sys.stderr.write(f"\r[{'#' * n}{'.' * (30 - n)}] {self.done}/{int(self.total)} "
                         f"points, {self.failed} failed, {rate:.2f}/s, ETA {eta:5.0f} s ")
        sys.stderr.flush()
        self._shown = True


@dataclass
class SweepReport:
    """What a sweep did: the table's path and counts."""

    table: Path
    points: int
    ran: int
    skipped: int
    failed: int
    wall_s: float
    where: str


def _client(scheduler: str | None, workers: int | None) -> tuple[Any, Any, str]:
    from distributed import Client, LocalCluster

    address = scheduler or os.environ.get("SMCOSIM_SCHEDULER") or None
    if address:
        return Client(address, timeout="30s"), None, address
    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                           dashboard_address=":0", silence_logs=logging.ERROR)
    return Client(cluster), cluster, f"LocalCluster({n} processes)"


def _on_dask(spec: SweepSpec, todo: list[Point], out: str, client: Any,
             record: Any) -> None:
    from distributed import as_completed

    window = 2 * max(len(client.scheduler_info().get("workers", {})), 1)
    spec_f = client.scatter(spec, broadcast=True)
    queue = iter(todo)
    by_future: dict[Any, Point] = {}

    def submit(pt: Point) -> Any:
        fut = client.submit(run_point, spec_f, pt, out, pure=False, key=f"point-{pt.key}-"
                            f"{time.time_ns()}")
        by_future[fut] = pt
        return fut

    ac = as_completed([submit(pt) for pt in itertools.islice(queue, window)])
    for fut in ac:
        pt = by_future.pop(fut)
        try:
            row = fut.result()
        except Exception as exc:  # the worker died (KilledWorker, ...): the point failed
            row = {"point": pt.index, "key": pt.key, "seed": pt.seed, **pt.params,
                   "status": "failed", "error": f"{type(exc).__name__}: {exc}",
                   "traceback": "", "wall_s": None, "cpu_s": None, "worker": ""}
        fut.release()
        record(row)
        nxt = next(queue, None)
        if nxt is not None:
            ac.add(submit(nxt))


def run_sweep(spec: SweepSpec, out: str | Path, *, scheduler: str | None = None,
              workers: int | None = None, progress: bool | None = None,
              retry_failed: bool = False, only: list[int] | None = None,
              client: Any = None) -> SweepReport:
    """Run every point of ``spec`` not yet recorded in ``out``; write ``out/table.parquet``.

    Parameters
    ----------
    spec : SweepSpec
        What to run.
    out : path
        The sweep's folder (created; rerunning into it resumes).
    scheduler : str, optional
        Address of a Dask scheduler (default ``$SMCOSIM_SCHEDULER``, else a LocalCluster).
    workers : int, optional
        LocalCluster size (default: the number of cores); ``0`` runs serially here.
    progress : bool, optional
        Progress bar (default: on a terminal).
    retry_failed : bool
        Run again the points recorded as failed.
    only : list of int, optional
        Run just these point indices (e.g. to rerun one Monte-Carlo point by itself).
    client : distributed.Client, optional
        Use this client (its cluster is left running).

    Returns
    -------
    SweepReport
    """
    spec.validate()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "spec.json").write_text(json.dumps(spec.to_dict(), indent=1, default=str))
    pts = spec.points()
    if only is not None:
        pts = [p for p in pts if p.index in set(only)]
    done = finished_keys(out, retry_failed=retry_failed)
    todo = [p for p in pts if p.key not in done]
    writer = TableWriter(out)
    bar = SweepProgress(len(todo), progress)
    t0 = time.perf_counter()

    version = project_version()

    def record(row: dict[str, Any]) -> None:
        row["version"] = version
        writer.add(row)
        bar.update(row["status"] == "ok")

    serial = workers == 0 and client is None and not (scheduler or
                                                      os.environ.get("SMCOSIM_SCHEDULER"))
    where, cluster = ("serial" if serial else "nothing to run"), None
    try:
        if serial:
            for pt in todo:
                record(run_point(spec, pt, str(out)))
        elif todo:
            own = client is None
            if own:
                client, cluster, where = _client(scheduler, workers)
            else:
                where = str(client.scheduler.address)
            try:
                _on_dask(spec, todo, str(out), client, record)
            finally:
                if own:
                    client.close()
                    if cluster is not None:
                        cluster.close()
    finally:
        bar.close()
        table = writer.finish()
    return SweepReport(table, len(pts), bar.done, len(pts) - len(todo), bar.failed,
                       time.perf_counter() - t0, where)
