"""Wrap a Python callable as a block with declared ports."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from ..core import Block, Inputs, Outputs, ParameterError, check_callable, check_flag, check_size
from ..symbolic import column, traced

__all__ = ["FunctionBlock"]


class FunctionBlock(Block):
    """y1, y2, ... = fn(t, u1, u2, ...), with named, sized ports.

    Parameters
    ----------
    fn : callable
        ``fn(t, *inputs)`` returning one array (one output) or a tuple.
    inputs, outputs : dict[str, int]
        Port names and sizes, in call/return order.
    feedthrough : bool
        Whether the outputs depend on the current inputs (True unless ``fn`` ignores them).
    period : optional, keyword-only
        Sample period (None: continuous, evaluated at every tick and integration stage).

    Examples
    --------
    >>> f = FunctionBlock(lambda t, a, b: a + b, inputs={"a": 3, "b": 3}, outputs={"s": 3})
    """

    u = Inputs("input_sizes", doc="the arguments of fn, as named in 'inputs'")
    y = Outputs("output_sizes", feedthrough="feedthrough", doc="what fn returns, as named")

    def __init__(
        self,
        fn: Callable[..., Any],
        inputs: Mapping[str, int],
        outputs: Mapping[str, int],
        feedthrough: bool = True,
        *,
        period: Any = None,
    ) -> None:
        super().__init__(period=period)
        self.fn = check_callable("FunctionBlock", "fn", fn)
        for what, ports in (("inputs", inputs), ("outputs", outputs)):
            if not isinstance(ports, Mapping):
                raise ParameterError(f"FunctionBlock: parameter {what!r} must be a dict "
                                     f"name -> size, got {ports!r}")
        if not outputs:
            raise ParameterError("FunctionBlock: parameter 'outputs' needs at least one output")
        self.input_sizes = {k: check_size("FunctionBlock", f"inputs[{k!r}]", n)
                            for k, n in inputs.items()}
        self.output_sizes = {k: check_size("FunctionBlock", f"outputs[{k!r}]", n)
                             for k, n in outputs.items()}
        self.feedthrough = check_flag("FunctionBlock", "feedthrough", feedthrough)
        self._sizes = tuple(self.output_sizes.values())

    def output(self, t: float, x: None, u: Any) -> Any:
        y = self.fn(t, *u)
        if len(self._sizes) == 1:
            return np.asarray(y, float).reshape(self._sizes[0])
        return tuple(np.asarray(v, float).reshape(n)
                     for v, n in zip(y, self._sizes, strict=True))

    # a twin: the user's fn, called with symbols (and its failure to trace named)
    def symbolic_output(self, t: Any, x: None, u: Any) -> Any:
        y = traced(self, "fn", self.fn, t, *u)
        ys = (y,) if len(self._sizes) == 1 else tuple(y)
        return tuple(column(v, n, f"block {self.name!r} output {p.name!r}")
                     for v, n, p in zip(ys, self._sizes, self.outputs, strict=True))
