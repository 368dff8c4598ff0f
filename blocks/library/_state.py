"""The state-is-the-output mixin of the unit delay and the discrete integrator."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..core import check_broadcast, check_size


class StateOutput:
    """y_k = x_k, x_0 = ``self.x0``: an output that reads the state only, so it breaks loops."""

    x0: np.ndarray

    def __init__(self, n: int = 1, *, period: Any, x0: Any = 0.0) -> None:
        super().__init__(period=period)  # the Block's, next in the subclass's MRO
        kind = type(self).__name__
        self.n = check_size(kind, "n", n)
        self.x0 = check_broadcast(kind, "x0", x0, self.n)

    def initial_state(self) -> np.ndarray:
        return self.x0.copy()

    def output(self, t: float, x: np.ndarray, u: Any) -> np.ndarray:
        return x

    symbolic_output = output  # y = x traces as it is
