"""What the PCA and RRS switching laws share: the pseudo-code's normalised action and the
replay of the logged u+ bound into a `BoundMonitor` after a run."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..constraints.monitor import BoundMonitor

#: ||k|| at or below which the action is switched off (pseudo-code lines 5-6).
K_TOL = 1e-6


def normalised_action(k: np.ndarray, amplitude: float) -> np.ndarray:
    """u = -k A / ||k|| (eqs 20, 28 in the pseudo-code's fixed-amplitude form); 0 if ||k|| small."""
    nk = float(np.sqrt(k.dot(k)))
    if nk <= K_TOL:
        return np.zeros(k.shape)
    return k * (-amplitude / nk)


def replay_bounds(
    name: str, names: tuple[str, ...], amplitude: float, period: float,
    logs: dict[str, tuple[np.ndarray, np.ndarray]],
) -> dict[str, Any] | None:
    """Feed the logged ``phi``, ``bound``, ``transversal`` of a switching law to a
    `BoundMonitor` and return its report (one `BoundWarning` when the gain was too small)."""
    if not {"phi", "bound", "transversal"} <= logs.keys():
        return None
    t, phi = logs["phi"]
    bound = logs["bound"][1][:, 0]
    trans = logs["transversal"][1][:, 0] > 0.5
    mon = BoundMonitor(name, period=period, capacity=max(len(t), 1))
    arr = np.array(names, dtype=object)
    for i in np.flatnonzero((phi >= 0).any(axis=1)):
        mon.record(float(t[i]), float(bound[i]), amplitude, tuple(arr[phi[i] >= 0]),
                   bool(trans[i]))
    # the warning points at the user's Simulator.run: report, replay, summarize, _summarize, run
    return mon.report(stacklevel=6)
