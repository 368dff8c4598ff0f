"""How high may an adaptive switching gain follow its u+ bound? The ceiling study.

Section 6 asks for amplitudes "as close as possible to their lower bounds (with, perhaps, some
safety margin)"; `use_adaptive_gains` applies (1 + margin) times the bound of eqs (22)-(23)
and (30)-(31) at every tick, up to a ceiling. With no ceiling the amplitude never falls below
its bound; with a ceiling it does wherever the bound exceeds the ceiling. This study runs the
adaptive variant for several ceilings (multiples of the case's fixed amplitudes) and reports,
for each, how far below its bound the applied amplitude was and what the run looked like:

``ticks_below``
    active, transversal ticks of the PCA and RRS laws at which the applied amplitude was below
    its bound (`BoundMonitor.margin` < 0), and ``intervals_below`` the intervals they form;
``worst_bound_over_gain``
    the largest bound / applied amplitude on those ticks (1 where there are none);
``tracking_error_max`` / ``tracking_error_rms``
    ‖p*_ref − p‖ after the initial phase, m (the case analysis' numbers);
``qd_d_total_variation``
    Σ‖q̇_d[k+1] − q̇_d[k]‖₁ after the initial phase, rad/s (`compare.chattering`);
``max_joint_speed_over_limit``
    the largest |q̇_i| / q̇_max,i after the initial phase;
``claims_held`` of the case's claims, and ``finished`` / ``t_finish``.

``python docs/examples/adaptive_ceiling.py`` prints the table for Section 7;
docs/comparison.md quotes it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .builder import Fig1Model
from .compare import VariantRun, record, run_variant

__all__ = ["CEILINGS", "ceiling_study", "ceiling_row", "fixed_row", "ceiling_table"]

#: The ceilings of the docs' study, as multiples of the fixed amplitudes; None: no ceiling.
CEILINGS: tuple[float | None, ...] = (1.0, 2.0, 5.0, 10.0, 30.0, None)


def _below(model: Fig1Model, res: Any) -> tuple[int, int, float]:
    """(ticks below the bound, intervals below, worst bound / gain) over the PCA and RRS laws."""
    ticks, intervals, worst = 0, 0, 1.0
    for box in ("pca", "rrs"):
        mon = model.diagram.blocks[box].blocks["law"].bound_monitor(res)
        if not len(mon):
            continue
        below = mon.transversal & (mon.margin < 0)
        ticks += int(below.sum())
        intervals += len(mon.intervals_below())
        if below.any():
            worst = max(worst, float(np.max(mon.bound[below] / mon.gain[below])))
    return ticks, intervals, worst


def _row(run: VariantRun, ceiling: float | None) -> dict[str, Any]:
    rec = record(run)
    ticks, intervals, worst = _below(run.model, run.analysis.results)
    return {
        "variant": run.name, "ceiling": ceiling, "finished": bool(rec["finished"]),
        "t_finish": rec["t_finish"], "ticks_below": ticks, "intervals_below": intervals,
        "worst_bound_over_gain": worst,
        "tracking_error_max": rec["tracking_error_after"]["max"],
        "tracking_error_rms": rec["tracking_error_after"]["rms"],
        "qd_d_total_variation": rec["chattering"]["qd_d_total_variation"],
        "max_joint_speed_over_limit": max(rec["joint_speed_after"]["max_over_limit"]),
        "claims_held": rec["claims_held"],
    }


def ceiling_row(ceiling: float | None, build: Callable[[], Fig1Model],
                analyse: Callable[..., Any], t_max: float = 60.0) -> dict[str, Any]:
    """One run of the adaptive variant with ``ceiling`` (module docstring's numbers)."""
    return _row(run_variant("adaptive", build, analyse, t_max=t_max, timed=False,
                            ceiling=ceiling), ceiling)


def fixed_row(build: Callable[[], Fig1Model], analyse: Callable[..., Any],
              t_max: float = 60.0) -> dict[str, Any]:
    """The same numbers for the case's fixed amplitudes (Section 7.3), the reference row."""
    return _row(run_variant("fixed", build, analyse, t_max=t_max, timed=False), None)


def ceiling_study(build: Callable[[], Fig1Model], analyse: Callable[..., Any],
                  ceilings: Sequence[float | None] = CEILINGS, t_max: float = 60.0
                  ) -> list[dict[str, Any]]:
    """`fixed_row`, then `ceiling_row` for each ceiling."""
    return [fixed_row(build, analyse, t_max)] + [ceiling_row(c, build, analyse, t_max)
                                                 for c in ceilings]


def ceiling_table(rows: Sequence[dict[str, Any]]) -> str:
    """The study as a Markdown table, a row per run (`fixed_row` first if given)."""
    head = ("| ceiling (x fixed gain) | ticks below bound (intervals) | worst bound / gain "
            "| tracking error after, max / RMS, mm | total variation of q̇_d, rad/s "
            "| max joint speed / q̇_max | claims held | finished at t, s |\n"
            "|---|---|---|---|---|---|---|---|\n")
    lines = []
    for r in rows:
        c = ("fixed gains" if r["variant"] == "fixed" else
             "none" if r["ceiling"] is None else f"{r['ceiling']:g}")
        lines.append(
            f"| {c} | {r['ticks_below']} ({r['intervals_below']}) "
            f"| {r['worst_bound_over_gain']:.3g} "
            f"| {1e3 * r['tracking_error_max']:.3g} / {1e3 * r['tracking_error_rms']:.3g} "
            f"| {r['qd_d_total_variation']:.4g} | {r['max_joint_speed_over_limit']:.3g} "
            f"| {r['claims_held']} | {r['t_finish']:.5g} |")
    return head + "\n".join(lines) + "\n"
