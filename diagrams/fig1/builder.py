"""The paper's Fig. 1 loop, with its sub-diagrams Figs 2-4, for any robot, task and constraints.

``build_fig1(params, task, pca_set, rrs_set, path, q0)`` returns the diagram: the algorithms
at ``T_s``, the sensors and the joint controllers' input sampled at ``T_R``, the robot
continuous. The task uses the first ``task.n`` joints of ``task.chain`` for ``task.m``
workspace coordinates; the other joints are held (desired speed 0). A case (e.g.
`diagrams.cases.section7`) supplies the robot, the task, the constraint sets, the path and the
parameter values.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from blocks import DiscreteDerivative, Gain, ParameterError, ZeroOrderHold
from blocks.constraints.constraint import ConstraintSet
from blocks.core import Block
from blocks.robot import SerialChain
from blocks.robot.plant import InverseDynamicsJointController, RobotPlant
from blocks.scheme import KinematicController, MotionParameter, PathGenerator

from ..diagram import Diagram
from .params import SchemeParams
from .signals import ALGORITHM_OUTPUTS, CONTROLLER_OUTPUTS
from .subdiagrams import path_conditioning, redundancy_supervisor, speed_autoregulation

__all__ = ["ALGORITHM_OUTPUTS", "CONTROLLER_OUTPUTS", "Fig1Model", "build_fig1",
           "build_fig1_controller", "build_fig1_servoed_robot", "check_constraint_set"]

#: What `build_fig1` accepts as the robot: the native model, its FMU, an FMU file, a block.
PlantSpec = Block | str | os.PathLike


@dataclass
class Fig1Model:
    """What `build_fig1` built, for post-processing: the diagram and the models it used."""

    diagram: Diagram
    params: SchemeParams
    task: Any
    pca_constraints: ConstraintSet
    rrs_constraints: ConstraintSet
    path: PathGenerator
    lam_end: float


def build_fig1(params: SchemeParams, task: Any, pca_set: ConstraintSet,
               rrs_set: ConstraintSet, path: Callable[[Any], Any], q0: Any, *,
               plant: PlantSpec = "native") -> Fig1Model:
    """Build the Fig. 1 diagram (eqs 3-5, 13-29) of ``task`` on ``task.chain``.

    Parameters
    ----------
    params : SchemeParams
        Rates, gains and limits (validated here).
    task : object
        ``chain`` (SerialChain), ``n`` task joints, ``m`` coordinates and ``compile()``
        giving ``kinematics: q (n) -> (p (m,), J (m, n))``, e.g. `blocks.robot.SprayTask`.
    pca_set, rrs_set : ConstraintSet
        The PCA constraints on p*_ref (m variables) and the RRS constraints on q (n).
    path : callable
        ``v(lam: casadi.SX) -> casadi.SX`` (m x 1), the path of eq (3).
    q0 : array_like (chain.n,)
        Initial joint positions of the robot.
    plant : "native", "fmu", an FMU path, or a Block
        The native CasADi `RobotPlant`, the chain's plant FMU (`fmus.plant`), a given FMU file
        (model exchange, parameters ``q0``), or any block with input ``tau`` and outputs ``q``,
        ``qd`` (chain.n each).

    Returns
    -------
    Fig1Model
        The diagram (run it with ``diagrams.Simulator``; stop with ``until=("lam.lam", ...)``)
        and the models used.
    """
    p = params.validate(task.n)
    chain = task.chain
    if not isinstance(chain, SerialChain):
        raise ParameterError(f"build_fig1: 'task.chain' must be a SerialChain, got {chain!r}")
    pca_set = check_constraint_set(pca_set, task.m, "pca_set")
    rrs_set = check_constraint_set(rrs_set, task.n, "rrs_set")
    gen = PathGenerator(path, lam_range=(0.0, p.lam_end), period=p.T_s)
    q0 = np.asarray(q0, float)
    if q0.shape != (chain.n,) or not np.isfinite(q0).all():
        raise ParameterError(f"build_fig1: 'q0' must be {chain.n} finite values, got {q0!r}")
    d = Diagram("fig1")
    _add_boxes(d, p, task, pca_set, rrs_set, gen, _plant(plant, chain, q0))
    _wire(d)
    d.wire(_SERVO_ARROW)
    d.wire(_ROBOT_ARROWS)
    return Fig1Model(d, p, task, pca_set, rrs_set, gen, p.lam_end)


def build_fig1_controller(params: SchemeParams, task: Any, pca_set: ConstraintSet,
                          rrs_set: ConstraintSet, path: Callable[[Any], Any], *,
                          servo: bool = True) -> Fig1Model:
    """The Fig. 1 controller alone: every box of `build_fig1` but the robot, as a diagram
    with exposed ports (what `diagrams.export.export_fmu` turns into an FMU).

    The robot's sensors (the T_R zero-order holds of eq (1)'s q and q̇) stay inside: they
    sample the controller's inputs, as they sample the robot's state in `build_fig1`; the
    joint controllers read the inputs directly.

    With ``servo=False`` the joint controllers are left out too (they go with the robot:
    `build_fig1_servoed_robot`) and the controller ends where the paper's pseudo-code does,
    at SendToJointControllers(q̇_d): output ``qd_cmd`` (chain.n), the held joint-velocity
    command, in place of ``tau`` (`ALGORITHM_OUTPUTS`).

    Parameters
    ----------
    params, task, pca_set, rrs_set, path
        As for `build_fig1`.
    servo : bool
        Keep the joint controllers (output τ) or not (output the command q̇_d).

    Returns
    -------
    Fig1Model
        ``diagram`` is the controller ``"controller"``: inputs ``q``, ``qd`` (chain.n each:
        the robot's joint positions and speeds), outputs `CONTROLLER_OUTPUTS` (``tau``, the
        joint torques, and the signals a `diagrams.fig1.analysis.Fig1Analysis` reads), or
        `ALGORITHM_OUTPUTS` without the servo.
    """
    p = params.validate(task.n)
    pca_set = check_constraint_set(pca_set, task.m, "pca_set")
    rrs_set = check_constraint_set(rrs_set, task.n, "rrs_set")
    gen = PathGenerator(path, lam_range=(0.0, p.lam_end), period=p.T_s)
    d = Diagram("controller")
    _add_boxes(d, p, task, pca_set, rrs_set, gen, None, servo)
    _wire(d)
    if servo:
        d.wire(_SERVO_ARROW)
    d.expose_input("q", *(["jc.q"] if servo else []), "sensor_q.u")
    d.expose_input("qd", *(["jc.qd"] if servo else []), "sensor_qd.u")
    for name, src in (CONTROLLER_OUTPUTS if servo else ALGORITHM_OUTPUTS).items():
        d.expose_output(name, src)
    return Fig1Model(d, p, task, pca_set, rrs_set, gen, p.lam_end)


def build_fig1_servoed_robot(params: SchemeParams, chain: SerialChain, q0: Any, *,
                             plant: PlantSpec = "native") -> Diagram:
    """The robot with its joint controllers, the other side of ``build_fig1_controller(...,
    servo=False)``: input ``qd_cmd`` (the joint-velocity command), outputs ``q``, ``qd``
    and ``tau`` (chain.n each). The servo reads the robot's state as in `build_fig1`
    (continuous unless ``params.joint_controller_period`` is set).

    Parameters
    ----------
    params : SchemeParams
        K_dj and the joint controllers' period.
    chain : SerialChain
        The robot (also the servo's model).
    q0 : array_like (chain.n,)
        Initial joint positions.
    plant : as for `build_fig1`
    """
    q0 = np.asarray(q0, float)
    d = Diagram("servoed_robot")
    d.add(jc=_servo(chain, params), robot=_plant(plant, chain, q0))
    d.wire("robot.q -> jc.q; robot.qd -> jc.qd; jc.tau -> robot.tau")
    d.expose_input("qd_cmd", "jc.qd_d")
    for name in ("q", "qd"):
        d.expose_output(name, f"robot.{name}")
    d.expose_output("tau", "jc.tau")
    return d


def _add_boxes(d: Diagram, p: SchemeParams, task: Any, pca_set: ConstraintSet,
               rrs_set: ConstraintSet, gen: PathGenerator, robot: Block | None,
               servo: bool = True) -> None:
    """Every box of Fig. 1 (the Figs 2-4 ones as sub-diagrams); no robot when None, no joint
    controllers unless ``servo``."""
    T, TR, n, m = p.T_s, p.T_R, task.n, task.m
    p_ref0 = gen.v(0.0)
    kin = task.compile().kinematics
    select = np.hstack([np.eye(n), np.zeros((n, task.chain.n - n))])
    d.add(
        lam=MotionParameter(period=T),
        path=gen,
        pca=path_conditioning(p, T, pca_set, p_ref0),
        p_star_dot=DiscreteDerivative(n=m, x0=p_ref0, period=T),
        kin=KinematicController(lambda q: kin(q)[0], p.K_p, n, m, period=T),
        rrs=redundancy_supervisor(p, T, task, rrs_set),
        saa=speed_autoregulation(p, T, m=m, n=n),
        hold=ZeroOrderHold(n=n, period=TR),
        embed=Gain(select.T, period=TR),
        **({"jc": _servo(task.chain, p)} if servo else {}),
        **({} if robot is None else {"robot": robot}),
        sensor_q=ZeroOrderHold(n=task.chain.n, period=TR),
        sensor_qd=ZeroOrderHold(n=task.chain.n, period=TR),
        q=Gain(select, period=TR),
        qd=Gain(select, period=TR),
    )


#: The arrows of Fig. 1 to and from the robot.
_ROBOT_ARROWS = """
    robot.q -> jc.q sensor_q.u; robot.qd -> jc.qd sensor_qd.u; jc.tau -> robot.tau
"""
#: The arrow to the joint controllers: the held joint-velocity command (pseudo-code's
#: SendToJointControllers).
_SERVO_ARROW = "embed.y -> jc.qd_d"


def _servo(chain: SerialChain, p: SchemeParams) -> Block:
    """The joint controllers: q̈_dj = K_dj (q̇_d − q̇) through the inverse dynamics."""
    return InverseDynamicsJointController(chain, p.K_dj, period=p.joint_controller_period)


def _wire(d: Diagram) -> None:
    """The arrows of Fig. 1 but those of the robot (`_ROBOT_ARROWS`)."""
    d.wire("""
        lam.lam -> path.lam; lam.rate -> path.lam_dot; lam.accel -> path.lam_ddot
        path.p_ref -> pca.p_ref; path.p_ref_dot -> pca.p_ref_dot; path.p_ref_ddot -> pca.p_ref_ddot
        pca.p_star -> p_star_dot.u kin.p_star; p_star_dot.y -> kin.p_star_dot pca.p_star_dot
        kin.pd_dot -> rrs.pd_dot saa.pd_dot; rrs.qd_d -> saa.qd_d hold.u
        saa.lam_dot -> lam.lam_dot; hold.y -> embed.u
        sensor_q.y -> q.u; sensor_qd.y -> qd.u; q.y -> kin.q rrs.q; qd.y -> rrs.qd
    """)


def check_constraint_set(cs: Any, n: int, what: str) -> ConstraintSet:
    """``cs`` if it is a `ConstraintSet` on ``n`` variables; a `ParameterError` otherwise."""
    if not isinstance(cs, ConstraintSet) or cs.n != n:
        raise ParameterError(f"build_fig1: {what!r} must be a ConstraintSet on {n} "
                             f"variables, got {cs!r}")
    return cs


def _plant(plant: PlantSpec, chain: SerialChain, q0: np.ndarray) -> Block:
    if isinstance(plant, Block):
        return plant
    if isinstance(plant, os.PathLike):
        from fmus.block import FMUBlock

        return FMUBlock(plant, mode="me", parameters={"q0": q0})
    if plant == "native":
        return RobotPlant(chain, q0=q0)
    if plant == "fmu":
        from fmus.plant import plant_fmu_block

        return plant_fmu_block(chain, q0=q0)
    raise ParameterError(f"build_fig1: 'plant' must be 'native', 'fmu', an FMU path or a "
                         f"Block, got {plant!r}")
