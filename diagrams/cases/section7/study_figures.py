"""Figures and numbers of the two Section 7 studies, from their sweep tables (docs/sweeps.md).

`gain_study_figure` draws, for each T_s, maps over (u_SMp, u_SMb) of the tracking error after
the initial phase, the largest violation and the chattering of f_PC and f_RR, with the u+
lower bounds of the bound checker (eqs 22-23, 30-31) on the same axes; `robustness_figure`
the distributions of the Monte-Carlo runs. The ``*_numbers`` functions return what each
figure shows, computed from the same table.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

__all__ = ["GAIN_PANELS", "draw_gain_study", "gain_study_figure", "gain_study_numbers",
           "robustness_figure", "robustness_numbers", "run_study", "spec_path"]

#: Columns of the gain-study maps, with their titles.
GAIN_PANELS = (
    ("tracking_error_after.max", "max tracking error after the initial phase (m)"),
    ("study.max_violation", "largest constraint violation"),
    ("study.chattering_pca_total_variation_per_s", "chattering: total variation of f_PC (/s)"),
    ("study.chattering_rrs_total_variation_per_s", "chattering: total variation of f_RR (/s)"),
)


def spec_path(name: str) -> Any:
    """Path of a shipped study spec: ``"gain_study"`` or ``"robustness"``."""
    from pathlib import Path

    return Path(__file__).resolve().parent / "sweeps" / f"{name}.toml"


def _grid(df: Any, column: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(u_SMp values, u_SMb values, column on that grid: rows u_SMb, columns u_SMp)."""
    pivot = df.pivot_table(index="u_SMb", columns="u_SMp", values=column, aggfunc="first")
    return (pivot.columns.to_numpy(float), pivot.index.to_numpy(float),
            pivot.to_numpy(float))


def gain_study_numbers(df: Any) -> dict[str, Any]:
    """Per T_s: the maps of `GAIN_PANELS` and the bounds (median over the runs) drawn."""
    ok = df[df.status == "ok"]
    out: dict[str, Any] = {"points": int(len(df)), "failed": int((df.status != "ok").sum())}
    for ts, part in ok.groupby("T_s"):
        entry: dict[str, Any] = {f"u_plus_{box}{kind}_median": float(
            part[f"study.u_plus_{box}{kind}"].median()) for box in ("pca", "rrs")
            for kind in ("", "_exact") if f"study.u_plus_{box}{kind}" in part}
        for col, _ in GAIN_PANELS:
            x, y, z = _grid(part, col)
            entry[col] = {"u_SMp": x.tolist(), "u_SMb": y.tolist(), "values": z.tolist()}
        held = part[part["study.bounds_held"] == 1.0]
        entry["points_with_every_bound_held"] = int(len(held))
        out[f"T_s={ts:g}"] = entry
    return out


def gain_study_figure(df: Any) -> Any:
    """The gain-study maps (one row per T_s), u+ bounds of eqs (22)/(30) as dashed lines and
    the exact bound as dotted ones (`draw_gain_study` of `gain_study_numbers`)."""
    return draw_gain_study(gain_study_numbers(df))


def draw_gain_study(nums: dict[str, Any]) -> Any:
    """The gain-study figure drawn from its numbers (`gain_study_numbers`): each line and map
    is a value of ``nums``."""
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    rows = [k for k in nums if k.startswith("T_s=")]
    fig, axes = plt.subplots(len(rows), len(GAIN_PANELS), figsize=(4.2 * len(GAIN_PANELS),
                             3.6 * len(rows)), squeeze=False, constrained_layout=True)
    for r, key in enumerate(rows):
        entry = nums[key]
        for c, (col, title) in enumerate(GAIN_PANELS):
            ax = axes[r][c]
            m = entry[col]
            z = np.ma.masked_invalid(np.asarray(m["values"], float))
            pos = z.compressed()[z.compressed() > 0]
            norm = LogNorm(pos.min(), pos.max()) if pos.size and pos.max() > pos.min() else None
            mesh = ax.pcolormesh(m["u_SMp"], m["u_SMb"], np.ma.masked_less_equal(z, 0)
                                 if norm else z, shading="nearest", norm=norm, cmap="viridis")
            fig.colorbar(mesh, ax=ax)
            ax.axvline(entry["u_plus_pca_median"], color="w", ls="--", lw=1.5)
            ax.axhline(entry["u_plus_rrs_median"], color="r", ls="--", lw=1.5)
            rrs = [entry["u_plus_rrs_median"]]
            if "u_plus_pca_exact_median" in entry:
                ax.axvline(entry["u_plus_pca_exact_median"], color="w", ls=":", lw=2.0)
                ax.axhline(entry["u_plus_rrs_exact_median"], color="r", ls=":", lw=2.0)
                rrs.append(entry["u_plus_rrs_exact_median"])
            ax.set_xscale("log")
            ax.set_yscale("log")
            lo = min(min(m["u_SMb"]), *rrs) / 1.5
            hi = max(max(m["u_SMb"]), *rrs) * 1.5
            ax.set_ylim(lo, hi)
            ax.set_xlabel("u_SMp (PCA amplitude)")
            ax.set_ylabel("u_SMb (RRS amplitude)")
            ax.set_title(f"{title}\n{key} s", fontsize=9)
    fig.suptitle("Section 6 gain study: white = PCA, red = RRS; dashed = eq (22)/(30) bound, "
                 "dotted = exact bound (median over the runs)", fontsize=10)
    return fig


def robustness_numbers(df: Any, worst: int = 5) -> dict[str, Any]:
    """Distributions of the Monte-Carlo runs and the ``worst`` runs by max tracking error."""
    ok = df[df.status == "ok"]
    err = ok["tracking_error_after.max"].astype(float)
    out: dict[str, Any] = {
        "runs": int(len(df)), "ok": int(len(ok)), "failed": int(len(df) - len(ok)),
        "finished": int((ok["finished"] == 1.0).sum()),
        "fraction_every_bound_held": float((ok["study.bounds_held"] == 1.0).mean()),
        "fraction_pca_bound_held": float((ok["study.bounds_held_pca"] == 1.0).mean()),
        "fraction_rrs_bound_held": float((ok["study.bounds_held_rrs"] == 1.0).mean()),
        "max_tracking_error_quantiles": {q: float(err.quantile(q)) for q in (0.5, 0.9, 1.0)},
        "max_violation_quantiles": {q: float(ok["study.max_violation"].quantile(q))
                                    for q in (0.5, 0.9, 1.0)},
        "runs_with_error_unknown": int(err.isna().sum()),
    }
    cols = ["point", "seed", "tracking_error_after.max", "study.max_violation",
            "payload_mass", "coulomb_scale", "viscous_scale"]
    out["worst"] = ok.sort_values("tracking_error_after.max", ascending=False,
                                  na_position="first").head(worst)[cols].to_dict("records")
    return out


def robustness_figure(df: Any) -> Any:
    """Histograms: max tracking error, largest PCA and RRS violation; the payload effect."""
    import matplotlib.pyplot as plt

    nums = robustness_numbers(df)
    ok = df[df.status == "ok"]
    fig, axes = plt.subplots(1, 4, figsize=(17, 3.8), constrained_layout=True)
    panels = (("tracking_error_after.max", "max tracking error after the initial phase (m)"),
              ("study.max_violation_pca", "largest PCA violation (m)"),
              ("study.max_violation_rrs", "largest RRS violation"))
    for ax, (col, title) in zip(axes, panels, strict=False):
        ax.hist(ok[col].dropna().astype(float), bins=30, color="tab:blue")
        ax.set_xlabel(title)
        ax.set_ylabel("runs")
    ax = axes[3]
    ax.scatter(ok["payload_mass"], ok["tracking_error_after.max"], s=8,
               c=ok["coulomb_scale"], cmap="coolwarm")
    ax.set_xlabel("payload mass on link 6 (kg)")
    ax.set_ylabel("max tracking error (m)")
    fig.suptitle(f"Monte-Carlo robustness, {nums['ok']} runs: every u+ bound held in "
                 f"{100 * nums['fraction_every_bound_held']:.0f}% (PCA "
                 f"{100 * nums['fraction_pca_bound_held']:.0f}%, RRS "
                 f"{100 * nums['fraction_rrs_bound_held']:.0f}%)", fontsize=10)
    return fig


def run_study(name: str, sweep_dir: Any, out_dir: Any, reduce: Any = None,
              workers: int | None = None) -> dict[str, Any]:
    """Run (or resume) a shipped study into ``sweep_dir``, draw its figure into
    ``out_dir/sweep_<name>.png`` and return the numbers behind it, also written to
    ``out_dir/sweep_<name>.json`` with the table they come from (its grid and metric columns)
    in ``out_dir/sweep_<name>.csv``.

    Parameters
    ----------
    name : {"gain_study", "robustness"}
        The study (its spec is `spec_path(name)`).
    sweep_dir, out_dir : path
        The sweep's folder (resumed if it holds done points) and the figure's folder.
    reduce : callable, optional
        Changes the `SweepSpec` in place before the run (the tests' reduced sizes).
    workers : int, optional
        LocalCluster workers (default: one per core).
    """
    from pathlib import Path

    from diagrams.sweep import SweepSpec, read_table, run_sweep

    figure, numbers = {"gain_study": (gain_study_figure, gain_study_numbers),
                       "robustness": (robustness_figure, robustness_numbers)}[name]
    spec = SweepSpec.from_toml(spec_path(name))
    if reduce is not None:
        reduce(spec)
    run_sweep(spec, sweep_dir, workers=workers)
    table = read_table(sweep_dir)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figure(table).savefig(out / f"sweep_{name}.png", dpi=110)
    nums = numbers(table)
    (out / f"sweep_{name}.json").write_text(json.dumps(nums, indent=1, default=float) + "\n")
    cols = ["point", "seed", "status", *spec.grid, *spec.metrics]
    table[[c for c in cols if c in table]].to_csv(out / f"sweep_{name}.csv", index=False,
                                                  float_format="%.17g")
    return nums
