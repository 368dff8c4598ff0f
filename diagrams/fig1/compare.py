"""The three ways of handling the constraints on one case, side by side (``smcosim compare``).

Variants (`VARIANTS`), each the case's own Fig. 1 diagram with boxes swapped by
`diagrams.fig1.variants`:

``fixed``     the paper's sliding modes with the case's fixed switching gains (Section 7.3);
``adaptive``  the same with gains that follow their u+ bound of eqs (22)/(30) with a ceiling
              (`use_adaptive_gains`);
``adaptive-exact``  gains that follow the exact bound with a margin and no ceiling
              (`use_exact_adaptive_gains`);
``qp``        the PCA and the RRS replaced by a projection and a QP (`use_qp`).

Each variant is run once with its blocks timed (`diagrams.profile`), and analysed by the
case's own analysis (a `Fig1Analysis` subclass whose ``summary`` holds the numbers and the
claims, e.g. the Section 7 `CaseStudy`), so the claims are evaluated by the same code as the
case study. `record` turns a run into the numbers of the comparison:

* tracking error ‖p*_ref − p‖ after the initial phase (max, RMS), and ‖p_ref − p‖ over the
  ticks where the original reference is inside the workspace constraints (the same yardstick
  for all three: the variants condition the reference differently);
* the largest violation of each constraint group (workspace constraints at p and at p*_ref;
  the C-space constraints grouped by name without digits: p1e..p6e -> "pe", q1..q5 -> "q");
* joint speeds after the initial phase against q̇_max;
* chattering: switching frequency (changes of the set of active constraints per second, and
  of the SAA's two switching signals) and the total variation Σ‖q̇_d[k+1] − q̇_d[k]‖₁ of the
  joint-velocity command, both after the initial phase;
* the cost per tick of the constraint handling (the PCA and RRS sub-diagrams' blocks, µs per
  firing from the timed run) and the run's wall time (inflated by the timers);
* each claim of the case and whether it holds.
"""

from __future__ import annotations

import re
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import NonFiniteValueError
from ..profile import time_blocks
from ..simulator import Simulator
from .analysis import held, sigma_along
from .builder import Fig1Model
from .variants import use_adaptive_gains, use_exact_adaptive_gains, use_qp

__all__ = ["VARIANTS", "LABELS", "VariantRun", "run_variant", "run_variants", "record",
           "chattering", "violations"]

#: Variant name -> the edit of a freshly built model that makes it.
VARIANTS: dict[str, Callable[[Fig1Model], Fig1Model]] = {
    "fixed": lambda model: model,
    "adaptive": use_adaptive_gains,
    "adaptive-exact": use_exact_adaptive_gains,
    "qp": use_qp,
}
LABELS = {"fixed": "sliding mode, fixed gains", "adaptive": "sliding mode, adaptive gains",
          "adaptive-exact": "sliding mode, gains following the exact bound",
          "qp": "QP (projection + DAQP)"}


@dataclass
class VariantRun:
    """One variant's run: its model, the case's analysis of it, wall time, block costs."""

    name: str
    model: Fig1Model
    analysis: Any
    wall_s: float
    block_us: dict[str, float]
    warnings: list[str] = field(default_factory=list)


def run_variant(name: str, build: Callable[[], Fig1Model], analyse: Callable[..., Any],
                t_max: float = 60.0, timed: bool = True, mode: str = "auto",
                **options: Any) -> VariantRun:
    """Build the case (``build()``), make it variant ``name``, run it, analyse it.

    ``timed``: time every block (`diagrams.profile`; slows the run; interpreted runs only).
    ``mode``: `diagrams.compiled.choose_simulator`'s (``"auto"``: compiled when the variant
    traces; the QP does not, and runs interpreted; a compiled run stopped by a non-finite u+
    bound, more active constraints than its closed forms, runs again interpreted with a
    `RuntimeWarning` kept in the record). ``options`` go to the variant's edit (e.g.
    ``margin`` of `use_adaptive_gains`, ``solver`` of `use_qp`). The run's warnings (e.g. the
    bound monitor's, or the interpreted fallback's) are kept in the record, not shown.
    """
    from ..compiled.choose import choose_simulator, stopped_at_symbolic_limit

    if name not in VARIANTS:
        raise KeyError(f"compare: no variant {name!r}; variants: {list(VARIANTS)}")
    model = VARIANTS[name](build(), **options) if options else VARIANTS[name](build())
    end = model.lam_end
    until = ("lam.lam", lambda v: v[0] >= end)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        chosen = choose_simulator(model.diagram, mode, progress=False, until=until)
        costs = time_blocks(chosen.sim) if timed and chosen.mode == "interpreted" else dict
        t0 = time.perf_counter()
        try:
            res, ran = chosen.sim.run(t_max, until=until), chosen.mode
        except NonFiniteValueError as exc:
            # beyond a block's symbolic form (its symbolic_limits, e.g. the compiled u+
            # bound's closed forms): in "auto" mode, the variant runs again interpreted
            if not (mode == "auto" and chosen.mode == "compiled"
                    and stopped_at_symbolic_limit(exc)):
                raise
            warnings.warn(f"{exc}; this variant ran interpreted", RuntimeWarning, stacklevel=2)
            sim = Simulator(model.diagram, progress=False)
            costs = time_blocks(sim) if timed else dict
            t0 = time.perf_counter()
            res, ran = sim.run(t_max, until=until), "interpreted"
        wall = time.perf_counter() - t0
    res.metadata["mode"] = ran
    analysis = analyse(model, res)
    return VariantRun(name, model, analysis, wall, costs(), [str(w.message) for w in caught])


def run_variants(build: Callable[[], Fig1Model], analyse: Callable[..., Any],
                 names: tuple[str, ...] = tuple(VARIANTS), t_max: float = 60.0,
                 timed: bool = True, mode: str = "auto") -> dict[str, VariantRun]:
    """`run_variant` for each of ``names``."""
    return {n: run_variant(n, build, analyse, t_max, timed, mode) for n in names}


def _group(name: str) -> str:
    return re.sub(r"\d+", "", name) or name


def violations(a: Any) -> dict[str, float]:
    """Largest violation (max σ, 0 if never violated) of each constraint group."""
    out = {"workspace at p": max(float(a.sigma_pc_p.max()), 0.0),
           "workspace at p*_ref": max(float(a.sigma_pc_star.max()), 0.0)}
    names = a.model.rrs_constraints.names
    for g in dict.fromkeys(_group(n) for n in names):
        cols = [i for i, n in enumerate(names) if _group(n) == g]
        out[f"C-space {g}"] = max(float(a.sigma_rr[:, cols].max()), 0.0)
    return out


def chattering(a: Any) -> dict[str, float]:
    """Switching frequencies and the total variation of q̇_d after the initial phase."""
    t = a.time("qd_d")
    after = t >= (a.t_1mm if a.t_1mm is not None else np.inf)
    if after.sum() < 2:
        return {"seconds": 0.0}
    span = float(t[after][-1] - t[after][0])
    qd_d = a.sig("qd_d")[after]
    active = np.hstack([a.active_pc, a.active_rr])[after]
    changes = int((np.diff(active, axis=0) != 0).any(axis=1).sum())
    saa = np.hstack([a.sig("u_w"), a.sig("u_j")])[after] > 0.5
    saa_changes = int((np.diff(saa, axis=0) != 0).any(axis=1).sum())
    tv = float(np.abs(np.diff(qd_d, axis=0)).sum())
    return {"seconds": span, "active_set_changes_per_s": changes / span,
            "saa_switches_per_s": saa_changes / span,
            "qd_d_total_variation": tv, "qd_d_total_variation_per_s": tv / span}


def _feasible_reference_error(a: Any) -> dict[str, float | None]:
    """‖p_ref − p‖ after the initial phase where p_ref violates no workspace constraint."""
    p_ref = held(a.results, a.name_of("p_ref"), a.t)
    inside = (sigma_along(a.model.pca_constraints, p_ref) < 0).all(axis=1) & a.after
    if not inside.any():
        return {"max": None, "rms": None, "share_of_ticks": 0.0}
    e = np.linalg.norm(p_ref - a.p, axis=1)[inside]
    return {"max": float(e.max()), "rms": float(np.sqrt(np.mean(e**2))),
            "share_of_ticks": float(inside.sum() / max(a.after.sum(), 1))}


def _joint_speeds(a: Any) -> dict[str, Any]:
    qmax = a.qdot_max
    speed = np.abs(a.qd[a.after])
    if not len(speed):
        return {"max_over_limit": None, "seconds_above_limit": None}
    dt = float(np.median(np.diff(a.t))) if len(a.t) > 1 else 0.0
    return {"max_over_limit": (speed.max(axis=0) / qmax).tolist(),
            "seconds_above_limit": float((speed > qmax).any(axis=1).sum() * dt)}


def _costs(run: VariantRun) -> dict[str, Any]:
    pca = {k: v for k, v in run.block_us.items() if k.startswith("pca.")}
    rrs = {k: v for k, v in run.block_us.items() if k.startswith("rrs.")}
    ticks = int(run.analysis.results.metadata["ticks"])
    if not run.block_us:  # not timed (compiled, or timed=False): no cost to report
        return {"pca_us_per_tick": None, "rrs_us_per_tick": None, "per_block_us": {},
                "wall_s_instrumented": None, "wall_us_per_tick_instrumented": None,
                "wall_s": run.wall_s, "mode": run.analysis.results.metadata.get("mode")}
    return {"pca_us_per_tick": sum(pca.values()), "rrs_us_per_tick": sum(rrs.values()),
            "per_block_us": {**pca, **rrs}, "wall_s_instrumented": run.wall_s,
            "wall_us_per_tick_instrumented": run.wall_s / max(ticks, 1) * 1e6,
            "wall_s": run.wall_s, "mode": run.analysis.results.metadata.get("mode")}


def record(run: VariantRun) -> dict[str, Any]:
    """The comparison numbers of one variant (module docstring); JSON-able."""
    a = run.analysis
    s = a.summary
    u_plus = s.get("u_plus", {})
    return {
        "variant": run.name, "label": LABELS[run.name],
        "finished": s["finished"], "t_finish": s["t_finish"], "ticks": s["steps"],
        "initial_error": s["initial_error"],
        "tracking_error_after": s["tracking_error_after"],
        "tracking_error_to_feasible_p_ref": _feasible_reference_error(a),
        "max_violation": violations(a),
        "joint_speed_after": _joint_speeds(a),
        "chattering": chattering(a),
        "u_plus": {k: None if v is None else {
            "intervals_below": len(v["intervals_below"]),
            "transversality_failures": len(v["transversality_failures"]),
            "exact_ticks_below": v["exact"]["ticks_below"] if "exact" in v else None}
            for k, v in u_plus.items()},
        "cost": _costs(run),
        "claims": [{"figure": c["figure"], "claim": c["claim"], "holds": c["holds"]}
                   for c in s["claims"]],
        "claims_held": sum(bool(c["holds"]) for c in s["claims"]),
        "warnings": run.warnings,
    }
