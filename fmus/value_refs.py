"""`ValueRefs`: a fixed set of FMU value references with a bound float64 buffer, so that the
hot get/set calls of `fmus.instance.FMUInstance` pass preallocated ctypes arrays."""

from __future__ import annotations

from collections.abc import Sequence
from ctypes import POINTER, c_double, c_uint

import numpy as np

__all__ = ["ValueRefs"]

_DOUBLE_P = POINTER(c_double)


class ValueRefs:
    """A fixed set of value references with a bound float64 buffer for get/set calls."""

    def __init__(self, vrs: Sequence[int], n_values: int) -> None:
        self.vrs = list(int(v) for v in vrs)
        self.nvr = len(self.vrs)
        self.c_vrs = (c_uint * max(1, self.nvr))(*self.vrs)
        self.n_values = int(n_values)
        self.buf = np.zeros(max(1, self.n_values))
        self.ptr = self.buf.ctypes.data_as(_DOUBLE_P)
