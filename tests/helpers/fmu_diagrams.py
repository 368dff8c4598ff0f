"""Diagrams the FMU-export tests export (``smcosim export-fmu --diagram
tests.helpers.fmu_diagrams:pd_controller``)."""

from __future__ import annotations

import numpy as np

from blocks import FunctionBlock, TimeFunction, ZeroOrderHold
from diagrams import Diagram

__all__ = ["BASE", "pd_controller"]

#: The base tick of `pd_controller`, s.
BASE = 0.0005


def pd_controller() -> Diagram:
    """Inputs x (position, speed), outputs u (the force) and r (the reference)."""
    d = Diagram("pd")
    d.add(sensor=ZeroOrderHold(2, period=0.005),
          law=FunctionBlock(lambda t, xs, r: -20 * (xs[0] - r[0]) - 5 * xs[1],
                            inputs={"xs": 2, "r": 1}, outputs={"u": 1}, period=BASE),
          ref=TimeFunction(np.sin, period=BASE))
    d.connect("sensor.y", "law.xs")
    d.connect("ref.y", "law.r")
    d.expose_input("x", "sensor.u")
    d.expose_output("u", "law.u")
    d.expose_output("r", "ref.y")
    return d
