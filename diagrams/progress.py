"""A minimal progress bar of simulated time, shown only on a terminal."""

from __future__ import annotations

import sys
import time

__all__ = ["Progress"]


class Progress:
    """Progress of a run in simulated seconds, on stderr.

    Parameters
    ----------
    total : float
        Simulated time at the end, s.
    enabled : bool or None
        None: only when stderr is a terminal.
    """

    def __init__(self, total: float, enabled: bool | None = None) -> None:
        self.total = total
        self.enabled = sys.stderr.isatty() if enabled is None else bool(enabled)
        self._last = 0.0
        self._t0 = time.perf_counter()
        self._shown = False

    def update(self, t: float, fraction: float | None = None) -> None:
        """Redraw (at most 10 times per wall second); ``fraction`` overrides t / total."""
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self._last < 0.1:
            return
        self._last = now
        if fraction is None:
            fraction = t / self.total if self.total > 0 else 1.0
        frac = min(max(fraction, 0.0), 1.0)
        n = int(30 * frac)
        sys.stderr.write(
            f"\r[{'#' * n}{'.' * (30 - n)}] {100 * frac:5.1f}%  t={t:8.3f} s "
            f"({now - self._t0:6.1f} s wall)"
        )
        sys.stderr.flush()
        self._shown = True

    def close(self) -> None:
        """End the bar's line."""
        if self._shown:
            sys.stderr.write("\n")
            sys.stderr.flush()


class Status:
    """One line on stderr for a step with no bar (compiling C): what it does, then how long
    it took.

    Parameters
    ----------
    message : str
        What the step does, e.g. ``"compiling the diagram to C"``.
    enabled : bool or None
        None: only when stderr is a terminal.
    """

    def __init__(self, message: str, enabled: bool | None = None) -> None:
        self.enabled = sys.stderr.isatty() if enabled is None else bool(enabled)
        self._t0 = time.perf_counter()
        if self.enabled:
            sys.stderr.write(f"{message} ...")
            sys.stderr.flush()

    def close(self, outcome: str = "done") -> None:
        """End the line with ``outcome`` and the seconds it took."""
        if self.enabled:
            sys.stderr.write(f" {outcome} in {time.perf_counter() - self._t0:.1f} s\n")
            sys.stderr.flush()
