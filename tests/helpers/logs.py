"""Comparing the logs of two runs (the interpreted and the compiled simulator's)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from diagrams.results import Results

__all__ = ["same_logs"]


def same_logs(a: Results, b: Results, tol: float) -> None:
    """Assert two runs logged the same signals on the same time grids, every value within
    ``tol`` relative to the signal's largest magnitude (at least 1)."""
    assert a.names == b.names
    for n in a.names:
        assert a[n].shape == b[n].shape, n
        assert np.array_equal(a.time(n), b.time(n)), n
        scale = max(1.0, float(np.abs(a[n]).max()))
        assert np.abs(a[n] - b[n]).max() <= tol * scale, n
