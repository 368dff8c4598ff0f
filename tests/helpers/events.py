"""The bouncing ball's impacts: analytic and as a run logged them."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from diagrams.results import Results

__all__ = ["ball_impacts", "impacts"]


def ball_impacts(h0: float, v0: float, e: float, g: float, n: int) -> list[float]:
    """The analytic impact times of the bouncing ball."""
    v = math.sqrt(v0**2 + 2 * g * h0)
    t = (v0 + v) / g
    out = [t]
    while len(out) < n:
        v *= e
        t += 2 * v / g
        out.append(t)
    return out


def impacts(res: Results, block: str = "ball") -> list[float]:
    """The times of ``block``'s downward zero crossings (the ball's impacts) in ``res``."""
    return [ev["t"] for ev in res.metadata["events"]
            if ev["block"] == block and ev.get("directions") == [-1]]
