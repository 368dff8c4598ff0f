"""A robot of one's own: the Section 7 task placed by a task file (`TaskSpec`) on a URDF chain.

`robot_params(urdf, spec)` turns the URDF and the task file into `RobotParams`, every value
fixed and recorded: the chain cut at the gun joint, the link end-points chosen without twins,
static points or collinear triples (`blocks.robot.points`), the joint ranges and speed limits,
the canvas and side planes, and q(0) from the inverse kinematics within the joint limits
(`blocks.robot.ik`): p(0) = p_ref(0) − e_p(0) with the gun along ``tool_axis``. `build_robot`
builds the Fig. 1 diagram from `RobotParams` alone (it reads the URDF again), through the same
`diagrams.fig1.build_fig1` and spray constraint sets as the shipped cases.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from blocks import ParameterError
from blocks.constraints.spray import canvas_constraints, spray_rrs_constraints
from blocks.robot import SerialChain, SprayTask
from blocks.robot.ik import solve_within_limits
from blocks.robot.points import choose_endpoints, collinear_triples
from blocks.robot.urdf import joint_child_link
from diagrams.fig1 import Fig1Model, build_fig1
from diagrams.fig1.spray import SprayParams

from .spec import BOUND_CHECK, FLOWER_CENTRE, PAPER, TaskSpec

__all__ = ["RobotParams", "build_robot", "flower", "robot_chain", "robot_params", "robot_task"]


@dataclass(kw_only=True)
class RobotParams(SprayParams):
    """Every value of a robot-of-one's-own run (`SprayParams` plus the task's).

    Attributes (besides those of `SprayParams`; units m, rad, s)
    ------------------------------------------------------------
    urdf, base, tip : the URDF file and the chain's links (tip: the gun joint's child link).
    friction, motor_inertia : the URDF ``<dynamics>`` switches.
    K_PC, K_RR_planes, K_RR_joints, K_RR_or : approaching parameters, s (Section 7.3 iv).
    wrist_to_nozzle, standoff : wrist to nozzle along the gun axis; nozzle to the tracked
        point, d_S (`blocks.robot.SprayTask`).
    direction : the gun along +1 or −1 times the gun joint's axis.
    endpoint_frames : frames whose origins are the first link end-points (then the wrist,
        ``p5_offset = 0``, and the nozzle).
    shift : the flower's offset from eq (40).
    q0 : initial task joints (the gun joint held at 0).
    qdot_max_source : where the joint speed limits come from.
    """

    urdf: str
    base: str | None
    tip: str | None
    friction: bool = False
    motor_inertia: bool = False
    K_PC: float = 0.03
    K_RR_planes: float = 0.1
    K_RR_joints: float = 0.1
    K_RR_or: float = 0.03
    wrist_to_nozzle: float
    standoff: float = 0.25
    direction: int = 1
    endpoint_frames: list[int]
    shift: list[float]
    q0: list[float]
    qdot_max_source: str


def robot_chain(urdf: str, base: str | None, tip: str | None, *, friction: bool = False,
                motor_inertia: bool = False) -> SerialChain:
    """The chain of the URDF from ``base`` to ``tip`` (`SerialChain.from_urdf`)."""
    return SerialChain.from_urdf(urdf, base=base, tip=tip, friction=friction,
                                 motor_inertia=motor_inertia)


def robot_task(p: RobotParams, chain: SerialChain | None = None) -> SprayTask:
    """The spray task of ``p``: the gun along the last joint of the chain (held)."""
    ch = chain if chain is not None else robot_chain(p.urdf, p.base, p.tip, friction=p.friction,
                                                     motor_inertia=p.motor_inertia)
    return SprayTask(ch, tool_to_point=p.wrist_to_nozzle + p.standoff,
                     wrist_to_nozzle=p.wrist_to_nozzle, p5_offset=0.0,
                     endpoint_frames=p.endpoint_frames, direction=p.direction)


def flower(lam: ca.SX, shift: list[float]) -> ca.SX:
    """The eight-petal flower of eq (40), moved by ``shift`` (m)."""
    r = 0.255 * ca.sin(4 * lam)
    c = [FLOWER_CENTRE[k] + shift[k] for k in range(3)]
    return ca.vertcat(c[0], c[1] + r * ca.cos(lam - np.pi / 8),
                      c[2] + r * ca.sin(lam - np.pi / 8))


def _limits(chain: SerialChain, n: int, where: str) -> np.ndarray:
    lim = chain.qlim[:n]
    open_ = [chain.links[i].name for i in range(n) if not np.isfinite(lim[i]).all()]
    if open_:
        raise ParameterError(f"{where}: joints {open_} have no range (continuous): the RRS's "
                             "joint constraints (eq 38) need one; give them <limit lower upper>")
    return lim


def _speeds(spec: TaskSpec, chain: SerialChain, n: int, where: str) -> list[float]:
    lim = spec.table["joint_speed"]["limits"]
    if lim != "urdf":
        if len(lim) != n:
            raise ParameterError(f"{where}: [joint_speed] limits must be {n} values (the task "
                                 f"joints {[lk.name for lk in chain.links[:n]]}), got {lim}")
        return [float(v) for v in lim]
    qd = chain.qd_max[:n]
    unknown = [chain.links[i].name for i in range(n) if not np.isfinite(qd[i])]
    if unknown:
        raise ParameterError(f"{where}: [joint_speed] limits = \"urdf\", but the URDF has no "
                             f"velocity limit for {unknown}: give the limits (rad/s) and their "
                             "source")
    return qd.tolist()


def _points(spec: TaskSpec, chain: SerialChain, lim: np.ndarray, w2n: float,
            where: str) -> tuple[list[int], dict[str, Any]]:
    pts = spec.table["tool"].get("points", "chosen")
    sign = int(spec.table["tool"].get("direction", 1))
    if pts == "chosen":
        choice = choose_endpoints(chain, w2n, lim, direction=sign)
        return list(choice.frames), {"chosen": True, "dropped": choice.dropped}
    task = SprayTask(chain, tool_to_point=w2n + 1.0, wrist_to_nozzle=w2n, endpoint_frames=pts,
                     direction=sign)
    names = [f"o{k}" for k in pts] + ["wrist", "nozzle"]
    rng = np.random.default_rng(0)
    Q = rng.uniform(lim[:, 0], lim[:, 1], size=(24, len(lim)))
    f = ca.Function("ends", [task.q], [task.endpoints])
    triples = collinear_triples(np.stack([np.asarray(f(q)) for q in Q]), names)
    if triples:
        warnings.warn(f"{where}: [tool] points: {triples} are collinear in every configuration: "
                      "when three of them meet a side plane together their gradients are "
                      "dependent and the RRS cannot hold them (docs/own_robot.md); use "
                      "points = \"chosen\"", UserWarning, stacklevel=4)
    return list(pts), {"chosen": False, "collinear": [list(t) for t in triples]}


def robot_params(urdf: str, spec: TaskSpec, u_SMp: float | None = None,
                 u_SMb: float | None = None) -> tuple[RobotParams, dict[str, Any]]:
    """`RobotParams` of a URDF and a task file, and the account of how each was chosen.

    ``u_SMp``, ``u_SMb`` override the task file's gains (the bound check's choice).
    """
    where = f"task file {spec.source!r}"
    rob = spec.table["robot"]
    tip = rob.get("tip")
    if "gun_joint" in rob:
        tip = joint_child_link(urdf, rob["gun_joint"])
    fr, mi = bool(rob.get("friction", False)), bool(rob.get("motor_inertia", False))
    chain = robot_chain(urdf, rob.get("base"), tip, friction=fr, motor_inertia=mi)
    if chain.n < 4:
        raise ParameterError(f"{where}: the chain {chain.name!r} has {chain.n} joints; the "
                             "spray task needs the gun joint and at least 3 more")
    n = chain.n - 1
    lim = _limits(chain, n, where)
    w2n = float(spec.table["tool"]["wrist_to_nozzle"])
    frames, points = _points(spec, chain, lim, w2n, where)
    given = {"u_SMp": u_SMp, "u_SMb": u_SMb}
    pilot = {k: spec.get("gains", k) == BOUND_CHECK for k in given}
    amp = {k: float(given[k]) if given[k] is not None else
           float(PAPER[k]) if pilot[k] else float(spec.get("gains", k)) for k in given}
    sch = {k: float(spec.get("scheme", k)) for k in (
        "T_s", "T_R", "K_dj", "K_p", "alpha_SA", "pdot_max", "lam_dot_d", "alpha_PC",
        "alpha_RR", "K_PC", "K_RR_planes", "K_RR_joints", "K_RR_or")}
    q0, ik = _start(spec, chain, n, lim, w2n, where)
    p = RobotParams(
        **{k: v for k, v in sch.items() if not k.startswith("K_") or k in ("K_dj", "K_p")},
        qdot_max=_speeds(spec, chain, n, where), u_SMp=amp["u_SMp"], u_SMb=amp["u_SMb"],
        lam_end=2 * math.pi, y_a=spec.plane("canvas", "y_a"), y_b=spec.plane("canvas", "y_b"),
        z_c=spec.plane("canvas", "z_c"), z_d=spec.plane("canvas", "z_d"),
        y_e=spec.plane("side_planes", "y_e"), y_f=spec.plane("side_planes", "y_f"),
        beta_max=float(spec.get("side_planes", "beta_max")),
        q_mid=lim.mean(axis=1).tolist(), dq_max=(lim[:, 1] - lim[:, 0]).tolist(),
        urdf=str(urdf), base=rob.get("base"), tip=tip, friction=fr,
        motor_inertia=mi, K_PC=sch["K_PC"], K_RR_planes=sch["K_RR_planes"],
        K_RR_joints=sch["K_RR_joints"], K_RR_or=sch["K_RR_or"], wrist_to_nozzle=w2n,
        standoff=float(spec.get("tool", "standoff")), endpoint_frames=frames,
        direction=int(spec.table["tool"].get("direction", 1)),
        shift=spec.shift, q0=q0, qdot_max_source=spec.table["joint_speed"]["source"])
    p.validate(n)
    account = {"task_file": spec.source, "urdf": str(urdf), "chain": chain.name,
               "joints": [lk.name for lk in chain.links], "gun_joint": chain.links[-1].name,
               "points": {"frames": frames, **points}, "initial_configuration": ik,
               "joint_speed": {"limits": p.qdot_max, "source": p.qdot_max_source},
               "gains": {k: {"value": amp[k], "from": "task file" if not pilot[k] else
                             "the paper's amplitude, for the pilot run" if given[k] is None
                             else "the u+ bound check of the pilot run (10 % margin)"}
                         for k in amp},
               "pilot": {k: pilot[k] and given[k] is None for k in amp}}
    return p, account


def _start(spec: TaskSpec, chain: SerialChain, n: int, lim: np.ndarray, w2n: float,
           where: str) -> tuple[list[float], dict[str, Any]]:
    """q(0): p(q0) = p_ref(0) − e_p(0) and the gun along ``tool_axis``, within the limits."""
    task = SprayTask(chain, tool_to_point=w2n + float(spec.get("tool", "standoff")),
                     wrist_to_nozzle=w2n, direction=int(spec.table["tool"].get("direction", 1)))
    path0 = np.asarray(ca.evalf(flower(ca.DM(0.0), spec.shift))).ravel()
    target = path0 - np.asarray(spec.get("start", "e_p0"), float)
    axis = np.asarray(spec.table["start"].get("tool_axis", [1.0, 0.0, 0.0]), float)
    if not np.linalg.norm(axis) > 0:
        raise ParameterError(f"{where}: [start] tool_axis must not be zero")
    axis = axis / np.linalg.norm(axis)
    r = ca.Function("r", [task.q], [ca.vertcat(task.p - ca.DM(target),
                                               task.tool_axis - ca.DM(axis))])
    what = (f"p(0) = {np.round(target, 4).tolist()} m (p_ref(0) − e_p(0)) with the gun along "
            f"{np.round(axis, 4).tolist()} ({where})")
    sol = solve_within_limits(r, spec.table["start"].get("guess"), lim, target=what)
    return sol.q.tolist(), {"target_p": target.tolist(), "tool_axis": axis.tolist(),
                            "residual": sol.residual, "start": sol.start,
                            "max_abs_q_norm": sol.q_norm_max}


def build_robot(params: RobotParams, plant: Any = "native") -> Fig1Model:
    """The Fig. 1 diagram of a robot of one's own (see the module docstring)."""
    p = params
    task = robot_task(p)
    p.validate(task.n)
    pca = canvas_constraints(ca.SX.sym("p_ref_star", 3), p.y_a, p.y_b, p.z_c, p.z_d, p.K_PC)
    rrs = spray_rrs_constraints(task.q, task.endpoints, task.beta, p.y_e, p.y_f, p.K_RR_planes,
                                p.q_mid, p.dq_max, p.K_RR_joints, p.beta_max, p.K_RR_or)
    shift = [float(v) for v in p.shift]
    return build_fig1(p, task, pca, rrs, lambda lam: flower(lam, shift),
                      np.append(np.asarray(p.q0, float), 0.0), plant=plant)

