"""Recording the sliding-mode gain against its lower bound during a run (eqs 22, 30; Section 6).

The PCA / RRS blocks call `BoundMonitor.record` at every tick where constraints are active
(or `record_result` with a `bounds.BoundResult`). After the run the monitor gives the
arrays, the intervals where the gain was below its bound, a summary (with one `BoundWarning`)
and the smallest gain that would have held over the run, with a safety margin — the Section 6
guideline that ||u_SMp||, ||u_SMb|| be as close as possible to their lower bounds.

``gain`` and ``bound`` must be in the same form: u+ against `BoundResult.bound`, or the
pseudo-code's amplitude A = ||u_SM||₂ against `BoundResult.amplitude_bound`.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np

from blocks.constraints.bounds import BoundResult

__all__ = ["BoundMonitor", "BoundWarning"]


class BoundWarning(UserWarning):
    """The sliding-mode gain was below its lower bound, or transversality failed, in a run."""


class BoundMonitor:
    """Preallocated, geometrically growing record of (t, bound, gain, active set, transversal).

    Parameters
    ----------
    name : str
        Shown in the warning (e.g. "PCA", "RRS").
    period : float, optional
        Recording period (the block's sample period), s. Records less than 1.5 periods
        apart belong to one interval. When None it is the smallest positive time step
        recorded.
    capacity : int
        Initial number of records; doubled whenever full.
    failure : str
        What a record without a defined bound means, for the warning ("transversality
        failed" for eqs 22/30; for the exact bound, that no amplitude holds).
    strict : bool
        A gain equal to its bound counts as below it (eqs 22/30 ask u+ > bound); False for
        the exact bound, which is the least amplitude that holds.

    Examples
    --------
    >>> mon = BoundMonitor("PCA", period=0.001)
    >>> for i, b in enumerate([0.1, 0.2, 0.3, 0.1]):
    ...     mon.record(i * 0.001, b, 0.25, ("a",))
    >>> [(round(t0, 3), round(t1, 3), round(m, 3)) for t0, t1, m in mon.intervals_below()]
    [(0.002, 0.002, -0.05)]
    >>> round(mon.smallest_gain(margin=0.1), 3)
    0.33
    """

    def __init__(self, name: str = "gain", period: float | None = None, capacity: int = 1024,
                 failure: str = "transversality failed", strict: bool = True) -> None:
        self.name = str(name)
        self.failure, self.strict = str(failure), bool(strict)
        if period is not None:
            period = float(period)
            if not (math.isfinite(period) and period > 0):
                raise ValueError(f"BoundMonitor {self.name!r}: period must be > 0, got {period}")
        self.period = period
        cap = max(int(capacity), 1)
        self._t = np.empty(cap)
        self._bound = np.empty(cap)
        self._gain = np.empty(cap)
        self._transversal = np.empty(cap, dtype=bool)
        self._set = np.empty(cap, dtype=np.int32)
        self._sets: list[tuple[str, ...]] = []
        self._set_index: dict[tuple[str, ...], int] = {}
        self._n = 0

    # ------------------------------------------------------------------------- recording
    def _grow(self) -> None:
        cap = 2 * self._t.size
        for attr in ("_t", "_bound", "_gain", "_transversal", "_set"):
            old = getattr(self, attr)
            new = np.empty(cap, dtype=old.dtype)
            new[: self._n] = old[: self._n]
            setattr(self, attr, new)

    def record(self, t: float, bound: float, gain: float, active_names: Sequence[str] = (),
               transversal: bool = True) -> None:
        """Record one tick where constraints are active.

        Parameters
        ----------
        t : float
            Time, s (non-decreasing between calls).
        bound : float
            The gain's lower bound at t (ignored when not transversal).
        gain : float
            The gain in force at t, in the same form as ``bound``.
        active_names : sequence of str
            Active constraints (for a transversality failure: those involved).
        transversal : bool
            False if the transversality condition failed at t.
        """
        i = self._n
        if i == self._t.size:
            self._grow()
        key = active_names if type(active_names) is tuple else tuple(active_names)
        idx = self._set_index.get(key)
        if idx is None:
            idx = self._set_index[key] = len(self._sets)
            self._sets.append(key)
        self._t[i] = t
        self._bound[i] = bound if transversal else math.nan
        self._gain[i] = gain
        self._transversal[i] = transversal
        self._set[i] = idx
        self._n = i + 1

    def record_many(self, t: np.ndarray, bound: np.ndarray, gain: np.ndarray,
                    active: np.ndarray, names: Sequence[str], transversal: np.ndarray) -> None:
        """Record many ticks at once, as `record` of each in turn would.

        Parameters
        ----------
        t, bound, gain, transversal : ndarray (n,)
            As `record`'s arguments, one per tick.
        active : ndarray (n, N) of bool
            The active constraints of each tick, columns in the order of ``names``.
        names : sequence of str
            The N constraint names.
        """
        n = len(t)
        if n == 0:
            return
        while self._n + n > self._t.size:
            self._grow()
        keys, first, inverse = np.unique(np.packbits(active, axis=1), axis=0,
                                         return_index=True, return_inverse=True)
        arr = np.array(names, dtype=object)
        index = np.empty(len(keys), dtype=np.int32)
        for u in np.argsort(first, kind="stable"):  # new sets numbered as `record` would
            key = tuple(arr[active[first[u]]])
            idx = self._set_index.get(key)
            if idx is None:
                idx = self._set_index[key] = len(self._sets)
                self._sets.append(key)
            index[u] = idx
        trans = np.asarray(transversal, dtype=bool)
        i, j = self._n, self._n + n
        self._t[i:j] = t
        self._bound[i:j] = np.where(trans, bound, math.nan)
        self._gain[i:j] = gain
        self._transversal[i:j] = trans
        self._set[i:j] = index[np.asarray(inverse).ravel()]
        self._n = j

    def record_result(self, t: float, result: BoundResult, gain: float, *, amplitude: bool = True
                      ) -> None:
        """Record a `BoundResult`; ``gain`` is the amplitude A, or u+ with ``amplitude=False``."""
        if result.transversal:
            b = result.amplitude_bound if amplitude else result.bound
            self.record(t, b, gain, result.names, True)
        else:
            self.record(t, math.nan, gain, result.dependent or result.names, False)

    # --------------------------------------------------------------------------- results
    def __len__(self) -> int:
        return self._n

    @property
    def t(self) -> np.ndarray:
        """Recorded times (a view)."""
        return self._t[: self._n]

    @property
    def bound(self) -> np.ndarray:
        """Recorded bounds; nan where transversality failed."""
        return self._bound[: self._n]

    @property
    def gain(self) -> np.ndarray:
        """Recorded gains."""
        return self._gain[: self._n]

    @property
    def margin(self) -> np.ndarray:
        """gain − bound (a new array); nan where transversality failed."""
        return self.gain - self.bound

    @property
    def transversal(self) -> np.ndarray:
        """Per record: did the transversality condition hold."""
        return self._transversal[: self._n]

    def active_names(self, i: int) -> tuple[str, ...]:
        """Active constraint names of record ``i``."""
        if not -self._n <= i < self._n:
            raise IndexError(f"record {i} out of range ({self._n} records)")
        return self._sets[int(self._set[i])]

    def arrays(self) -> dict[str, np.ndarray]:
        """Copies of t, bound, gain, margin and transversal, e.g. for saving with results."""
        return {
            "t": self.t.copy(),
            "bound": self.bound.copy(),
            "gain": self.gain.copy(),
            "margin": self.margin,
            "transversal": self.transversal.copy(),
        }

    def _gap(self) -> float:
        if self.period is not None:
            return 1.5 * self.period
        dt = np.diff(self.t)
        dt = dt[dt > 0]
        return 1.5 * float(dt.min()) if dt.size else math.inf

    def _runs(self, flags: np.ndarray) -> list[tuple[int, int]]:
        """[start, stop) index runs of consecutive flagged records closer than the gap."""
        idx = np.flatnonzero(flags)
        if idx.size == 0:
            return []
        t = self.t
        gap = self._gap()
        brk = (np.diff(idx) > 1) | (np.diff(t[idx]) > gap)
        starts = np.concatenate(([0], np.flatnonzero(brk) + 1))
        stops = np.concatenate((starts[1:], [idx.size]))
        return [(int(idx[a]), int(idx[b - 1]) + 1) for a, b in zip(starts, stops, strict=True)]

    def intervals_below(self) -> list[tuple[float, float, float]]:
        """Intervals where the gain was at or below its bound.

        Returns
        -------
        list of (t0, t1, min_margin)
            First and last recorded time of each run of consecutive below-bound records
            (records further apart than 1.5 recording periods, or separated by a record
            above the bound or without transversality, start a new interval), and the
            smallest margin in it (<= 0).
        """
        m = self.margin
        below = self.transversal & ((m <= 0) if self.strict else (m < 0))
        t = self.t
        return [(float(t[a]), float(t[b - 1]), float(m[a:b].min())) for a, b in self._runs(below)]

    def transversality_failures(self) -> list[dict[str, Any]]:
        """Intervals where transversality failed: ``{"t0", "t1", "names"}`` (names involved)."""
        t = self.t
        out = []
        for a, b in self._runs(~self.transversal):
            names: list[str] = []
            for j in np.unique(self._set[a:b]):
                names.extend(nm for nm in self._sets[int(j)] if nm not in names)
            out.append({"t0": float(t[a]), "t1": float(t[b - 1]), "names": names})
        return out

    def min_margin(self) -> float | None:
        """Smallest gain − bound over the transversal records (None if there are none)."""
        m = self.margin[self.transversal]
        return float(m.min()) if m.size else None

    def smallest_gain(self, margin: float = 0.1) -> float:
        """The smallest gain that would have held over the whole run, times (1 + margin).

        That is max_t bound(t) · (1 + margin) over the transversal records (0 when there are
        none, or every bound is <= 0), the Section 6 guideline with a safety margin. Records
        without transversality are excluded: no finite gain holds there (see
        `transversality_failures`).
        """
        margin = float(margin)
        if not (math.isfinite(margin) and margin >= 0):
            raise ValueError(f"smallest_gain: margin must be finite and >= 0, got {margin}")
        b = self.bound[self.transversal]
        return max(float(b.max()), 0.0) * (1.0 + margin) if b.size else 0.0

    def ticks_below(self) -> int:
        """Number of records with the gain below its (defined) bound."""
        m = self.margin[self.transversal]
        return int(((m <= 0) if self.strict else (m < 0)).sum())

    def problems(self) -> str | None:
        """The warning's text (intervals below the bound, records without one), or None."""
        below = self.intervals_below()
        fails = self.transversality_failures()
        if not (below or fails):
            return None
        parts = []
        if below:
            worst = min(iv[2] for iv in below)
            spans = ", ".join(f"[{a:.4g}, {b:.4g}] s" for a, b, _ in below[:5])
            more = f" and {len(below) - 5} more" if len(below) > 5 else ""
            parts.append(
                f"gain below its lower bound in {len(below)} interval(s): {spans}{more}; "
                f"worst margin {worst:.4g}; smallest gain with 10% margin "
                f"{self.smallest_gain():.4g}; {self.ticks_below()} tick(s) below"
            )
        if fails:
            spans = ", ".join(
                f"[{f['t0']:.4g}, {f['t1']:.4g}] s ({', '.join(f['names'])})" for f in fails[:5]
            )
            more = f" and {len(fails) - 5} more" if len(fails) > 5 else ""
            parts.append(f"{self.failure} in {len(fails)} interval(s): {spans}{more}")
        return "; ".join(parts)

    def exact_summary(self) -> dict[str, Any]:
        """JSON-able ``{"ticks_below", "intervals_below": [[t0, t1], ...], "max_bound",
        "min_margin", "undefined": [{"t0", "t1", "names"}, ...]}`` (``summary.json``)."""
        b = self.bound[self.transversal]
        return {"ticks_below": self.ticks_below(),
                "intervals_below": [[a, c] for a, c, _ in self.intervals_below()],
                "max_bound": float(b.max()) if b.size else 0.0,
                "min_margin": self.min_margin(),
                "undefined": self.transversality_failures()}

    def report(self, warn: bool = True, stacklevel: int = 2) -> dict[str, Any]:
        """Summarise the run; issue one `BoundWarning` if anything went wrong.

        Returns
        -------
        dict
            JSON-able ``{"name", "min_margin", "intervals_below": [[t0, t1, min_margin], ...],
            "transversality_failures": [{"t0", "t1", "names"}, ...], "n_records",
            "smallest_gain"}`` (``smallest_gain`` with the default 10 % margin).
        """
        summary = {
            "name": self.name,
            "min_margin": self.min_margin(),
            "intervals_below": [list(iv) for iv in self.intervals_below()],
            "transversality_failures": self.transversality_failures(),
            "n_records": self._n,
            "smallest_gain": self.smallest_gain(),
        }
        problem = self.problems() if warn else None
        if problem is not None:
            warnings.warn(f"{self.name}: {problem}", BoundWarning, stacklevel=stacklevel)
        return summary

    def __repr__(self) -> str:
        return f"<BoundMonitor {self.name!r}: {self._n} records>"
