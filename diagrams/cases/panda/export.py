"""The Panda controller as an FMU: the diagrams an exported Panda controller holds.

`controller` gives the Fig. 1 controller of the Panda case (`build_panda_controller`: every
box but the robot; inputs ``q``, ``qd`` of the 7 joints, outputs ``tau`` and the analysis'
signals) with the start values of its inputs (the Panda's q(0), joint 7 at 0); `algorithm`
the same cut before the joint controllers (output ``qd_cmd``); `CONTROLLER_STEP` is the
communication step, T_s. The plant FMU on the other side is
``fmus.build_chain_fmu(path, panda())``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from diagrams.diagram import Diagram
from diagrams.fig1.builder import build_fig1_servoed_robot
from diagrams.fig1.export import ControllerExport, controller_export, servo_loop_ssp

from .params import PandaParams, build_panda_controller, panda_task

__all__ = ["CONTROLLER_STEP", "algorithm", "controller", "initial_state", "servoed_robot",
           "ssp_loop"]

#: The communication step of the exported Panda controller: T_s, s.
CONTROLLER_STEP = PandaParams.T_s


def initial_state(params: PandaParams | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The Panda's q(0) (7: joints 1-6 of `PandaParams.q0`, joint 7 at 0) and q̇(0) = 0."""
    p = params or PandaParams()
    return np.concatenate([np.asarray(p.q0, float), [0.0]]), np.zeros(7)


def controller(params: PandaParams | None = None, *, servo: bool = True
               ) -> ControllerExport:
    """The Panda controller diagram (``servo=False``: without the joint controllers), its
    input start values ``{"q": q0, "qd": 0}``, tunable parameters and status outputs
    (`diagrams.fig1.export.controller_export`)."""
    return controller_export(build_panda_controller(params, servo=servo),
                             *initial_state(params))


def algorithm(params: PandaParams | None = None
              ) -> ControllerExport:
    """`controller` without the joint controllers (output ``qd_cmd``)."""
    return controller(params, servo=False)


def servoed_robot(params: PandaParams | None = None) -> Diagram:
    """The Panda with its joint controllers (`build_fig1_servoed_robot`): input ``qd_cmd``,
    outputs ``q``, ``qd``, ``tau``; the other side of `algorithm`."""
    p = (params or PandaParams()).validate()
    return build_fig1_servoed_robot(p, panda_task(p).chain, initial_state(p)[0])


def ssp_loop(params: PandaParams | None = None) -> dict[str, Any]:
    """``smcosim export-ssp --case panda``: the loop of `algorithm` and `servoed_robot`."""
    return servo_loop_ssp(algorithm(params), servoed_robot(params), CONTROLLER_STEP)
