"""diagrams.linear.linearize against independent computations: the analytic linearisation of
the README's PD loop (continuous and sampled, and from a snapshot of its run), finite
differences of the interpreted simulation, Section 7 from a snapshot at t = 4 s, and the
refusals (a block without a symbolic form, bad signals and points)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from blocks import FunctionBlock, StateSpace, TimeFunction, ZeroOrderHold
from blocks.core import Block, Input, Output
from blocks.library import ODE
from diagrams import Diagram, Simulator
from diagrams.linear import LinearizationError, OperatingPoint, linearize
from diagrams.linear.snapshots import from_snapshot

K = np.array([[20.0, 5.0]])  # the README's PD gains


def _pd_loop(sampled: bool, x0=(0.0, 0.0), ref=np.sin) -> Diagram:
    d = Diagram("pd_loop")
    period = 0.0005 if sampled else None
    d.add(plant=StateSpace(([[0, 1], [0, 0]], [[0], [1]], np.eye(2), np.zeros((2, 1))), x0=x0),
          ref=TimeFunction(ref, period=period),
          pd=FunctionBlock(lambda t, xs, r: -20 * (xs[0] - r[0]) - 5 * xs[1],
                           inputs={"xs": 2, "r": 1}, outputs={"u": 1}, period=period))
    if sampled:
        d.add(sensor=ZeroOrderHold(n=2, period=0.005))
        d.connect("plant.y", "sensor.u")
        d.connect("sensor.y", "pd.xs")
    else:
        d.connect("plant.y", "pd.xs")
    d.connect("ref.y", "pd.r")
    d.connect("pd.u", "plant.u")
    return d


def test_readme_pd_loop_continuous_is_the_analytic_model():
    sys = linearize(_pd_loop(False), inputs=["ref.y"], outputs=["plant.y"])
    assert sys.dt == 0
    np.testing.assert_array_equal(sys.A, [[0.0, 1.0], [-20.0, -5.0]])
    np.testing.assert_array_equal(sys.B, [[0.0], [20.0]])
    np.testing.assert_array_equal(sys.C, np.eye(2))
    np.testing.assert_array_equal(sys.D, np.zeros((2, 1)))
    assert list(sys.state_labels) == ["plant[0]", "plant[1]"]
    assert list(sys.input_labels) == ["ref/y"]
    np.testing.assert_allclose(np.sort_complex(sys.poles()),
                               np.sort_complex(np.roots([1.0, 5.0, 20.0])), rtol=1e-12)


def test_readme_pd_loop_sampled_is_the_analytic_lifted_model():
    """Sensor every 5 ms, PD every 0.5 ms, x'' = u: over the hyperperiod (10 base ticks h),
    x_{j+1} = Phi x_j + Gam u_j with u_j = -K x_0 + 20 r_j (the held sample x_0); RK4 is
    exact on this plant (a cubic in t)."""
    sys = linearize(_pd_loop(True), inputs=["ref.y"], outputs=["plant.y"])
    h, n = 0.0005, 10
    Phi, Gam = np.array([[1.0, h], [0.0, 1.0]]), np.array([[h * h / 2], [h]])
    powers = [np.linalg.matrix_power(Phi, k) for k in range(n + 1)]
    A = powers[n] - sum(powers[n - 1 - j] @ Gam @ K for j in range(n))
    B = np.hstack([20.0 * powers[n - 1 - j] @ Gam for j in range(n)])
    assert sys.dt == pytest.approx(0.005)
    np.testing.assert_allclose(sys.A, A, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(sys.B, B, rtol=1e-12, atol=1e-15)
    # outputs: x_i at each base tick i (the plant is continuous), from x_0 and u_0 .. u_{i-1}
    C = np.vstack([powers[i] - sum(powers[i - 1 - j] @ Gam @ K for j in range(i))
                   for i in range(n)])
    D = np.zeros((2 * n, n))
    for i in range(n):
        for j in range(i):
            D[2 * i:2 * i + 2, [j]] = 20.0 * powers[i - 1 - j] @ Gam
    np.testing.assert_allclose(sys.C, C, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(sys.D, D, rtol=1e-12, atol=1e-15)
    assert sys.input_labels[3] == "ref/y@3" and sys.output_labels[3] == "plant/y[1]@1"


@pytest.mark.parametrize("phase", [3, 9])
def test_lifted_model_from_between_the_sensor_firings_has_the_held_sample_as_state(phase):
    """t = phase base ticks after a sensor firing: the held sample s is a state of the model;
    A from the linear recurrence of the loop, written out here (x_{j+1} = Phi x_j + Gam u_j,
    u_j = -K s_j, s_j = x_j when the sensor fires, else held)."""
    h = 0.0005
    x0, s0 = np.array([0.2, -0.1]), np.array([0.25, 0.0])
    op = OperatingPoint(t=phase * h, states={"plant": x0}, outputs={"sensor.y": s0})
    sys = linearize(_pd_loop(True, x0=x0), op, inputs=["ref.y"], outputs=["plant.y"])
    assert list(sys.state_labels) == ["plant[0]", "plant[1]", "sensor/y[0]:held",
                                      "sensor/y[1]:held"]
    Phi, Gam = np.array([[1.0, h], [0.0, 1.0]]), np.array([h * h / 2, h])

    def window(z):
        x, s = z[:2].copy(), z[2:].copy()
        for j in range(10):
            if (phase + j) % 10 == 0:
                s = x.copy()
            x = Phi @ x + Gam * float(-(K @ s)[0])
        return np.concatenate([x, s])

    A = np.column_stack([window(e) for e in np.eye(4)])
    np.testing.assert_allclose(sys.A, A, rtol=1e-12, atol=1e-15)
    with pytest.raises(LinearizationError, match=r"output\(s\) \['nope.y'\]"):
        linearize(_pd_loop(True), OperatingPoint(outputs={"nope.y": [0.0]}),
                  inputs=["ref.y"], outputs=["plant.y"])


def test_a_single_rate_discrete_part_is_discrete_with_its_period():
    """x+ = x + T u, u = -k x + r, both every 10 ms (a faster block elsewhere sets a 1 ms base
    tick): one period, one copy of each signal, A = 1 - T k."""
    from blocks import Constant, Gain, Sum
    from blocks.library.integrators import DiscreteIntegrator

    d = Diagram("single_rate")
    d.add(acc=DiscreteIntegrator(period=0.01, x0=0.5), k=Gain(-3.0, period=0.01),
          add=Sum("++", period=0.01), r=Constant(1.0),
          fast=TimeFunction(np.cos, period=0.001))
    d.connect("acc.y", "k.u")
    d.connect("k.y", "add.u1")
    d.connect("r.y", "add.u2")
    d.connect("add.y", "acc.u")
    sys = linearize(d, inputs=["r.y"], outputs=["acc.y"])
    assert sys.dt == pytest.approx(0.01)
    assert list(sys.input_labels) == ["r/y"] and list(sys.output_labels) == ["acc/y"]
    np.testing.assert_allclose(sys.A, [[1.0 - 0.01 * 3.0]], rtol=1e-14)
    np.testing.assert_allclose(sys.B, [[0.01]], rtol=1e-14)
    np.testing.assert_allclose(sys.D, [[0.0]])


def _pendulum_loop(x0) -> Diagram:
    """A nonlinear hybrid loop: pendulum (continuous), sensor 2 ms, a nonlinear law 1 ms."""
    d = Diagram("pendulum_loop")
    d.add(pend=ODE(lambda t, x, u: np.array([x[1], -9.81 * np.sin(x[0]) - 0.3 * x[1] + u[0]]),
                   x0=x0),
          sensor=ZeroOrderHold(n=2, period=0.002),
          law=FunctionBlock(lambda t, x: -4.0 * np.sin(x[0]) - 1.5 * x[1] * np.cos(x[0]),
                            inputs={"x": 2}, outputs={"u": 1}, period=0.001))
    d.connect("pend.x", "sensor.u")
    d.connect("sensor.y", "law.x")
    d.connect("law.u", "pend.u")
    return d


def test_lifted_model_equals_finite_differences_of_the_interpreted_simulation():
    x0 = np.array([0.7, -0.4])
    sys = linearize(_pendulum_loop(x0), OperatingPoint(states={"pend": x0}),
                    inputs=["law.u"], outputs=["pend.x"])
    assert sys.dt == pytest.approx(0.002) and sys.A.shape == (2, 2)

    def end_state(x_start) -> np.ndarray:
        res = Simulator(_pendulum_loop(x_start), progress=False).run(0.002)
        return res["pend.x"][-1]  # the state after one hyperperiod (two base ticks)

    step = 1e-6
    fd = np.column_stack([(end_state(x0 + step * e) - end_state(x0 - step * e)) / (2 * step)
                          for e in np.eye(2)])
    np.testing.assert_allclose(sys.A, fd, rtol=1e-6, atol=1e-9)
    assert np.abs(sys.A - np.eye(2)).max() > 1e-3  # not a trivial map


def test_run_to_gives_the_states_the_tick_at_t_starts_at():
    """The interpreted run's states at t = 3 ms (its continuous step over the last tick
    taken), bit-equal to what a longer run logs there."""
    from diagrams.linear import run_to

    x0 = np.array([0.7, -0.4])
    op = run_to(_pendulum_loop(x0), 0.003)
    res = Simulator(_pendulum_loop(x0), progress=False).run(0.005)
    k = int(np.searchsorted(res.time("pend.x"), 0.003 - 1e-12))
    assert op.t == pytest.approx(0.003)
    np.testing.assert_array_equal(np.ravel(op.states["pend"]), res["pend.x"][k])
    np.testing.assert_array_equal(op.outputs["sensor.y"], res["sensor.y"][1])  # held from 2 ms


def test_continuous_model_equals_finite_differences_of_the_block_equations():
    """The pendulum under a continuous nonlinear law: A against central differences of the
    interpreted derivative (the blocks' numeric methods, composed as the simulator does)."""
    x0 = np.array([0.7, -0.4])
    d = Diagram("c")
    d.add(pend=ODE(lambda t, x, u: np.array([x[1], -9.81 * np.sin(x[0]) + u[0]]), x0=x0),
          law=FunctionBlock(lambda t, x: -4.0 * np.sin(x[0]) * x[1], inputs={"x": 2},
                            outputs={"u": 1}))
    d.connect("pend.x", "law.x")
    d.connect("law.u", "pend.u")
    sys = linearize(d, OperatingPoint(states={"pend": x0}), inputs=["law.u"],
                    outputs=["pend.x"])

    def f(x):
        law, pend = d.blocks["law"], d.blocks["pend"]
        u = law.output(0.0, None, law.input_tuple(x))
        return pend.derivative(0.0, x, pend.input_tuple(np.atleast_1d(u)))

    step = 1e-6
    fd = np.column_stack([(f(x0 + step * e) - f(x0 - step * e)) / (2 * step) for e in np.eye(2)])
    np.testing.assert_allclose(sys.A, fd, rtol=1e-6)
    np.testing.assert_allclose(sys.B, [[0.0], [1.0]])


class _MathTanh(Block):
    """y = tanh(u) with math.tanh: no symbolic form."""

    u = Input(1)
    y = Output(1, feedthrough=True)

    def output(self, t, x, u):
        import math

        return np.array([math.tanh(float(u[0][0]))])


def _tanh_loop() -> Diagram:
    d = Diagram("tanh_loop")
    d.add(plant=StateSpace(([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), x0=[0.3]), sat=_MathTanh())
    d.connect("plant.y", "sat.u")
    d.connect("sat.y", "plant.u")
    return d


def test_a_block_without_symbolic_form_is_refused_by_name_or_differentiated_on_request():
    with pytest.raises(LinearizationError, match=r"block 'sat' \(_MathTanh\) has no symbolic "
                                                 r"form.*numeric=\['sat'\]"):
        linearize(_tanh_loop(), outputs=["plant.y"], inputs=["plant.u"])
    sys = linearize(_tanh_loop(), OperatingPoint(states={"plant": [0.3]}),
                    inputs=["plant.u"], outputs=["plant.y"], numeric=["sat"])
    exact = -1.0 + (1.0 - np.tanh(0.3) ** 2)
    np.testing.assert_allclose(sys.A, [[exact]], rtol=1e-8)


def test_bad_signals_and_points_are_refused_before_any_work():
    d = _pd_loop(True)
    with pytest.raises(LinearizationError, match="input 'plant.nope' is no port"):
        linearize(d, inputs=["plant.nope"], outputs=["plant.y"])
    with pytest.raises(LinearizationError, match="at least one output"):
        linearize(d, inputs=["ref.y"])
    with pytest.raises(LinearizationError, match="block 'sensor' .*between firings and its held "
                                                 "output 'sensor.y' is not in"):
        linearize(d, OperatingPoint(t=0.001), inputs=["ref.y"], outputs=["plant.y"])
    with pytest.raises(LinearizationError, match="block 'plant'.*does not map"):
        linearize(d, OperatingPoint(states={"plant": [1.0, 2.0, 3.0]}), inputs=["ref.y"],
                  outputs=["plant.y"])
    with pytest.raises(LinearizationError, match="block 'plant' is not finite"):
        linearize(d, OperatingPoint(states={"plant": [np.nan, 0.0]}), inputs=["ref.y"],
                  outputs=["plant.y"])
    with pytest.raises(LinearizationError, match=r"block\(s\) \['ghost'\]"):
        linearize(d, OperatingPoint(states={"ghost": [0.0]}), inputs=["ref.y"],
                  outputs=["plant.y"])


def test_an_open_input_reads_its_operating_value():
    """plant.u undriven: the port is an input of the model, its operating value given."""
    d = Diagram("open")
    d.add(pend=ODE(lambda t, x, u: np.array([x[1], -np.sin(x[0]) + u[0] * np.cos(x[0])]),
                   x0=[0.2, 0.0]))
    sys = linearize(d, OperatingPoint(states={"pend": [0.2, 0.0]}, inputs={"pend.u": [2.0]}),
                    inputs=["pend.u"], outputs=["pend.x"])
    np.testing.assert_allclose(sys.A, [[0, 1], [-np.cos(0.2) - 2.0 * np.sin(0.2), 0]],
                               rtol=1e-14)
    np.testing.assert_allclose(sys.B, [[0], [np.cos(0.2)]], rtol=1e-14)
    with pytest.raises(LinearizationError, match="'pend.u' must be 1 finite values"):
        linearize(d, OperatingPoint(inputs={"pend.u": [np.inf]}), inputs=["pend.u"],
                  outputs=["pend.x"])


# Linearising from a snapshot of a run (diagrams.snapshot): the states tick k starts at
# (bit-equal to the uninterrupted run's), the held outputs of the blocks between firings.

def test_a_snapshot_between_the_sensor_firings_gives_the_held_sample_as_state():
    d = _pd_loop(True, x0=(0.2, -0.1))
    sim = Simulator(d, progress=False)
    res = sim.run(0.003, snapshot_at=[0.0015])
    snap = sim.snapshots[0]  # after the tick at 1.5 ms: the window starts at 2 ms
    from_run = linearize(d, snap, inputs=["ref.y"], outputs=["plant.y"])
    assert list(from_run.state_labels)[2:] == ["sensor/y[0]:held", "sensor/y[1]:held"]
    k = int(np.searchsorted(res.time("plant.y"), 0.002 - 1e-12))
    by_hand = OperatingPoint(t=0.002, states={"plant": res["plant.y"][k]},
                             outputs={"sensor.y": res["sensor.y"][0], "ref.y": [0.0],
                                      "pd.u": res["pd.u"][k - 1]})
    np.testing.assert_array_equal(linearize(d, by_hand, inputs=["ref.y"],
                                            outputs=["plant.y"]).A, from_run.A)


def test_section7_snapshot_states_are_those_of_the_tick_after_it():
    from diagrams.cases.section7.params import build_section7

    loop, ins, outs = build_section7().diagram, ["jc.qd_d"], ["robot.q"]
    sim = Simulator(loop, progress=False, log=["robot.q", "robot.qd"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = sim.run(4.0, snapshot_at=[3.9995])
    op = from_snapshot(sim.snapshots[0], loop)
    i = int(np.searchsorted(res.time("robot.q"), 4.0 - 1e-12))
    assert op.t == 4.0
    np.testing.assert_array_equal(np.ravel(op.states["robot"]),
                                  np.r_[res["robot.q"][i], res["robot.qd"][i]])
    model = linearize(loop, sim.snapshots[0], ins, outs)
    assert model.nstates == 48 and abs(np.abs(model.poles()).max() - 1.0031) < 5e-5
