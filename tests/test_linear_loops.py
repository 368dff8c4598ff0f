"""diagrams.linear on the project's loops: the poles the inverse-dynamics joint controllers
place by construction (PUMA-560 and Panda, any configuration), python-control's own
linearize of an equivalent NonlinearIOSystem on the tutorial's loop, and the Section 7 loop
linearised at t = 4 s of its run."""

from __future__ import annotations

import os
import re
from pathlib import Path

import control as ct
import numpy as np
import pytest

from blocks import FunctionBlock
from blocks.named import flatten_state
from diagrams import Diagram
from diagrams.cases.panda.params import PandaParams, panda_task
from diagrams.cases.section7.params import Section7Params, section7_models
from diagrams.fig1.builder import build_fig1_servoed_robot
from diagrams.linear import OperatingPoint, linearize
from diagrams.linear.snapshots import run_to

ROOT = Path(__file__).resolve().parents[1]
K_P = 20.0  # Section 7.3 (iii), applied per joint here


def _robots():
    p7 = Section7Params()
    pp = PandaParams()
    return [("puma560", p7, section7_models(p7)[0].chain), ("panda", pp, panda_task(pp).chain)]


def _position_loop(params, chain, q) -> Diagram:
    """The servoed robot with a joint-space position correction qd_d = K_p (r - q)."""
    n = chain.n
    d = Diagram("position_loop")
    d.add(servoed=build_fig1_servoed_robot(params, chain, q),
          corr=FunctionBlock(lambda t, q, r: K_P * (r - q), inputs={"q": n, "r": n},
                             outputs={"qd_d": n}))
    d.connect("servoed.q", "corr.q")
    d.connect("corr.qd_d", "servoed.qd_cmd")
    return d


@pytest.mark.parametrize(("name", "params", "chain"), _robots(), ids=["puma560", "panda"])
def test_inverse_dynamics_places_the_joint_poles_at_any_configuration(name, params, chain):
    """q'' = K_dj (qd_d - qd) exactly (the controller's RNE is the plant's): per joint
    s^2 + K_dj s (velocity command in) and s^2 + K_dj s + K_dj K_p (position loop)."""
    n, kd = chain.n, params.K_dj
    rng = np.random.default_rng(7)
    for _ in range(3):
        q, qd = rng.uniform(-2.0, 2.0, n), rng.uniform(-1.0, 1.0, n)
        servo = build_fig1_servoed_robot(params, chain, q)
        sys = linearize(servo, OperatingPoint(states={"robot": np.r_[q, qd]},
                                              inputs={"qd_cmd": rng.uniform(-1, 1, n)}),
                        inputs=["qd_cmd"], outputs=["q"])
        exact = np.block([[np.zeros((n, n)), np.eye(n)], [np.zeros((n, n)), -kd * np.eye(n)]])
        assert np.abs(sys.A - exact).max() <= 1e-11 * kd
        np.testing.assert_allclose(sys.B, np.vstack([np.zeros((n, n)), kd * np.eye(n)]),
                                   atol=1e-11 * kd)
        loop = linearize(_position_loop(params, chain, q),
                         OperatingPoint(states={"servoed.robot": np.r_[q, qd]},
                                        inputs={"corr.r": rng.uniform(-1, 1, n)}),
                         inputs=["corr.r"], outputs=["servoed.q"])
        want = np.sort_complex(np.repeat(np.roots([1.0, kd, kd * K_P]), n))
        got = np.sort_complex(loop.poles())
        assert np.abs(got - want).max() <= 1e-9 * np.abs(want).max()


def _tutorial_diagram(tmp_path) -> Diagram:
    code = re.findall(r"```python\n(.*?)```", (ROOT / "docs" / "tutorial.md").read_text(),
                      flags=re.S)[0]
    code = code.split("res = Simulator(d)")[0]  # the diagram, not its run
    ns: dict = {}
    exec(compile(code, "tutorial.md", "exec"), ns)  # noqa: S102 - the page's own example
    return ns["d"]


def test_tutorial_loop_equals_python_controls_linearize_of_an_equivalent_system(tmp_path):
    """The tutorial's servo (PID 1 ms, sensor and filter 2 ms, motor continuous) over its
    2 ms hyperperiod as a python-control NonlinearIOSystem written with the blocks' numeric
    methods, linearised by python-control (finite differences)."""
    d = _tutorial_diagram(tmp_path)
    op = run_to(d, 0.5)
    sys = linearize(d, op, inputs=["ramp.y"], outputs=["motor.y"])
    assert sys.dt == pytest.approx(0.002)
    assert list(sys.input_labels) == ["ramp/y@0", "ramp/y@1"]
    motor, sensor, filt = d.blocks["motor"], d.blocks["sensor"], d.blocks["filt"]
    err, pid = d.blocks["ctrl"].blocks["err"], d.blocks["ctrl"].blocks["pid"]
    h, n_pid = 0.001, flatten_state(op.states["ctrl.pid"]).size

    def rk4(x, u):
        f = [lambda x_: motor.derivative(0.0, x_, motor.input_tuple(u))]
        k0 = f[0](x)
        k1 = f[0](x + h / 2 * k0)
        k2 = f[0](x + h / 2 * k1)
        k3 = f[0](x + h * k2)
        return x + h / 6 * (k0 + 2 * k1 + 2 * k2 + k3)

    def ticks(t, x, u):
        xm = x[:2]
        xp = pid.X(*np.split(x[2:2 + n_pid], 3))  # the named state (i, e_prev, d_prev)
        xf = x[2 + n_pid:].reshape(np.shape(filt.initial_state()))
        ys, xs = [], []
        f0 = None
        for j in range(2):
            tj = t + j * h
            ys.append(motor.output(tj, xm, motor.input_tuple(np.zeros(1))))  # D = 0
            if j == 0:  # sensor and filter fire at even milliseconds
                s0 = sensor.output(tj, None, sensor.input_tuple(ys[0]))
                f0 = filt.output(tj, xf, filt.input_tuple(s0))
                xf = filt.update(tj, xf, filt.input_tuple(s0))
            e = err.output(tj, None, err.input_tuple(np.array([u[j]]), f0))
            v = pid.output(tj, xp, pid.input_tuple(e))[0]
            xp = pid.update(tj, xp, pid.input_tuple(e))
            xm = rk4(xm, v)
            xs = np.concatenate([xm, flatten_state(xp), np.ravel(xf)])
        return xs, np.concatenate(ys)

    x0 = np.concatenate([np.ravel(op.states["motor"]), flatten_state(op.states["ctrl.pid"]),
                         np.ravel(op.states["filt"])])
    nl = ct.nlsys(lambda t, x, u, params: ticks(t, x, u)[0],
                  lambda t, x, u, params: ticks(t, x, u)[1], dt=0.002, states=x0.size,
                  inputs=2, outputs=2)
    ref = linearize(d, op, inputs=["ramp.y"], outputs=["motor.y"])
    theirs = ct.linearize(nl, x0, [1.0, 1.0], t=op.t)
    order = [ref.state_labels.index(s) for s in
             ["motor[0]", "motor[1]"] + [f"ctrl/pid[{i}]" for i in range(n_pid)]
             + [lab for lab in ref.state_labels if lab.startswith("filt")]]
    P = np.eye(len(order))[order]
    scale = np.abs(theirs.A).max()
    np.testing.assert_allclose(P @ sys.A @ P.T, theirs.A, atol=1e-6 * scale)
    np.testing.assert_allclose(P @ sys.B, theirs.B, atol=1e-6 * np.abs(theirs.B).max())
    np.testing.assert_allclose(sys.C @ P.T, theirs.C, atol=1e-6)
    np.testing.assert_allclose(sys.D, theirs.D, atol=1e-6)


@pytest.fixture(scope="module")
def section7_at_4s():
    from diagrams.cases.section7.params import build_section7

    diagram, ins, outs = build_section7().diagram, ["jc.qd_d"], ["robot.q"]
    return diagram, run_to(diagram, 4.0), ins, outs


def test_section7_loop_at_4s_lifted_over_t_r(section7_at_4s):
    """Within one T_R the kinematic loop sees the sensors once (at tick 0), so the lifted
    D from the servo command at tick j to q at tick i > j is the servoed robot's own RK4
    response: per joint, of q'' = K_dj (u - q')."""
    diagram, op, ins, outs = section7_at_4s
    assert op.t == pytest.approx(4.0)
    sys = linearize(diagram, op, ins, outs)
    p = Section7Params()
    assert sys.dt == pytest.approx(p.T_R)
    n_ticks = round(p.T_R / p.T_s)
    assert sys.B.shape[1] == 6 * n_ticks and sys.C.shape[0] == 6 * n_ticks
    assert "robot[0]" in sys.state_labels and "lam[0]" in sys.state_labels
    h, kd = p.T_s, p.K_dj
    A1, B1 = np.array([[0.0, 1.0], [0.0, -kd]]), np.array([[0.0], [kd]])
    M = h * A1
    Phi = np.eye(2) + M + M @ M / 2 + M @ M @ M / 6 + M @ M @ M @ M / 24
    Gam = h * (np.eye(2) + M / 2 + M @ M / 6 + M @ M @ M / 24) @ B1
    for i in range(n_ticks):
        for j in range(n_ticks):
            block = sys.D[6 * i:6 * i + 6, 6 * j:6 * j + 6]
            want = (np.array([[1.0, 0.0]]) @ np.linalg.matrix_power(Phi, i - 1 - j) @ Gam
                    )[0, 0] if i > j else 0.0
            np.testing.assert_allclose(block, want * np.eye(6), atol=1e-12)
    assert np.isfinite(sys.poles()).all()


def test_smcosim_linearize_writes_the_model_poles_and_bode(tmp_path, section7_at_4s):
    from diagrams.cli import main

    out = tmp_path / "lin"
    os.environ.setdefault("MPLBACKEND", "Agg")
    assert main(["linearize", "--case", "section7", "--at", "4.0", "--out", str(out)]) == 0
    z = np.load(out / "statespace.npz")
    diagram, op, ins, outs = section7_at_4s
    sys = linearize(diagram, op, ins, outs)
    np.testing.assert_array_equal(z["A"], sys.A)
    np.testing.assert_array_equal(z["D"], sys.D)
    assert z["dt"] == pytest.approx(0.005) and list(z["states"]) == list(sys.state_labels)
    poles = np.loadtxt(out / "poles.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(np.sort(poles[:, 2]), np.sort(np.abs(sys.poles())), rtol=1e-12)
    text = (out / "statespace.md").read_text()
    assert "48 states, 60 inputs, 60 outputs; discrete, dt = 0.005 s." in text
    assert (out / "bode.png").stat().st_size > 10000


def test_smcosim_linearize_refuses_a_bad_signal_before_the_run(tmp_path, capsys):
    from diagrams.cli import main

    out = tmp_path / "lin"
    assert main(["linearize", "--at", "4.0", "--inputs", "jc.nope", "--out", str(out)]) == 2
    assert "input 'jc.nope' is no port" in capsys.readouterr().err
    assert not out.exists()
