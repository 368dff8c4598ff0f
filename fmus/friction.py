"""The plant FMU's joint friction: the chain's own law, or another smoothing speed.

The chain's friction torque on joint i (`blocks.robot.chain`) is
``f_i(q̇) = |G|² B q̇ + |G| Tc(q̇)``. Since friction enters the rigid-body model as a joint
torque, ``fd(q, q̇, τ) = fd₀(q, q̇, τ - f(q̇))`` with ``fd₀`` the friction-free forward
dynamics. By default the Coulomb term is the chain's smooth law
(`blocks.robot.rne.coulomb_torque`, ε = ``chain.coulomb_smoothing``, 0.01 rad/s):

    Tc_ε(q̇) = a tanh(q̇/ε) + b tanh²(q̇/ε),   a = (Tc+ - Tc-)/2,  b = (Tc+ + Tc-)/2,

equal to Tc+ (resp. Tc-) to within e^{-2|q̇|/ε} once |q̇| ≫ ε, 0 at rest, infinitely smooth,
so the FMU computes what the native plant does. The exact step (``coulomb_smoothing=None``
on the chain) suits fixed-step integrators only: a variable-step solver such as CVode in
model exchange stalls on it ("mxstep steps taken"), and event indicators on q̇ would only
move the problem (a joint held at rest by friction makes q̇ chatter around 0, an endless
train of events). `chain_dynamics(..., coulomb_smoothing=ε)` builds the FMU with another ε
than the chain's. The law is stiff near rest (slope a|G|/ε), which an implicit solver
handles; a fixed-step co-simulation needs sub-steps h ≲ ε M_ii / (a |G|) (the FMU's
``substeps`` parameter) where friction is not cancelled by the controller.
"""

from __future__ import annotations

import math

import casadi as ca

from blocks.robot import SerialChain
from blocks.robot.rne import coulomb_torque

__all__ = ["chain_dynamics", "smooth_friction_dynamics"]


def smooth_friction_dynamics(chain: SerialChain, eps: float,
                             motor_inertia: bool | None = None) -> ca.Function:
    """``fd(q, qd, tau) -> qdd`` with viscous friction and the smoothed Coulomb friction.

    Parameters
    ----------
    chain : SerialChain
        The robot.
    eps : float
        Smoothing speed ε > 0, rad/s (m/s for a prismatic joint).
    motor_inertia : bool, optional
        Override the chain's flag.
    """
    if not (isinstance(eps, (int, float)) and math.isfinite(eps) and eps > 0):
        raise ValueError(f"coulomb_smoothing must be a speed > 0, got {eps!r}")
    fd0 = chain.forward_dynamics_function(friction=False, motor_inertia=motor_inertia)
    n = chain.n
    q, qd, tau = (ca.SX.sym(name, n) for name in ("q", "qd", "tau"))
    fric = []
    for i, link in enumerate(chain.links):
        g = abs(link.G)
        fric.append(g * g * link.B * qd[i] + g * coulomb_torque(link.Tc, qd[i], eps))
    qdd = fd0(q, qd, tau - ca.vertcat(*fric))
    return ca.Function("fd", [q, qd, tau], [qdd], ["q", "qd", "tau"], ["qdd"])


def chain_dynamics(chain: SerialChain, friction: bool | None, motor_inertia: bool | None,
                   coulomb_smoothing: float | None) -> ca.Function:
    """The forward dynamics a plant FMU compiles: the chain's own (``coulomb_smoothing``
    None), or with the Coulomb friction smoothed over ε = ``coulomb_smoothing`` (only when
    friction is on)."""
    use_friction = chain.friction if friction is None else bool(friction)
    if coulomb_smoothing is None or not use_friction:
        return chain.forward_dynamics_function(friction=friction, motor_inertia=motor_inertia)
    return smooth_friction_dynamics(chain, coulomb_smoothing, motor_inertia)
