"""Linear and product blocks: gain, signed sum, elementwise product."""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from ..core import Block, Input, Inputs, Output, ParameterError, check_array, check_size
from ..xp import NUMPY, Namespace, symbolic

__all__ = ["Gain", "Sum", "Product"]


class Gain(Block):
    """y = k u (k a scalar or an (m, n) matrix).

    Parameters
    ----------
    k : float or array_like
        Gain; a matrix maps n inputs to m outputs.
    n : int
        Input size (ignored for a matrix gain, whose columns give it).
    period : optional, keyword-only
        Sample period, s (None: continuous).
    """

    u = Input("n", doc="input")
    y = Output("m", feedthrough=True, doc="k u")
    tunable = ("k",)

    def __init__(self, k: Any, n: int = 1, *, period: Any = None) -> None:
        super().__init__(period=period)
        k = check_array("Gain", "k", k)
        if k.ndim == 2:
            self.m, self.n = k.shape
            self._mat = True
        elif k.ndim == 0:
            self.m = self.n = check_size("Gain", "n", n)
            self._mat = False
        else:
            raise ParameterError(f"Gain: parameter 'k' must be a scalar or a matrix, "
                                 f"got shape {k.shape}")
        self.k = k if self._mat else float(k)

    def output(self, t: float, x: None, u: Any, xp: Namespace = NUMPY, p: Any = None) -> Any:
        k = self.k if p is None else p.k  # p: the compiled mode's (blocks.xp)
        return k @ u.u if self._mat else k * u.u

    symbolic_output = symbolic(output)


class Sum(Block):
    """y = sum_i s_i u_i with signs ``"+-"`` etc.

    Parameters
    ----------
    signs : str
        One ``+`` or ``-`` per input; the inputs are named ``u1, u2, ...``.
    n : int
        Signal size.
    period : optional, keyword-only
        Sample period, s (None: continuous).
    """

    u = Inputs("terms", doc="u1, u2, ...: one term per sign")
    y = Output("n", feedthrough=True, doc="signed sum")

    def __init__(self, signs: str = "++", n: int = 1, *, period: Any = None) -> None:
        super().__init__(period=period)
        if not isinstance(signs, str) or not signs or set(signs) - {"+", "-"}:
            raise ParameterError(f"Sum: parameter 'signs' must be a string of + and -, "
                                 f"got {signs!r}")
        self.signs, self.n = signs, check_size("Sum", "n", n)
        self.terms = {f"u{i + 1}": "n" for i in range(len(signs))}
        self._s = [1.0 if c == "+" else -1.0 for c in signs]

    def output(self, t: float, x: None, u: Any) -> np.ndarray:
        if self.signs == "++":
            return u[0] + u[1]
        y = self._s[0] * u[0]
        for s, v in zip(self._s[1:], u[1:], strict=True):
            y = y + v if s > 0 else y - v
        return y

    symbolic_output = output  # plain arithmetic: the same code traces


class Product(Block):
    """Elementwise product y = u1 * u2 * ... (sizes broadcast: a scalar times a vector).

    Parameters
    ----------
    shapes : sequence of int
        Size of each input ``u1, u2, ...``; the output has the largest size.
    period : optional, keyword-only
        Sample period, s (None: continuous).
    """

    u = Inputs("factors", doc="u1, u2, ...: the factors")
    y = Output("n", feedthrough=True, doc="elementwise product")

    def __init__(self, shapes: tuple[int, ...] = (1, 1), *, period: Any = None) -> None:
        super().__init__(period=period)
        if isinstance(shapes, (str, bytes)) or len(shapes) < 2:
            raise ParameterError(f"Product: parameter 'shapes' needs >= 2 sizes, got {shapes!r}")
        sizes = [check_size("Product", "shapes", s) for s in shapes]
        self.n = max(sizes)
        if any(s not in (1, self.n) for s in sizes):
            raise ParameterError(f"Product: parameter 'shapes' {tuple(sizes)} do not broadcast")
        self.factors = {f"u{i + 1}": s for i, s in enumerate(sizes)}

    def output(self, t: float, x: None, u: Any) -> np.ndarray:
        y = u[0] * u[1]
        for v in u[2:]:
            y = y * v
        return y if y.shape == (self.n,) else np.broadcast_to(y, (self.n,)).copy()

    # a twin: NumPy broadcasts a scalar factor and copies, CasADi repeats it (ca.repmat)
    def symbolic_output(self, t: Any, x: None, u: Any) -> Any:
        y = u[0] * u[1]  # CasADi's * is elementwise and broadcasts a 1x1, as NumPy's does
        for v in u[2:]:
            y = y * v
        return y if y.numel() == self.n else ca.repmat(y, self.n, 1)
