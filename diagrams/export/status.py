"""Status outputs of an exported controller: a diagnostic is reported, never passed on as a
non-finite output (docs/fmu.md, "Diagnostics of an exported controller").

A switching law's ``bound`` (the amplitude bound of eqs 22-23 / 30-31) is a diagnostic: it is
undefined where transversality fails (NaN in the interpreted laws, 0 with ``transversal`` 0 in
their compiled form) and infinite where the compiled form has no closed form (three or more
active constraints up to the rank, docs/compiled.md). `BoundStatus` turns (bound,
transversal, gain) into a finite ``value`` (the bound where it is a number, else 0) and a
``status`` code (`BOUND_STATUS`); `add_bound_status` puts one behind each law of a diagram and
exposes both, so an exported FMU reports the condition through its ``status_<role>`` output
and a warning in the FMI logger (the wrapper logs the status codes' changes:
`export_fmu(..., status=...)`), and its control outputs go on.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import casadi as ca
import numpy as np

from blocks.core import Block, Input, Output

from ..diagram import Diagram

__all__ = ["BOUND_STATUS", "BoundStatus", "add_bound_status"]

#: The codes of a `BoundStatus` ``status`` output and what each means.
BOUND_STATUS = {
    0: "sliding condition met (the gain is at or above the bound, or no constraint is active)",
    1: "the bound is above the gain (the sufficient condition for the sliding regime fails)",
    2: "transversality fails: the bound is undefined (the active gradients are dependent)",
    3: "the bound is infinite: no closed form for this many active constraints in compiled "
       "form",
}


class BoundStatus(Block):
    """(bound, transversal, gain) of a switching law -> (finite bound, status code).

    ``status`` (`BOUND_STATUS`): 3 if the bound is infinite, else 2 if transversality fails
    (``transversal`` < 0.5, or a NaN bound), else 1 if bound > gain, else 0; ``value`` is the
    bound where it is a finite number, else 0 (its status says why).

    Parameters
    ----------
    period : period, keyword-only
        The law's period (the block is due when the law is).
    """

    bound = Input(1, doc="amplitude bound of the law (eq 22-23 or 30-31)")
    transversal = Input(1, doc="1 if the active gradients are transversal, else 0")
    gain = Input(1, doc="the amplitude applied at this tick")
    value = Output(1, feedthrough=True, doc="the bound where finite, else 0")
    status = Output(1, feedthrough=True, doc="BOUND_STATUS code")

    def __init__(self, *, period: Any = None) -> None:
        super().__init__(period=period)

    def output(self, t: float, x: None, u: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        b, trans, gain = (float(v[0]) for v in u)
        if np.isinf(b):
            code = 3
        elif not trans >= 0.5 or np.isnan(b):
            code = 2
        else:
            code = 1 if b > gain else 0
        return np.array([b if np.isfinite(b) else 0.0]), np.array([float(code)])

    def symbolic_output(self, t: Any, x: None, u: list[Any]) -> tuple[Any, Any]:
        b, trans, gain = u
        # NaN and inf made finite first (C's fmin/fmax drop a NaN), so that no branch of an
        # if_else carries one; b != b would be simplified away by CasADi
        big = float(np.finfo(float).max)
        clean = ca.fmax(ca.fmin(b, big), -big)
        finite, infinite = ca.fabs(b) < np.inf, ca.fabs(b) == np.inf
        undefined = ca.logic_or(ca.logic_not(trans >= 0.5),
                                ca.logic_not(ca.logic_or(finite, infinite)))
        code = ca.if_else(infinite, 3.0, ca.if_else(undefined, 2.0,
                                                    ca.if_else(clean > gain, 1.0, 0.0)))
        return ca.if_else(finite, clean, 0.0), code


def add_bound_status(diagram: Diagram, laws: Mapping[str, str]) -> dict[str, dict[int, str]]:
    """Put a `BoundStatus` behind each switching law of ``diagram`` (changed in place).

    Parameters
    ----------
    diagram : Diagram
        Exposes ``bound_<role>`` for each role of ``laws``.
    laws : mapping
        role -> the sub-diagram holding the law (``{"pc": "pca", "rr": "rrs"}``): its outputs
        ``bound`` and ``transversal`` and its block ``law`` (output ``gain``).

    Returns
    -------
    dict
        ``status_<role>`` -> `BOUND_STATUS`: the status outputs, for
        ``export_fmu(..., status=...)``. ``bound_<role>`` is then the finite value and
        ``status_<role>`` the code.
    """
    out = {}
    for role, sub in laws.items():
        law = diagram.blocks[sub].blocks["law"]
        name = f"status_{role}"
        diagram.add(BoundStatus(period=law.period), name=name)
        diagram.connect(f"{sub}.bound", f"{name}.bound")
        diagram.connect(f"{sub}.transversal", f"{name}.transversal")
        diagram.connect(f"{sub}.law.gain", f"{name}.gain")
        diagram.expose_output(f"bound_{role}", f"{name}.value")
        diagram.expose_output(name, f"{name}.status")
        out[name] = dict(BOUND_STATUS)
    return out
