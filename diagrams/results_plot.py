"""`Results.plot`: signals against time, one axis per signal, with their limits.

A signal's limits come from ``limits={name: {"lower": ..., "upper": ...}}`` or, when not
given, from the run's ``metadata["limits"]`` (written by whoever knows them, e.g. a case's
joint-speed limits). A limit is a number, one number per component (each component's line and
limit share a colour, so one can see which component crosses its own limit), or the name of
another logged signal (a bound that moves, e.g. a switching gain's bound).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

#: A `diagrams.results.Results` (not imported: results imports this module).
Results = Any

__all__ = ["plot"]

_LIMIT_KEYS = ("lower", "upper")


def _components(res: Results, name: str) -> np.ndarray:
    v = res[name]
    return v.reshape(len(v), -1)


def _limit_values(res: Results, name: str, value: Any, n: int) -> tuple[np.ndarray | None,
                                                                        np.ndarray]:
    """(time, values (samples, n) or (n,)) of one limit: a constant, per component, or a
    signal."""
    if isinstance(value, str):
        lim = _components(res, value)
        if lim.shape[1] not in (1, n):
            raise ValueError(f"plot: the limit of {name!r} is signal {value!r} with "
                             f"{lim.shape[1]} components, the signal has {n}")
        return res.time(value), np.broadcast_to(lim, (len(lim), n))
    arr = np.asarray(value, dtype=float).ravel()
    if arr.size not in (1, n) or not np.isfinite(arr).all():
        raise ValueError(f"plot: the limit of {name!r} must be one finite number or {n} "
                         f"(one per component), got {value!r}")
    return None, np.broadcast_to(arr, (n,))


def _draw_limits(ax: Axes, res: Results, name: str, spec: dict[str, Any], n: int,
                 colours: list[str]) -> None:
    unknown = set(spec) - set(_LIMIT_KEYS)
    if unknown:
        raise ValueError(f"plot: limits of {name!r} have keys {sorted(unknown)}; use "
                         f"{_LIMIT_KEYS}")
    for key in _LIMIT_KEYS:
        if spec.get(key) is None:
            continue
        t, vals = _limit_values(res, name, spec[key], n)
        of = f" ({spec[key]})" if isinstance(spec[key], str) else ""
        one = n == 1 or (t is None and np.allclose(vals, vals.flat[0]))
        for j in range(1 if one else n):
            colour = "C3" if one else colours[j]
            label = f"{key} limit{of}" if one else f"{key} limit [{j}]{of}"
            if t is None:
                ax.axhline(float(vals[j]), color=colour, ls="--", lw=0.8, label=label)
            else:
                ax.plot(t, vals[:, j], color=colour, ls="--", lw=0.8, label=label)


def plot(res: Results, *names: str, ax: Axes | None = None,
         limits: dict[str, dict[str, Any]] | None = None, **kwargs: Any) -> Figure | Axes:
    """Plot signals against time.

    Parameters
    ----------
    res : Results
    *names : str
        Signals (leaf or exposed names).
    ax : matplotlib Axes, optional
        Draw every signal on this one axis and return it; by default a new `Figure` with one
        axis per signal (shared time axis) is returned.
    limits : dict, optional
        ``{name: {"lower": x, "upper": y}}`` (see the module docstring); defaults to the
        run's ``metadata["limits"]``; ``{}`` draws none.
    **kwargs
        Passed to ``Axes.plot`` for the signals' lines.

    Raises
    ------
    KeyError
        A name that is not a logged signal.
    ValueError
        No name, or a limit of the wrong size or form.
    """
    from matplotlib.figure import Figure

    if not names:
        raise ValueError(f"plot(): name at least one signal; logged: {res.names}")
    for name in names:
        res.leaf(name)  # KeyError naming the logged signals
    known = res.limits if limits is None else limits
    if ax is not None:
        axes = [ax] * len(names)
        fig = None
    else:
        fig = Figure(figsize=(7.0, 1.2 + 1.8 * len(names)), layout="constrained")
        axes = list(fig.subplots(len(names), 1, sharex=True, squeeze=False)[:, 0])
    for a, name in zip(axes, names, strict=True):
        y = _components(res, name)
        colours = []
        for j in range(y.shape[1]):
            label = name if y.shape[1] == 1 else f"{name}[{j}]"
            (line,) = a.plot(res.time(name), y[:, j], label=label, **kwargs)
            colours.append(line.get_color())
        spec = known.get(name) or known.get(res.leaf(name))
        if spec:
            _draw_limits(a, res, name, spec, y.shape[1], colours)
        if fig is not None:
            unit = res.units.get(res.leaf(name), "")
            a.set_ylabel(f"{name} [{unit}]" if unit else name)
            a.grid(True, lw=0.4, alpha=0.5)
            if y.shape[1] > 1 or spec:
                a.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    axes[-1].set_xlabel("t [s]")
    if fig is None:
        ax.legend()
        return ax
    return fig
