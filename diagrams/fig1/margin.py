"""How large a margin must gains that follow the exact bound keep? The margin study.

``use_exact_adaptive_gains`` applies ``(1 + margin)`` times the exact least amplitude of
`blocks.constraints.exact` at every tick (decaying to a lower bound with the time constant
``release``), with no ceiling. The exact bound is the least amplitude of the continuous-time
analysis (q̇ ≈ q̇_d, the drift frozen over a step); the loop reaches φ through the filter of
eq (27), the joint servos and the sensor hold, so the margin is what makes up for that lag.
This study runs the ``adaptive-exact`` variant for several (margin, release, floor) settings and the
fixed gains, and measures, per run, the goals of gains that follow the bound:

``finished`` / ``t_finish``
    λ reached its end, and when;
``exact_ticks_below``
    active ticks (PCA + RRS) where the applied amplitude was below the exact bound;
``tracking_error_max`` / ``tracking_error_rms``
    ‖p*_ref − p‖ after the initial phase, m;
``qd_d_total_variation``
    Σ‖q̇_d[k+1] − q̇_d[k]‖₁ after the initial phase, rad/s (`compare.chattering`);
``max_violation``
    the largest crossing of every constraint group (`compare.violations`);
``claims_held`` and ``claims_failed`` of the case's claims.

`goals` compares a row with the fixed gains' row. "The constraints hold as well as with the
fixed gains" is read literally: no constraint group is crossed by more than with the fixed
gains (where they cross none, not at all), and every claim that holds for the fixed gains
holds; ``within_band`` is the looser reading, each group crossed by at most the larger of the
fixed gains' crossing and the claims' chattering band (`BAND`, 1 mm).
``python docs/examples/adaptive_exact_margin.py`` prints the table docs/comparison.md quotes.

`until_lost` is the cheap form for a case where the loop is lost (the Panda): one interpreted
run per setting, stopped when a joint's q̇_d exceeds a limit, and where it stopped.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .builder import Fig1Model
from .compare import record, run_variant

__all__ = ["BAND", "SETTINGS", "margin_row", "row_of", "fixed_row", "margin_study", "goals",
           "margin_table", "until_lost"]

#: The claims' chattering band: a constraint crossed by at most this is held (Figs. 8, 10).
BAND = 1e-3
#: (margin, release s, floor as a fraction of the fixed gains) settings of the docs' study.
SETTINGS: tuple[tuple[float, float, float], ...] = (
    (0.2, 0.05, 0.01), (0.5, 0.05, 0.01), (0.75, 0.05, 0.01), (1.0, 0.05, 0.01),
    (1.5, 0.05, 0.01), (2.0, 0.05, 0.01), (3.0, 0.05, 0.01),
    (0.75, 0.2, 0.01), (1.0, 0.2, 0.01), (1.5, 0.2, 0.01),
    (0.2, 0.5, 0.01), (0.5, 0.5, 0.01), (1.0, 0.5, 0.01),
    (0.2, 0.05, 0.4), (0.5, 0.05, 0.2))


def row_of(run: Any, setting: tuple[float, float, float] | None = None) -> dict[str, Any]:
    """The study's numbers of one finished `compare.VariantRun` (module docstring);
    ``setting``: its (margin, release, floor), None for the fixed gains."""
    rec = record(run)
    below = [v["exact_ticks_below"] for v in rec["u_plus"].values() if v is not None]
    margin, release, floor = setting or (None, None, None)
    return {
        "variant": run.name, "margin": margin, "release": release, "floor": floor,
        "finished": bool(rec["finished"]), "t_finish": rec["t_finish"],
        "exact_ticks_below": int(sum(below)),
        "tracking_error_max": rec["tracking_error_after"]["max"],
        "tracking_error_rms": rec["tracking_error_after"]["rms"],
        "qd_d_total_variation": rec["chattering"]["qd_d_total_variation"],
        "max_violation": rec["max_violation"],
        "claims_held": rec["claims_held"],
        "claims_failed": [c["claim"] for c in rec["claims"] if not c["holds"]],
    }


def margin_row(setting: tuple[float, float, float], build: Callable[[], Fig1Model],
               analyse: Callable[..., Any], t_max: float = 60.0) -> dict[str, Any]:
    """One run of ``adaptive-exact`` with ``setting`` = (margin, release, floor)."""
    margin, release, floor = setting
    return row_of(run_variant("adaptive-exact", build, analyse, t_max=t_max, timed=False,
                              margin=margin, release=release, floor=floor), setting)


def fixed_row(build: Callable[[], Fig1Model], analyse: Callable[..., Any],
              t_max: float = 60.0) -> dict[str, Any]:
    """The same numbers for the case's fixed amplitudes (Section 7.3), the reference row."""
    return row_of(run_variant("fixed", build, analyse, t_max=t_max, timed=False))


def margin_study(build: Callable[[], Fig1Model], analyse: Callable[..., Any],
                 settings: Sequence[tuple[float, float, float]] = SETTINGS,
                 t_max: float = 60.0) -> list[dict[str, Any]]:
    """`fixed_row`, then `margin_row` for each setting, each with its `goals`."""
    fixed = fixed_row(build, analyse, t_max)
    rows = [margin_row(s, build, analyse, t_max) for s in settings]
    return [fixed] + [{**r, "goals": goals(r, fixed)} for r in rows]


def goals(row: dict[str, Any], fixed: dict[str, Any]) -> dict[str, bool]:
    """Which goals a row meets against the fixed gains' row (module docstring); ``all``."""
    crossed = row["max_violation"].items()
    worse = [g for g, v in crossed if v > fixed["max_violation"][g]]
    outside = [g for g, v in crossed if v > max(fixed["max_violation"][g], BAND)]
    lost = set(row["claims_failed"]) - set(fixed["claims_failed"])
    out = {
        "finishes": row["finished"],
        "never_below_exact_bound": row["exact_ticks_below"] == 0,
        "tracking_within_10_percent": all(
            row[k] <= 1.1 * fixed[k] for k in ("tracking_error_max", "tracking_error_rms")),
        "total_variation_lower": row["qd_d_total_variation"] < fixed["qd_d_total_variation"],
        "constraints_as_fixed": not worse and not lost,
    }
    return {**out, "all": all(out.values()), "within_band": not outside and not lost}


def until_lost(setting: tuple[float, float, float], build: Callable[[], Fig1Model],
               qd_limit: float = 50.0, t_max: float = 10.0) -> dict[str, Any]:
    """One interpreted run of ``adaptive-exact`` with ``setting`` = (margin, release, floor),
    stopped at the first tick where a joint's |q̇_d| exceeds ``qd_limit`` (rad/s).

    Returns ``lost`` (it stopped so) and ``t_end``, ``lam_end_reached``, the first tick with
    two or more RRS constraints active together (``first_two_active``, None if none) and the
    largest feasible RRS exact bound (``max_exact``).
    """
    from ..simulator import Simulator
    from .variants import use_exact_adaptive_gains

    margin, release, floor = setting
    model = use_exact_adaptive_gains(build(), margin=margin, release=release, floor=floor)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the run's bound warnings
        res = Simulator(model.diagram, progress=False).run(
            t_max, until=("rrs.resolve.qd_d", lambda v: float(np.abs(v).max()) > qd_limit))
    t = res.time("rrs.law.phi")
    two = (res["rrs.law.phi"] >= 0).sum(axis=1) >= 2
    feasible = res["rrs.law.exact_feasible"][:, 0] > 0.5
    qd = res["rrs.resolve.qd_d"]
    return {"margin": margin, "release": release, "floor": floor,
            "lost": bool(np.abs(qd[-1]).max() > qd_limit), "t_end": float(t[-1]),
            "lam_end_reached": bool(res["lam.lam"][:, 0].max() >= model.lam_end),
            "first_two_active": float(t[two][0]) if two.any() else None,
            "max_exact": float(res["rrs.law.exact_bound"][feasible, 0].max(initial=0.0))}


def _pct(v: float, ref: float) -> str:
    return f"{100 * (v / ref - 1):+.1f}%"


def margin_table(rows: Sequence[dict[str, Any]]) -> str:
    """The study as a Markdown table (the fixed gains' row first), violations in mm."""
    fixed = rows[0]
    groups = list(fixed["max_violation"])
    head = ("| gains | finished at t, s | ticks below exact bound | tracking error after, max / "
            "RMS, mm (vs fixed) | total variation of q̇_d, rad/s (vs fixed) | "
            + " | ".join(f"largest crossing, {g}, mm" for g in groups)
            + " | claims held | crossings within max(fixed, 1 mm) | all goals |\n"
            + "|---" * (8 + len(groups)) + "|\n")
    lines = []
    for r in rows:
        name = ("fixed gains" if r["variant"] == "fixed" else
                f"(1 + {r['margin']:g}) x exact, release {r['release']:g} s, floor "
                f"{100 * r['floor']:g}%")
        fin = f"{r['t_finish']:.5g}" if r["finished"] else "no"
        err = (f"{1e3 * r['tracking_error_max']:.3g} / {1e3 * r['tracking_error_rms']:.3g}")
        tv = f"{r['qd_d_total_variation']:.4g}"
        if r is not fixed:
            err += (f" ({_pct(r['tracking_error_max'], fixed['tracking_error_max'])} / "
                    f"{_pct(r['tracking_error_rms'], fixed['tracking_error_rms'])})")
            tv += f" ({_pct(r['qd_d_total_variation'], fixed['qd_d_total_variation'])})"
        viol = " | ".join(f"{1e3 * r['max_violation'][g]:.3g}" for g in groups)
        met = "—" if r is fixed else ("yes" if r["goals"]["all"] else "no: " + ", ".join(
            k.replace("_", " ") for k, v in r["goals"].items()
            if k not in ("all", "within_band") and not v))
        band = "—" if r is fixed else ("yes" if r["goals"]["within_band"] else "no")
        lines.append(f"| {name} | {fin} | {r['exact_ticks_below']} | {err} | {tv} | {viol} "
                     f"| {r['claims_held']} | {band} | {met} |")
    return head + "\n".join(lines) + "\n"
