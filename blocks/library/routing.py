"""Signal routing: concatenate signals (Mux), split one (Demux), pick elements (Selector)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..core import Block, Input, Inputs, Output, Outputs, ParameterError, check_size
from ..xp import NUMPY, Namespace, symbolic

__all__ = ["Mux", "Demux", "Selector"]


def _parts(block: str, sizes: Any, prefix: str) -> tuple[tuple[int, ...], dict[str, int], int]:
    """(sizes, {port name: size} of the family, total size) of a Mux or Demux."""
    if isinstance(sizes, (str, bytes)) or not isinstance(sizes, Sequence) or len(sizes) < 1:
        raise ParameterError(f"{block}: parameter 'sizes' must be a sequence of sizes, "
                             f"got {sizes!r}")
    checked = tuple(check_size(block, "sizes", s) for s in sizes)
    return checked, {f"{prefix}{i + 1}": s for i, s in enumerate(checked)}, sum(checked)


class _Parts:
    """The (sizes, period) constructor of a Mux or Demux; ``_prefix`` names the family."""

    _prefix = "u"

    def __init__(self, sizes: Sequence[int] = (1, 1), *, period: Any = None) -> None:
        super().__init__(period=period)  # the Block's, next in the subclass's MRO
        self.sizes, self.parts, self.n = _parts(type(self).__name__, sizes, self._prefix)


class Mux(_Parts, Block):
    """y = [u1, u2, ...]: the inputs concatenated, in order.

    Parameters
    ----------
    sizes : sequence of int
        Size of each input ``u1, u2, ...``; the output's is their sum.
    period : optional, keyword-only
        Sample period, s (None: continuous).
    """

    u = Inputs("parts", doc="u1, u2, ...: the pieces, in order")
    y = Output("n", feedthrough=True, doc="the concatenated signal")

    def output(self, t: float, x: None, u: Any, xp: Namespace = NUMPY) -> Any:
        return xp.concat(*u)

    symbolic_output = symbolic(output)


class Demux(_Parts, Block):
    """y1, y2, ... = consecutive pieces of u.

    Parameters
    ----------
    sizes, period
        As in `Mux`, with ``sizes`` the size of each output ``y1, y2, ...``; the input's is
        their sum.
    """

    u = Input("n", doc="the signal to split")
    y = Outputs("parts", feedthrough=True, doc="y1, y2, ...: the pieces, in order")

    _prefix = "y"

    def __init__(self, sizes: Sequence[int] = (1, 1), *, period: Any = None) -> None:
        super().__init__(sizes, period=period)
        self._cuts = np.cumsum(self.sizes)[:-1].tolist()

    def output(self, t: float, x: None, u: Any, xp: Namespace = NUMPY) -> Any:
        ends = [0, *self._cuts, self.n]
        pieces = [xp.copy(u.u[a:b]) for a, b in zip(ends[:-1], ends[1:], strict=True)]
        return pieces[0] if len(pieces) == 1 else tuple(pieces)

    symbolic_output = symbolic(output)


class Selector(Block):
    """y = u[indices]: chosen elements of a signal, in the order given (repeats allowed).

    Parameters
    ----------
    indices : sequence of int
        0-based element indices into u, each in [0, n).
    n : int
        Input size.
    period : optional, keyword-only
        Sample period, s (None: continuous).
    """

    u = Input("n", doc="signal")
    y = Output("m", feedthrough=True, doc="the selected elements")

    def __init__(self, indices: Sequence[int], n: int, *, period: Any = None) -> None:
        super().__init__(period=period)
        self.n = check_size("Selector", "n", n)
        if isinstance(indices, (str, bytes)) or not isinstance(indices, Sequence) or not indices:
            raise ParameterError(f"Selector: parameter 'indices' must be a non-empty sequence "
                                 f"of integers, got {indices!r}")
        whole = all(isinstance(i, (int, np.integer)) and not isinstance(i, (bool, np.bool_))
                    for i in indices)
        idx = [int(i) for i in indices] if whole else []
        if not whole or any(not 0 <= i < self.n for i in idx):
            raise ParameterError(f"Selector: parameter 'indices' must be integers in "
                                 f"[0, {self.n}), got {list(indices)!r}")
        self.indices = np.array(idx, dtype=int)
        self.m = len(idx)

    def output(self, t: float, x: None, u: Any) -> np.ndarray:
        return u.u[self.indices]

    # a twin: NumPy indexes with the index array (faster), CasADi only with a list
    def symbolic_output(self, t: Any, x: None, u: Any) -> Any:
        return u.u[self.indices.tolist()]
