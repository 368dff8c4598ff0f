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


class BoundReporting:
    """Mixin of the PCA and RRS switching laws: their logged ``phi``, ``bound`` and
    ``transversal`` outputs, replayed into a `BoundMonitor` after a run.

    The law needs ``cset`` (its ConstraintSet), ``amplitude``, ``period``, ``name`` and a class
    attribute ``gain_name`` ("u_PC+" or "u_RR+").
    """

    gain_name = "u+"
    bound_check: type = type(None)  # PCBoundCheck or RRBoundCheck

    def _init_law(self, constraints: Any, amplitude: float, alpha: float,
                  check_bound: bool) -> None:
        """The parameters both laws validate and keep (eqs 20-21, 28-29)."""
        from ..constraints.constraint import ConstraintSet
        from ..core import ParameterError, check_positive

        who = type(self).__name__
        if not isinstance(constraints, ConstraintSet):
            raise ParameterError(f"{who}: 'constraints' must be a ConstraintSet")
        self.cset = constraints
        self.N = constraints.N
        self.amplitude = check_positive(who, "amplitude", amplitude)
        self.alpha = check_positive(who, "alpha", alpha)
        self.check_bound = bool(check_bound)
        self._bound = self.bound_check(constraints, self.alpha) if self.check_bound else None
        self._u0 = np.zeros(constraints.n)  # the action when nothing is active
        self._zero = np.zeros(1)
        self._one = np.ones(1)

    def _monitor(self, logs: dict[str, tuple[np.ndarray, np.ndarray]]) -> BoundMonitor:
        t, phi = logs["phi"]
        bound = logs["bound"][1][:, 0]
        trans = logs["transversal"][1][:, 0] > 0.5
        mon = BoundMonitor(f"{self.name} ({self.gain_name} amplitude)",
                           period=float(self.period), capacity=max(len(t), 1))
        arr = np.array(self.cset.names, dtype=object)
        for i in np.flatnonzero((phi >= 0).any(axis=1)):
            mon.record(float(t[i]), float(bound[i]), self.amplitude, tuple(arr[phi[i] >= 0]),
                       bool(trans[i]))
        return mon

    def bound_monitor(self, results: Any) -> BoundMonitor:
        """The `BoundMonitor` of a finished run, from its results (e.g. to ask
        ``smallest_gain(margin=0.2)``, Section 6's guideline).

        Parameters
        ----------
        results : diagrams.Results
            Results of a run in which this block's outputs were logged.
        """
        return self._monitor({p: (results.time(f"{self.name}.{p}"), results[f"{self.name}.{p}"])
                              for p in ("phi", "bound", "transversal")})

    def summarize(self, logs: dict[str, tuple[np.ndarray, np.ndarray]]) -> dict[str, Any] | None:
        """After a run: the bound check of the logged ticks (`BoundMonitor.report`): one
        `BoundWarning` when the gain was below its bound or transversality failed."""
        if not {"phi", "bound", "transversal"} <= logs.keys():
            return None
        # the warning points at the user's Simulator.run: report, summarize, _summarize, run
        return self._monitor(logs).report(stacklevel=5)
