"""diagrams.linear.trim: equilibria of the pendulum and the double integrator, known in closed
form, and cases with none."""

from __future__ import annotations

import numpy as np
import pytest

from blocks import Constant, StateSpace
from blocks.library import ODE
from blocks.library.integrators import DiscreteIntegrator
from diagrams import Diagram
from diagrams.linear import LinearizationError, OperatingPoint, TrimError, linearize, trim

G, L, B = 9.81, 1.0, 0.5


def _pendulum() -> Diagram:
    d = Diagram("pendulum")
    d.add(pend=ODE(lambda t, x, u: np.array([x[1], -G / L * np.sin(x[0]) - B * x[1] + u[0]]),
                   x0=[0.0, 0.0]))
    return d


@pytest.mark.parametrize(("start", "angle"), [(3.0, np.pi), (0.4, 0.0), (-3.5, -np.pi)])
def test_pendulum_hanging_and_upright_equilibria(start, angle):
    op = trim(_pendulum(), inputs={"pend.u": 0.0},
              guess=OperatingPoint(states={"pend": [start, 0.2]}))
    np.testing.assert_allclose(op.states["pend"], [angle, 0.0], atol=1e-12)
    poles = np.sort(linearize(_pendulum(), op, inputs=["pend.u"], outputs=["pend.x"]).poles().real)
    c = np.cos(angle) * G / L  # s^2 + B s + c
    np.testing.assert_allclose(poles, np.sort(np.roots([1.0, B, c]).real), rtol=1e-12)


def test_pendulum_held_at_an_angle_solves_for_the_torque():
    op = trim(_pendulum(), inputs={"pend.u": 0.0}, outputs={"pend.x": [np.pi / 6, 0.0]},
              free=["pend.u"])
    np.testing.assert_allclose(op.inputs["pend.u"], [G / L * np.sin(np.pi / 6)], rtol=1e-12)
    np.testing.assert_allclose(op.states["pend"], [np.pi / 6, 0.0], atol=1e-12)


def _double_integrator() -> Diagram:
    d = Diagram("double_integrator")
    d.add(p=StateSpace(([[0, 1], [0, 0]], [[0], [1]], np.eye(2), np.zeros((2, 1)))))
    return d


def test_double_integrator_rests_anywhere_at_zero_input_and_where_asked():
    op = trim(_double_integrator(), inputs={"p.u": 0.0}, outputs={"p.y": [2.0, 0.0]},
              free=["p.u"])
    np.testing.assert_allclose(op.states["p"], [2.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(op.inputs["p.u"], [0.0], atol=1e-12)


def test_no_equilibrium_is_a_clear_error():
    d = _double_integrator()
    d.add(push=Constant(1.0))
    d.connect("push.y", "p.u")
    with pytest.raises(TrimError, match=r"no equilibrium found: d/dt of state p\[1\] stays at 1"):
        trim(d)  # x'' = 1: never at rest
    with pytest.raises(TrimError, match=r"d/dt of state p\[0\] stays at 0.5"):
        # at rest means x' = 0, so a target x' = 1 cannot be met: the best point splits it
        trim(_double_integrator(), inputs={"p.u": 0.0}, outputs={"p.y": [2.0, 1.0]},
             free=["p.u"])


def test_discrete_fixed_point_and_its_absence():
    d = Diagram("acc")
    d.add(acc=DiscreteIntegrator(period=0.1, x0=3.0))
    op = trim(d, inputs={"acc.u": 0.0})  # x+ = x + T u: every x is fixed at u = 0
    np.testing.assert_allclose(op.states["acc"], [3.0])
    with pytest.raises(TrimError, match=r"update of state acc stays at 0.05"):
        trim(d, inputs={"acc.u": 0.5})


def test_bad_trim_arguments():
    with pytest.raises(LinearizationError, match=r"free input\(s\) \['pend.v'\]"):
        trim(_pendulum(), inputs={"pend.u": 0.0}, free=["pend.v"])
    with pytest.raises(LinearizationError, match="target of 'pend.x' must have 2 values"):
        trim(_pendulum(), inputs={"pend.u": 0.0}, outputs={"pend.x": [1.0]})
