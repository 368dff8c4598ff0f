"""Unconnected inputs that hold their start values (docs/fmu.md, "Unconnected inputs").

A block may say what an input left unconnected holds (`blocks.core.Block.unconnected_input`):
an FMU block gives its input variables' start values, as every FMI master uses them. Such
an input is fed, in the flattened diagram, by a `StartValue` source named
``<block>__<port>_start`` and reported once per diagram with an `UnconnectedInputWarning`
naming every one; ``Diagram.strict_wiring = True`` refuses them as today's rule refuses
every unconnected input (`UnconnectedInputError`), which native blocks keep.
"""

from __future__ import annotations

import warnings
import weakref
from typing import Any

import casadi as ca
import numpy as np

from blocks.core import Block, Output

from .errors import UnconnectedInputError, UnconnectedInputWarning

__all__ = ["StartValue", "hold_start_values"]

#: The held inputs each diagram has reported (the warning comes once per diagram).
_REPORTED: weakref.WeakKeyDictionary[Any, set] = weakref.WeakKeyDictionary()


class StartValue(Block):
    """y = the start value an unconnected input holds (a continuous constant source)."""

    y = Output("shape", doc="the held start value")

    def __init__(self, value: Any) -> None:
        super().__init__(period=None)
        self.value = np.array(value, float).reshape(-1)
        self.shape = self.value.shape

    def output(self, t: float, x: None, u: list[np.ndarray]) -> np.ndarray:
        return self.value

    def symbolic_output(self, t: Any, x: None, u: list[Any]) -> Any:
        return ca.DM(self.value)


def hold_start_values(diagram: Any, blocks: dict[str, Block], missing: list[Any],
                      input_name: Any) -> dict[Any, tuple[str, Block]]:
    """For every unconnected leaf input in ``missing``: (source name, `StartValue`) where its
    block gives a start value, else an `UnconnectedInputError` naming every input without
    one (or every one, with ``diagram.strict_wiring``); warns once per diagram."""
    held, refused = {}, []
    for lp in missing:
        blk = blocks[lp.block]
        value = None if getattr(diagram, "strict_wiring", False) else \
            blk.unconnected_input(lp.port)
        if value is None:
            refused.append(input_name(lp))
        else:
            held[lp] = (f"{lp.block}__{lp.port}_start", StartValue(value))
    if refused:
        why = (" (strict_wiring refuses the FMU inputs that would hold their start values)"
               if getattr(diagram, "strict_wiring", False) else "")
        raise UnconnectedInputError(f"{diagram.name}: unconnected input(s): "
                                    f"{', '.join(refused)}{why}")
    reported = _REPORTED.setdefault(diagram, set())
    new = sorted(input_name(lp) for lp in held if lp not in reported)
    if new:
        reported.update(held)
        values = "; ".join(f"{input_name(lp)} = {np.round(src.value, 6).tolist()}"
                           for lp, (_, src) in sorted(held.items(), key=lambda kv: str(kv[0])))
        warnings.warn(f"{diagram.name}: unconnected input(s) {', '.join(new)} hold their "
                      f"start values ({values}), as an FMI master holds them; connect them, "
                      "or set strict_wiring = True on the diagram to refuse them",
                      UnconnectedInputWarning, stacklevel=4)
    return held
