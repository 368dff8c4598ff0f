"""The logs of one run: preallocated buffers, batched moves with shape and finiteness checks.

In the hot loop a firing of a logged block costs one store of a reference to its output (or
output tuple) into a preallocated list: the arrays are read-only once returned. Every
``CHECK_EVERY`` ticks (and at the end, or on a failure) the new references are copied into
each logged port's NumPy buffer in one vectorised step, after checking that every sample has
the declared shape and a numeric dtype (a wrong one is never broadcast into the log), and the
new samples are checked for NaN/inf.
"""

from __future__ import annotations

import functools
import math
import os
import platform
from fractions import Fraction
from operator import attrgetter, itemgetter
from typing import TYPE_CHECKING, Any

import numpy as np

from blocks.core import Block

from .errors import LogSizeError, NonFiniteValueError, OutputShapeError
from .results import Results

if TYPE_CHECKING:
    from .plan import Plan
    from .schedule import Entry

__all__ = ["CHECK_EVERY", "Log", "check_log_size", "check_output_value", "first_firing",
           "package_versions", "run_metadata", "summarize_blocks"]

CHECK_EVERY = 1024  # ticks between moves (and finiteness checks) of the logs


def check_output_value(e: Entry, j: int, v: Any, want: tuple[int, ...], t: float,
                       exposed: str = "") -> None:
    """Raise `OutputShapeError` naming block, port (and the name a sub-diagram exposes it
    by, ``exposed``) and time unless ``v`` is a numeric NumPy array of shape ``want``."""
    port = e.block.outputs[j].name
    where = f"block {e.label()} output {port!r}{exposed} at t={t:.6g} s"
    if not isinstance(v, np.ndarray):
        raise OutputShapeError(
            f"{where} is a {type(v).__name__}, not a numpy array of shape {want}; return "
            "np.asarray(...) (blocks output numpy arrays)", e.name, t, {}, None)
    if v.shape != want:
        raise OutputShapeError(f"{where} has shape {v.shape}, declared {want}", e.name, t, {},
                               None)
    if v.dtype.kind not in "fiub":
        raise OutputShapeError(f"{where} has dtype {v.dtype}, not a real number type", e.name,
                               t, {}, None)


_F64 = np.dtype(float)
_DTYPE, _NDIM, _NBYTES = attrgetter("dtype"), attrgetter("ndim"), attrgetter("nbytes")


def _joined(vs: list[Any], want: tuple[int, ...]) -> np.ndarray | None:
    """The samples ``vs`` as one ``(len(vs),) + want`` array by joining their bytes, when
    every one is a C-contiguous float64 `numpy.ndarray` of shape ``want`` (read off its type,
    dtype, ndim, length and, for a matrix, nbytes: no shape tuple per sample, the cheapest
    checks per sample); None otherwise (the caller then checks each sample). Fewer
    instructions than `numpy.array` of the list, which discovers the shape of every sample
    (docs/performance.md)."""
    if len(want) > 2 or not vs:
        return None
    if (set(map(type, vs)) != {np.ndarray} or set(map(_DTYPE, vs)) != {_F64}
            or set(map(_NDIM, vs)) != {len(want)}
            or (want and set(map(len, vs)) != {want[0]})
            or (len(want) == 2 and set(map(_NBYTES, vs)) != {8 * want[0] * want[1]})):
        return None
    try:
        data = b"".join(vs)  # each sample's buffer: refused (TypeError) unless C-contiguous
    except TypeError:
        return None
    return np.frombuffer(data, dtype=_F64).reshape((len(vs),) + want)


def first_firing(stride: int, k0: int) -> int:
    """The index of a block's first firing at or after tick ``k0`` (ceil(k0 / stride))."""
    return -(-k0 // stride)


class Log:
    """Preallocated logs of the slots ``slots`` of one run of ``plan`` from tick ``k0`` (a
    run started from a snapshot) up to tick ``k_end``; metadata as `run_metadata` takes it."""

    def __init__(self, plan: Plan, slots: tuple[int, ...], k_end: int, k0: int = 0,
                 engine: dict[str, Any] | None = None) -> None:
        self.plan, self.k0, self.engine = plan, k0, dict(engine or {})
        self.counts = [0] * len(plan.entries)
        self.bufs: dict[int, np.ndarray] = {}
        self.refs: dict[int, list[Any]] = {}  # by block index
        self.owner = plan.owner
        self.slots: dict[int, list[tuple[int, int | None]]] = {}  # block -> (slot, port j)
        self.moved: dict[int, int] = {}
        for s in slots:
            e = self.owner[s]
            n = max(0, k_end // e.stride - first_firing(e.stride, k0) + 1)
            self.bufs[s] = np.full((n,) + plan.shapes[s], np.nan)
            if e.bi not in self.refs:
                self.refs[e.bi] = [None] * n
                self.slots[e.bi] = []
                self.moved[e.bi] = 0
            self.slots[e.bi].append((s, None if e.no == 1 else s - e.o0))

    def _time(self, e: Entry, j: int) -> float:
        base = self.plan.base
        j += first_firing(e.stride, self.k0)
        return j * e.stride * base.numerator / base.denominator

    def _batch(self, s: int, j: int | None, c0: int, c: int
               ) -> tuple[np.ndarray, OutputShapeError | None]:
        """The samples c0..c of slot ``s`` as one array, each checked for shape and dtype;
        if one fails, the samples before it and the error naming it."""
        e = self.owner[s]
        refs = self.refs[e.bi][c0:c]
        vs = refs if j is None else list(map(itemgetter(j), refs))
        want = self.plan.shapes[s]
        arr = _joined(vs, want)
        if arr is not None:
            return arr, None
        if set(map(type, vs)) == {np.ndarray}:
            try:
                arr = np.array(vs)
            except ValueError:  # ragged: some sample has another shape
                arr = None
            if arr is not None and arr.shape[1:] == want and arr.dtype.kind in "fiub":
                return arr, None
        for i, v in enumerate(vs):  # find the first bad sample, to name it
            try:
                check_output_value(e, s - e.o0, v, want, self._time(e, c0 + i),
                                   self.plan.exposed_as(s))
            except OutputShapeError as err:
                return np.array(vs[:i]).reshape((i,) + want), err
        return np.array(vs), None  # e.g. ndarray subclasses: each sample checked above

    def move(self) -> list[tuple[int, int, int]]:
        """Copy the references logged since the last call into the buffers, then drop them;
        raise `OutputShapeError` at a malformed sample. Every block's samples before the
        time of the first malformed one are kept (the blocks downstream of it included)."""
        moved, first, done = [], None, []
        for bi, slots in self.slots.items():
            c0, c = self.moved[bi], self.counts[bi]
            if c == c0:
                continue
            good = c
            for s, j in slots:
                arr, err = self._batch(s, j, c0, c)
                self.bufs[s][c0:c0 + len(arr)] = arr
                if err is not None and c0 + len(arr) < good:
                    good = c0 + len(arr)
                    if first is None or err.time < first.time:
                        first = err
                moved.append((s, c0, c0 + len(arr)))
            self.moved[bi] = good
            done.append((bi, c0, c))
        if first is not None:  # the references stay: a later move redoes the same cut
            self._cut_at(first.time)
            raise first
        for bi, c0, c in done:
            self.refs[bi][c0:c] = [None] * (c - c0)
        return moved

    def _cut_at(self, t: float) -> None:
        """Keep every block's samples before time ``t`` only (a malformed sample there)."""
        base = self.plan.base
        k = round(t * base.denominator / base.numerator)
        for bi in self.slots:
            stride = self.plan.entries[bi].stride
            n = first_firing(stride, k) - first_firing(stride, self.k0)
            self.moved[bi] = max(0, min(self.moved[bi], n))

    def check_finite(self) -> None:
        """Move the new references into the buffers; raise `NonFiniteValueError` at the
        first NaN/inf logged since the last check."""
        first = None
        for s, c0, c in self.move():
            if c == c0:
                continue
            e = self.owner[s]
            ok = np.isfinite(self.bufs[s][c0:c].reshape(c - c0, -1)).all(axis=1)
            if not ok.all():
                tj = self._time(e, c0 + int(np.argmin(ok)))
                if first is None or tj < first[0]:
                    first = (tj, s, e)
        if first is not None:
            tj, s, e = first
            raise NonFiniteValueError(
                f"non-finite value in output {self.plan.port_label(s)!r} of block {e.name!r} "
                f"at t={tj:.6g} s", e.name, tj, {}, None,
            )

    def results(self, k: int, wall: float, reason: str, complete: bool = False) -> Results:
        """Results of ticks ``0..k-1`` (and what was logged of tick ``k`` unless
        ``complete``); samples that fail the shape check are cut off, not broadcast."""
        plan = self.plan
        try:
            self.move()  # what was logged since the last check (NaN kept as logged)
        except OutputShapeError:
            pass  # keep the samples before the bad batch; the error is reported elsewhere
        signals, strides = {}, {}
        for s, buf in self.bufs.items():
            e = self.owner[s]
            n = self.moved[e.bi]
            if complete:  # firings at ticks k0..k-1
                n = min(n, first_firing(e.stride, k) - first_firing(e.stride, self.k0))
            signals[plan.slot_names[s]] = buf[:n]
            strides[plan.slot_names[s]] = e.stride
        meta = run_metadata(plan, k, wall, reason, self.k0, **self.engine)
        return Results(signals, strides, plan.base, meta, aliases=dict(plan.aliases))


def summarize_blocks(entries: list[Entry], res: Results) -> None:
    """Let each block summarise its own logged outputs (e.g. the u+ bound checks) into
    ``res.summary[block name]``."""
    for e in entries:
        if type(e.block).summarize is Block.summarize:
            continue
        logs = {}
        for p in e.block.outputs:
            key = f"{e.name}.{p.name}"
            if key in res:
                logs[p.name] = (res.time(key), res[key])
        out = e.block.summarize(logs)
        if out is not None:
            res.summary[e.name] = out


def _available_memory() -> int | None:
    """Bytes of memory available (Linux ``MemAvailable``; else physical pages), or None."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def _gib(n: float) -> str:
    return f"{n / 2**30:.3g} GiB" if n >= 2**30 else f"{n / 2**20:.3g} MiB"


def check_log_size(plan: Plan, slots: tuple[int, ...], k_end: int, t_end: float,
                   max_log_bytes: int | None) -> None:
    """Refuse a run whose preallocated logs of ``slots`` would not fit (``max_log_bytes``,
    else the memory available), naming the biggest signals: before anything is allocated."""
    sizes: dict[str, int] = {}
    blocks: set[int] = set()
    for s in slots:
        e = plan.owner[s]
        n = k_end // e.stride + 1
        sizes[plan.slot_names[s]] = n * 8 * math.prod(plan.shapes[s])
        if e.bi not in blocks:  # the block's list of references, 8 bytes per sample
            blocks.add(e.bi)
            sizes[plan.slot_names[s]] += n * 8
    total = sum(sizes.values())
    limit = max_log_bytes if max_log_bytes is not None else _available_memory()
    if limit is None or total <= limit:
        return
    top = sorted(sizes, key=lambda n: -sizes[n])[:5]
    raise LogSizeError(
        f"{plan.name}: the logs of run({t_end!r}) ({k_end + 1} ticks) would take "
        f"{_gib(total)}, more than the {_gib(limit)} "
        + ("allowed (max_log_bytes)" if max_log_bytes is not None else "of memory available")
        + "; biggest: " + ", ".join(f"{n} {_gib(sizes[n])}" for n in top)
        + ". Log fewer signals (Simulator(..., log=[...]) or log=None) or run a shorter time")


def run_metadata(plan: Plan, k: int, wall: float, reason: str, k0: int = 0,
                 integrator: str = "rk4", options: dict[str, Any] | None = None,
                 **engine: Any) -> dict[str, Any]:
    """The results metadata of a run of ``plan`` that ended before tick ``k`` (both modes):
    the diagram, base tick, ticks, stop reason, integrator, wall time, every block's type,
    period and parameters, the package versions; ``start_tick`` when it started from a
    snapshot at tick ``k0``; then ``engine``'s own entries (the compiled mode's)."""
    base: Fraction = plan.base
    meta = {
        "diagram": plan.name,
        "base_tick": str(base),
        "ticks": k,
        "t_final": (k - 1) * base.numerator / base.denominator,
        "stop_reason": reason,
        "integrator": integrator,
        "integrator_step": float(base) if integrator == "rk4" else None,
        "integrator_options": dict(options or {}) if integrator == "solve_ivp" else {},
        "wall_s": wall,
        "blocks": plan.block_metadata(),
        "versions": package_versions(),
        "units": {f"{b}.{p.name}": p.unit for b, blk in plan.flat.blocks.items()
                  for p in blk.outputs if p.unit},
    }
    if k0:
        meta["start_tick"] = k0
    versions = engine.pop("versions", {})
    meta.update(engine)
    meta["versions"].update(versions)
    return meta


def package_versions() -> dict[str, str]:
    """The versions of Python and of the packages a run depends on (for the metadata)."""
    return dict(_versions_cached())


@functools.cache
def _versions_cached() -> tuple[tuple[str, str], ...]:
    """Package versions, looked up once per process (the lookup is slow)."""
    import importlib.metadata as md

    out = {"python": platform.python_version()}
    for pkg in ("smcosim", "numpy", "scipy", "casadi", "control", "fmpy"):
        try:
            out[pkg] = md.version(pkg)
        except md.PackageNotFoundError:
            pass
    return tuple(out.items())
