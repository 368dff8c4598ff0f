"""The comparison's outputs: ``comparison.json`` (a record per variant), ``comparison.md``
(the table) and ``comparison.png`` (the three runs overlaid), from `compare.record`.

`comparison_table(records, costs=False)` is the part that depends only on the simulation
(deterministic: the docs page embeds it and the tests compare it with a fresh run);
``costs=True`` adds the measured cost per tick, which changes from run to run.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from ..results import jsonable  # noqa: E402
from .compare import LABELS, VariantRun, record  # noqa: E402

__all__ = ["comparison_table", "comparison_figure", "figure_numbers", "write_comparison"]

COLOURS = {"fixed": "tab:blue", "adaptive": "tab:orange", "qp": "tab:green"}


def _f(v: Any, scale: float = 1.0, digits: int = 3) -> str:
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (list, tuple)):
        return ", ".join(_f(x, scale, digits) for x in v)
    return f"{float(v) * scale:.{digits}g}"


def _rows(r: dict[str, Any]) -> dict[str, str]:
    te, tf, ch = r["tracking_error_after"], r["tracking_error_to_feasible_p_ref"], r["chattering"]
    rows = {
        "finished (λ = λ_end) at t, s": f"{_f(r['finished'])}, {_f(r['t_finish'], digits=5)}",
        "tracking error ‖p*_ref − p‖ after the initial phase, max / RMS, mm":
            f"{_f(te['max'], 1e3)} / {_f(te['rms'], 1e3)}",
        "‖p_ref − p‖ where p_ref is allowed, max / RMS, mm":
            f"{_f(tf['max'], 1e3)} / {_f(tf['rms'], 1e3)}",
    }
    for g, v in r["max_violation"].items():
        rows[f"largest violation, {g}"] = _f(v)
    js = r["joint_speed_after"]
    rows["max joint speed / q̇_max after the initial phase"] = _f(js["max_over_limit"], digits=3)
    rows["time any joint is above q̇_max, s"] = _f(js["seconds_above_limit"])
    rows["active-set changes per s (PCA + RRS)"] = _f(ch.get("active_set_changes_per_s"))
    rows["SAA switches per s"] = _f(ch.get("saa_switches_per_s"))
    rows["total variation of q̇_d, rad/s (per s)"] = (
        f"{_f(ch.get('qd_d_total_variation'), digits=4)} "
        f"({_f(ch.get('qd_d_total_variation_per_s'))})")
    for k, v in r["u_plus"].items():
        rows[f"u+ bound ({k}): intervals below / transversality failures"] = (
            "—" if v is None else f"{v['intervals_below']} / {v['transversality_failures']}")
    for k, v in r["u_plus"].items():
        rows[f"exact bound ({k}): ticks below"] = (
            "—" if v is None or v.get("exact_ticks_below") is None else
            str(v["exact_ticks_below"]))
    rows["claims that hold"] = f"{r['claims_held']} of {len(r['claims'])}"
    return rows


def _cost_rows(r: dict[str, Any]) -> dict[str, str]:
    c = r["cost"]
    return {"PCA box, µs per tick (timed run)": _f(c["pca_us_per_tick"]),
            "RRS box, µs per tick (timed run)": _f(c["rrs_us_per_tick"]),
            "whole run, wall s (timed run)": _f(c["wall_s_instrumented"])}


def comparison_table(records: dict[str, dict[str, Any]], costs: bool = False) -> str:
    """The Markdown table (quantities x variants) and the claims table."""
    names = list(records)
    rows = {n: _rows(r) | (_cost_rows(r) if costs else {}) for n, r in records.items()}
    head = "| | " + " | ".join(LABELS[n] for n in names) + " |"
    lines = [head, "|---" * (len(names) + 1) + "|"]
    for q in rows[names[0]]:
        lines.append(f"| {q} | " + " | ".join(rows[n].get(q, "—") for n in names) + " |")
    lines += ["", "| claim (Section 7.4) | " + " | ".join(LABELS[n] for n in names) + " |",
              "|---" * (len(names) + 1) + "|"]
    for i, c in enumerate(records[names[0]]["claims"]):
        fig = f"Fig. {c['figure']}" if c["figure"][:1].isdigit() else c["figure"]
        cells = [_f(records[n]["claims"][i]["holds"]) for n in names]
        lines.append(f"| {fig}: {c['claim']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _series(run: VariantRun) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    a = run.analysis
    tq = a.time("qd_d")
    return {"e": (a.t, a.e_norm), "qd_d": (tq, np.linalg.norm(a.sig("qd_d"), axis=1)),
            "lam": (a.time("lam"), a.sig("lam")[:, 0]),
            "sigma_rr": (a.t, a.sigma_rr.max(axis=1))}


def figure_numbers(runs: dict[str, VariantRun]) -> dict[str, dict[str, float]]:
    """The numbers behind each panel, per variant: max error after the initial phase (m), max
    ‖q̇_d‖ (rad/s), final λ, max over time of the largest C-space σ."""
    out = {}
    for n, run in runs.items():
        s, a = _series(run), run.analysis
        out[n] = {"max_error_after": float(s["e"][1][a.after].max()) if a.after.any() else None,
                  "max_norm_qd_d": float(s["qd_d"][1].max()),
                  "final_lambda": float(s["lam"][1][-1]),
                  "max_sigma_rr": float(s["sigma_rr"][1].max())}
    return out


def comparison_figure(runs: dict[str, VariantRun]) -> Figure:
    """Four panels overlaying the variants: tracking error, ‖q̇_d‖, λ and the largest σ_RR."""
    fig, axes = plt.subplots(4, 1, figsize=(7.0, 8.5), sharex=True, constrained_layout=True)
    titles = ("(a) tracking error ‖p*_ref − p‖, m", "(b) joint-velocity command ‖q̇_d‖, rad/s",
              "(c) motion parameter λ", "(d) largest C-space σ_RR (≤ 0: fulfilled)")
    for n, run in runs.items():
        s = _series(run)
        for ax, key in zip(axes, ("e", "qd_d", "lam", "sigma_rr"), strict=True):
            ax.plot(*s[key], lw=0.7, color=COLOURS.get(n), label=LABELS[n])
    axes[0].set_yscale("log")
    axes[3].axhline(0.0, color="k", lw=0.6)
    for ax, title in zip(axes, titles, strict=True):
        ax.set_title(title, fontsize=9, loc="left")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("t, s")
    return fig


def write_comparison(runs: dict[str, VariantRun], out_dir: str | Path, case: str,
                     costs: bool = True) -> dict[str, Path]:
    """Write comparison.json, comparison.md and comparison.png into ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    records = {n: record(r) for n, r in runs.items()}
    paths = {"json": out / "comparison.json", "md": out / "comparison.md",
             "png": out / "comparison.png"}
    paths["json"].write_text(json.dumps({"case": case, "variants": records,
                                         "figure": figure_numbers(runs)},
                                        indent=2, default=jsonable))
    paths["md"].write_text(f"# Constraint handling compared: {case}\n\n"
                           + comparison_table(records, costs=costs))
    fig = comparison_figure(runs)
    fig.savefig(paths["png"], dpi=110)
    plt.close(fig)
    return paths
