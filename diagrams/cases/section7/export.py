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

from .params import Section7Params, build_section7_controller, section7_models

__all__ = ["CONTROLLER_STEP", "CONTROLLER_TUNABLE", "algorithm", "controller", "initial_state",
           "servoed_robot"]

#: The communication step of the exported controller: T_s of Section 7.3 (viii), s.
CONTROLLER_STEP = Section7Params.T_s
#: What the exported controller lets a master tune between steps: the switching amplitudes
#: u_SMp, u_SMb of Section 7.3 (vi)-(vii) and the SAA limits ṗ_max, q̇_max of (v).
CONTROLLER_TUNABLE = ("pca.law.amplitude", "rrs.law.amplitude", "saa.law_w.pdot_max",
                      "saa.law_j.qdot_max")


def initial_state(params: Section7Params | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The robot's q(0) (6: Section 7.3 (xiii), joint 6 at 0) and q̇(0) = 0."""
    p = params or Section7Params()
    return np.concatenate([np.asarray(p.q0, float), [0.0]]), np.zeros(6)


def controller(params: Section7Params | None = None
               ) -> tuple[Diagram, dict[str, Any], tuple[str, ...]]:
    """The Section 7 controller diagram, its input start values ``{"q": q0, "qd": 0}`` and
    its tunable parameters (`CONTROLLER_TUNABLE`)."""
    q0, qd0 = initial_state(params)
    return build_section7_controller(params).diagram, {"q": q0, "qd": qd0}, CONTROLLER_TUNABLE


def algorithm(params: Section7Params | None = None
              ) -> tuple[Diagram, dict[str, Any], tuple[str, ...]]:
    """The Section 7 controller cut where the pseudo-code sends q̇_d to the joint
    controllers (``build_fig1_controller(..., servo=False)``: output ``qd_cmd``), its input
    start values and tunable parameters; export it with ``feedthrough=True``."""
    q0, qd0 = initial_state(params)
    return (build_section7_controller(params, servo=False).diagram, {"q": q0, "qd": qd0},
            CONTROLLER_TUNABLE)


def servoed_robot(params: Section7Params | None = None) -> Diagram:
    """The PUMA-560 of Section 7 with its joint controllers (`build_fig1_servoed_robot`):
    input ``qd_cmd``, outputs ``q``, ``qd``, ``tau``; the other side of `algorithm`."""
    p = (params or Section7Params()).validate()
    task, _, _ = section7_models(p)
    return build_fig1_servoed_robot(p, task.chain, initial_state(p)[0])
