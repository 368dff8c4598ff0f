"""The paper's Fig. 1 loop, with its sub-diagrams Figs 2-4, and the Section 7.3 parameters.

``build_fig1(Fig1Params())`` returns the diagram of the spray-painting case study: the
algorithms at T_s = 0.5 ms, the sensors and the joint controllers' input sampled at
T_R = 5 ms, the PUMA-560 continuous. Every value of Section 7.3 (i)-(xiii) is a field of
`Fig1Params` and can be overridden; `Fig1Params.validate` refuses bad values, naming them,
before anything is built.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, fields
from typing import Any

import numpy as np

from blocks import (
    ButterworthLowPass2,
    Constant,
    DiscreteDerivative,
    FirstOrderLowPass,
    Gain,
    ParameterError,
    Product,
    Sum,
    UnitDelay,
    ZeroOrderHold,
)
from blocks.constraints.constraint import ConstraintSet
from blocks.constraints.section7 import pca_canvas, rrs_constraints
from blocks.core import Block, as_period
from blocks.robot.plant import InverseDynamicsJointController, RobotPlant
from blocks.robot.puma560 import puma560
from blocks.robot.spray_task import SprayTask
from blocks.scheme import (
    JointSpeedLaw,
    KinematicController,
    MotionParameter,
    NullSpace,
    PathGenerator,
    PCASwitchingLaw,
    RedundancyResolution,
    RRSSwitchingLaw,
    WorkspaceSpeedLaw,
    flower_path,
)

from .diagram import Diagram

__all__ = [
    "Fig1Params",
    "Fig1Model",
    "build_fig1",
    "speed_autoregulation",
    "path_conditioning",
    "redundancy_supervisor",
]


@dataclass
class Fig1Params:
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
    wrist_to_nozzle, standoff : tool geometry (ix): 0.056 flange + 0.144 tool; d_S.
    p5_offset : where p_5 of eqs (36)-(37) sits on the tool axis from the wrist centre
        (0: the DH origin o5 = o4, DESIGN.md; footnote 7 suggests a point towards p_6).
    y_a, y_b, z_c, z_d : canvas planes (x).
    y_e, y_f, beta_max : side planes and tool angle limit (xi).
    q_mid, dq_max : joint limits (xii).
    e_p0, q0 : initial error and configuration (xiii); e_p0 is implied by q0 and only checked.
    lam_end : stop when λ reaches it (2π).
    friction, motor_inertia : dynamics options of the robot model (RTB 7.1 includes both).
    b_c : classical performance vector (ii), zero.
    check_bounds : evaluate the u+ lower bounds of eqs (22)-(23) and (30)-(31) every tick.
    """

    T_s: float = 0.0005
    T_R: float = 0.005
    K_dj: float = 100.0
    joint_controller_period: float | None = None
    K_p: float = 20.0
    K_PC: float = 0.03
    K_RR_planes: float = 0.1
    K_RR_joints: float = 0.1
    K_RR_or: float = 0.03
    alpha_SA: float = 20.0
    pdot_max: float = 0.6
    qdot_max: float | list[float] = 1.0
    lam_dot_d: float = 1.0
    alpha_PC: float = 20.0
    u_SMp: float = 0.15
    alpha_RR: float = 20.0
    u_SMb: float = 5.0
    wrist_to_nozzle: float = 0.2
    standoff: float = 0.25
    p5_offset: float = 0.0
    y_a: float = 0.07
    y_b: float = -0.37
    z_c: float = 0.177
    z_d: float = -0.123
    y_e: float = 0.01
    y_f: float = -0.26
    beta_max: float = 0.5
    q_mid: list[float] = field(default_factory=lambda: [0.0, math.pi / 2, -math.pi / 2,
                                                        math.pi / 6, 0.0])
    dq_max: list[float] = field(default_factory=lambda: [5.55, 4.643, 4.521, 4.887, 3.491])
    e_p0: list[float] = field(default_factory=lambda: [0.05, 0.1, -0.05])
    q0: list[float] = field(default_factory=lambda: [-0.316, 1.368, -3.821, -0.401, 0.923])
    lam_end: float = 2 * math.pi
    friction: bool = True
    motor_inertia: bool = True
    b_c: list[float] | None = None
    check_bounds: bool = True

    def validate(self) -> Fig1Params:
        """Refuse out-of-range values with a `ParameterError` naming the parameter."""
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name in ("joint_controller_period", "b_c", "friction", "motor_inertia",
                          "check_bounds", "y_a", "y_b", "z_c", "z_d", "y_e", "y_f", "p5_offset"):
                continue
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                if not (math.isfinite(v) and v > 0):
                    raise ParameterError(f"Fig1Params: {f.name!r} must be finite and > 0, "
                                         f"got {v!r}")
        for name in ("T_s", "T_R"):
            as_period(getattr(self, name), f"Fig1Params.{name}")
        if self.joint_controller_period is not None:
            as_period(self.joint_controller_period, "Fig1Params.joint_controller_period")
        for name, n in (("q_mid", 5), ("dq_max", 5), ("q0", 5), ("e_p0", 3)):
            arr = np.asarray(getattr(self, name), dtype=float)
            if arr.shape != (n,) or not np.isfinite(arr).all():
                raise ParameterError(f"Fig1Params: {name!r} must be {n} finite values, got "
                                     f"{getattr(self, name)!r}")
        qm = np.broadcast_to(np.asarray(self.qdot_max, float), (5,)) if np.ndim(
            self.qdot_max) == 0 else np.asarray(self.qdot_max, float)
        if qm.shape != (5,) or not (np.isfinite(qm).all() and (qm > 0).all()):
            raise ParameterError(f"Fig1Params: 'qdot_max' must be > 0, a scalar or 5 values, "
                                 f"got {self.qdot_max!r}")
        if self.b_c is not None and np.asarray(self.b_c, float).shape != (5,):
            raise ParameterError(f"Fig1Params: 'b_c' must be 5 values, got {self.b_c!r}")
        for a in ("alpha_SA", "alpha_PC", "alpha_RR"):
            if self.T_s > 0.1 * math.pi / getattr(self, a):
                raise ParameterError(
                    f"Fig1Params: {a}={getattr(self, a)} rad/s is too fast for T_s={self.T_s} s "
                    "(Section 6: T << pi/alpha; we require T <= 0.1 pi/alpha)"
                )
        return self

    def to_dict(self) -> dict[str, Any]:
        """Plain dict (for the results' metadata)."""
        return asdict(self)


@dataclass
class Fig1Model:
    """What `build_fig1` built, for post-processing: the diagram and the models it used."""

    diagram: Diagram
    params: Fig1Params
    task: SprayTask
    pca_constraints: Any
    rrs_constraints: Any
    path: PathGenerator
    lam_end: float


def speed_autoregulation(p: Fig1Params, T: Any) -> Diagram:
    """Fig. 2 (eqs 13-15, split per Section 7.1.1): λ̇ = f_SA,W f_SA,J λ̇_d.

    Inputs ``pd_dot``, ``qd_dot``; outputs ``lam_dot``, ``f_w``, ``f_j``, ``u_w``, ``u_j``,
    ``sigma_w``, ``sigma_j``. The filters start at 0: the task starts at rest.
    """
    d = Diagram("saa")
    d.add(
        law_w=WorkspaceSpeedLaw(p.pdot_max, T, m=3),
        law_j=JointSpeedLaw(p.qdot_max, T, n=5),
        filt_w=FirstOrderLowPass(p.alpha_SA, T),
        filt_j=FirstOrderLowPass(p.alpha_SA, T),
        lam_dot_d=Constant([p.lam_dot_d], period=T),
        scale=Product((1, 1, 1), period=T),
    )
    d.connect("law_w.u", "filt_w.u")
    d.connect("law_j.u", "filt_j.u")
    d.connect("filt_w.y", "scale.u1")
    d.connect("filt_j.y", "scale.u2")
    d.connect("lam_dot_d.y", "scale.u3")
    d.expose_input("pd_dot", "law_w.pd_dot")
    d.expose_input("qd_dot", "law_j.qd_dot")
    for name, src in (("lam_dot", "scale.y"), ("f_w", "filt_w.y"), ("f_j", "filt_j.y"),
                      ("u_w", "law_w.u"), ("u_j", "law_j.u"), ("sigma_w", "law_w.sigma"),
                      ("sigma_j", "law_j.sigma")):
        d.expose_output(name, src)
    return d


def path_conditioning(p: Fig1Params, T: Any, cset: Any, p_ref0: np.ndarray) -> Diagram:
    """Fig. 3 (eqs 18-21): p*_ref = p_ref + f_PC, f_PC the Butterworth-filtered switching law.

    The law reads p*_ref and ṗ*_ref of the previous tick through unit delays (the pseudo-code
    calls PCA(p_ref, p*_ref, ṗ*_ref) before updating them); both start from p_ref(0) and 0.
    Inputs ``p_ref``, ``p_ref_dot``, ``p_ref_ddot``, ``p_star_dot``; outputs ``p_star``,
    ``f_pc``, ``u``, ``phi``, ``bound``, ``transversal``.
    """
    d = Diagram("pca")
    d.add(
        law=PCASwitchingLaw(cset, p.u_SMp, p.alpha_PC, T, check_bound=p.check_bounds),
        filt=ButterworthLowPass2(p.alpha_PC, T, n=3),
        add=Sum("++", n=3, period=T),
        prev_p_star=UnitDelay(T, n=3, initial=p_ref0),
        prev_p_star_dot=UnitDelay(T, n=3),
    )
    d.connect("law.u", "filt.u")
    d.connect("filt.y", "add.u2")
    d.connect("add.y", "prev_p_star.u")
    d.connect("prev_p_star.y", "law.p_star")
    d.connect("prev_p_star_dot.y", "law.p_star_dot")
    d.expose_input("p_ref", "add.u1", "law.p_ref")
    d.expose_input("p_ref_dot", "law.p_ref_dot")
    d.expose_input("p_ref_ddot", "law.p_ref_ddot")
    d.expose_input("p_star_dot", "prev_p_star_dot.u")
    for name, src in (("p_star", "add.y"), ("f_pc", "filt.y"), ("u", "law.u"),
                      ("phi", "law.phi"), ("bound", "law.bound"),
                      ("transversal", "law.transversal")):
        d.expose_output(name, src)
    return d


def redundancy_supervisor(p: Fig1Params, T: Any, task: SprayTask, cset: Any,
                          b_c: Block | None = None) -> Diagram:
    """Fig. 4 (eqs 26-29) with eq (5): q̇_d = J†ṗ_d + B (b_c + f_RR).

    Inputs ``q``, ``q_dot``, ``pd_dot``; outputs ``qd_d``, ``f_rr``, ``u``, ``phi``,
    ``bound``, ``transversal``, ``b``.
    """
    kin = task.compile().kinematics
    d = Diagram("rrs")
    d.add(
        nullspace=NullSpace(lambda q: kin(q)[1], 5, 3, T),
        law=RRSSwitchingLaw(cset, p.u_SMb, p.alpha_RR, T, check_bound=p.check_bounds),
        filt=FirstOrderLowPass(p.alpha_RR, T, n=5),
        b_c=b_c if b_c is not None else Constant(np.zeros(5) if p.b_c is None else p.b_c,
                                                 period=T),
        add=Sum("++", n=5, period=T),
        resolve=RedundancyResolution(5, 3, T),
    )
    d.connect("nullspace.B", "law.B", "resolve.B")
    d.connect("nullspace.jpinv", "law.jpinv", "resolve.jpinv")
    d.connect("b_c.y", "add.u1", "law.b_c")
    d.connect("law.u", "filt.u")
    d.connect("filt.y", "add.u2")
    d.connect("add.y", "resolve.b")
    d.expose_input("q", "nullspace.q", "law.q")
    d.expose_input("q_dot", "law.q_dot")
    d.expose_input("pd_dot", "law.pd_dot", "resolve.pd_dot")
    for name, src in (("qd_d", "resolve.qd_d"), ("f_rr", "filt.y"), ("u", "law.u"),
                      ("phi", "law.phi"), ("bound", "law.bound"),
                      ("transversal", "law.transversal"), ("b", "add.y")):
        d.expose_output(name, src)
    return d


def build_fig1(
    params: Fig1Params | None = None,
    plant: Block | str = "native",
    pca_constraints: Callable[[Any], ConstraintSet] | None = None,
    rrs_constraints_of: Callable[[SprayTask], ConstraintSet] | None = None,
) -> Fig1Model:
    """Build the Fig. 1 diagram of the Section 7 case study.

    Parameters
    ----------
    params : Fig1Params, optional
        Section 7.3 by default.
    plant : "native", "fmu", or a Block
        The robot: the native CasADi `RobotPlant`, the project's PUMA-560 FMU (built on the
        fly if needed, see `fmus.build`), or any block with input ``tau`` (6) and outputs
        ``q``, ``qd`` (6).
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
        The diagram (run it with ``diagrams.Simulator``; stop with ``until=("lam.lam", ...)``)
        and the models used.
    """
    p = (params or Fig1Params()).validate()
    T, TR = p.T_s, p.T_R
    chain = puma560(friction=p.friction, motor_inertia=p.motor_inertia)
    try:
        task = SprayTask(chain, tool_to_point=p.wrist_to_nozzle + p.standoff,
                         wrist_to_nozzle=p.wrist_to_nozzle, p5_offset=p.p5_offset)
    except ValueError as exc:
        raise ParameterError(f"Fig1Params: {exc}") from exc
    pca_set = pca_canvas(y_a=p.y_a, y_b=p.y_b, z_c=p.z_c, z_d=p.z_d, K_PC=p.K_PC)
    rrs_set = rrs_constraints(task.q, task.endpoints, task.beta, y_e=p.y_e, y_f=p.y_f,
                              K_planes=p.K_RR_planes, q_mid=p.q_mid, dq_max=p.dq_max,
                              K_joints=p.K_RR_joints, beta_max=p.beta_max, K_or=p.K_RR_or)
    if pca_constraints is not None:
        pca_set = _constraint_set(pca_constraints(pca_set), 3, "pca_constraints")
    if rrs_constraints_of is not None:
        rrs_set = _constraint_set(rrs_constraints_of(task, rrs_set), 5, "rrs_constraints_of")
    path = PathGenerator(flower_path, T, lam_range=(0.0, p.lam_end))
    p_ref0 = path.v(0.0)
    q0 = np.concatenate([np.asarray(p.q0, float), [0.0]])
    robot = _plant(plant, chain, q0)
    kin = task.compile().kinematics

    d = Diagram("fig1")
    select = np.hstack([np.eye(5), np.zeros((5, 1))])
    d.add(
        lam=MotionParameter(T),
        path=path,
        pca=path_conditioning(p, T, pca_set, p_ref0),
        p_star_dot=DiscreteDerivative(T, n=3, initial=p_ref0),
        kin=KinematicController(lambda q: kin(q)[0], p.K_p, 5, 3, T),
        rrs=redundancy_supervisor(p, T, task, rrs_set),
        saa=speed_autoregulation(p, T),
        hold=ZeroOrderHold(TR, n=5),
        embed=Gain(select.T, period=TR),
        jc=InverseDynamicsJointController(chain, p.K_dj, period=p.joint_controller_period),
        robot=robot,
        sensor_q=ZeroOrderHold(TR, n=6),
        sensor_qd=ZeroOrderHold(TR, n=6),
        q=Gain(select, period=TR),
        qd=Gain(select, period=TR),
    )
    d.connect("lam.lam", "path.lam")
    d.connect("lam.rate", "path.lam_dot")
    d.connect("lam.accel", "path.lam_ddot")
    d.connect("path.p_ref", "pca.p_ref")
    d.connect("path.p_ref_dot", "pca.p_ref_dot")
    d.connect("path.p_ref_ddot", "pca.p_ref_ddot")
    d.connect("pca.p_star", "p_star_dot.u", "kin.p_star")
    d.connect("p_star_dot.y", "kin.p_star_dot", "pca.p_star_dot")
    d.connect("kin.pd_dot", "rrs.pd_dot", "saa.pd_dot")
    d.connect("rrs.qd_d", "saa.qd_dot", "hold.u")
    d.connect("saa.lam_dot", "lam.lam_dot")
    d.connect("hold.y", "embed.u")
    d.connect("embed.y", "jc.qd_d")
    d.connect("robot.q", "jc.q", "sensor_q.u")
    d.connect("robot.qd", "jc.qd", "sensor_qd.u")
    d.connect("jc.tau", "robot.tau")
    d.connect("sensor_q.y", "q.u")
    d.connect("sensor_qd.y", "qd.u")
    d.connect("q.y", "kin.q", "rrs.q")
    d.connect("qd.y", "rrs.q_dot")
    return Fig1Model(d, p, task, pca_set, rrs_set, path, p.lam_end)


def _constraint_set(cs: Any, n: int, what: str) -> ConstraintSet:
    if not isinstance(cs, ConstraintSet) or cs.n != n:
        raise ParameterError(f"build_fig1: {what!r} must return a ConstraintSet on {n} "
                             f"variables, got {cs!r}")
    return cs


def _plant(plant: Block | str, chain: Any, q0: np.ndarray) -> Block:
    if isinstance(plant, Block):
        return plant
    if plant == "native":
        return RobotPlant(chain, q0=q0)
    if plant == "fmu":
        from fmus.puma import puma_fmu_block

        return puma_fmu_block(q0=q0, friction=chain.friction, motor_inertia=chain.motor_inertia)
    raise ParameterError(f"build_fig1: 'plant' must be 'native', 'fmu' or a Block, got {plant!r}")
