"""One point of a sweep, evaluated where it runs (a Dask worker or the client): `run_point`.

The target is resolved and, if it is a class, instantiated with the spec's ``fixed``
parameters once per process (`target_instance`); its instance is called for every point the
process gets, so models built in ``__init__`` and the compiled CasADi functions (memoised per
process by `blocks.compiled`) are reused. A function target is called with the fixed and the
point's parameters merged.

Calling convention: ``target(params: dict, seed: int)`` returns a `diagrams.Results` or any
object with a ``summary`` mapping (and, optionally, ``results``: the `Results`).
"""

from __future__ import annotations

import json
import os
import time
import traceback
import warnings
from pathlib import Path
from typing import Any

from ..errors import SimulationInterrupted
from .spec import Point, SweepSpec, resolve

__all__ = ["run_point", "target_instance", "metrics_of", "worker_name"]

_instances: dict[str, Any] = {}


def target_instance(spec: SweepSpec) -> Any:
    """The spec's target in this process: a class instantiated once with ``fixed``."""
    key = json.dumps([spec.target_name, spec.fixed], sort_keys=True, default=str)
    if key not in _instances:
        obj = resolve(spec.target)
        if isinstance(obj, type):
            _instances[key] = obj(**spec.fixed)
        else:
            fixed = dict(spec.fixed)
            _instances[key] = lambda params, seed: obj({**fixed, **params}, seed)
    return _instances[key]


def worker_name() -> str:
    """The Dask worker's address, or ``local-PID`` outside a worker."""
    try:
        from distributed import get_worker

        return str(get_worker().address)
    except (ImportError, ValueError):
        return f"local-{os.getpid()}"


def _lookup(summary: Any, path: str) -> Any:
    node = summary
    for seg in path.split("."):
        if isinstance(node, (list, tuple)) and seg.lstrip("-").isdigit():
            node = node[int(seg)]
        elif isinstance(node, dict) and seg in node:
            node = node[seg]
        else:
            raise KeyError(f"metric {path!r}: no {seg!r} in the run's summary")
    if isinstance(node, bool) or node is None:
        return None if node is None else float(node)
    if not isinstance(node, (int, float)):
        raise TypeError(f"metric {path!r} is a {type(node).__name__}, not a number")
    return float(node)


def metrics_of(spec: SweepSpec, out: Any) -> dict[str, float | None]:
    """The spec's metrics of one run's output (summary paths, then metric functions)."""
    summary = getattr(out, "summary", out)
    results = getattr(out, "results", out)
    got: dict[str, float | None] = {m: _lookup(summary, m) for m in spec.metrics}
    for name, ref in spec.metric_functions.items():
        value = resolve(ref)(results)
        if isinstance(value, dict):
            got.update({f"{name}.{k}": None if v is None else float(v)
                        for k, v in value.items()})
        else:
            got[name] = None if value is None else float(value)
    return got


def run_point(spec: SweepSpec, point: Point, out_dir: str | None = None) -> dict[str, Any]:
    """Run one point; returns its table row (failures are rows too, never raised).

    Returns
    -------
    dict
        ``point, key, seed``, the parameters, the metrics, ``status`` (``"ok"`` or
        ``"failed"``), ``error`` and ``traceback`` (empty when ok), ``warnings`` (the run's
        warnings, one per line: they are recorded, not printed), ``wall_s``, ``cpu_s`` (the
        worker process's CPU time over the point: below ``wall_s`` when the machine is
        shared), ``worker``,
        ``results_file`` (when the spec keeps results).
    """
    t0, c0 = time.perf_counter(), time.process_time()
    row: dict[str, Any] = {"point": point.index, "key": point.key, "seed": point.seed,
                           **point.params}
    caught: list[warnings.WarningMessage] = []
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            out = target_instance(spec)(dict(point.params), point.seed)
            row.update(metrics_of(spec, out))
        if spec.keep_results and out_dir is not None:
            res = getattr(out, "results", out)
            path = Path(out_dir) / "results" / f"point-{point.index:06d}.npz"
            path.parent.mkdir(parents=True, exist_ok=True)
            part = path.with_name(f".{path.stem}.{os.getpid()}.npz")
            res.save(part)
            os.replace(part, path)
            row["results_file"] = str(path.relative_to(out_dir))
        row.update(status="ok", error="", traceback="")
    except SimulationInterrupted:  # Ctrl-C during a run: stop the sweep, not this point
        raise
    except Exception as exc:  # recorded in the table; the sweep goes on
        row.update(status="failed", error=f"{type(exc).__name__}: {exc}",
                   traceback=traceback.format_exc())
    row["warnings"] = "\n".join(dict.fromkeys(
        f"{w.category.__name__}: {w.message}" for w in caught))
    row["wall_s"] = time.perf_counter() - t0
    row["cpu_s"] = time.process_time() - c0
    row["worker"] = worker_name()
    return row
