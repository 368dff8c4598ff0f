"""The Section 7.3 parameters (i)-(xiii) and the Section 7 Fig. 1 diagram built from them.

``build_section7(Section7Params())`` returns the diagram of the spray-painting case study: the
PUMA-560 (`puma560`), the spray task, the flower path of eq (40), the canvas (eqs 32-35) and
RRS (eqs 36-39) constraint sets, wired by the generic `diagrams.fig1.build_fig1`. Every value
of Section 7.3 is a field of `Section7Params` and can be overridden; `validate` refuses bad
values, naming them, before anything is built.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from blocks import ParameterError
from blocks.constraints.constraint import ConstraintSet
from blocks.robot.rne import COULOMB_SMOOTHING
from blocks.robot.spray_task import SprayTask
from diagrams.fig1.builder import (
    Fig1Model,
    build_fig1,
    build_fig1_controller,
    check_constraint_set,
)
from diagrams.fig1.params import PaperSchemeParams, check_number, check_values

from .constraints import (
    CANVAS,
    DQ_MAX,
    Q_MID,
    SIDE_PLANES,
    pca_canvas,
    rrs_constraints,
)
from .path import flower_path
from .puma560 import puma560

__all__ = ["Section7Params", "build_section7", "build_section7_controller", "section7_models"]


@dataclass
class Section7Params(PaperSchemeParams):
    """Parameters of the Section 7 case study; defaults are Section 7.3 (i)-(xiii).

    Attributes (units: s, m, rad)
    -----------------------------
    T_s : algorithms' sampling period (viii), 0.5 ms.
    T_R : robot sampling period of sensors and joint-controller inputs (i), 5 ms.
    K_dj : joint-controller gain (i), 1/s.
    joint_controller_period : None = continuous servo reading the robot's own state (our
        choice, docs/case_study.md); a number = a discrete controller at that period.
    K_p : kinematic position gain (iii), 1/s.
    K_PC, K_RR_planes, K_RR_joints, K_RR_or : approaching parameters (iv), s.
    alpha_SA, pdot_max, qdot_max, lam_dot_d : SAA (v).
    alpha_PC, u_SMp : PCA filter cutoff and switching amplitude (vi).
    alpha_RR, u_SMb : RRS filter cutoff and switching amplitude (vii).
    wrist_to_nozzle, standoff : tool geometry (ix), along the tool axis: wrist centre
        (o4 = o5 = o6) to the nozzle, 0.056 flange + 0.144 tool; nozzle to p, d_S.
    p5_offset : where p_5 of eqs (36)-(37) sits on the tool axis from the wrist centre
        (0: the DH origin o5 = o4; footnote 7 suggests a point towards p_6;
        docs/own_robot.md, "The tool").
    y_a, y_b, z_c, z_d : canvas planes (x).
    y_e, y_f, beta_max : side planes and tool angle limit (xi).
    q_mid, dq_max : joint limits (xii).
    e_p0, q0 : initial error and configuration (xiii); e_p0 is implied by q0 and checked
        against it: p_ref(0) − p(q0) within `E_P0_TOL` (None: not checked).
    lam_end : stop when λ reaches it (2π).
    friction, motor_inertia : dynamics options of the robot model (RTB 7.1 includes both).
    coulomb_smoothing : ε of the smooth Coulomb friction, rad/s (docs/choices.md, "Friction
        at rest"); None: the toolbox's exact step.
    b_c : classical performance vector (ii), zero.
    check_bounds : evaluate the u+ lower bounds of eqs (22)-(23) and (30)-(31) every tick.
    """

    wrist_to_nozzle: float = 0.2
    standoff: float = 0.25
    p5_offset: float = 0.0
    y_a: float = CANVAS["y_a"]
    y_b: float = CANVAS["y_b"]
    z_c: float = CANVAS["z_c"]
    z_d: float = CANVAS["z_d"]
    y_e: float = SIDE_PLANES["y_e"]
    y_f: float = SIDE_PLANES["y_f"]
    beta_max: float = SIDE_PLANES["beta_max"]
    q_mid: list[float] = field(default_factory=lambda: list(Q_MID))
    dq_max: list[float] = field(default_factory=lambda: list(DQ_MAX))
    e_p0: list[float] | None = field(default_factory=lambda: [0.05, 0.1, -0.05])
    q0: list[float] = field(default_factory=lambda: [-0.316, 1.368, -3.821, -0.401, 0.923])
    friction: bool = True
    motor_inertia: bool = True
    coulomb_smoothing: float | None = COULOMB_SMOOTHING

    _POSITIVE = PaperSchemeParams._POSITIVE + ("wrist_to_nozzle", "standoff", "beta_max")
    _FLAGS = PaperSchemeParams._FLAGS + ("friction", "motor_inertia")
    #: Largest tool lengths we accept, m: the PUMA-560 reaches about 0.9 m from the shoulder;
    #: a longer tool or stand-off is a typo (e.g. mm for m), not a spray gun.
    _TOOL_MAX = {"wrist_to_nozzle": 1.0, "standoff": 1.0}
    #: How far e_p0 may differ from p_ref(0) − p(q0), m (q0 is given to 1 mrad: ~0.5 mm).
    E_P0_TOL = 1e-3

    def validate(self, n: int | None = 5) -> Section7Params:
        """Refuse bad values with a `ParameterError` naming the parameter (see `SchemeParams`)."""
        super().validate(5)
        for name in ("y_a", "y_b", "z_c", "z_d", "y_e", "y_f", "p5_offset"):
            check_number("Section7Params", name, getattr(self, name), positive=False)
        if self.coulomb_smoothing is not None:
            check_number("Section7Params", "coulomb_smoothing", self.coulomb_smoothing)
        for name, top in self._TOOL_MAX.items():
            if getattr(self, name) > top:
                raise ParameterError(f"Section7Params: {name!r} must be at most {top} m (a "
                                     f"tool on the PUMA-560), got {getattr(self, name)!r}")
        for name, size in (("q_mid", 5), ("dq_max", 5), ("q0", 5), ("e_p0", 3)):
            value = getattr(self, name)
            if name == "e_p0" and value is None:
                continue
            arr = check_values("Section7Params", name, value)
            if arr.shape != (size,) or not np.isfinite(arr).all():
                raise ParameterError(f"Section7Params: {name!r} must be {size} finite values, "
                                     f"got {value!r}")
        return self


def build_section7(
    params: Section7Params | None = None,
    plant: Any = "native",
    pca_constraints: Callable[[ConstraintSet], ConstraintSet] | None = None,
    rrs_constraints_of: Callable[[SprayTask, ConstraintSet], ConstraintSet] | None = None,
) -> Fig1Model:
    """Build the Fig. 1 diagram of the Section 7 case study.

    Parameters
    ----------
    params : Section7Params, optional
        Section 7.3 by default.
    plant : "native", "fmu", an FMU path, or a Block
        The robot (see `diagrams.fig1.build_fig1`): "fmu" is the PUMA-560 plant FMU built on
        the fly (`fmus.plant`).
    pca_constraints : callable, optional
        ``f(default) -> ConstraintSet`` on p (3): the workspace constraints of the PCA. It gets
        the Section 7 canvas set (eqs 32-35) and may return it extended (e.g.
        ``ConstraintSet(default.constraints + (sphere,), default.x)``) or replaced.
    rrs_constraints_of : callable, optional
        ``f(task, default) -> ConstraintSet`` on q (5): the C-space constraints of the RRS,
        given the `SprayTask` (its symbolic ``q``, ``p``, ``endpoints``, ``beta``) and the
        Section 7 set (eqs 36-39).

    Returns
    -------
    Fig1Model
        The diagram and the models used (``params`` is this `Section7Params`).
    """
    p = (params or Section7Params()).validate()
    task, pca_set, rrs_set = section7_models(p)
    if pca_constraints is not None:
        pca_set = check_constraint_set(pca_constraints(pca_set), 3, "pca_constraints")
    if rrs_constraints_of is not None:
        rrs_set = check_constraint_set(rrs_constraints_of(task, rrs_set), 5,
                                       "rrs_constraints_of")
    model = build_fig1(p, task, pca_set, rrs_set, flower_path,
                       np.concatenate([np.asarray(p.q0, float), [0.0]]), plant=plant)
    _check_initial_error(p, model)
    return model


def build_section7_controller(params: Section7Params | None = None, *,
                              servo: bool = True) -> Fig1Model:
    """The Section 7 controller: the Fig. 1 diagram of `build_section7` without the robot,
    inputs ``q``, ``qd`` (6 each), outputs ``tau`` (6) and the analysis' signals
    (`diagrams.fig1.builder.build_fig1_controller`); what ``smcosim export-fmu`` exports.
    ``servo=False`` leaves the joint controllers out too (output ``qd_cmd``).
    """
    p = (params or Section7Params()).validate()
    task, pca_set, rrs_set = section7_models(p)
    return build_fig1_controller(p, task, pca_set, rrs_set, flower_path, servo=servo)


def _check_initial_error(p: Section7Params, model: Fig1Model) -> None:
    """Section 7.3 (xiii): e_p(0) = p_ref(0) − p(q0); refuse an ``e_p0`` that q0 contradicts."""
    if p.e_p0 is None:
        return
    p0 = np.asarray(model.task.compile().kinematics(np.asarray(p.q0, float))[0]).ravel()
    implied = model.path.v(0.0) - p0
    if np.abs(implied - np.asarray(p.e_p0, float)).max() > p.E_P0_TOL:
        raise ParameterError(
            f"Section7Params: 'e_p0' = {list(p.e_p0)} m does not match q0: p_ref(0) − p(q0) = "
            f"{np.round(implied, 4).tolist()} m (set e_p0 to that, or to None not to check)")


def section7_models(p: Section7Params) -> tuple[SprayTask, ConstraintSet, ConstraintSet]:
    """The PUMA-560 spray task and the Section 7.1 PCA and RRS constraint sets for ``p``
    (what `build_section7` wires; built once and reused by studies that vary only gains)."""
    chain = puma560(friction=p.friction, motor_inertia=p.motor_inertia,
                    coulomb_smoothing=p.coulomb_smoothing)
    try:
        task = SprayTask(chain, tool_to_point=p.wrist_to_nozzle + p.standoff,
                         wrist_to_nozzle=p.wrist_to_nozzle, p5_offset=p.p5_offset)
    except ValueError as exc:
        raise ParameterError(f"Section7Params: {exc}") from exc
    pca_set = pca_canvas(y_a=p.y_a, y_b=p.y_b, z_c=p.z_c, z_d=p.z_d, K_PC=p.K_PC)
    rrs_set = rrs_constraints(task.q, task.endpoints, task.beta, y_e=p.y_e, y_f=p.y_f,
                              K_planes=p.K_RR_planes, q_mid=p.q_mid, dq_max=p.dq_max,
                              K_joints=p.K_RR_joints, beta_max=p.beta_max, K_or=p.K_RR_or)
    return task, pca_set, rrs_set
