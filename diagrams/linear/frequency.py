"""Frequency response of a linearised diagram through python-control's own functions:
`channel` (one input to one output), `bode` (magnitude and phase), `margins` (gain and phase
margins of a loop transfer), and `bode_figure` (a PNG; never shown).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import control as ct
import numpy as np

from .signals import LinearizationError, label

__all__ = ["bode", "bode_figure", "channel", "margins"]


def _index(names: Sequence[str], name: str, what: str) -> int:
    for candidate in (name, label(name)):
        if candidate in names:
            return list(names).index(candidate)
    raise LinearizationError(f"no {what} {name!r}; {what}s: {list(names)}")


#: Entries of A, B, C at most this fraction of the largest are round-off for `channel`'s
#: ``reduce`` (an exact model of decoupled joints couples them by ~1e-13 of K_dj).
ROUND_OFF = 1e-12


def _connected(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> list[int]:
    """States reached from B and seen by C through entries above `ROUND_OFF`."""
    tol = ROUND_OFF * max(np.abs(A).max(initial=0.0), np.abs(B).max(initial=0.0),
                          np.abs(C).max(initial=0.0), 1e-300)
    link = np.abs(A) > tol  # link[i, j]: state j drives state i

    def closure(seed: np.ndarray, edges: np.ndarray) -> np.ndarray:
        seen = seed.copy()
        while True:
            grown = seen | edges[:, seen].any(axis=1)
            if (grown == seen).all():
                return seen
            seen = grown

    reached = closure(np.abs(B).max(axis=1) > tol, link)
    seen = closure(np.abs(C).max(axis=0) > tol, link.T)
    return [int(k) for k in np.flatnonzero(reached & seen)]


def channel(sys: ct.StateSpace, input: str | None = None, output: str | None = None,
            reduce: bool = False) -> ct.StateSpace:
    """The SISO model from ``input`` to ``output`` (labels as `linearize` names them, or the
    diagram's dotted names; None: the first one). ``reduce``: only the states the channel
    reaches and sees, entries at most `ROUND_OFF` of the largest taken as zero (the exact
    coupling of other joints through round-off)."""
    i = 0 if input is None else _index(sys.input_labels, input, "input")
    o = 0 if output is None else _index(sys.output_labels, output, "output")
    keep = list(range(sys.nstates))
    if reduce:
        keep = _connected(sys.A, sys.B[:, [i]], sys.C[[o], :])
    return ct.ss(sys.A[np.ix_(keep, keep)], sys.B[keep][:, [i]], sys.C[[o]][:, keep],
                 sys.D[[o]][:, [i]], sys.dt, inputs=[sys.input_labels[i]],
                 outputs=[sys.output_labels[o]],
                 states=[sys.state_labels[k] for k in keep] or None)


def _omega(sys: ct.StateSpace, omega: Any) -> np.ndarray:
    if omega is not None:
        return np.asarray(omega, float)
    top = np.pi / sys.dt if sys.isdtime(strict=True) else 1e4
    return np.logspace(-1, np.log10(top * (0.999 if sys.isdtime(strict=True) else 1.0)), 400)


def bode(sys: ct.StateSpace, input: str | None = None, output: str | None = None,
         omega: Any = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(omega rad/s, magnitude, phase deg)`` of one channel (`channel`), from
    ``control.frequency_response``; a discrete model up to its Nyquist frequency."""
    siso = channel(sys, input, output)
    w = _omega(siso, omega)
    resp = ct.frequency_response(siso, w)
    phase = np.degrees(np.unwrap(np.ravel(resp.phase)))
    return np.asarray(resp.omega, float), np.ravel(resp.magnitude), phase


def margins(sys: ct.StateSpace, input: str | None = None, output: str | None = None
            ) -> dict[str, float]:
    """Gain margin (a ratio), phase margin (deg) and their crossover frequencies (rad/s) of
    the loop transfer from ``input`` to ``output``: ``control.stability_margins`` on the
    reduced channel (`channel`: states coupled to it by round-off alone would add
    crossovers of no meaning); inf or nan where a crossover does not exist."""
    with np.errstate(invalid="ignore"):  # python-control compares the nan of "no crossover"
        gm, pm, _, wpc, wgc, _ = ct.stability_margins(channel(sys, input, output, True))
    return {"gain_margin": float(gm), "phase_margin_deg": float(pm),
            "phase_crossover_rad_s": float(wpc), "gain_crossover_rad_s": float(wgc)}


def bode_figure(sys: ct.StateSpace, path: str | os.PathLike,
                pairs: Sequence[tuple[str | None, str | None]] = ((None, None),),
                omega: Any = None, title: str = "", legend: Sequence[str] | None = None
                ) -> list[tuple[np.ndarray, ...]]:
    """Write the Bode plot of the channels ``pairs`` ((input, output) labels) to ``path``
    (PNG), ``legend`` naming them (default "input -> output"); return the ``(omega,
    magnitude, phase)`` plotted, per pair."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_m, ax_p) = plt.subplots(2, 1, sharex=True, figsize=(7, 5.5))
    curves = []
    for k, (i, o) in enumerate(pairs):
        w, mag, ph = bode(sys, i, o, omega)
        siso = channel(sys, i, o)
        name = legend[k] if legend else f"{siso.input_labels[0]} -> {siso.output_labels[0]}"
        ax_m.semilogx(w, 20 * np.log10(np.maximum(mag, 1e-300)), label=name)
        ax_p.semilogx(w, ph, label=name)
        curves.append((w, mag, ph))
    ax_m.set_ylabel("magnitude (dB)")
    ax_p.set_ylabel("phase (deg)")
    ax_p.set_xlabel("frequency (rad/s)")
    for ax in (ax_m, ax_p):
        ax.grid(True, which="both", alpha=0.3)
    ax_m.legend(fontsize=7)
    if title:
        ax_m.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return curves
