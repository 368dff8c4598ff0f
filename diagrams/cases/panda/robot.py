"""The Franka Emika Panda: modified-DH kinematics (manufacturer) and identified dynamics (Gaz).

Sources
-------
- Kinematics, joint position, speed and torque limits: Franka Emika, *Franka Control
  Interface documentation*, "Robot and interface specifications" (the modified-DH table of
  the arm, flange ``d = 0.107`` m; limits of every joint).
- Inertial parameters of links 1-7 (mass, centre of mass in frame ``i``, inertia about the
  centre of mass in frame-``i`` axes): C. Gaz, M. Cognetti, A. Oliva, P. Robuffo Giordano,
  A. De Luca, "Dynamic identification of the Franka Emika Panda robot with retrieval of
  feasible parameters using penalty-based optimization", *IEEE Robotics and Automation
  Letters* 4(4), 2019, pp. 4147-4154. The values are transcribed from the published tables
  (docs/panda.md). Their friction model (a sigmoid in q̇) has no counterpart in the chain's
  viscous + Coulomb drive model and is left out: the Panda model is friction-free.

The same numbers are written as a URDF, ``panda.urdf`` next to this file (link frames = the
modified-DH frames); `panda` reads it, `panda_mdh` builds the chain from the table, and a test
checks that the two agree to 1e-12.
"""

from __future__ import annotations

import math
from pathlib import Path

from blocks.robot import SerialChain
from blocks.robot.links import homogeneous

__all__ = ["PANDA_MDH", "PANDA_URDF", "FLANGE", "panda", "panda_mdh"]

_H = math.pi / 2
#: The URDF file of the project (written from the tables of this module).
PANDA_URDF = Path(__file__).with_name("panda.urdf")
#: Flange offset along z7 (m).
FLANGE = 0.107

#: Modified-DH rows (``a`` = a_{i-1}, ``alpha`` = alpha_{i-1}, ``d`` = d_i), limits
#: (``qlim`` rad, ``qd_max`` rad/s, ``tau_max`` N m) and Gaz et al.'s inertial parameters
#: (``m`` kg, ``r`` m in frame i, ``I`` = [Ixx Iyy Izz Ixy Iyz Ixz] kg m² about the COM).
PANDA_MDH: tuple[dict, ...] = (
    dict(a=0.0, d=0.333, alpha=0.0, qlim=(-2.8973, 2.8973), qd_max=2.175, tau_max=87.0,
         m=4.970684, r=(3.875e-03, 2.081e-03, -4.762e-02),
         I=(7.0337e-01, 7.0661e-01, 9.117e-03, -1.39e-04, 1.9169e-02, 6.772e-03)),
    dict(a=0.0, d=0.0, alpha=-_H, qlim=(-1.7628, 1.7628), qd_max=2.175, tau_max=87.0,
         m=0.646926, r=(-3.141e-03, -2.872e-02, 3.495e-03),
         I=(7.962e-03, 2.811e-02, 2.5995e-02, -3.925e-03, 7.04e-04, 1.0254e-02)),
    dict(a=0.0, d=0.316, alpha=_H, qlim=(-2.8973, 2.8973), qd_max=2.175, tau_max=87.0,
         m=3.228604, r=(2.7518e-02, 3.9252e-02, -6.6502e-02),
         I=(3.7242e-02, 3.6155e-02, 1.083e-02, -4.761e-03, -1.2805e-02, -1.1396e-02)),
    dict(a=0.0825, d=0.0, alpha=_H, qlim=(-3.0718, -0.0698), qd_max=2.175, tau_max=87.0,
         m=3.587895, r=(-5.317e-02, 1.04419e-01, 2.7454e-02),
         I=(2.5853e-02, 1.9552e-02, 2.8323e-02, 7.796e-03, 8.641e-03, -1.332e-03)),
    dict(a=-0.0825, d=0.384, alpha=-_H, qlim=(-2.8973, 2.8973), qd_max=2.61, tau_max=12.0,
         m=1.225946, r=(-1.1953e-02, 4.1065e-02, -3.8437e-02),
         I=(3.5549e-02, 2.9474e-02, 8.627e-03, -2.117e-03, 2.29e-04, -4.037e-03)),
    dict(a=0.0, d=0.0, alpha=_H, qlim=(-0.0175, 3.7525), qd_max=2.61, tau_max=12.0,
         m=1.666555, r=(6.0149e-02, -1.4117e-02, -1.0517e-02),
         I=(1.964e-03, 4.354e-03, 5.433e-03, 1.09e-04, 3.41e-04, -1.158e-03)),
    dict(a=0.088, d=0.0, alpha=_H, qlim=(-2.8973, 2.8973), qd_max=2.61, tau_max=12.0,
         m=0.735522, r=(1.0517e-02, -4.252e-03, 6.1597e-02),
         I=(1.2516e-02, 1.0027e-02, 4.815e-03, -4.28e-04, -7.41e-04, -1.196e-03)),
)


def panda(*, friction: bool = False, motor_inertia: bool = False) -> SerialChain:
    """The Panda read from ``panda.urdf``: base ``panda_link0``, tip the flange ``panda_link8``."""
    return SerialChain.from_urdf(PANDA_URDF, base="panda_link0", tip="panda_link8",
                                 friction=friction, motor_inertia=motor_inertia)


def panda_mdh(*, friction: bool = False, motor_inertia: bool = False) -> SerialChain:
    """The Panda from its modified-DH table `PANDA_MDH`, tool = the flange ``Tz(0.107)``."""
    names = [dict(row, name=f"panda_joint{i + 1}") for i, row in enumerate(PANDA_MDH)]
    return SerialChain.from_modified_dh(names, name="panda", friction=friction,
                                        motor_inertia=motor_inertia,
                                        tool=homogeneous(p=(0.0, 0.0, FLANGE)))
