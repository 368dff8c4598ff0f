"""A robot that is not its model: payload on the last link, scaled friction.

For robustness studies the plant differs from the model the controller uses. The
perturbation enters the compiled dynamics as *parameters*, so one compiled function serves
every perturbed run (only numbers change between runs):

    (M(q) + M_p(q)) q̈ = τ − h₀(q, q̇) − h_p(q, q̇) − s_v τ_v(q̇) − s_c τ_c(q̇)

with M, h₀ the chain's inertia (incl. reflected motor inertia) and Coriolis/gravity torques,
τ_v = G² B q̇ and τ_c = |G| Tc(q̇) the chain's viscous and Coulomb friction (`blocks.robot.rne`)
scaled by ``viscous_scale`` s_v and ``coulomb_scale`` s_c, and the payload a rigid body fixed
in the last frame: mass m, centre of mass c (in that frame), inertia I_c about c (frame axes):

    M_p = m J_cᵀ J_c + J_ωᵀ I_w J_ω,
    h_p = m J_cᵀ (J̇_c q̇ − g) + J_ωᵀ (I_w J̇_ω q̇ + ω × I_w ω),   I_w = R I_c Rᵀ,

J_c the Jacobian of c in the base frame, J_ω the angular rows of the geometric Jacobian.
With no payload and both scales 1 it is the chain's forward dynamics (to rounding).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import casadi as ca
import numpy as np

from ..core import ParameterError, check_vector
from .chain import SerialChain
from .links import inertia_matrix
from .plant import RobotPlant
from .rne import coulomb_torque

__all__ = ["PerturbedRobotPlant"]

N_THETA = 12  # m, c (3), I_c (6: Ixx Iyy Izz Ixy Iyz Ixz), s_v, s_c


def _payload_terms(chain: SerialChain, q: ca.SX, qd: ca.SX, th: ca.SX) -> tuple[ca.SX, ca.SX]:
    """M_p(q) and h_p(q, q̇) of the payload whose parameters are ``th[0:10]``."""
    m, c_local = th[0], th[1:4]
    xx, yy, zz, xy, yz, xz = (th[4 + k] for k in range(6))
    Ic = ca.vertcat(ca.horzcat(xx, xy, xz), ca.horzcat(xy, yy, yz), ca.horzcat(xz, yz, zz))
    tip = chain.frames(q)[-1]
    R = tip[:3, :3]
    c = ca.mtimes(R, c_local) + tip[:3, 3]
    Jc = ca.jacobian(c, q)
    Jw = chain.jacobian(q)[3:, :]
    Iw = ca.mtimes([R, Ic, R.T])
    w = ca.mtimes(Jw, qd)
    jc_dot_qd = ca.mtimes(ca.jacobian(ca.mtimes(Jc, qd), q), qd)
    jw_dot_qd = ca.mtimes(ca.jacobian(w, q), qd)
    g = ca.SX(np.asarray(chain.gravity, float))
    Mp = m * ca.mtimes(Jc.T, Jc) + ca.mtimes([Jw.T, Iw, Jw])
    hp = (m * ca.mtimes(Jc.T, jc_dot_qd - g)
          + ca.mtimes(Jw.T, ca.mtimes(Iw, jw_dot_qd) + ca.cross(w, ca.mtimes(Iw, w))))
    return Mp, hp


def _friction_terms(chain: SerialChain, qd: ca.SX) -> tuple[ca.SX, ca.SX]:
    """The chain's viscous and Coulomb friction torques, as in `blocks.robot.rne`."""
    visc, coul = [], []
    for i, link in enumerate(chain.links):
        gabs = abs(link.G)
        visc.append(gabs * gabs * link.B * qd[i])
        coul.append(gabs * coulomb_torque(link.Tc, qd[i], chain.coulomb_smoothing))
    return ca.vertcat(*visc), ca.vertcat(*coul)


def perturbed_xdot(chain: SerialChain, *, friction: bool = True,
                   motor_inertia: bool | None = None) -> ca.Function:
    """``Function("robot_xdot_perturbed", [x, tau, theta], [xdot])`` (module docstring)."""
    n = chain.n
    x, tau, th = ca.SX.sym("x", 2 * n), ca.SX.sym("tau", n), ca.SX.sym("theta", N_THETA)
    q, qd = x[:n], x[n:]
    M = chain.inertia(q, motor_inertia=motor_inertia)
    h = chain.bias(q, qd, friction=False)
    Mp, hp = _payload_terms(chain, q, qd, th)
    rhs = tau - h - hp
    if friction:
        visc, coul = _friction_terms(chain, qd)
        rhs = rhs - th[10] * visc - th[11] * coul
    qdd = ca.solve(M + Mp, rhs)
    return ca.Function("robot_xdot_perturbed", [x, tau, th], [ca.vertcat(qd, qdd)])


class PerturbedRobotPlant(RobotPlant):
    """`RobotPlant` with a payload on the last link and scaled friction (module docstring).

    Parameters
    ----------
    chain, q0, qd0, friction, motor_inertia, native
        As for `RobotPlant`.
    payload_mass : float
        m, kg (>= 0).
    payload_com : array_like (3,)
        c in the last link's frame, m.
    payload_inertia : array_like (6,) or (3, 3)
        I_c about c, ``[Ixx Iyy Izz Ixy Iyz Ixz]`` in the last frame's axes, kg m².
    viscous_scale, coulomb_scale : float
        s_v, s_c (>= 0): 1 is the chain's friction.

    Attributes
    ----------
    theta : ndarray (12,)
        The perturbation as the compiled function's parameter vector ``[m, c (3), I_c (6:
        Ixx Iyy Izz Ixy Iyz Ixz), s_v, s_c]``; tunable (`blocks.core.Block.tunable`).

    Notes
    -----
    `set_perturbation` changes any of them between runs without rebuilding anything; the
    compiled mode (`CompiledSimulator(..., tunable=["robot.theta"])`) reads ``theta`` at each
    run the same way.
    """

    tunable = ("theta",)

    def __init__(self, chain: SerialChain, q0: Sequence[float] | np.ndarray | None = None,
                 qd0: Sequence[float] | np.ndarray | None = None, *,
                 friction: bool | None = None, motor_inertia: bool | None = None,
                 native: bool | None = None, payload_mass: float = 0.0,
                 payload_com: Any = (0.0, 0.0, 0.0), payload_inertia: Any = (0.0,) * 6,
                 viscous_scale: float = 1.0, coulomb_scale: float = 1.0) -> None:
        self._friction = chain.friction if friction is None else bool(friction)
        self._motor_inertia = motor_inertia
        super().__init__(chain, q0, qd0, friction=friction, motor_inertia=motor_inertia,
                         native=native)
        self._theta = self.theta = self._f.args[2]  # the numeric function's own input buffer
        self.set_perturbation(payload_mass=payload_mass, payload_com=payload_com,
                              payload_inertia=payload_inertia, viscous_scale=viscous_scale,
                              coulomb_scale=coulomb_scale)

    def _xdot_function(self, chain: SerialChain, friction: bool | None,
                       motor_inertia: bool | None) -> ca.Function:
        return perturbed_xdot(chain, friction=self._friction, motor_inertia=motor_inertia)

    def derivative(self, t: float, x: np.ndarray, u: Any) -> np.ndarray:
        if self.theta is not self._theta:  # a new array assigned to ``theta``
            self._theta[...] = self.theta
        return super().derivative(t, x, u)

    def symbolic_derivative(self, t: Any, x: Any, u: Any, p: Any = None) -> Any:
        """The perturbed dynamics as expressions of ``theta`` (``p.theta``: a symbol when
        the compiled mode tunes it)."""
        return self._f(x, u.tau, self.theta if p is None else p.theta)

    def set_perturbation(self, **values: Any) -> None:
        """Set ``payload_mass``, ``payload_com``, ``payload_inertia``, ``viscous_scale`` or
        ``coulomb_scale`` (the others keep their values); checked, named on error."""
        who = "PerturbedRobotPlant"
        unknown = sorted(set(values) - {"payload_mass", "payload_com", "payload_inertia",
                                        "viscous_scale", "coulomb_scale"})
        if unknown:
            raise ParameterError(f"{who}: unknown parameter(s) {unknown}")
        th = np.asarray(self.theta, dtype=float).copy()
        for name, idx in (("payload_mass", 0), ("viscous_scale", 10), ("coulomb_scale", 11)):
            if name in values:
                v = values[name]
                if isinstance(v, bool) or not isinstance(v, (int, float, np.floating)) or not (
                        np.isfinite(v) and v >= 0):
                    raise ParameterError(f"{who}: parameter {name!r} must be a finite number "
                                         f">= 0, got {v!r}")
                th[idx] = float(v)
        if "payload_com" in values:
            th[1:4] = check_vector(who, "payload_com", values["payload_com"], 3)
        if "payload_inertia" in values:
            try:
                Ic = inertia_matrix(values["payload_inertia"], who)
            except ValueError as exc:
                raise ParameterError(f"{who}: parameter 'payload_inertia': {exc}") from exc
            if np.linalg.eigvalsh(Ic).min() < -1e-12:
                raise ParameterError(f"{who}: parameter 'payload_inertia' must be positive "
                                     f"semi-definite, got {Ic.tolist()}")
            th[4:10] = [Ic[0, 0], Ic[1, 1], Ic[2, 2], Ic[0, 1], Ic[1, 2], Ic[0, 2]]
        self._theta[...] = th
        self.theta = self._theta
        self.payload_mass, self.viscous_scale, self.coulomb_scale = th[0], th[10], th[11]
        self.payload_com, self.payload_inertia = th[1:4].copy(), th[4:10].copy()
