"""The recursive Newton-Euler algorithm for a chain of joint transforms (`blocks.robot.links`).

Outward pass: angular velocity ``w``, angular acceleration ``wd`` and linear acceleration of
each frame origin, in the link's own frame, the base accelerated by ``-gravity``; the joint
point of link ``i`` (on its axis) is fixed to link ``i-1``, its origin is ``child_offset``
from it. Inward pass: force ``f`` and moment ``nm`` about the joint point that link ``i-1``
exerts on link ``i``, in frame ``i``; the joint torque is their projection on the joint axis
(moment for a revolute joint, force for a prismatic one) plus the drive terms (reflected
motor inertia ``G² Jm q̈``, friction ``|G| (B |G| q̇ + Tc(q̇))``, see `blocks.robot.chain`).
The Coulomb term is `coulomb_torque`: smoothed by default (``COULOMB_SMOOTHING``), the
exact step when the chain's ``coulomb_smoothing`` is None.

For standard DH (joint point = origin ``i-1``, axis z) it is the textbook recursion of
Luh, Walker and Paul as in the Robotics Toolbox ``rne``, term for term.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import casadi as ca
import numpy as np

from ..core import ParameterError
from .links import ChainLink

__all__ = ["COULOMB_SMOOTHING", "check_coulomb_smoothing", "coulomb_torque", "newton_euler"]

#: Default Coulomb smoothing speed ε (rad/s for a revolute joint, m/s for a prismatic one):
#: the chains' default law (docs/choices.md, "Friction at rest").
COULOMB_SMOOTHING = 0.01


def check_coulomb_smoothing(where: str, eps: Any) -> float | None:
    """``eps`` as the ε of `coulomb_torque`: None, or a finite speed > 0 (`ParameterError`
    naming ``where`` otherwise)."""
    if eps is None:
        return None
    if isinstance(eps, (bool, np.bool_)) or not isinstance(eps, (int, float, np.floating)) \
            or not np.isfinite(eps) or eps <= 0:
        raise ParameterError(f"{where}: parameter 'coulomb_smoothing' must be None or a speed "
                             f"> 0 (rad/s), got {eps!r}")
    return float(eps)


def coulomb_torque(tc: tuple[float, float], qd: ca.SX, eps: float | None) -> ca.SX:
    """The motor-side Coulomb friction ``Tc(q̇)`` of one joint.

    With ``eps`` (ε > 0), the smooth law ``a tanh(q̇/ε) + b tanh²(q̇/ε)``,
    ``a = (Tc+ − Tc−)/2``, ``b = (Tc+ + Tc−)/2``: 0 at rest, Tc+ (resp. Tc−) to within
    ``e^{-2|q̇|/ε}`` once ``|q̇| ≫ ε``, so a joint at rest feels a torque proportional to
    its round-off speed, not a sign decided by it. With ``eps=None`` the exact step:
    Tc+ for q̇ > 0, Tc− for q̇ < 0, 0 at rest.

    Parameters
    ----------
    tc : (float, float)
        ``(Tc+, Tc−)`` (N m, motor side; Tc− normally negative).
    qd : casadi.SX
        The joint speed (scalar).
    eps : float or None
        Smoothing speed ε, or None for the step.
    """
    tcp, tcm = tc
    if eps is None:
        return tcp * (qd > 0) + tcm * (qd < 0)
    w = ca.tanh(qd / eps)
    return 0.5 * (tcp - tcm) * w + 0.5 * (tcp + tcm) * w * w


def _outward(links: Sequence[ChainLink], q: ca.SX, qd: ca.SX, qdd: ca.SX,
             g: np.ndarray) -> tuple[list, ...]:
    """RNE outward pass: per link the rotation, the lever from its joint point to its
    origin, the inertial force at the COM and the moment about the COM (frame i)."""
    w = ca.SX.zeros(3)
    wd = ca.SX.zeros(3)
    acc = ca.SX(-g)
    rots, levers, forces, moments = [], [], [], []
    for i, link in enumerate(links):
        R = link.transform(q[i])[:3, :3]
        Rt = R.T
        z = ca.SX(link.joint_axis)
        x = link.joint_point
        if np.any(x):  # acceleration of the joint point, fixed to link i-1
            xs = ca.SX(x)
            acc = acc + ca.cross(wd, xs) + ca.cross(w, ca.cross(w, xs))
        pstar = link.child_offset(q[i])
        if link.prismatic:
            w_new = ca.mtimes(Rt, w)
            wd_new = ca.mtimes(Rt, wd)
            acc_new = (ca.mtimes(Rt, acc + z * qdd[i]) + ca.cross(wd_new, pstar)
                       + 2 * ca.cross(w_new, ca.mtimes(Rt, z * qd[i]))
                       + ca.cross(w_new, ca.cross(w_new, pstar)))
        else:
            wd_new = ca.mtimes(Rt, wd + z * qdd[i] + ca.cross(w, z * qd[i]))
            w_new = ca.mtimes(Rt, w + z * qd[i])
            acc_new = (ca.cross(wd_new, pstar) + ca.cross(w_new, ca.cross(w_new, pstar))
                       + ca.mtimes(Rt, acc))
        w, wd, acc = w_new, wd_new, acc_new
        r = ca.SX(np.asarray(link.r))
        Ic = ca.SX(link.I)
        a_com = ca.cross(wd, r) + ca.cross(w, ca.cross(w, r)) + acc
        forces.append(link.m * a_com)
        moments.append(ca.mtimes(Ic, wd) + ca.cross(w, ca.mtimes(Ic, w)))
        rots.append(R)
        levers.append(pstar)
    return rots, levers, forces, moments


def _drive_torque(link: ChainLink, t: ca.SX, qd: ca.SX, qdd: ca.SX,
                  use_fric: bool, use_jm: bool, eps: float | None) -> ca.SX:
    if use_jm and link.Jm != 0.0:
        t = t + link.G**2 * link.Jm * qdd
    if use_fric:
        gabs = abs(link.G)
        if link.B != 0.0:
            t = t + gabs * gabs * link.B * qd
        tcp, tcm = link.Tc
        if tcp != 0.0 or tcm != 0.0:
            t = t + gabs * coulomb_torque(link.Tc, qd, eps)
    return t


def newton_euler(links: Sequence[ChainLink], q: ca.SX, qd: ca.SX, qdd: ca.SX,
                 g: np.ndarray, use_fric: bool, use_jm: bool,
                 coulomb_smoothing: float | None = COULOMB_SMOOTHING) -> ca.SX:
    """Joint torques (n x 1 SX) of the chain ``links`` at ``q, q̇, q̈`` under gravity ``g``.

    ``use_fric`` / ``use_jm`` switch the friction and reflected motor-inertia terms on;
    ``coulomb_smoothing`` is the ε of `coulomb_torque` (None: the exact step).
    """
    rots, levers, forces, moments = _outward(links, q, qd, qdd, g)
    n = len(links)

    tau = []
    f = ca.SX.zeros(3)
    nm = ca.SX.zeros(3)
    for i in range(n - 1, -1, -1):
        link = links[i]
        r = ca.SX(np.asarray(link.r))
        lever = levers[i]  # joint point i -> origin i, frame i
        if i == n - 1:
            f_next, n_next = ca.SX.zeros(3), ca.SX.zeros(3)
            lever_next = lever
        else:
            Rn = rots[i + 1]
            f_next, n_next = ca.mtimes(Rn, f), ca.mtimes(Rn, nm)
            x_next = links[i + 1].joint_point
            lever_next = lever + ca.SX(x_next) if np.any(x_next) else lever
        # moment about joint point i of: the outer link's reaction (acting at its joint
        # point) and this link's inertial force (acting at its COM)
        nm = (n_next + ca.cross(lever_next, f_next)
              + ca.cross(lever + r, forces[i]) + moments[i])
        f = f_next + forces[i]
        axis = ca.mtimes(rots[i].T, ca.SX(link.joint_axis))  # joint axis in frame i
        t = ca.dot(f if link.prismatic else nm, axis)
        tau.append(_drive_torque(link, t, qd[i], qdd[i], use_fric, use_jm, coulomb_smoothing))
    return ca.vertcat(*reversed(tau))
