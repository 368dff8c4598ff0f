"""The PUMA-560 of the paper's Section 7: Robotics Toolbox for MATLAB, Release 7.1, ``puma560.m``.

Source of the numbers: P. Corke, *Robotics Toolbox for MATLAB*, Release 7.1 (2002), file
``puma560.m``, which compiles the kinematic and dynamic parameters of P. Corke and
B. Armstrong-Hélouvry, "A search for consensus among model parameters reported for the
PUMA 560 robot", Proc. IEEE ICRA 1994, pp. 1608-1613 (standard DH, Paul's sign of the link
twists, SI units). roboticstoolbox-python's ``models.DH.Puma560`` carries the same values,
except that it adds a 26.45 in = 0.6718 m pedestal as ``d_1``; the paper's model has none
(its footnote 6: the base frame's origin is at the height of the shoulder joint), and
neither does this table.

Conventions: ``I`` is about the link's centre of mass in the link-frame axes, as
``[Ixx Iyy Izz Ixy Iyz Ixz]``; ``r`` is the centre of mass in the link frame; ``Jm``, ``B``
and ``Tc = (Tc+, Tc-)`` are referred to the motor side, ``G`` is the gear ratio (negative for
joints 1 and 3). The mass of link 1 is 0 (Armstrong found none; it does not enter the
torques, only its ``Izz`` = 0.35 kg m² about the waist axis does).
"""

from __future__ import annotations

import math

from blocks.robot import DHLink, SerialChain
from blocks.robot.rne import COULOMB_SMOOTHING

__all__ = ["PUMA560_TABLE", "puma560"]

_DEG = math.pi / 180.0

#: One dict per link (base to tip): the Release 7.1 ``puma560.m`` values.
PUMA560_TABLE: tuple[dict, ...] = (
    dict(a=0.0, d=0.0, alpha=math.pi / 2, m=0.0, r=(0.0, 0.0, 0.0),
         I=(0.0, 0.35, 0.0, 0.0, 0.0, 0.0),
         Jm=200e-6, G=-62.6111, B=1.48e-3, Tc=(0.395, -0.435),
         qlim=(-160 * _DEG, 160 * _DEG)),
    dict(a=0.4318, d=0.0, alpha=0.0, m=17.4, r=(-0.3638, 0.006, 0.2275),
         I=(0.13, 0.524, 0.539, 0.0, 0.0, 0.0),
         Jm=200e-6, G=107.815, B=0.817e-3, Tc=(0.126, -0.071),
         qlim=(-45 * _DEG, 225 * _DEG)),
    dict(a=0.0203, d=0.15005, alpha=-math.pi / 2, m=4.8, r=(-0.0203, -0.0141, 0.070),
         I=(0.066, 0.086, 0.0125, 0.0, 0.0, 0.0),
         Jm=200e-6, G=-53.7063, B=1.38e-3, Tc=(0.132, -0.105),
         qlim=(-225 * _DEG, 45 * _DEG)),
    dict(a=0.0, d=0.4318, alpha=math.pi / 2, m=0.82, r=(0.0, 0.019, 0.0),
         I=(1.8e-3, 1.3e-3, 1.8e-3, 0.0, 0.0, 0.0),
         Jm=33e-6, G=76.0364, B=71.2e-6, Tc=(11.2e-3, -16.9e-3),
         qlim=(-110 * _DEG, 170 * _DEG)),
    dict(a=0.0, d=0.0, alpha=-math.pi / 2, m=0.34, r=(0.0, 0.0, 0.0),
         I=(0.3e-3, 0.4e-3, 0.3e-3, 0.0, 0.0, 0.0),
         Jm=33e-6, G=71.923, B=82.6e-6, Tc=(9.26e-3, -14.5e-3),
         qlim=(-100 * _DEG, 100 * _DEG)),
    dict(a=0.0, d=0.0, alpha=0.0, m=0.09, r=(0.0, 0.0, 0.032),
         I=(0.15e-3, 0.15e-3, 0.04e-3, 0.0, 0.0, 0.0),
         Jm=33e-6, G=76.686, B=36.7e-6, Tc=(3.96e-3, -10.5e-3),
         qlim=(-266 * _DEG, 266 * _DEG)),
)


def puma560(*, friction: bool = True, motor_inertia: bool = True,
            coulomb_smoothing: float | None = COULOMB_SMOOTHING) -> SerialChain:
    """The PUMA-560 (Robotics Toolbox Release 7.1) as a 6-joint `SerialChain`, no pedestal.

    Parameters
    ----------
    friction, motor_inertia : bool
        Defaults of the chain's dynamics flags (viscous + Coulomb friction, reflected motor
        inertia ``G² Jm``); both on, as in the toolbox's ``rne``.
    coulomb_smoothing : float or None
        ε of the smooth Coulomb friction (`blocks.robot.rne.coulomb_torque`), rad/s; None:
        the toolbox's exact step.
    """
    links = [DHLink(**row) for row in PUMA560_TABLE]
    return SerialChain(links, name="puma560", friction=friction, motor_inertia=motor_inertia,
                       coulomb_smoothing=coulomb_smoothing)
