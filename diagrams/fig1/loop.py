"""The Fig. 1 loop closed around a separate controller: the controller of
`diagrams.fig1.builder.build_fig1_controller` (as a sub-diagram, or as the FMU that
`diagrams.export.export_fmu` made of it) and a robot block (native, or a plant FMU).

A co-simulation FMU exported by `diagrams.export` sees its inputs one base tick late
(docs/compiled.md, "Exporting an FMU"): at the communication point t it returns the
diagram's outputs at t computed with the inputs of the previous communication point.
`controller_loop(..., delay=T)` builds the native diagram with exactly these semantics (unit
delays of one base tick T on the measured q, q̇, starting from the robot's initial state),
which the FMU loop reproduces to rounding; `delay=None` closes the loop directly.

`LoopAnalysis` is `diagrams.fig1.analysis.Fig1Analysis` reading the controller's exposed
outputs (``controller.lam``, ``controller.phi_rr``, ...) and the robot's ``robot.q``,
``robot.qd``: the same numbers (t_finish, constraint intervals, ...) for a loop run.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any

import numpy as np

from blocks import UnitDelay
from blocks.core import Block

from ..diagram import Diagram
from .analysis import SIGNALS, Fig1Analysis
from .builder import CONTROLLER_OUTPUTS

__all__ = ["LoopAnalysis", "ServoLoopAnalysis", "controller_loop", "servo_loop"]


def controller_loop(controller: Block | Diagram, robot: Block, q0: Any,
                    delay: Fraction | float | None = None) -> Diagram:
    """``robot.q, robot.qd -> controller -> controller.tau -> robot.tau``.

    Parameters
    ----------
    controller : Block or Diagram
        Inputs ``q``, ``qd`` and outputs `CONTROLLER_OUTPUTS` (``tau`` first).
    robot : Block
        Input ``tau``, outputs ``q``, ``qd`` (a `blocks.robot.RobotPlant` or a plant FMU).
    q0 : array_like
        The robot's initial joint positions (the delays' initial q; q̇ starts at 0).
    delay : period, optional
        Put unit delays of this period on the measured q and q̇ (the exported FMU's
        semantics when it is the controller's base tick).

    Returns
    -------
    Diagram
        ``"loop"`` with blocks ``controller`` and ``robot`` (and ``delay_q``, ``delay_qd``).
    """
    if delay is None:
        return _closed(controller, robot, "tau")
    q0 = np.asarray(q0, float)
    d = Diagram("loop")
    d.add(controller=controller, robot=robot,
          delay_q=UnitDelay(n=q0.size, x0=q0, period=delay),
          delay_qd=UnitDelay(n=q0.size, period=delay))
    for s in ("q", "qd"):
        d.connect(f"robot.{s}", f"delay_{s}.u")
        d.connect(f"delay_{s}.y", f"controller.{s}")
    d.connect("controller.tau", "robot.tau")
    return d


def _closed(controller: Block | Diagram, robot: Block | Diagram, command: str) -> Diagram:
    """``robot.q, robot.qd -> controller -> controller.<command> -> robot.<command>``."""
    d = Diagram("loop")
    d.add(controller=controller, robot=robot)
    d.connect("robot.q", "controller.q")
    d.connect("robot.qd", "controller.qd")
    d.connect(f"controller.{command}", f"robot.{command}")
    return d


def servo_loop(controller: Block | Diagram, robot: Block | Diagram) -> Diagram:
    """``robot.q, robot.qd -> controller -> controller.qd_cmd -> robot.qd_cmd``: the Fig. 1
    loop cut where the pseudo-code sends q̇_d to the joint controllers.

    Parameters
    ----------
    controller : Block or Diagram
        ``build_fig1_controller(..., servo=False)`` or its FMU (exported with
        ``feedthrough=True`` and run by ``FMUBlock(..., feedthrough=True)``): inputs ``q``,
        ``qd``, outputs `ALGORITHM_OUTPUTS`.
    robot : Block or Diagram
        `build_fig1_servoed_robot` or its FMU: input ``qd_cmd``, outputs ``q``, ``qd``,
        ``tau``.
    """
    return _closed(controller, robot, "qd_cmd")


class LoopAnalysis(Fig1Analysis):
    """`Fig1Analysis` of a `controller_loop` run: each role's signal is the controller's
    exposed output of that name (``robot.q``, ``robot.qd`` for the robot's state)."""

    def name_of(self, role: str) -> str:
        if role in ("q", "qd"):
            return f"robot.{role}"
        if role in CONTROLLER_OUTPUTS:
            return f"controller.{role}"
        raise KeyError(f"LoopAnalysis: the controller does not expose {SIGNALS[role]!r} "
                       f"(role {role!r}); it exposes {list(CONTROLLER_OUTPUTS)}")


class ServoLoopAnalysis(LoopAnalysis):
    """`LoopAnalysis` of a `servo_loop` run: τ is the servoed robot's output."""

    def name_of(self, role: str) -> str:
        return "robot.tau" if role == "tau" else super().name_of(role)
