"""``smcosim bound-audit``: each u+ bound against the empirical least amplitude of the loop.

For a case's Fig. 1 run with its fixed gains, `audit` picks, per switching law (PCA, RRS),
``ticks`` active ticks where either bound (eq 22/30 or the exact one of
`blocks.constraints.exact`) is at least half the law's amplitude, spread over the run, plus a
third as many control ticks among the other active ticks. From a snapshot of the run just
before each (`Simulator.snapshot`), it reruns the closed loop for ``horizon`` seconds with
that law's amplitude held at a trial value and finds by bisection the least amplitude that
brings every constraint active at the audit tick back within the chattering band and keeps
it there for the last third of the horizon:

    held(A)  ⇔  max of φ_i over the last third of the horizon  <=  max(BAND, φ_i at the tick)

for each such i (φ of eqs 17/25, the sliding variable the law holds at 0; BAND = 1 mm, or
the constraint's own unit, the band of the claims). The first two thirds are left to the
loop's lag: the RRS acts on φ through the filter of eq (27), the joint servos and the 5 ms
sensor hold, so φ goes on rising for a few sensor periods whatever the amplitude. The rows
and their ratios go to ``bound_audit.json`` and a figure of the three against time
(docs/constraints.md reports them).
"""

from __future__ import annotations

import json
import math
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..simulator import Simulator
from .builder import Fig1Model

__all__ = ["BAND", "AuditRow", "amplitude_held", "audit", "empirical_least", "pick_ticks",
           "ratios", "write_audit"]

#: The chattering band of φ (the claims' 1 mm, or the constraint's own unit).
BAND = 1e-3
_LAWS = {"pca": "pca.law", "rrs": "rrs.law"}


@dataclass
class AuditRow:
    """One audited tick: the bounds the law logged and the empirical least amplitude."""

    t: float
    law: str
    active: list[str]
    paper_bound: float | None  # None where eq (22)/(30) is undefined (transversality)
    exact_bound: float | None  # None where no amplitude holds (infeasible LP)
    empirical_min: float | None  # None: not held by any amplitude up to the bracket's top
    kind: str  # "near" (a bound >= half the gain) or "control"


def pick_ticks(res: Any, law: str, gain: float, ticks: int) -> list[tuple[int, str]]:
    """(index into the law's log, kind) of the audited ticks of one law, in time order."""
    path = _LAWS[law]
    phi = res[f"{path}.phi"]
    active = (phi >= 0).any(axis=1)
    active[0] = False  # a snapshot is taken at the end of the tick before
    paper = np.where(res[f"{path}.transversal"][:, 0] > 0.5, res[f"{path}.bound"][:, 0], 0.0)
    exact = res[f"{path}.exact_bound"][:, 0]
    near = active & (np.maximum(paper, exact) >= 0.5 * gain)
    out = []
    for mask, n, kind in ((near, ticks, "near"), (active & ~near, max(ticks // 3, 1),
                                                   "control")):
        idx = np.flatnonzero(mask)
        if idx.size:
            pick = np.unique(idx[np.linspace(0, idx.size - 1, min(n, idx.size)).astype(int)])
            out += [(int(i), kind) for i in pick]
    return sorted(out)


@contextmanager
def amplitude_held(law: Any, amplitude: float) -> Iterator[Any]:
    """Within the block, the switching ``law`` applies ``amplitude`` at every tick: its fixed
    amplitude is set to it and an adaptive gain (`AdaptiveGain`) is set aside, so that an
    audit can start from a snapshot of a run with adaptive gains; both are restored after."""
    fixed, adaptive = law.amplitude, law.adaptive
    law.adaptive = None
    law.set_amplitude(amplitude)
    try:
        yield law
    finally:
        law.adaptive = adaptive
        law.set_amplitude(fixed)


def _held(sim: Simulator, snap: Any, law: Any, amplitude: float, t_end: float,
          cols: np.ndarray, limit: np.ndarray, settle: float) -> bool:
    """Whether the rerun from ``snap`` with ``amplitude`` has φ_i <= limit_i (i in ``cols``)
    at every tick after ``settle``."""
    with amplitude_held(law, amplitude), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the restarts' own bound warnings
        res = sim.run(t_end, start=snap)
    name = f"{law.name}.phi"
    phi = res[name][res.time(name) >= settle - 1e-12][:, cols]
    return bool((phi.max(axis=0) <= limit).all())


def empirical_least(sim: Simulator, snap: Any, law: Any, phi0: np.ndarray, t: float,
                    horizon: float, top: float, steps: int = 8) -> float | None:
    """The empirical least amplitude of ``law`` at the tick ``t`` (module docstring): the
    least in [0, ``top``], by ``steps`` bisection steps, whose rerun from ``snap`` (the end
    of the tick before) brings every constraint with ``phi0`` >= 0 (φ at the tick) within
    max(`BAND`, φ_i at the tick) over the last third of ``horizon``; 0.0 if none is needed,
    None if ``top`` does not hold."""
    cols = np.flatnonzero(phi0 >= 0)
    limit = np.maximum(BAND, phi0[cols])
    args = (t + horizon, cols, limit, t + 2 * horizon / 3)
    if not _held(sim, snap, law, top, *args):
        return None
    if _held(sim, snap, law, 1e-12 * top, *args):
        return 0.0
    lo, hi = 0.0, top
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        if _held(sim, snap, law, mid, *args):
            hi = mid
        else:
            lo = mid
    return hi


def audit(model: Fig1Model, ticks: int = 30, horizon: float = 0.03, steps: int = 8,
          t_max: float = 60.0) -> list[AuditRow]:
    """The audit rows of one case (module docstring); ``steps`` bisection steps."""
    sim = Simulator(model.diagram, progress=False)
    end = model.lam_end
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = sim.run(t_max, until=("lam.lam", lambda v: v[0] >= end))
    picked: list[tuple[str, int, str]] = []
    laws = {}
    for law, path in _LAWS.items():
        box, name = path.split(".")
        laws[law] = model.diagram.blocks[box].blocks[name]
        picked += [(law, i, kind) for i, kind in
                   pick_ticks(res, law, laws[law].amplitude, ticks)]
    base = float(sim.base)
    times = {(law, i): float(res.time(f"{_LAWS[law]}.phi")[i]) for law, i, _ in picked}
    marks = sorted({t - base for t in times.values()})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim.run(max(marks) + base, snapshot_at=marks)
    snaps = {round(s.time, 12): s for s in sim.snapshots}
    rows = []
    for law, i, kind in picked:
        lw, path = laws[law], _LAWS[law]
        fixed = lw.amplitude
        t = times[(law, i)]
        phi0 = res[f"{path}.phi"][i]
        trans = res[f"{path}.transversal"][i, 0] > 0.5
        feas = res[f"{path}.exact_feasible"][i, 0] > 0.5
        paper = float(res[f"{path}.bound"][i, 0]) if trans else None
        exact = float(res[f"{path}.exact_bound"][i, 0]) if feas else None
        top = max(4.0 * fixed, 2.0 * (exact or 0.0))
        snap = snaps[min(snaps, key=lambda s, t=t: abs(s - (t - base)))]
        emp = empirical_least(sim, snap, lw, phi0, t, horizon, top, steps)
        rows.append(AuditRow(t, law, [lw.cset.names[j] for j in np.flatnonzero(phi0 >= 0)],
                             paper, exact, emp, kind))
    return rows


def ratios(rows: list[AuditRow]) -> dict[str, Any]:
    """Per law and bound: median and worst (largest |log|) of bound / empirical minimum over
    the rows where both are defined and positive."""
    out: dict[str, Any] = {}
    for law in _LAWS:
        entry: dict[str, Any] = {}
        for key in ("paper_bound", "exact_bound"):
            r = [getattr(x, key) / x.empirical_min for x in rows if x.law == law
                 and getattr(x, key) and x.empirical_min]
            entry[key] = None if not r else {
                "n": len(r), "median": float(np.median(r)),
                "worst": float(max(r, key=lambda v: abs(math.log(v))))}
        out[law] = entry
    return out


def write_audit(rows: list[AuditRow], out: Path, case: str, horizon: float) -> dict[str, Any]:
    """``bound_audit.json`` and ``bound_audit.png`` into ``out``; returns the JSON object."""
    from matplotlib.figure import Figure

    data = {"case": case, "band": BAND, "horizon_s": horizon,
            "rows": [asdict(r) for r in rows], "ratios": ratios(rows)}
    out.mkdir(parents=True, exist_ok=True)
    (out / "bound_audit.json").write_text(json.dumps(data, indent=1))
    fig = Figure(figsize=(8.0, 6.0), layout="constrained")
    for k, law in enumerate(_LAWS):
        ax = fig.add_subplot(2, 1, k + 1)
        mine = [r for r in rows if r.law == law]
        for key, mark, label in (("paper_bound", "x", "eq (22)/(30)"),
                                 ("exact_bound", "o", "exact bound"),
                                 ("empirical_min", "s", "empirical least amplitude")):
            pts = [(r.t, getattr(r, key)) for r in mine if getattr(r, key)]
            if pts:
                ax.plot(*zip(*pts, strict=True), mark, ms=5, mfc="none", label=label)
        ax.set_yscale("log")
        ax.set_xlabel("t [s]")
        ax.set_ylabel(f"{law.upper()} amplitude")
        ax.grid(True, lw=0.4, alpha=0.5)
        ax.legend(fontsize=8)
    fig.suptitle(f"bound audit ({case}): bounds and the empirical least amplitude", fontsize=10)
    fig.savefig(out / "bound_audit.png", dpi=110)
    return data
