"""A scope: record chosen signals, decimated, under names of your choice.

Results already log every output of every block at its own rate. A `Scope` is for the
other case: a long run where only a few signals matter, or matter only every so often. It
samples its inputs every ``period`` and outputs them unchanged under the names given, so
``Simulator(d, log=scope_log(d))`` logs only what the diagram's scopes record, at their
rates, and ``results["scope.position"]`` reads one back.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..core import Block, Inputs, Outputs, ParameterError, check_size
from ..xp import NUMPY, Namespace, symbolic

__all__ = ["Scope", "scope_log"]


class Scope(Block):
    """Record the input signals every ``period``: outputs named like the inputs, equal to them.

    Parameters
    ----------
    signals : dict[str, int]
        Name and size of each recorded signal; each is an input and an output of that name.
    period : float, keyword-only
        Recording interval, s (a multiple of the sources' periods decimates them).
    """

    u = Inputs("signals", doc="one input per recorded signal, named as in 'signals'")
    y = Outputs("signals", feedthrough=True, doc="the recorded samples, same names")

    def __init__(self, signals: Mapping[str, int], *, period: Any) -> None:
        super().__init__(period=period)
        if not isinstance(signals, Mapping) or not signals:
            raise ParameterError(f"Scope: parameter 'signals' must be a non-empty dict "
                                 f"name -> size, got {signals!r}")
        self.signals = {k: check_size("Scope", f"signals[{k!r}]", v) for k, v in signals.items()}

    def output(self, t: float, x: None, u: Any, xp: Namespace = NUMPY) -> Any:
        return xp.copy(u[0]) if len(u) == 1 else tuple(xp.copy(v) for v in u)

    symbolic_output = symbolic(output)


def scope_log(diagram: Any) -> list[str]:
    """The ``log=`` list of a `diagrams.Simulator` that logs only the diagram's scopes.

    Parameters
    ----------
    diagram : diagrams.Diagram
        A diagram (sub-diagrams included: scopes inside them are found by their flat name).
    """
    out: list[str] = []

    def visit(d: Any, prefix: str) -> None:
        for name, blk in d.blocks.items():
            if isinstance(blk, Scope):
                out.extend(f"{prefix}{name}.{s}" for s in blk.signals)
            elif hasattr(blk, "blocks"):
                visit(blk, f"{prefix}{name}.")

    visit(diagram, "")
    if not out:
        raise ParameterError(f"scope_log: diagram {getattr(diagram, 'name', diagram)!r} "
                             "has no Scope block")
    return out
