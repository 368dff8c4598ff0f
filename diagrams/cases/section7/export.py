"""The Section 7 controller as an FMU: what ``smcosim export-fmu`` exports by default.

`controller` gives the Fig. 1 controller of the case study (`build_section7_controller`: every
box but the robot; inputs ``q``, ``qd``, outputs ``tau`` and the analysis' signals) with the
start values of its inputs (the robot's initial state of Section 7.3 (xiii)); `CONTROLLER_STEP`
is its communication step, the algorithms' period T_s (the base tick). docs/compiled.md
("Exporting an FMU") says why the step is T_s and what the closed loop with the PUMA-560 FMU
reproduces.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from diagrams.diagram import Diagram
from diagrams.fig1.builder import build_fig1_servoed_robot
from diagrams.fig1.export import (
    CONTROLLER_TUNABLE,
    ControllerExport,
    controller_export,
    servo_loop_ssp,
)

from .params import Section7Params, build_section7_controller, section7_models

__all__ = ["CONTROLLER_STEP", "CONTROLLER_TUNABLE", "algorithm", "controller", "initial_state",
           "servoed_robot", "ssp_loop"]

#: The communication step of the exported controller: T_s of Section 7.3 (viii), s.
CONTROLLER_STEP = Section7Params.T_s


def initial_state(params: Section7Params | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The robot's q(0) (6: Section 7.3 (xiii), joint 6 at 0) and q̇(0) = 0."""
    p = params or Section7Params()
    return np.concatenate([np.asarray(p.q0, float), [0.0]]), np.zeros(6)


def controller(params: Section7Params | None = None
               ) -> ControllerExport:
    """The Section 7 controller diagram, its input start values ``{"q": q0, "qd": 0}``, its
    tunable parameters (`CONTROLLER_TUNABLE`) and its status outputs ``status_pc``,
    ``status_rr`` (`diagrams.fig1.export.controller_export`)."""
    return controller_export(build_section7_controller(params), *initial_state(params))


def algorithm(params: Section7Params | None = None
              ) -> ControllerExport:
    """The Section 7 controller cut where the pseudo-code sends q̇_d to the joint
    controllers (``build_fig1_controller(..., servo=False)``: output ``qd_cmd``), as
    `controller`; export it with ``feedthrough=True``."""
    return controller_export(build_section7_controller(params, servo=False),
                             *initial_state(params))


def servoed_robot(params: Section7Params | None = None) -> Diagram:
    """The PUMA-560 of Section 7 with its joint controllers (`build_fig1_servoed_robot`):
    input ``qd_cmd``, outputs ``q``, ``qd``, ``tau``; the other side of `algorithm`."""
    p = (params or Section7Params()).validate()
    task, _, _ = section7_models(p)
    return build_fig1_servoed_robot(p, task.chain, initial_state(p)[0])


def ssp_loop(params: Section7Params | None = None) -> dict[str, Any]:
    """``smcosim export-ssp --case section7``: the loop of `algorithm` and `servoed_robot`
    (`diagrams.fig1.export.servo_loop_ssp`)."""
    return servo_loop_ssp(algorithm(params), servoed_robot(params), CONTROLLER_STEP)
