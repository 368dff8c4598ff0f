"""Robot blocks of Fig. 1: the plant (forward dynamics) and the joint controller (Section 7.3 (i)).

Both take the full chain (n = 6 for the PUMA-560; the spray task holds joint 6 with
``q̇_d6 = 0``) and call the chain's compiled CasADi Functions through `CompiledFunction`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import casadi as ca
import numpy as np

from ..compiled import CompiledFunction
from ..core import Block, Input, Output, ParameterError, check_positive, check_vector
from ..xp import NUMPY, Namespace, symbolic
from .chain import SerialChain

__all__ = ["RobotPlant", "InverseDynamicsJointController"]


class _ChainBlock(Block):
    """What the two robot blocks share: a checked `SerialChain` (and its n) and the choice
    of a C-compiled copy of their CasADi function (``native``)."""

    def __init__(self, chain: Any, *, period: Any, native: bool | None) -> None:
        super().__init__(period=period)
        if not isinstance(chain, SerialChain):
            raise ParameterError(f"{type(self).__name__}: parameter 'chain' must be a "
                                 f"SerialChain, got {type(chain).__name__}")
        self.chain = chain
        self.n = chain.n
        self.native = native


class RobotPlant(_ChainBlock):
    """The robot: ``d/dt [q, q̇] = [q̇, M(q)⁻¹ (tau − h(q, q̇))]`` (continuous).

    Parameters
    ----------
    chain : SerialChain
        The manipulator model (e.g. `diagrams.cases.section7.puma560.puma560`).
    q0, qd0 : array_like (n,), optional
        Initial joint positions (rad or m) and velocities; default zeros.
    friction, motor_inertia : bool, optional
        Override the chain's dynamics flags (see `SerialChain.rne`).
    native : bool or None
        Evaluate a C-compiled copy of the forward dynamics (`blocks.compiled.jit_compile`;
        its cost: docs/performance.md); None (default): by the function's size.

    Notes
    -----
    State ``x = [q, q̇]`` (2n). Outputs are the state, so they are not direct feedthrough:
    the plant breaks the control loop.
    """

    tau = Input("n", doc="joint torques (forces for prismatic joints)", unit="N m")
    q = Output("n", feedthrough=False, doc="joint positions", unit="rad")
    qd = Output("n", feedthrough=False, doc="joint velocities", unit="rad/s")

    def __init__(
        self,
        chain: SerialChain,
        q0: Sequence[float] | np.ndarray | None = None,
        qd0: Sequence[float] | np.ndarray | None = None,
        *,
        friction: bool | None = None,
        motor_inertia: bool | None = None,
        native: bool | None = None,
    ) -> None:
        super().__init__(chain, period=None, native=native)
        self.q0 = check_vector("RobotPlant", "q0", np.zeros(self.n) if q0 is None else q0,
                               self.n)
        self.qd0 = check_vector("RobotPlant", "qd0", np.zeros(self.n) if qd0 is None else qd0,
                                self.n)
        self._f = CompiledFunction(self._xdot_function(chain, friction, motor_inertia),
                                   jit=self.native)
        self._x, self._u = self._f.args[:2]  # a subclass may add parameter inputs
        self._xdot = self._f.res[0]

    def _xdot_function(self, chain: SerialChain, friction: bool | None,
                       motor_inertia: bool | None) -> ca.Function:
        """``Function("robot_xdot", [x, tau, ...], [xdot])``: the state derivative."""
        fd = chain.forward_dynamics_function(friction=friction, motor_inertia=motor_inertia)
        x, tau = ca.SX.sym("x", 2 * self.n), ca.SX.sym("tau", self.n)
        xdot = ca.vertcat(x[self.n:], fd(x[: self.n], x[self.n:], tau))
        return ca.Function("robot_xdot", [x, tau], [xdot])

    def initial_state(self) -> np.ndarray:
        return np.concatenate([self.q0, self.qd0])

    def output(self, t: float, x: Any, u: Any, xp: Namespace = NUMPY) -> tuple[Any, Any]:
        n = self.n
        return xp.copy(x[:n]), xp.copy(x[n:])  # copies: x is a view of the integrator's

    symbolic_output = symbolic(output)

    # one source: the numeric derivative is the CasADi function itself, called in place
    def derivative(self, t: float, x: np.ndarray, u: Any) -> np.ndarray:
        self._x[...] = x
        self._u[...] = u.tau
        self._f.trigger()
        return self._xdot.copy()

    def symbolic_derivative(self, t: Any, x: Any, u: Any) -> Any:
        return self._f(x, u.tau)  # the same CasADi function, as expressions


class InverseDynamicsJointController(_ChainBlock):
    """Joint controller of Section 7.3 (i): ``q̈_dj = K_dj (q̇_d − q̇)``, ``tau = RNE(q, q̇, q̈_dj)``.

    Parameters
    ----------
    chain : SerialChain
        The model used for the inverse dynamics.
    kd : float
        ``K_dj`` (1/s), > 0; the paper uses 100.
    period : float, optional, keyword-only
        Sample period (s); None (default) for a continuous controller.
    friction, motor_inertia : bool, optional
        Override the chain's dynamics flags.
    native : bool or None
        Evaluate a C-compiled copy of the RNE (`blocks.compiled.jit_compile`);
        None (default): by the function's size.
    """

    qd_d = Input("n", doc="desired joint velocities", unit="rad/s")
    q = Input("n", doc="measured joint positions", unit="rad")
    qd = Input("n", doc="measured joint velocities", unit="rad/s")
    tau = Output("n", feedthrough=True, doc="joint torques", unit="N m")

    def __init__(
        self,
        chain: SerialChain,
        kd: float = 100.0,
        *,
        period: Any = None,
        friction: bool | None = None,
        motor_inertia: bool | None = None,
        native: bool | None = None,
    ) -> None:
        super().__init__(chain, period=period, native=native)
        self.kd = check_positive("InverseDynamicsJointController", "kd", kd)
        rne = chain.inverse_dynamics_function(friction=friction, motor_inertia=motor_inertia)
        qd_d, q, qd = (ca.SX.sym(s, self.n) for s in ("qd_d", "q", "qd"))
        law = ca.Function("joint_control", [qd_d, q, qd], [rne(q, qd, self.kd * (qd_d - qd))])
        self._law = CompiledFunction(law, jit=self.native)  # the control law and RNE, one call
        self._args = self._law.args
        self._tau = self._law.res[0]

    # one source: the numeric output is the CasADi law itself, called in place
    def output(self, t: float, x: Any, u: Any) -> np.ndarray:
        a = self._args
        a[0][...] = u.qd_d
        a[1][...] = u.q
        a[2][...] = u.qd
        self._law.trigger()
        return self._tau.copy()

    def symbolic_output(self, t: Any, x: None, u: Any) -> Any:
        return self._law(u.qd_d, u.q, u.qd)  # the same control law and RNE, as expressions
