"""The Panda case: the Section 7 study (parameters (i)-(xiii)) moved onto the Franka Panda.

``build_panda(PandaParams())`` is the Section 7 spray-painting task on the Panda read from its
URDF (`robot.panda`), wired by the same `diagrams.fig1.build_fig1`, with the constraint sets
of Section 7.1 (`blocks.constraints.spray`: the canvas planes, the side planes, joint limits
and tool angle) and the flower of eq (40). What changes, and why (docs/panda.md):

- the task: the spray gun's axis is joint 7's axis, so joint 7 is held (at 0) as the PUMA's
  joint 6 is; the task uses joints 1-6 for the 3 coordinates of p: n − m = 3 (the PUMA: 2);
- the tool: distances along the gun from the frame-7 origin: flange 0.107 m + the paper's
  0.144 m tool = 0.251 m to the nozzle, then the stand-off d_S = 0.25 m;
- the flower and the canvas planes c, d are moved by `shift` (x +0.15 m, z +0.75 m) to where
  the Panda reaches them with the gun horizontal; the y planes (a, b and the side planes e, f)
  and the flower's y are the paper's, so the canvas/side-plane geometry is the same;
- link end-points p_1..p_7: the origins of frames 1, 3, 4, 5, 7 (o2 = o1, o6 = o5), the flange
  and the nozzle: the vertices of the arm's polyline;
- the joint limits of the RRS (eq 38) and the joint speed limits of the SAA (eq 12) are the
  URDF's (`q_mid`, `dq_max`, `qdot_max` are derived from the chain, not typed);
- q(0) places p(0) at p_ref(0) − e_p(0) with the paper's e_p(0) and the gun horizontal
  (beta(0) = 0), found once by inverse kinematics (the test re-checks it);
- the switching amplitudes are chosen with the u+ bound check (docs/panda.md has the bounds).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from blocks import ParameterError
from blocks.constraints import ConstraintSet
from blocks.constraints.spray import canvas_constraints, spray_rrs_constraints
from blocks.robot.spray_task import SprayTask
from diagrams.fig1 import Fig1Model, PaperSchemeParams, build_fig1, check_number
from diagrams.fig1.builder import build_fig1_controller

from .robot import FLANGE, panda

__all__ = ["PandaParams", "build_panda", "build_panda_controller", "panda_models", "panda_task",
           "flower", "ENDPOINT_FRAMES", "N_TASK"]

#: Frames whose origins are the first link end-points (then the flange and the nozzle).
ENDPOINT_FRAMES = (1, 3, 4, 5, 7)
#: Task joints: 1-6 (joint 7, the gun axis, is held).
N_TASK = 6

_CHAIN = panda()
_LIMITS = _CHAIN.qlim[:N_TASK]


@dataclass
class PandaParams(PaperSchemeParams):
    """Section 7.3's parameters (i)-(xiii) with the Panda's values where the robot differs.

    Attributes (units: s, m, rad; the names are Section 7's, `Section7Params`)
    -------------------------------------------------------------------------
    T_s, T_R, K_dj, K_p, alpha_SA, pdot_max, lam_dot_d, alpha_PC, alpha_RR, lam_end,
    K_PC, K_RR_planes, K_RR_joints, K_RR_or, standoff, y_a, y_b, y_e, y_f, beta_max,
    e_p0 : the paper's values (Section 7.3).
    shift : the flower's (and the canvas planes') offset from eq (40), m.
    z_c, z_d : canvas planes c, d of eqs (34)-(35), moved by ``shift[2]``.
    wrist_to_nozzle : wrist (the frame-7 origin, joint 7's point on its axis) to the nozzle
        along the gun axis: flange 0.107 + tool 0.144, m (`blocks.robot.SprayTask`).
    p5_offset : the end-point before the nozzle, from the wrist along the gun axis: the
        flange, 0.107 m (docs/own_robot.md, "The tool").
    qdot_max : the URDF velocity limits of joints 1-6 (eq 12), rad/s.
    q_mid, dq_max : mid position and range of joints 1-6 from the URDF limits (eq 38).
    q0 : initial joints 1-6 (joint 7 held at 0), rad.
    u_SMp, u_SMb : switching amplitudes, chosen with the u+ bound check (docs/panda.md).
    friction, motor_inertia : off: the Panda model has neither (robot.py).
    """

    qdot_max: float | list[float] = field(
        default_factory=lambda: _CHAIN.qd_max[:N_TASK].tolist())
    u_SMp: float = 0.12
    u_SMb: float = 3.5
    wrist_to_nozzle: float = FLANGE + 0.144
    standoff: float = 0.25
    p5_offset: float = FLANGE
    shift: list[float] = field(default_factory=lambda: [0.15, 0.0, 0.75])
    y_a: float = 0.07
    y_b: float = -0.37
    z_c: float = 0.177 + 0.75
    z_d: float = -0.123 + 0.75
    y_e: float = 0.01
    y_f: float = -0.26
    beta_max: float = 0.5
    q_mid: list[float] = field(default_factory=lambda: _LIMITS.mean(axis=1).tolist())
    dq_max: list[float] = field(
        default_factory=lambda: (_LIMITS[:, 1] - _LIMITS[:, 0]).tolist())
    e_p0: list[float] = field(default_factory=lambda: [0.05, 0.1, -0.05])
    q0: list[float] = field(default_factory=lambda: [
        -0.0399372867, -0.113013142, -0.3371340185, -1.5295775657, 1.1804037567, 2.7345705117])
    friction: bool = False
    motor_inertia: bool = False

    _POSITIVE = PaperSchemeParams._POSITIVE + ("wrist_to_nozzle", "standoff", "beta_max")
    _FLAGS = PaperSchemeParams._FLAGS + ("friction", "motor_inertia")

    def validate(self, n: int | None = N_TASK) -> PandaParams:
        """Refuse bad values with a `ParameterError` naming the parameter."""
        super().validate(N_TASK)
        for name in ("y_a", "y_b", "z_c", "z_d", "y_e", "y_f", "p5_offset"):
            check_number("PandaParams", name, getattr(self, name), positive=False)
        for name, size in (("q_mid", N_TASK), ("dq_max", N_TASK), ("q0", N_TASK),
                           ("e_p0", 3), ("shift", 3)):
            arr = np.asarray(getattr(self, name))
            if arr.shape != (size,) or arr.dtype.kind not in "iuf" or not np.isfinite(arr).all():
                raise ParameterError(f"PandaParams: {name!r} must be {size} finite values, "
                                     f"got {getattr(self, name)!r}")
        return self


def flower(lam: ca.SX, shift: Sequence[float]) -> ca.SX:
    """The eight-petal flower of eq (40), moved by ``shift`` (m)."""
    r = 0.255 * ca.sin(4 * lam)
    return ca.vertcat(0.7818 + shift[0], -0.1501 + shift[1] + r * ca.cos(lam - np.pi / 8),
                      0.0266 + shift[2] + r * ca.sin(lam - np.pi / 8))


def panda_task(p: PandaParams, chain=None) -> SprayTask:
    """The spray task on the Panda: joints 1-6, gun along joint 7's axis."""
    return SprayTask(chain if chain is not None else panda(friction=p.friction,
                                                           motor_inertia=p.motor_inertia),
                     tool_to_point=p.wrist_to_nozzle + p.standoff,
                     wrist_to_nozzle=p.wrist_to_nozzle, p5_offset=p.p5_offset,
                     endpoint_frames=ENDPOINT_FRAMES)


def panda_models(p: PandaParams) -> tuple[SprayTask, ConstraintSet, ConstraintSet, Any]:
    """The Panda spray task, its PCA and RRS constraint sets and its path (``lam -> p_ref``)
    for ``p``: what `build_panda` and `build_panda_controller` wire."""
    task = panda_task(p)
    pca_set = canvas_constraints(ca.SX.sym("p_ref_star", 3), p.y_a, p.y_b, p.z_c, p.z_d,
                                 p.K_PC)
    rrs_set = spray_rrs_constraints(task.q, task.endpoints, task.beta, p.y_e, p.y_f,
                                    p.K_RR_planes, p.q_mid, p.dq_max, p.K_RR_joints,
                                    p.beta_max, p.K_RR_or)
    shift = [float(v) for v in p.shift]
    return task, pca_set, rrs_set, lambda lam: flower(lam, shift)


def build_panda(params: PandaParams | None = None, plant: object = "native") -> Fig1Model:
    """Build the Fig. 1 diagram of the Panda case (see the module docstring)."""
    p = (params or PandaParams()).validate()
    task, pca_set, rrs_set, path = panda_models(p)
    q0 = np.concatenate([np.asarray(p.q0, float), [0.0]])
    return build_fig1(p, task, pca_set, rrs_set, path, q0, plant=plant)


def build_panda_controller(params: PandaParams | None = None, *,
                           servo: bool = True) -> Fig1Model:
    """The Panda controller: `build_panda` without the robot (inputs ``q``, ``qd``, 7 each;
    `diagrams.fig1.builder.build_fig1_controller`), what an exported Panda controller FMU
    holds; ``servo=False`` leaves the joint controllers out too (output ``qd_cmd``)."""
    p = (params or PandaParams()).validate()
    task, pca_set, rrs_set, path = panda_models(p)
    return build_fig1_controller(p, task, pca_set, rrs_set, path, servo=servo)
