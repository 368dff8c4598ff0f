"""The data of the browser replay (`diagrams.fig1.replay`): what the page draws, as JSON.

`replay_data(case, fps=)` gathers, from a finished Fig. 1 run of the spray task:

- ``frames``: at the frame times ``k / fps`` (the robot's state held there, the last base
  tick at or before, as `Results.at`), the robot's polyline (base, the chain's own frame
  origins, the nozzle: `diagrams.fig1.animation.frame_poses`, one CasADi map), the tool
  point ``p = l(q)`` of eq (1), the characteristic points ``p_1 .. p_P`` of eqs (36)-(37)
  and which of them has an active RRS constraint (φ_RR,i >= 0, eq (25)), λ and the tracking
  error. These are exact (float64, written in full).
- ``scene``: the desired path ``p_ref`` of eq (40), the canvas planes of Section 7.3 (x), the
  side planes (xi) and the trace of ``p`` while spraying (t >= t_1mm), with its times.
- ``panels``: on the run's time axis, the tracking error ‖p*_ref − p‖, the joint speeds over
  their limits q̇_i / q̇_max,i (eq (12)), the activity of every PCA and RRS constraint (eqs
  (17), (25)) and the switching gains against their bounds (the laws' ``gain`` and ``bound``
  outputs, eqs (22), (30)), where the run logged them.
- ``signals``: every logged signal (the leaf names, with their other names, shape, rate and
  unit), drawn on request.

Long signals are decimated by their envelope (`envelope`): ``bins`` bins of consecutive
samples, each drawn by its least and its greatest value in the order they occur, at the
bin's first and last sample times, so no peak (a chattering gain, the start spike) is lost.
These are float32, base64 (``{"f4": "..."}``) to keep the page small.
"""

from __future__ import annotations

import base64
from typing import Any

import numpy as np

from .animation import frame_poses
from .case import CaseStudy

__all__ = ["BINS", "envelope", "replay_data", "f4"]

#: Envelope bins of a decimated signal (two points each): finer than a screen's width.
BINS = 1000


def f4(a: np.ndarray) -> dict[str, Any]:
    """An array as little-endian float32, base64: ``{"f4": text, "shape": [...]}``."""
    a = np.asarray(a, dtype="<f4")
    return {"f4": base64.b64encode(np.ascontiguousarray(a).tobytes()).decode("ascii"),
            "shape": list(a.shape)}


def envelope(t: np.ndarray, y: np.ndarray, bins: int = BINS) -> tuple[np.ndarray, np.ndarray]:
    """The min-max envelope of samples ``y`` (N, ...) at times ``t`` (N,).

    A signal of at most ``2 * bins`` samples is returned as it is. Otherwise the samples are
    cut into ``bins`` runs of consecutive samples; each gives two points, at the run's first
    and last sample times, holding (per component) its least and greatest value in the order
    they occur. Returns ``(times (M,), values (M, ...))``.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    n = len(t)
    if n <= 2 * bins:
        return t, y
    edges = np.linspace(0, n, bins + 1).astype(np.int64)
    flat = y.reshape(n, -1)
    lo_i = np.empty((bins, flat.shape[1]), np.int64)
    hi_i = np.empty_like(lo_i)
    for b in range(bins):
        seg = flat[edges[b]: edges[b + 1]]
        lo_i[b] = edges[b] + np.argmin(seg, axis=0)
        hi_i[b] = edges[b] + np.argmax(seg, axis=0)
    first, second = np.minimum(lo_i, hi_i), np.maximum(lo_i, hi_i)
    cols = np.arange(flat.shape[1])
    vals = np.empty((2 * bins, flat.shape[1]))
    vals[0::2], vals[1::2] = flat[first, cols], flat[second, cols]
    times = np.empty(2 * bins)
    times[0::2], times[1::2] = t[edges[:-1]], t[edges[1:] - 1]
    return times, vals.reshape((2 * bins, *y.shape[1:]))


def _series(t: np.ndarray, y: np.ndarray, bins: int) -> dict[str, Any]:
    tt, yy = envelope(t, y, bins)
    return {"t": f4(tt), "y": f4(np.asarray(yy).reshape(len(tt), -1))}


def _held_at(t_sig: np.ndarray, values: np.ndarray, t: np.ndarray) -> np.ndarray:
    i = np.clip(np.searchsorted(t_sig, t + 1e-12, side="right") - 1, 0, len(t_sig) - 1)
    return values[i]


def _frames(case: CaseStudy, fps: float) -> dict[str, Any]:
    t_end = float(case.t[-1])
    t = np.arange(int(np.floor(t_end * fps + 1e-9)) + 1) / fps
    ps = frame_poses(case, t)
    lam = _held_at(case.time("lam"), case.sig("lam")[:, 0], t)
    return {
        "fps": fps, "t": t.tolist(), "t_sample": case.t[ps.index].tolist(),
        "links": ps.links.tolist(), "tool": ps.tool.tolist(), "points": ps.points.tolist(),
        "active": ps.active.tolist(), "lam": lam.tolist(),
        "error_mm": (1e3 * case.e_norm[ps.index]).tolist(),
    }


def _scene(case: CaseStudy) -> dict[str, Any]:
    lay = case.layout
    p_ref = case.sig("p_ref")
    p_ref = p_ref[:: max(1, len(p_ref) // 2000)]
    x0 = float(p_ref[0, 0])
    canvas = [[x0] * 5, [lay.y_a, lay.y_b, lay.y_b, lay.y_a, lay.y_a],
              [lay.z_c, lay.z_c, lay.z_d, lay.z_d, lay.z_c]]
    i0 = int(np.searchsorted(case.t, case.t_1mm)) if case.t_1mm is not None else len(case.t)
    step = max(1, (len(case.t) - i0) // 4000 + 1)
    trace_t, trace_p = case.t[i0::step], case.p[i0::step]
    return {"p_ref": p_ref.T.tolist(), "canvas": canvas, "sides": [lay.y_e, lay.y_f],
            "trace_t": trace_t.tolist(), "trace": trace_p.T.tolist(),
            "t_1mm": case.t_1mm}


def _activity(case: CaseStudy, bins: int) -> dict[str, Any]:
    """Every PCA and RRS constraint's activity, by bin: 1 when active anywhere in it."""
    names = [f"PCA {n}" for n in case.model.pca_constraints.names] + \
            [f"RRS {n}" for n in case.model.rrs_constraints.names]
    act = np.concatenate([case.active_pc, case.active_rr], axis=1).astype(float)
    t = case.time("phi_rr")
    if len(case.time("phi_pc")) != len(t):
        raise ValueError("replay: pca.phi and rrs.phi are logged at different rates")
    edges = np.linspace(0, len(t), min(bins, len(t)) + 1).astype(np.int64)
    z = np.maximum.reduceat(act, edges[:-1], axis=0)
    return {"names": names, "t": f4(t[edges[:-1]]), "z": f4(z.T)}


def _gains(case: CaseStudy, bins: int) -> list[dict[str, Any]]:
    """Each sliding-mode law's switching gain and the bounds it was checked against."""
    res, out = case.results, []
    for law in ("pca", "rrs"):
        lines = [n for n in (f"{law}.law.gain", f"{law}.law.bound", f"{law}.law.exact_bound")
                 if n in res]
        if f"{law}.law.gain" in lines:
            out.append({"law": law.upper(), "names": lines,
                        "series": [_series(res.time(n), res[n], bins) for n in lines]})
    return out


def _panels(case: CaseStudy, bins: int) -> dict[str, Any]:
    qdot_max = np.asarray(case.qdot_max, dtype=float)
    return {
        "error_mm": _series(case.t, 1e3 * case.e_norm, bins),
        "speed_ratio": _series(case.t, case.qd / qdot_max, bins),
        "qdot_max": qdot_max.tolist(),
        "activity": _activity(case, bins),
        "gains": _gains(case, bins),
    }


def _signals(case: CaseStudy, bins: int) -> list[dict[str, Any]]:
    from diagrams.results_view import signal_rows

    res = case.results
    out = []
    for row in signal_rows(res):
        name = row["signal"]
        v = res[name]
        out.append({**{k: row[k] for k in ("signal", "also", "shape", "rate", "unit")},
                    **_series(res.time(name), v.reshape(len(v), -1), bins)})
    return out


def replay_data(case: CaseStudy, fps: float = 30.0, bins: int = BINS) -> dict[str, Any]:
    """Everything the replay page draws (see the module docstring), JSON-able.

    Parameters
    ----------
    case : CaseStudy
        A finished run (`diagrams.fig1.animation.load_run`).
    fps : float
        Frames per simulated second of the timeline (> 0).
    bins : int
        Envelope bins of a decimated signal (`envelope`; >= 1).
    """
    if not (isinstance(fps, (int, float)) and np.isfinite(fps) and fps > 0):
        raise ValueError(f"replay: fps must be a number > 0, got {fps!r}")
    if not (isinstance(bins, int) and bins >= 1):
        raise ValueError(f"replay: bins must be an int >= 1, got {bins!r}")
    meta = case.results.metadata
    return {
        "format": "smcosim-replay", "version": 1,
        "title": f"{case.model.task.chain.name}: {meta.get('diagram', '?')} run, "
                 f"t = 0 .. {float(case.t[-1]):g} s",
        "robot": case.model.task.chain.name, "joints": int(case.model.task.n),
        "frames": _frames(case, float(fps)), "scene": _scene(case),
        "panels": _panels(case, bins), "signals": _signals(case, bins),
    }
