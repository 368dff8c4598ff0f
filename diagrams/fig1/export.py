"""What an exported Fig. 1 controller is made of: the controller diagram of
`build_fig1_controller` with a `diagrams.export.status.BoundStatus` behind each switching law,
the start values of its inputs, its tunable parameters, its status outputs and the units of
the ports whose blocks declare none: the arguments of `diagrams.export.export_fmu`
(docs/fmu.md, "Diagnostics of an exported controller").
"""

from __future__ import annotations

import re
from typing import Any, NamedTuple

import numpy as np

from ..diagram import Diagram
from ..export.status import add_bound_status
from .builder import Fig1Model

__all__ = ["CONTROLLER_TUNABLE", "ControllerExport", "FIG1_LAWS", "FIG1_UNITS",
           "SERVO_LOOP_CONNECTIONS", "controller_export", "servo_loop_ssp"]

#: What an exported controller lets a master tune between steps: the switching amplitudes
#: u_SMp, u_SMb of Section 7.3 (vi)-(vii) and the SAA limits ṗ_max, q̇_max of (v).
CONTROLLER_TUNABLE = ("pca.law.amplitude", "rrs.law.amplitude", "saa.law_w.pdot_max",
                      "saa.law_j.qdot_max")
#: The switching laws of Fig. 1 by role: the sub-diagram each is in.
FIG1_LAWS = {"pc": "pca", "rr": "rrs"}
#: The units of the controller's ports whose blocks declare none (pass-through and generic
#: blocks): the PCA acts on p (m; p*_ref = p_ref + f_PC, eq 18), the RRS on q̇ (rad/s;
#: q̇_d = J†ṗ_d + B (b_c + f_RR), eq 26), the SAA factors are dimensionless (eq 13). A law's
#: bound is on its action's amplitude, so in the action's unit.
FIG1_UNITS = {
    "q": "rad", "qd": "rad/s", "qd_cmd": "rad/s", "p_star": "m", "f_pc": "m", "u_pc": "m",
    "bound_pc": "m", "f_rr": "rad/s", "u_rr": "rad/s", "bound_rr": "rad/s", "b": "rad/s",
    "lam_dot": "rad/s", "f_w": "1", "f_j": "1", "u_w": "1", "u_j": "1", "status_pc": "1",
    "status_rr": "1", "exact_pc": "m", "exact_rr": "rad/s", "exact_feasible_pc": "1",
    "exact_feasible_rr": "1",
}


class ControllerExport(NamedTuple):
    """An exported controller's diagram and the `export_fmu` arguments that go with it."""

    diagram: Diagram
    input_start: dict[str, Any]
    tunable: tuple[str, ...]
    status: dict[str, dict[int, str]]
    units: dict[str, Any]

    def options(self) -> dict[str, Any]:
        """``input_start``, ``tunable``, ``status`` and ``units`` as keyword arguments of
        `diagrams.export.export_fmu`."""
        return {"input_start": self.input_start, "tunable": self.tunable,
                "status": self.status, "units": self.units}


def _constraint_unit(name: str) -> str:
    """The unit of σ of a spray-task RRS constraint (`blocks.constraints.spray`): a point's
    distance to a side plane (``p3e``) in m, a joint limit (``q2``) or the tool angle (``or``)
    in rad; "" for another constraint."""
    if re.fullmatch(r"p\d+[ef]", name):
        return "m"
    return "rad" if re.fullmatch(r"q\d+|or", name) else ""


def controller_export(model: Fig1Model, q0: Any, qd0: Any) -> ControllerExport:
    """The `ControllerExport` of ``model.diagram`` (a controller of `build_fig1_controller`,
    changed in place): outputs ``bound_pc``, ``bound_rr`` made finite and ``status_pc``,
    ``status_rr`` added (`add_bound_status`), the laws' exact bounds ``exact_pc``,
    ``exact_rr`` and their ``exact_feasible_pc``, ``exact_feasible_rr`` (1 feasible, 0 no
    amplitude holds, -1 unavailable: `blocks.constraints.exact.UNAVAILABLE`), inputs
    starting at q(0) = ``q0``, q̇(0) = ``qd0``, the tunable parameters `CONTROLLER_TUNABLE`,
    the units `FIG1_UNITS` and those of φ_RR (one per constraint of ``model.rrs_constraints``)."""
    status = add_bound_status(model.diagram, FIG1_LAWS)
    for role, sub in FIG1_LAWS.items():  # the exact bound (blocks.constraints.exact)
        model.diagram.expose_output(f"exact_{role}", f"{sub}.law.exact_bound")
        model.diagram.expose_output(f"exact_feasible_{role}", f"{sub}.law.exact_feasible")
    ports = {p.name for p in model.diagram.outputs} | {p.name for p in model.diagram.inputs}
    units = {k: v for k, v in FIG1_UNITS.items() if k in ports}
    units["phi_rr"] = [_constraint_unit(n) for n in model.rrs_constraints.names]
    return ControllerExport(model.diagram,
                            {"q": np.asarray(q0, float), "qd": np.asarray(qd0, float)},
                            CONTROLLER_TUNABLE, status, units)


#: The connections of `diagrams.fig1.loop.servo_loop`, as an SSP has them.
SERVO_LOOP_CONNECTIONS = (("robot.q", "controller.q"), ("robot.qd", "controller.qd"),
                          ("controller.qd_cmd", "robot.qd_cmd"))


def servo_loop_ssp(algorithm: ControllerExport, robot: Diagram, step: Any) -> dict[str, Any]:
    """What ``smcosim export-ssp`` packs for a case (`diagrams.ssp.cli`): the loop of
    `diagrams.fig1.loop.servo_loop` as two FMUs, the algorithm (``controller``) and the
    servoed robot (``robot``), both exported with direct feedthrough, and their connections.

    Returns
    -------
    dict
        ``name``, ``step``, ``components`` (name -> (diagram, `export_fmu` options)) and
        ``connections`` (`SERVO_LOOP_CONNECTIONS`).
    """
    return {"name": "servo_loop", "step": step,
            "components": {"controller": (algorithm.diagram,
                                          {**algorithm.options(), "feedthrough": True}),
                           "robot": (robot, {"dt": step, "feedthrough": True})},
            "connections": SERVO_LOOP_CONNECTIONS}
