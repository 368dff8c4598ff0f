"""Figs 5-12 of Section 7.4, drawn from a finished case-study run.

``figN(case)`` returns a `matplotlib.figure.Figure` with the panels of the paper's Fig. N
(no pyplot state, no ``show``: safe under the Agg backend); the numbers behind each figure
are in the cases (`diagrams.cases.section7.numbers`). `write_all` writes ``fig05.png`` ...
``fig12.png``. Every case's run is drawn by this module (the PUMA-560's, the Panda's).

Conventions: "after the initial phase" means t >= t_1mm, the first time the tracking error
‖p*_ref − p‖ falls below 1 mm; every signal is read from the run's one analysis
(`diagrams.fig1.case.CaseStudy`: ``p`` is the tracked point from the robot's
continuous state, ``q̇`` the robot's joint velocities).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from ..forked import run_forked
from .panels import (
    STYLES,
    active_rows,
    columns,
    largest_phi,
    legend_outside,
    limits_per_component,
    panel,
    shade_initial,
    spike_inset,
    stack,
)
from .saving import save_figure

if TYPE_CHECKING:
    from .spray_run import SprayRun

__all__ = [
    "fig5", "fig6", "fig7", "fig8", "fig9", "fig10", "fig11", "fig12",
    "DPI", "FIGURES", "FORMATS", "check_figure_options", "figure_paths",
    "figure_tasks", "write_all",
]

DPI = 120
#: The formats `write_all` writes (``smcosim run --format``).
FORMATS = ("png", "svg", "pdf")
_XYZ = ("x", "y", "z")
#: How the figures name a chain (`SerialChain.name`); other chains by their own name.
ROBOT_NAMES = {"puma560": "PUMA-560", "panda": "Franka Panda"}


def _robot_name(case: SprayRun) -> str:
    name = case.model.task.chain.name
    return ROBOT_NAMES.get(name, name)


def _twins(ends: np.ndarray) -> dict[int, int]:
    """End-points that coincide with an earlier one over the whole run: ``{i: j}``, j < i.

    ``ends`` is (N, 3, P); the PUMA's p_5 (= p_4, the wrist centre) is one.
    """
    out: dict[int, int] = {}
    for i in range(ends.shape[2]):
        for j in range(i):
            if np.abs(ends[:, :, i] - ends[:, :, j]).max() < 1e-9:
                out[i] = j
                break
    return out


def _static(ends: np.ndarray) -> list[int]:
    """End-points that do not move over the run (the base point p_1)."""
    return [i for i in range(ends.shape[2])
            if np.abs(ends[:, :, i] - ends[0, :, i]).max() < 1e-12]


# ----------------------------------------------------------------------------- Fig. 5
def fig5(case: SprayRun) -> Figure:
    """Fig. 5: 3D view of p_ref (eq 40) and p*_ref (eq 18) and the robot in q(0).

    The robot is drawn as the polyline through the link end-points p_1..p_P of eqs (36)-(37)
    at t = 0 (PUMA: p_1 static at the base origin, p_4 = p_5 the wrist centre, p_6 the
    nozzle; coinciding points share a label); the thick dashed line joins the nozzle p_P and
    the tracked point p, d_S = 0.25 m away.
    """
    s, prm = case.signals, case.layout
    p_ref, p_star = case.sig("p_ref"), case.sig("p_star")
    ends = s["endpoints"][0]  # (3, P)
    last = ends.shape[1] - 1
    twins = _twins(s["endpoints"])
    p0 = s["p"][0]
    fig = Figure(figsize=(7.0, 6.0), layout="constrained")
    ax = fig.add_subplot(projection="3d")
    ax.plot(*p_ref.T, ls=":", color="C0", lw=1.2, label=r"original $p_{ref}$")
    ax.plot(*p_star.T, color="C3", lw=1.0, label=r"modified $p^*_{ref}$")
    ax.plot(*ends, color="k", lw=3.0, marker="o", ms=4,
            label=rf"robot links ($p_1 \ldots p_{last + 1}$)")
    ax.plot(*np.column_stack([ends[:, last], p0]), color="k", ls="--", lw=2.5,
            label=rf"nozzle $p_{last + 1}$ to tracked point $p$")
    for i in range(last + 1):
        if i in twins:
            continue
        same = [i] + [k for k, j in twins.items() if j == i]
        lab = "$p_{" + ",".join(str(k + 1) for k in same) + "}$"
        ax.text(*ends[:, i], "  " + lab, fontsize=8)
    ax.text(*p0, "  $p$", fontsize=8)
    # The canvas of Section 7.3 (x) in the plane of the path, for orientation.
    x0 = float(p_ref[0, 0])
    cy = [prm.y_a, prm.y_b, prm.y_b, prm.y_a, prm.y_a]
    cz = [prm.z_c, prm.z_c, prm.z_d, prm.z_d, prm.z_c]
    ax.plot([x0] * 5, cy, cz, color="0.5", lw=0.8, ls="--", label="canvas limits (a, b, c, d)")
    ax.plot([0.0, 0.0], [0.0, 0.0], [ends[2, 0] - 0.1, ends[2, 0]], color="0.4", lw=4)
    pts = np.column_stack([ends, p_ref.T, p0[:, None]])
    lo, hi = pts.min(axis=1), pts.max(axis=1)
    ax.set_box_aspect(tuple(np.maximum(hi - lo, 0.05)))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.view_init(elev=22, azim=-125)
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(f"Fig. 5: reference paths and the {_robot_name(case)} in its initial "
                 "configuration", fontsize=10)
    return fig


# ----------------------------------------------------------------------------- Fig. 6
def fig6(case: SprayRun) -> Figure:
    """Fig. 6: joint torques τ1..τn of the inverse-dynamics joint controllers (Section 7.3 (i)):
    (a) the first ceil(n/2) joints, (b) the others (PUMA: τ1-τ3, τ4-τ6)."""
    t, tau = case.time("tau"), case.sig("tau")
    n = tau.shape[1]
    half = (n + 1) // 2
    fig, axes = stack(2, height=6.5)
    for k, (ax, joints) in enumerate(zip(axes, (range(half), range(half, n)), strict=True)):
        for j, i in enumerate(joints):
            ax.plot(t, tau[:, i], ls=STYLES[j], lw=0.9, color=f"C{j}", label=rf"$\tau_{i + 1}$")
        ax.set_ylabel("torque [N m]")
        legend_outside(ax)
        panel(ax, "ab"[k], "joint torques " + ", ".join(rf"$\tau_{i + 1}$" for i in joints))
        spike_inset(ax, t, tau[:, list(joints)], [f"τ{i + 1}" for i in joints], "N m")
    styles = "{τ1, τ4} solid blue, {τ2, τ5} dashed orange, {τ3, τ6} dash-dot green" \
        if n == 6 else "colour and line style by position in the panel"
    fig.suptitle(f"Fig. 6: joint torques ({styles})", fontsize=10)
    return fig


# ----------------------------------------------------------------------------- Fig. 7
def fig7(case: SprayRun) -> Figure:
    """Fig. 7: the PCA (eqs 17-21): (a) active constraints a-d (φ_PC,i >= 0), (b) max_i φ_PC,i,
    (c) the correction f_PC.

    Panel (b) plots the largest of the four modified constraint functions, max_i φ_PC,i:
    all four are fulfilled iff it is <= 0, and it chatters at 0 while p*_ref slides on a limit
    (the paper's caption says "minimum value"; see docs/case_study.md).
    """
    t = case.time("phi_pc")
    phi = case.sig("phi_pc")
    fig, (a, b, c) = stack(3)
    active_rows(a, t, phi >= 0, list(case.model.pca_constraints.names))
    panel(a, "a", r"active workspace constraints ($\phi_{PC,i} \geq 0$)")
    largest_phi(b, t, phi, "PC", "m")
    columns(c, t, case.sig("f_pc"), "PC", _XYZ, "m", 1.0)
    panel(c, "c", r"correction $f_{PC}$ generated by the PCA")
    fig.suptitle("Fig. 7: behaviour of the path conditioning", fontsize=10)
    return fig


# ----------------------------------------------------------------------------- Fig. 8
def fig8(case: SprayRun) -> Figure:
    """Fig. 8: front view (y-z) of p_ref, p*_ref and p with the canvas planes a-d (dashed)."""
    s, prm = case.signals, case.layout
    fig = Figure(figsize=(7.0, 5.4), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(case.sig("p_ref")[:, 1], case.sig("p_ref")[:, 2], ls=":", color="C0", lw=1.2,
            label=r"original $p_{ref}$")
    ax.plot(case.sig("p_star")[:, 1], case.sig("p_star")[:, 2], color="C3", lw=1.2,
            label=r"modified $p^*_{ref}$")
    ax.plot(s["p"][:, 1], s["p"][:, 2], color="k", lw=0.7, label="tracked point $p$")
    ax.plot(*s["p"][0, 1:], "ko", ms=4)
    ax.annotate("p(0)", s["p"][0, 1:], textcoords="offset points", xytext=(5, -10), fontsize=8)
    for val, name in ((prm.y_a, "a"), (prm.y_b, "b")):  # labels outside the data, on top
        ax.axvline(val, color="0.3", ls="--", lw=0.9)
        ax.annotate(f"{name}: y = {val:g}", (val, 1.0), xycoords=ax.get_xaxis_transform(),
                    xytext=(0, 3), textcoords="offset points", ha="center", va="bottom",
                    fontsize=8)
    for val, name in ((prm.z_c, "c"), (prm.z_d, "d")):  # and on the right
        ax.axhline(val, color="0.3", ls="--", lw=0.9)
        ax.annotate(f"{name}: z = {val:g}", (1.0, val), xycoords=ax.get_yaxis_transform(),
                    xytext=(3, 0), textcoords="offset points", ha="left", va="center",
                    fontsize=8)
    ax.set_aspect("equal")
    ax.set_xlabel("y [m]")
    ax.set_ylabel("z [m]")
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.legend(loc="upper center", fontsize=8, bbox_to_anchor=(0.5, -0.1), ncol=3)
    ax.set_title("Fig. 8: front view of the reference paths and the tracking point; "
                 "limit planes dashed", fontsize=10, pad=16)
    return fig


# ----------------------------------------------------------------------------- Fig. 9
def fig9(case: SprayRun) -> Figure:
    """Fig. 9: the RRS supervisor (eqs 25-29): (a) active constraints (φ_RR,i >= 0) among the 18
    of eqs (36)-(39), (b) max_i φ_RR,i, (c) the null-space action f_RR.

    Panel (a) lists the constraints that are active at least once (the others never are).
    """
    names = list(case.model.rrs_constraints.names)
    t = case.time("phi_rr")
    phi = case.sig("phi_rr")
    act = phi >= 0
    ever = [i for i in range(len(names)) if act[:, i].any()]
    fig, (a, b, c) = stack(3)
    if ever:
        active_rows(a, t, act[:, ever], [names[i] for i in ever])
    never = len(names) - len(ever)
    panel(a, "a", rf"active RRS constraints ($\phi_{{RR,i}} \geq 0$; {never} of "
           f"{len(names)} never active)")
    largest_phi(b, t, phi, "RR", "m, -, rad")
    f = case.sig("f_rr")
    columns(c, t, f, "RR", [str(j + 1) for j in range(f.shape[1])], "rad/s", 0.9)
    panel(c, "c", r"null-space action $f_{RR}$ generated by the supervisor")
    fig.suptitle("Fig. 9: behaviour of the redundancy resolution scheme", fontsize=10)
    return fig


# ----------------------------------------------------------------------------- Fig. 10
def fig10(case: SprayRun) -> Figure:
    """Fig. 10: fulfilment of the RRS constraints: (a) top view of the moving link end-points
    (PUMA: p2, p3, p4, p6) and p with the side planes e, f (eqs 36-37), (b) q_norm (eq 38),
    (c) σ_or = β − β_max (eq 39).

    Static end-points (p1) and those coinciding with an earlier one over the run (the PUMA's
    p5 = p4, the wrist centre) are not drawn (footnote 7).
    """
    s, prm = case.signals, case.layout
    t = case.t
    ends = s["endpoints"]
    last = ends.shape[2] - 1
    twins, static = _twins(ends), _static(ends)
    hidden = sorted(set(twins) | set(static))
    fig = Figure(figsize=(7.0, 9.0), layout="constrained")
    gs = fig.add_gridspec(3, 1, height_ratios=[1.5, 1.0, 1.0])
    a = fig.add_subplot(gs[0])
    shown = [i for i in range(last + 1) if i not in hidden]
    for k, i in enumerate(shown):
        same = [j for j, i0 in twins.items() if i0 == i]
        a.plot(ends[:, 0, i], ends[:, 1, i], lw=0.9, ls=STYLES[k % 3], color=f"C{k}",
               label=f"$p_{i + 1}$" + (" (nozzle)" if i == last else "")
               + "".join(f" (= $p_{j + 1}$)" for j in same))
    a.plot(s["p"][:, 0], s["p"][:, 1], color="k", lw=0.9, label="$p$")
    for val, name in ((prm.y_e, "e"), (prm.y_f, "f")):
        a.axhline(val, color="0.3", ls="--", lw=0.6)
        a.annotate(f"plane {name}: y = {val:g}", (0.0, val), textcoords="offset points",
                   xytext=(3, 3), fontsize=8)
    a.set_xlim(left=min(-0.02, float(ends[:, 0, shown].min()) - 0.02))
    a.set_aspect("equal")
    a.set_xlabel("x [m]")
    a.set_ylabel("y [m]")
    a.legend(loc="upper left", fontsize=8, bbox_to_anchor=(1.01, 1.0))
    panel(a, "a", "top view of the link end-points and p ("
           + ", ".join(f"p{i + 1}" for i in hidden) + " not shown)")
    b = fig.add_subplot(gs[1])
    qn = s["q_norm"]
    for j in range(qn.shape[1]):
        b.plot(t, qn[:, j], lw=1.0, ls=STYLES[j % 3], label=f"$q_{{norm,{j + 1}}}$")
    for v in (1.0, -1.0):
        b.axhline(v, color="C3", ls="--", lw=0.8)
    b.set_ylabel(r"$q_{norm}$ [-]")
    b.legend(loc="upper left", fontsize=8, bbox_to_anchor=(1.01, 1.0))
    panel(b, "b", r"normalised joint positions (limits $\pm 1$)")
    c = fig.add_subplot(gs[2], sharex=b)
    c.plot(t, s["beta"] - prm.beta_max, color="k", lw=0.9, label=r"$\sigma_{RR,or}$")
    c.axhline(0.0, color="C3", ls="--", lw=0.8, label="limit 0")
    c.set_ylabel(r"$\beta - \beta_{max}$ [rad]")
    c.set_xlabel("time [s]")
    c.legend(loc="upper left", fontsize=8, bbox_to_anchor=(1.01, 1.0))
    panel(c, "c", "constraint function of the tool orientation")
    fig.suptitle("Fig. 10: fulfilment of the RRS constraints", fontsize=10)
    return fig


# ----------------------------------------------------------------------------- Fig. 11
def fig11(case: SprayRun) -> Figure:
    """Fig. 11: the SAA (eqs 13-15, split per Section 7.1.1): (a) λ̇ = f_SA,W f_SA,J λ̇_d,
    (b) f_SA,W (workspace speed, eq 11), (c) f_SA,J (joint speeds, eq 12)."""
    t = case.time("lam_dot")
    fig, (a, b, c) = stack(3)
    for ax, role, lab, title in (
        (a, "lam_dot", r"$\dot\lambda$ [rad/s]", "scale factor generated by the SAA"),
        (b, "f_w", r"$f_{SA,W}$ [-]", "subsignal for the workspace speed constraint"),
        (c, "f_j", r"$f_{SA,J}$ [-]", "subsignal for the joint velocity constraints"),
    ):
        shade_initial(ax, case, label=ax is a)
        ax.plot(t, case.sig(role)[:, 0], color="k", lw=0.9)
        ax.set_ylabel(lab)
        ax.set_ylim(-0.05, 1.1)
        panel(ax, "abc"[(a, b, c).index(ax)], title)
    a.axhline(case.model.params.lam_dot_d, color="C0", ls=":", lw=0.8,
              label=r"desired $\dot\lambda_d$")
    a.legend(loc="lower right", fontsize=8)
    fig.suptitle(r"Fig. 11: speed auto-regulation ($\dot\lambda$ = (b) x (c) x $\dot\lambda_d$)",
                 fontsize=10)
    return fig


# ----------------------------------------------------------------------------- Fig. 12
def fig12(case: SprayRun) -> Figure:
    """Fig. 12: the SAA constraints after the initial phase: (a) e_p = p*_ref − p, (b) ‖ṗ‖/ṗ_max
    (eq 11), (c) joint velocities q̇_1..q̇_5 with ±q̇_max (eq 12)."""
    s, t = case.signals, case.t
    e = s["p_star"] - s["p"]
    fig, (a, b, c) = stack(3)
    for ax in (a, b, c):
        shade_initial(ax, case, label=ax is a)
    for j in range(3):
        a.plot(t, e[:, j], ls=STYLES[j], lw=1.0, color="k", label=f"$e_{{{_XYZ[j]}}}$")
    a.set_ylabel(r"$e_p$ [m]")
    legend_outside(a)
    panel(a, "a", "workspace position errors")
    b.plot(t, s["speed_ratio"], color="k", lw=0.9, label=r"$\|\dot p\| / \dot p_{max}$")
    b.axhline(1.0, color="C3", ls="--", lw=0.8, label="limit 1")
    b.set_ylabel(r"$\|\dot p\|/\dot p_{max}$ [-]")
    legend_outside(b)
    panel(b, "b", "normalised workspace speed")
    qd = s["qd"]
    for j in range(qd.shape[1]):
        c.plot(t, qd[:, j], lw=0.9, ls=STYLES[j % 3], color=f"C{j}", label=rf"$\dot q_{j + 1}$")
    qmax = case.qdot_max
    limits_per_component(c, qmax, [f"C{j}" for j in range(qd.shape[1])],
                         rf"$\pm\dot q_{{max}}$ = {float(qmax[0]):g} rad/s",
                         r"$\pm\dot q_{{max}}$ = {value:g} rad/s: joints {which}", t, qd,
                         r"$\dot q_{which}$ above its own limit")
    c.set_ylabel(r"$\dot q$ [rad/s]")
    legend_outside(c)
    panel(c, "c", r"joint velocities (limits $\pm\dot q_{max}$)")
    fig.suptitle("Fig. 12: SAA constraints after the initial error correction phase (spray off)",
                 fontsize=10)
    return fig



FIGURES: dict[str, Callable[[SprayRun], Figure]] = {
    "fig05": fig5, "fig06": fig6, "fig07": fig7, "fig08": fig8,
    "fig09": fig9, "fig10": fig10, "fig11": fig11, "fig12": fig12,
}


def check_figure_options(fmt: str, dpi: float) -> None:
    """Refuse a format other than `FORMATS` or a dpi outside [10, 2400] (a `ValueError`
    naming it): ``smcosim run`` asks before the run."""
    if fmt not in FORMATS:
        raise ValueError(f"figure format {fmt!r}: choose one of {FORMATS}")
    if not (isinstance(dpi, (int, float)) and np.isfinite(dpi) and 10 <= dpi <= 2400):
        raise ValueError(f"figure dpi {dpi!r}: must be a number in [10, 2400]")


def write_all(case: SprayRun, out_dir: str | Path, dpi: float = DPI,
              fmt: str = "png", jobs: int | None = 1) -> dict[str, Path]:
    """Write ``fig05.<fmt>`` ... ``fig12.<fmt>`` into ``out_dir`` (created if needed), over
    ``jobs`` processes (`diagrams.forked.run_forked`; None: one per core).

    Parameters
    ----------
    fmt : {"png", "svg", "pdf"}
        The file format; ``dpi`` is the resolution of a PNG (and of the raster parts of a
        vector figure).

    Returns
    -------
    dict[str, Path]
        ``{"fig05": path, ...}``.
    """
    check_figure_options(fmt, dpi)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = figure_paths(out, fmt)
    run_forked(figure_tasks(case, paths, dpi, fmt), jobs)
    return paths


def figure_paths(out: Path, fmt: str = "png") -> dict[str, Path]:
    """``{"fig05": out / "fig05.<fmt>", ...}``: where `write_all` puts each figure."""
    return {key: out / f"{key}.{fmt}" for key in FIGURES}


def figure_tasks(case: SprayRun, paths: dict[str, Path], dpi: float = DPI,
                 fmt: str = "png") -> list[Callable[[], None]]:
    """One task per figure: draw it and save it as ``paths[key]`` in ``fmt`` (for
    `run_forked`; `diagrams.fig1.saving.save_figure`: a PNG laid out once)."""
    def task(key: str) -> Callable[[], None]:
        return lambda: save_figure(FIGURES[key](case), paths[key], dpi, fmt)
    return [task(key) for key in paths]
