"""RobotPlant and InverseDynamicsJointController (Section 7.3 (i)), called directly."""

from __future__ import annotations

import math

import numpy as np
import pytest

from blocks.core import ParameterError
from blocks.robot import InverseDynamicsJointController, RobotPlant
from diagrams.cases.section7.puma560 import puma560

Q0 = np.array([-0.316, 1.368, -3.821, -0.401, 0.923, 0.0])


@pytest.fixture(scope="module")
def chain():
    return puma560()


def _port(block, name, outputs=True):
    ports = block.outputs if outputs else block.inputs
    return next(p for p in ports if p.name == name)


def test_plant_ports_state_and_outputs(chain):
    plant = RobotPlant(chain, q0=Q0, qd0=np.arange(6) * 0.1)
    assert plant.is_continuous and plant.n == 6
    assert [p.name for p in plant.inputs] == ["tau"]
    assert [p.name for p in plant.outputs] == ["q", "qd"]
    assert not _port(plant, "q").feedthrough and not _port(plant, "qd").feedthrough
    assert plant.port_shape(_port(plant, "tau", outputs=False)) == (6,)
    x0 = plant.initial_state()
    np.testing.assert_array_equal(x0, np.r_[Q0, np.arange(6) * 0.1])
    q, qd = plant.output(0.0, x0, plant.input_tuple(np.zeros(6)))
    np.testing.assert_array_equal(q, Q0)
    np.testing.assert_array_equal(qd, np.arange(6) * 0.1)
    q[0] = 99.0  # outputs are copies, not views of the state
    assert x0[0] == Q0[0]


def test_plant_derivative_is_forward_dynamics(chain):
    plant = RobotPlant(chain)
    fd = chain.forward_dynamics_function()
    rng = np.random.default_rng(0)
    for _ in range(5):
        x = rng.uniform(-2, 2, 12)
        tau = rng.uniform(-20, 20, 6)
        dx = plant.derivative(0.0, x, plant.input_tuple(tau))
        np.testing.assert_array_equal(dx[:6], x[6:])
        np.testing.assert_allclose(dx[6:], np.array(fd(x[:6], x[6:], tau)).ravel(), rtol=1e-13,
                                   atol=1e-12)


def test_plant_holds_still_under_gravity_torque(chain):
    """tau = g(q) (RNE at rest) gives qdd = 0; tau = 0 lets the arm fall."""
    rne = chain.inverse_dynamics_function()
    plant = RobotPlant(chain, q0=Q0)
    x = plant.initial_state()
    g = np.array(rne(Q0, np.zeros(6), np.zeros(6))).ravel()
    assert np.abs(g).max() > 10.0  # the shoulder carries tens of N m
    np.testing.assert_allclose(plant.derivative(0.0, x, plant.input_tuple(g)), 0.0, atol=1e-12)
    assert np.abs(plant.derivative(0.0, x, plant.input_tuple(np.zeros(6)))[6:]).max() > 1.0


def test_plant_parameter_validation(chain):
    with pytest.raises(ParameterError, match="'q0' must have length 6"):
        RobotPlant(chain, q0=[0.0] * 5)
    with pytest.raises(ParameterError, match="'qd0' must be finite"):
        RobotPlant(chain, qd0=[0, 0, 0, math.nan, 0, 0])
    with pytest.raises(ParameterError, match="'chain'"):
        RobotPlant("puma")


def test_controller_ports_and_output(chain):
    ctrl = InverseDynamicsJointController(chain)
    assert ctrl.is_continuous and ctrl.kd == 100.0
    assert [p.name for p in ctrl.inputs] == ["qd_d", "q", "qd"]
    assert _port(ctrl, "tau").feedthrough
    rne = chain.inverse_dynamics_function()
    rng = np.random.default_rng(1)
    qd_d, q, qd = rng.uniform(-1, 1, (3, 6))
    tau = ctrl.output(0.0, None, ctrl.input_tuple(qd_d, q, qd))
    np.testing.assert_allclose(tau, np.array(rne(q, qd, 100.0 * (qd_d - qd))).ravel(),
                               rtol=1e-14, atol=1e-12)
    tau2 = ctrl.output(0.0, None, ctrl.input_tuple(qd, q, qd))  # no error: gravity + C + friction
    np.testing.assert_allclose(tau2, np.array(rne(q, qd, np.zeros(6))).ravel(), atol=1e-12)
    assert tau[0] != tau2[0]  # the first result was copied, not overwritten


def test_controller_timing_and_validation(chain):
    ctrl = InverseDynamicsJointController(chain, kd=50.0, period=0.005)
    assert not ctrl.is_continuous and float(ctrl.period) == 0.005
    for bad in (0.0, -1.0, math.inf):
        with pytest.raises(ParameterError, match="'kd'"):
            InverseDynamicsJointController(chain, kd=bad)


@pytest.mark.parametrize("friction", [True, False])
def test_controller_plus_plant_give_first_order_joint_speeds(chain, friction):
    """With the same model, qdd = K_dj (qd_d - qd) exactly (Section 7.3 (i))."""
    ctrl = InverseDynamicsJointController(chain, kd=100.0, friction=friction)
    plant = RobotPlant(chain, friction=friction)
    rng = np.random.default_rng(2)
    worst = 0.0
    for _ in range(20):
        x = np.r_[rng.uniform(-math.pi, math.pi, 6), rng.uniform(-1.5, 1.5, 6)]
        qd_d = rng.uniform(-1, 1, 6)
        qd_d[5] = 0.0  # joint 6 held (Section 7)
        tau = ctrl.output(0.0, None, ctrl.input_tuple(qd_d, x[:6], x[6:]))
        qdd = plant.derivative(0.0, x, plant.input_tuple(tau))[6:]
        want = 100.0 * (qd_d - x[6:])
        worst = max(worst, np.abs(qdd - want).max() / np.abs(want).max())
    assert worst < 1e-11


def test_closed_loop_rk4_follows_the_exponential(chain):
    """RK4 on 0.5 ms of controller + plant: qd(t) = qd_d + (qd(0) - qd_d) exp(-K_dj t)."""
    ctrl = InverseDynamicsJointController(chain)
    plant = RobotPlant(chain, q0=Q0)
    qd_d = np.array([0.3, -0.2, 0.5, 0.1, -0.4, 0.0])

    def f(x):
        tau = ctrl.output(0.0, None, ctrl.input_tuple(qd_d, x[:6], x[6:]))
        return plant.derivative(0.0, x, plant.input_tuple(tau))

    x, h, steps = plant.initial_state(), 5e-4, 100
    for _ in range(steps):
        k1 = f(x)
        k2 = f(x + 0.5 * h * k1)
        k3 = f(x + 0.5 * h * k2)
        k4 = f(x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    t = h * steps
    decay = math.exp(-100.0 * t)
    np.testing.assert_allclose(x[6:], qd_d * (1 - decay), atol=1e-6)
    np.testing.assert_allclose(x[:6], Q0 + qd_d * (t - (1 - decay) / 100.0), atol=1e-8)


def test_native_blocks_equal_interpreted(chain):
    """The C-compiled hot path (native=True) gives the interpreted results."""
    rng = np.random.default_rng(3)
    plant, plant_c = RobotPlant(chain), RobotPlant(chain, native=True)
    ctrl, ctrl_c = (InverseDynamicsJointController(chain, native=flag) for flag in (False, True))
    for _ in range(5):
        x = rng.uniform(-2, 2, 12)
        u = ctrl.input_tuple(*rng.uniform(-1, 1, (3, 6)))
        np.testing.assert_allclose(ctrl_c.output(0, None, u), ctrl.output(0, None, u),
                                   rtol=1e-12, atol=1e-12)
        tau = plant.input_tuple(rng.uniform(-20, 20, 6))
        np.testing.assert_allclose(plant_c.derivative(0, x, tau), plant.derivative(0, x, tau),
                                   rtol=1e-11, atol=1e-11)
