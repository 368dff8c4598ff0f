"""Denavit-Hartenberg tables: the standard (distal) and the modified (Craig, proximal) convention.

Standard DH, `DHLink`: link ``i`` (1-based) carries frame ``i``; the transform from frame
``i-1`` to frame ``i`` is

    A_i(q_i) = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i),

with ``theta_i = q_i + offset_i`` for a revolute joint (``d_i = q_i + offset_i`` for a
prismatic one). Joint ``i`` moves about/along the z axis of frame ``i-1``.

Modified DH (J. J. Craig, *Introduction to Robotics*, ch. 3), `modified_dh_link`: the row
``i`` holds ``a_{i-1}``, ``alpha_{i-1}`` (of the previous link) with ``d_i``, ``theta_i``:

    A_i(q_i) = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i),

so joint ``i`` moves about/along the z axis of frame ``i`` itself, and frame ``i`` sits at
joint ``i`` (manufacturers publish this form, e.g. the Franka Panda). A modified-DH row is a
`blocks.robot.links.JointLink` with origin ``Rx(alpha) Tx(a) Tz(d)``; the COM ``r`` and the
inertia ``I`` are in frame ``i``, as for standard DH.

``SerialChain.from_dh(table)`` and ``SerialChain.from_modified_dh(table)`` build a chain from
a table of dicts (one per link, the `DHLink` / `modified_dh_link` keywords).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ..core import ParameterError
from .links import ChainLink, JointLink, _finite, homogeneous

__all__ = ["DHLink", "dh_transform", "modified_dh_link"]


@dataclass(frozen=True, kw_only=True)
class DHLink(ChainLink):
    """One row of a standard-DH table with the link's inertial and drive parameters.

    Parameters
    ----------
    a, d, alpha : float
        DH link length (m), link offset (m) and twist (rad).
    offset : float
        Joint-coordinate offset: ``theta = q + offset`` (revolute) or ``d = q + offset``
        (prismatic; then the ``d`` field is ignored).
    **kwargs
        The inertial, drive and limit data of `blocks.robot.links.ChainLink` (``m``, ``r``,
        ``I``, ``Jm``, ``G``, ``B``, ``Tc``, ``prismatic``, ``qlim``, ``qd_max``,
        ``tau_max``, ``name``); ``r`` and ``I`` are in frame ``i``.
    """

    a: float = 0.0
    d: float = 0.0
    alpha: float = 0.0
    offset: float = 0.0

    def __post_init__(self) -> None:
        for name in ("a", "d", "alpha", "offset"):
            object.__setattr__(self, name, _finite("DHLink", name, getattr(self, name)))
        super().__post_init__()

    @property
    def joint_axis(self) -> np.ndarray:
        """The joint axis in frame ``i-1``: its z axis."""
        return np.array([0.0, 0.0, 1.0])

    @property
    def joint_point(self) -> np.ndarray:
        """A point of the joint axis in frame ``i-1``: its origin."""
        return np.zeros(3)

    def transform(self, qi: Any) -> ca.SX:
        """``A_i``: frame ``i-1`` to frame ``i`` for joint value ``qi`` (4x4 SX)."""
        if self.prismatic:
            return dh_transform(0.0, qi + self.offset, self.a, self.alpha)
        return dh_transform(qi + self.offset, self.d, self.a, self.alpha)

    def child_offset(self, qi: Any) -> ca.SX:
        """``o_i − o_{i-1}`` in frame ``i``: ``[a, d sin(alpha), d cos(alpha)]``."""
        dval = qi + self.offset if self.prismatic else self.d
        return ca.vertcat(self.a, dval * math.sin(self.alpha), dval * math.cos(self.alpha))


def dh_transform(theta: Any, d: Any, a: float, alpha: float) -> ca.SX:
    """The standard-DH homogeneous transform ``Rz(theta) Tz(d) Tx(a) Rx(alpha)`` (4x4 SX)."""
    ct, st = ca.cos(theta), ca.sin(theta)
    ca_, sa = math.cos(alpha), math.sin(alpha)
    # exact zeros for the common twists keep the expressions small
    ca_ = 0.0 if abs(ca_) < 1e-15 else ca_
    sa = 0.0 if abs(sa) < 1e-15 else sa
    return ca.vertcat(
        ca.horzcat(ct, -st * ca_, st * sa, a * ct),
        ca.horzcat(st, ct * ca_, -ct * sa, a * st),
        ca.horzcat(0.0, sa, ca_, d),
        ca.horzcat(0.0, 0.0, 0.0, 1.0),
    )


def _rx(alpha: float) -> np.ndarray:
    c, s = math.cos(alpha), math.sin(alpha)
    c = 0.0 if abs(c) < 1e-15 else c
    s = 0.0 if abs(s) < 1e-15 else s
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def modified_dh_link(*, a: float = 0.0, d: float = 0.0, alpha: float = 0.0,
                     offset: float = 0.0, theta: float = 0.0, **kwargs: Any) -> JointLink:
    """One modified-DH (Craig) row as a `JointLink`: ``Rx(alpha) Tx(a) Rz(theta) Tz(d)``.

    Parameters
    ----------
    a, alpha : float
        ``a_{i-1}`` (m) and ``alpha_{i-1}`` (rad): length and twist of the previous link.
    d : float
        ``d_i`` (m); ignored for a prismatic joint (then ``d_i = q_i + offset``).
    offset : float
        Joint-coordinate offset: ``theta_i = q_i + offset`` (revolute) or
        ``d_i = q_i + offset`` (prismatic).
    theta : float
        The fixed ``theta_i`` of a prismatic joint (rad); must be 0 for a revolute one (use
        ``offset``).
    **kwargs
        The `ChainLink` data (``m``, ``r``, ``I`` in frame ``i``, drive data, limits, name).
    """
    a, d, alpha = (_finite("modified_dh_link", k, v)
                   for k, v in (("a", a), ("d", d), ("alpha", alpha)))
    theta = _finite("modified_dh_link", "theta", theta)
    prismatic = bool(kwargs.get("prismatic", False))
    R = _rx(alpha)
    if prismatic:
        ct, st = math.cos(theta), math.sin(theta)
        R = R @ np.array([[ct, -st, 0.0], [st, ct, 0.0], [0.0, 0.0, 1.0]])
        origin = homogeneous(R, [a, 0.0, 0.0])
    else:
        if theta != 0.0:
            raise ParameterError("modified_dh_link: parameter 'theta' is for prismatic joints; "
                                 "a revolute joint's fixed angle is its 'offset'")
        origin = homogeneous(R, np.array([a, 0.0, 0.0]) + R @ np.array([0.0, 0.0, d]))
    return JointLink(origin=origin, axis=(0.0, 0.0, 1.0), offset=offset, **kwargs)

