"""The panels Figs 5-12 share (`diagrams.fig1.figures`): stacked time axes, panel titles,
the initial-phase band, active-constraint rows, legends outside the data, a start spike shown
in an inset instead of squashing the rest, and limits drawn per component.

Every helper draws on a `matplotlib.axes.Axes` it is given (no pyplot state).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

if TYPE_CHECKING:
    from .spray_run import SprayRun

__all__ = ["STYLES", "active_rows", "columns", "largest_phi", "legend_outside",
           "limits_per_component", "panel", "shade_initial", "spike_inset", "stack"]

STYLES = ("-", "--", "-.", ":")


def stack(nrows: int, height: float = 7.5, width: float = 7.0) -> tuple[Figure, list[Axes]]:
    """A figure of ``nrows`` panels sharing the time axis."""
    fig = Figure(figsize=(width, height), layout="constrained")
    axes = fig.subplots(nrows, 1, sharex=True, squeeze=False)[:, 0].tolist()
    axes[-1].set_xlabel("time [s]")
    return fig, axes


def panel(ax: Axes, letter: str, title: str) -> None:
    ax.set_title(f"({letter}) {title}", fontsize=10, loc="left")
    ax.grid(True, lw=0.4, alpha=0.5)


def legend_outside(ax: Axes, **kwargs: object) -> None:
    """The legend to the right of the axes, where it covers no data."""
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, fontsize=8,
              **kwargs)


def shade_initial(ax: Axes, case: SprayRun, label: bool = False) -> None:
    """Grey band over the initial error correction (t < t_1mm, spray off)."""
    if case.t_1mm is not None:
        ax.axvspan(0.0, case.t_1mm, color="0.88", lw=0,
                   label="initial error correction (spray off)" if label else None)


def active_rows(ax: Axes, t: np.ndarray, active: np.ndarray, names: list[str]) -> None:
    """One row per constraint, a tick mark at every base tick where it is active."""
    for i, name in enumerate(names):
        on = active[:, i]
        ax.plot(t[on], np.full(int(on.sum()), i), ls="none", marker="|", ms=9, mew=1.0,
                color=f"C{i % 10}", label=name)
    ax.set_yticks(range(len(names)), names)
    ax.set_ylim(-0.7, len(names) - 0.3)
    ax.set_ylabel("active constraint")


def columns(ax: Axes, t: np.ndarray, f: np.ndarray, kind: str, names: Sequence[str], unit: str,
            lw: float) -> None:
    """Panel (c) of Figs 7 and 9: every component f_kind,i of the filtered switching action."""
    for j in range(f.shape[1]):
        ax.plot(t, f[:, j], ls=STYLES[j % 3], lw=lw, color=f"C{j}",
                label=rf"$f_{{{kind},{names[j]}}}$")
    ax.set_ylabel(rf"$f_{{{kind}}}$ [{unit}]")
    legend_outside(ax)


def max_phi_label(kind: str) -> str:
    """``max_i φ_kind,i`` as mathtext that renders in a rotated axis label: "max" with a
    subscript i, not the operator ``\\max_i`` (whose limit goes under it)."""
    return rf"max$_i\,\phi_{{{kind},i}}$"


def largest_phi(ax: Axes, t: np.ndarray, phi: np.ndarray, kind: str, unit: str) -> None:
    """Panel (b) of Figs 7 and 9: max_i φ_kind,i against its limit 0."""
    label = max_phi_label(kind)
    ax.plot(t, phi.max(axis=1), color="k", lw=0.8, label=label)
    ax.axhline(0.0, color="C3", ls="--", lw=0.8, label="limit 0")
    ax.set_ylabel(f"{label} [{unit}]")
    legend_outside(ax)
    name = {"PC": "PCA", "RR": "RRS"}[kind]
    panel(ax, "b", f"largest {name} constraint function (all fulfilled iff ≤ 0)")


def spike_inset(ax: Axes, t: np.ndarray, y: np.ndarray, names: Sequence[str], unit: str,
                head: float = 0.02) -> Axes | None:
    """Keep a start spike from squashing the rest: when the largest |y| over the first
    ``head`` of the run is more than twice the largest after it, the axis is clipped to the
    rest (with room above it), the spike is annotated with its value at the clip edge, and an
    inset draws the first part of the run at full scale with the same lines. Returns the
    inset (None when there is no spike)."""
    start = t <= t[0] + head * (t[-1] - t[0])
    if start.all() or not start.any():
        return None
    rest, full = np.abs(y[~start]).max(), np.abs(y).max()
    if full <= 2.0 * rest:
        return None
    lo, hi = float(y[~start].min()), float(y[~start].max())
    span = hi - lo
    floor = lo - 0.45 * span  # room for the note at the bottom edge
    # the rest of the run in the lower 54 % of the axis: the inset (from 62 %, its tick
    # labels hanging below that) and the top note sit above every point after the spike
    ax.set_ylim(floor, floor + (hi - floor) / 0.54)
    bottom, top = ax.get_ylim()
    for up in (True, False):  # one note per edge, naming every line that leaves it
        off = []
        for j in range(y.shape[1]):
            i = int(y[:, j].argmax() if up else y[:, j].argmin())
            if (y[i, j] > top) if up else (y[i, j] < bottom):
                off.append((i, j))
        if not off:
            continue
        ax.annotate("\n".join(["off scale (inset):"] + [
                        f"{names[j]} = {y[i, j]:.3g} {unit} at t = {t[i]:.3f} s" for i, j in off]),
                    xy=(t[off[0][0]], top if up else bottom), xytext=(8, -12 if up else 12),
                    textcoords="offset points", fontsize=8, va="top" if up else "bottom",
                    arrowprops={"arrowstyle": "->", "lw": 0.8})
    inset = ax.inset_axes((0.55, 0.62, 0.4, 0.34))
    for line in ax.get_lines():
        xd, yd = np.asarray(line.get_xdata()), np.asarray(line.get_ydata())
        keep = xd <= t[0] + head * (t[-1] - t[0])
        inset.plot(xd[keep], yd[keep], ls=line.get_linestyle(), color=line.get_color(),
                   lw=line.get_linewidth())
    inset.set_title(f"first {head * (t[-1] - t[0]):.2g} s, full scale", fontsize=7)
    inset.tick_params(labelsize=7)
    return inset


def joint_groups(limit: np.ndarray) -> list[tuple[float, list[int]]]:
    """``[(value, [j, ...]), ...]``: the components sharing each distinct limit value, in the
    order the values first appear (0-based indices)."""
    groups: dict[float, list[int]] = {}
    for j, v in enumerate(np.asarray(limit, dtype=float)):
        groups.setdefault(float(v), []).append(j)
    return list(groups.items())


def numbered(indices: Sequence[int]) -> str:
    """``"1-4"``, ``"5, 7"``, ``"6"``: 0-based indices as 1-based numbers, runs joined."""
    runs: list[list[int]] = []
    for j in indices:
        if runs and runs[-1][1] == j - 1:
            runs[-1][1] = j
        else:
            runs.append([j, j])
    return ", ".join(f"{a + 1}" + (f"-{b + 1}" if b > a else "") for a, b in runs)


def limits_per_component(ax: Axes, limit: np.ndarray, colours: Sequence[str], same: str,
                         differ: str, t: np.ndarray | None = None,
                         values: np.ndarray | None = None, over: str = "{which} over") -> None:
    """±limit lines: one red pair (legend ``same``) when every component has the same limit;
    else one pair per distinct value, labelled with the components it holds for (``differ``
    formatted with ``value`` and ``which``, their 1-based numbers: "±q̇_max = 2.61 rad/s:
    joints 5-6"), in the component's colour when only one has it, in grey dashes of their
    own when several share it. Given the samples ``values`` (one column per component) at
    times ``t``, where a component exceeds its own limit is drawn over its line, thick in its
    colour (legend ``over`` with ``which``), so one sees which component crosses its own
    limit and not only someone else's."""
    limit = np.asarray(limit, dtype=float)
    if np.allclose(limit, limit[0]):
        for sign in (1.0, -1.0):
            ax.axhline(sign * limit[0], color="C3", ls="--", lw=0.8,
                       label=same if sign > 0 else None)
        return
    dashes = [(0, (4, 3)), (0, (1, 2)), (0, (6, 2, 1, 2)), (0, (2, 2))]
    for k, (v, joints) in enumerate(joint_groups(limit)):
        colour = colours[joints[0]] if len(joints) == 1 else "0.35"
        for sign in (1.0, -1.0):
            ax.axhline(sign * v, color=colour, ls=dashes[k % len(dashes)], lw=0.8,
                       label=differ.format(value=v, which=numbered(joints)) if sign > 0
                       else None)
    if values is None or t is None:
        return
    above = np.abs(values) > limit
    for j in np.flatnonzero(above.any(axis=0)):
        ax.plot(t, np.where(above[:, j], values[:, j], np.nan), color=colours[j], lw=2.6,
                alpha=0.6, solid_capstyle="butt",
                label=over.format(which=numbered([j])))
