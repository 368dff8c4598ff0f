"""The generic blocks: their math, their refusal of bad parameters (named in the message),
the python-control filters against ``control.forced_response``, and the docs' example."""

from __future__ import annotations

import math
import re
from pathlib import Path

import control
import numpy as np
import pytest

from blocks import (
    ODE,
    ButterworthLowPass2,
    Constant,
    DiscreteDerivative,
    DiscreteIntegrator,
    DiscreteLTI,
    FirstOrderLowPass,
    FunctionBlock,
    Gain,
    ParameterError,
    PeriodError,
    Product,
    Relay,
    Saturation,
    StateSpace,
    Sum,
    TimeFunction,
    UnitDelay,
    ZeroOrderHold,
)
from blocks.core import check_size
from diagrams import Diagram, Simulator

DOC = Path(__file__).resolve().parents[1] / "docs" / "writing_blocks.md"


def ft(block, port: str = "y") -> bool:
    return block.output_port(port).feedthrough


def shapes(block) -> tuple[list, list]:
    return ([block.port_shape(p) for p in block.inputs],
            [block.port_shape(p) for p in block.outputs])


def run_on(block, signal, t_end: float, period: float, n: int = 1):
    """Drive ``block.u`` with ``signal(t)`` sampled at ``period``; return (t, u, y)."""
    d = Diagram("drive")
    d.add(src=TimeFunction(signal, n=n, period=period), blk=block)
    d.connect("src.y", "blk.u")
    res = Simulator(d).run(t_end)
    return res.time("src.y"), res["src.y"], res["blk.y"]


# ------------------------------------------------------------------ sources
def test_constant():
    c = Constant([1.0, -2.0, 3.5])
    assert np.array_equal(c.output(7.0, None, c.input_tuple()), [1.0, -2.0, 3.5])
    assert shapes(c) == ([], [(3,)]) and not ft(c) and c.is_continuous
    assert np.array_equal(Constant(4.0).output(0.0, None, []), [4.0])
    with pytest.raises(ParameterError, match="'value'"):
        Constant([1.0, math.nan])


def test_time_function():
    f = TimeFunction(lambda t: [math.sin(t), t * t], n=2, period=0.01)
    assert np.array_equal(f.output(0.5, None, f.input_tuple()), [math.sin(0.5), 0.25])
    assert shapes(f) == ([], [(2,)]) and not ft(f) and not f.is_continuous
    with pytest.raises(ParameterError, match="'fn'"):
        TimeFunction(3.0)
    with pytest.raises(ParameterError, match="'n'"):
        TimeFunction(math.sin, n=0)


# ------------------------------------------------------------------ arithmetic
def test_gain_scalar_and_matrix():
    g = Gain(2.5, n=3)
    y = g.output(0.0, None, g.input_tuple(np.array([1.0, -2.0, 4.0])))
    assert np.array_equal(y, [2.5, -5.0, 10.0])
    assert shapes(g) == ([(3,)], [(3,)]) and ft(g)
    K = np.array([[1.0, 2.0, 3.0], [0.0, -1.0, 0.5]])
    gm = Gain(K, period=0.01)
    u = np.array([1.0, 2.0, -2.0])
    assert np.array_equal(gm.output(0.0, None, gm.input_tuple(u)), [-1.0, -3.0])
    assert shapes(gm) == ([(3,)], [(2,)])
    for bad, name in ((math.nan, "'k'"), (np.ones((2, 2, 2)), "'k'"), (np.ones(3), "'k'")):
        with pytest.raises(ParameterError, match=name):
            Gain(bad)
    for n in (0, -1, 2.5, "3"):
        with pytest.raises(ParameterError, match="Gain: parameter 'n'"):
            Gain(1.0, n=n)


def test_sum():
    s = Sum("+-+", n=2)
    u = [np.array([1.0, 2.0]), np.array([10.0, 20.0]), np.array([0.5, 0.25])]
    assert np.array_equal(s.output(0.0, None, u), [-8.5, -17.75])
    assert [p.name for p in s.inputs] == ["u1", "u2", "u3"] and ft(s)
    assert np.array_equal(Sum("-").output(0.0, None, [np.array([3.0])]), [-3.0])
    for bad in ("", "+*", "++ "):
        with pytest.raises(ParameterError, match="'signs'"):
            Sum(bad)
    with pytest.raises(ParameterError, match="'n'"):
        Sum("++", n=0)


def test_product():
    p = Product((1, 3, 3))
    u = [np.array([2.0]), np.array([1.0, 2.0, 3.0]), np.array([0.5, -1.0, 2.0])]
    assert np.array_equal(p.output(0.0, None, u), [1.0, -4.0, 12.0])
    assert shapes(p) == ([(1,), (3,), (3,)], [(3,)]) and ft(p)
    y = Product((3, 1)).output(0.0, None, [np.array([1.0, 2.0, 3.0]), np.array([-1.0])])
    assert np.array_equal(y, [-1.0, -2.0, -3.0])
    with pytest.raises(ParameterError, match="'shapes'"):
        Product((3,))
    with pytest.raises(ParameterError, match="'shapes'"):
        Product((0, 3))
    with pytest.raises(ParameterError, match="do not broadcast"):
        Product((2, 3))


def test_saturation():
    s = Saturation([-1.0, 0.0], [1.0, 0.5], n=2)
    assert np.array_equal(s.output(0.0, None, s.input_tuple(np.array([-3.0, 0.2]))), [-1.0, 0.2])
    assert np.array_equal(s.output(0.0, None, s.input_tuple(np.array([0.3, 9.0]))), [0.3, 0.5])
    assert ft(s)
    with pytest.raises(ParameterError, match="lower <= upper"):
        Saturation(1.0, -1.0)
    with pytest.raises(ParameterError, match="Saturation: parameter 'lower'.*NaN"):
        Saturation(math.nan, 1.0)
    one_sided = Saturation(-math.inf, 1.0)
    assert one_sided.output(0.0, None, one_sided.input_tuple(np.array([-9.0])))[0] == -9.0
    with pytest.raises(ParameterError, match="'n'"):
        Saturation(0.0, 1.0, n=-2)


def test_relay():
    r = Relay(threshold=0.5, on=2.0, off=-1.0)
    out = [r.output(0.0, None, r.input_tuple(np.array([v])))[0] for v in (0.0, 0.4999, 0.5, 3.0)]
    assert out == [-1.0, -1.0, 2.0, 2.0]  # u >= threshold switches on
    assert ft(r)
    for name in ("threshold", "on", "off"):
        with pytest.raises(ParameterError, match=f"Relay: parameter '{name}'"):
            Relay(**{name: math.nan})


# ------------------------------------------------------------------ discrete
def test_discrete_integrator_forward_euler():
    T = 0.01
    t, u, y = run_on(DiscreteIntegrator(n=2, x0=[1.0, -1.0], period=T),
                     lambda t: [t, 1.0], 0.1, T, n=2)
    # y_k = x_k; x_{k+1} = x_k + T u_k: y_k = x0 + T sum_{j<k} u_j
    want = np.array([1.0, -1.0]) + T * np.vstack([[0.0, 0.0], np.cumsum(u, axis=0)[:-1]])
    assert np.allclose(y, want, rtol=0, atol=1e-15)
    assert y[0, 0] == 1.0 and y[3, 0] == 1.0 + T * (0.0 + 0.01 + 0.02)
    assert not ft(DiscreteIntegrator(period=T))
    with pytest.raises(ParameterError, match="'x0'"):
        DiscreteIntegrator(x0=math.inf, period=T)
    with pytest.raises(PeriodError, match="DiscreteIntegrator period"):
        DiscreteIntegrator(period=0.0)
    with pytest.raises(ParameterError, match="'n'"):
        DiscreteIntegrator(n=0, period=T)


def test_discrete_derivative_backward_difference():
    T = 0.01
    t, u, y = run_on(DiscreteDerivative(period=T), lambda t: t * t, 0.1, T)
    assert y[0, 0] == 0.0  # u_{-1} = u_0 by default
    assert np.allclose(y[1:, 0], (u[1:, 0] - u[:-1, 0]) / T, rtol=1e-15, atol=0)
    assert np.allclose(y[1:, 0], 2 * t[1:] - T, rtol=0, atol=1e-12)
    t2, u2, y2 = run_on(DiscreteDerivative(x0=-1.0, period=T), lambda t: t * t, 0.02, T)
    assert y2[0, 0] == (0.0 + 1.0) / T
    assert ft(DiscreteDerivative(period=T))
    with pytest.raises(ParameterError, match="'x0'"):
        DiscreteDerivative(x0=math.nan, period=T)


def test_zero_order_hold_and_unit_delay():
    T = 0.01
    z = ZeroOrderHold(n=2, period=T)
    u = np.array([1.0, 2.0])
    y = z.output(0.0, None, z.input_tuple(u))
    assert np.array_equal(y, u) and y is not u and ft(z)
    t, u, y = run_on(UnitDelay(x0=7.0, period=T), lambda t: 3.0 * t, 0.05, T)
    assert np.array_equal(y[:, 0], np.concatenate([[7.0], u[:-1, 0]]))
    assert not ft(UnitDelay(period=T))
    with pytest.raises(ParameterError, match="'x0'"):
        UnitDelay(x0=[math.nan], period=T)
    with pytest.raises(ParameterError, match="ZeroOrderHold: parameter 'n'"):
        ZeroOrderHold(n=0, period=T)
    with pytest.raises(PeriodError):
        ZeroOrderHold(period=-T)


# ------------------------------------------------------------------ continuous
def test_state_space():
    A = np.array([[0.0, 1.0], [-4.0, -0.4]])
    B = np.array([[0.0], [1.0]])
    C = np.array([[1.0, 0.0], [0.0, 2.0]])
    D = np.array([[0.0], [0.5]])
    ss = StateSpace((A, B, C, D), x0=[1.0, -1.0])
    x, u = np.array([0.3, -0.2]), np.array([2.0])
    assert np.allclose(ss.derivative(0.0, x, ss.input_tuple(u)), A @ x + B @ u, rtol=1e-15)
    assert np.allclose(ss.output(0.0, x, ss.input_tuple(u)), C @ x + D @ u, rtol=1e-15)
    assert np.array_equal(ss.initial_state(), [1.0, -1.0]) and ft(ss)
    assert not ft(StateSpace((A, B, C, 0 * D)))
    tf = StateSpace(control.tf([1.0], [1.0, 2.0, 1.0]))
    assert shapes(tf) == ([(1,)], [(1,)]) and tf.n_x == 2
    with pytest.raises(ParameterError, match="'x0'"):
        StateSpace((A, B, C, D), x0=[1.0])
    with pytest.raises(ParameterError, match="dt"):
        StateSpace(control.ss(A, B, C, D, 0.01))


def test_state_space_in_a_run_matches_expm():
    import scipy.linalg

    A = np.array([[0.0, 1.0], [-4.0, -0.4]])
    B = np.array([[0.0], [1.0]])
    d = Diagram("ss")
    d.add(p=StateSpace((A, B, np.eye(2), np.zeros((2, 1))), x0=[1.0, 0.0]),
          u=Constant([0.5]))
    d.connect("u.y", "p.u")
    res = Simulator(d, dt=0.001).run(2.0)
    # exact step response: x(t) = e^{At} x0 + A^{-1}(e^{At} - I) B u
    E = scipy.linalg.expm(A * 2.0)
    want = E @ [1.0, 0.0] + np.linalg.solve(A, (E - np.eye(2)) @ B[:, 0] * 0.5)
    assert np.abs(res["p.y"][-1] - want).max() < 1e-11


def test_ode():
    o = ODE(lambda t, x, u: -x + u * t, [1.0, 2.0], n_in=2)
    x = np.array([1.0, 2.0])
    assert np.array_equal(o.derivative(2.0, x, o.input_tuple(np.array([1.0, 0.5]))), [1.0, -1.0])
    y = o.output(0.0, x, o.input_tuple(np.zeros(2)))
    assert np.array_equal(y, x) and y is not x and not ft(o, "x")
    assert shapes(o) == ([(2,)], [(2,)])
    with pytest.raises(ParameterError, match="'rhs'"):
        ODE(None, [0.0])
    with pytest.raises(ParameterError, match="'x0'"):
        ODE(lambda t, x, u: x, [math.nan])
    with pytest.raises(ParameterError, match="'n_in'"):
        ODE(lambda t, x, u: x, [0.0], n_in=0)


def test_function_block():
    f = FunctionBlock(lambda t, a, b: (a + b, t * a[:1]), inputs={"a": 2, "b": 2},
                      outputs={"s": 2, "p": 1}, period=0.01)
    s, p = f.output(3.0, None, f.input_tuple(np.array([1.0, 2.0]), np.array([0.5, 0.5])))
    assert np.array_equal(s, [1.5, 2.5]) and np.array_equal(p, [3.0])
    assert shapes(f) == ([(2,), (2,)], [(2,), (1,)]) and ft(f, "s") and ft(f, "p")
    one = FunctionBlock(lambda t: 2.0 * t, inputs={}, outputs={"y": 1}, feedthrough=False)
    assert np.array_equal(one.output(1.5, None, one.input_tuple()), [3.0]) and not ft(one)
    with pytest.raises(ParameterError, match="'fn'"):
        FunctionBlock("f", {}, {"y": 1})
    with pytest.raises(ParameterError, match="at least one output"):
        FunctionBlock(lambda t: t, {}, {})
    with pytest.raises(ParameterError, match=r"parameter \"outputs\['y'\]\""):
        FunctionBlock(lambda t: t, {}, {"y": 0})


def test_check_size():
    assert check_size("B", "n", 3) == 3 and check_size("B", "n", np.int64(2)) == 2
    assert check_size("B", "n", 4.0) == 4
    for bad in (0, -1, 1.5, "2", None, True, math.nan):
        with pytest.raises(ParameterError, match="B: parameter 'n'"):
            check_size("B", "n", bad)


# ------------------------------------------------------------------ python-control filters
def _forced(sys_d, u: np.ndarray, T: float) -> np.ndarray:
    t = np.arange(u.shape[-1]) * T
    return np.asarray(control.forced_response(sys_d, T=t, U=u).outputs)


def test_discrete_lti_of_transfer_function_matches_forced_response():
    T = 0.01
    sys = control.tf([1.0, 2.0], [1.0, 5.0])  # D != 0: feedthrough
    blk = DiscreteLTI(sys, period=T)
    assert ft(blk) and blk.order == 1
    t, u, y = run_on(blk, lambda t: math.sin(3 * t) + (1.0 if t > 0.3 else 0.0), 1.0, T)
    want = _forced(control.sample_system(sys, T), u[:, 0], T)
    assert np.abs(y[:, 0] - want).max() < 1e-12
    assert np.abs(want).max() > 0.5
    sys2 = control.tf([4.0], [1.0, 0.8, 4.0])  # strictly proper: ZOH gives no feedthrough
    assert not ft(DiscreteLTI(sys2, period=T))
    blk2 = DiscreteLTI(sys2, method="tustin", period=T)  # ... Tustin does
    assert ft(blk2)
    t, u, y = run_on(blk2, lambda t: 1.0 if t > 0.05 else 0.0, 2.0, T)
    want = _forced(control.sample_system(sys2, T, method="tustin"), u[:, 0], T)
    assert np.abs(y[:, 0] - want).max() < 1e-12 and y[-1, 0] > 0.5


def test_discrete_lti_mimo_and_discrete_input():
    T = 0.02
    sysd = control.ss([[0.9, 0.1], [0.0, 0.8]], [[1.0, 0.0], [0.0, 1.0]],
                      [[1.0, 1.0], [0.0, 2.0]], [[0.0, 0.5], [0.0, 0.0]], T)
    blk = DiscreteLTI(sysd, period=T)
    assert shapes(blk) == ([(2,)], [(2,)])
    t, u, y = run_on(blk, lambda t: [math.cos(5 * t), t], 1.0, T, n=2)
    want = _forced(sysd, u.T, T).T
    assert np.abs(y - want).max() < 1e-12
    with pytest.raises(ParameterError, match="dt=0.02 differs from period 0.01"):
        DiscreteLTI(sysd, period=0.01)
    with pytest.raises(ParameterError, match="'channels' > 1 needs a SISO"):
        DiscreteLTI(sysd, channels=2, period=T)
    with pytest.raises(ParameterError, match="'x0'"):
        DiscreteLTI(sysd, x0=[1.0], period=T)


def test_first_order_low_pass_matches_forced_response():
    T, a = 0.001, 20.0
    blk = FirstOrderLowPass(a, n=2, x0=0.0, period=T)
    sigs = lambda t: [1.0 if t >= 0.01 else 0.0, math.copysign(1.0, math.sin(40 * t))]  # noqa: E731
    t, u, y = run_on(blk, sigs, 0.5, T, n=2)
    sysd = control.sample_system(control.tf([a], [1.0, a]), T)  # ZOH
    for ch in range(2):
        fr = _forced(sysd, u[:, ch], T)
        # the output is the *updated* state (FiltFirstOrder): y_k = f_{k+1}
        assert np.abs(y[:-1, ch] - fr[1:]).max() < 1e-12
    assert abs(y[-1, 0] - (1 - math.exp(-a * (0.5 - 0.01 + T)))) < 1e-9  # step response
    assert ft(blk) and blk.parameters()["alpha"] == a
    with pytest.raises(ParameterError, match="'alpha'"):
        FirstOrderLowPass(-1.0, period=T)
    with pytest.raises(ParameterError, match="cannot be resolved with period"):
        FirstOrderLowPass(1000.0, period=0.01)
    with pytest.raises(ParameterError, match="'n'"):
        FirstOrderLowPass(a, n=0, period=T)


def test_butterworth_low_pass_matches_forced_response():
    T, a = 0.001, 30.0
    blk = ButterworthLowPass2(a, n=3, period=T)
    sig = lambda t: [math.sin(5 * t), 1.0 if t > 0.02 else 0.0, math.sin(60 * t)]  # noqa: E731
    t, u, y = run_on(blk, sig, 0.6, T, n=3)
    tf = control.tf([a * a], [1.0, math.sqrt(2) * a, a * a])  # same filter, written as a TF
    sysd = control.sample_system(tf, T)
    for ch in range(3):
        fr = _forced(sysd, u[:, ch], T)
        assert np.abs(y[:-1, ch] - fr[1:]).max() < 1e-10
    assert abs(y[-1, 1] - 1.0) < 1e-3  # unit DC gain
    assert np.abs(y[300:, 2]).max() < 0.3  # 60 rad/s is attenuated above the 30 rad/s cutoff
    with pytest.raises(ParameterError, match="'alpha'"):
        ButterworthLowPass2(0.0, period=T)
    with pytest.raises(ParameterError, match="cannot be resolved"):
        ButterworthLowPass2(400.0, period=0.001)


# ------------------------------------------------------------------ docs/writing_blocks.md
def _doc_namespace() -> dict:
    code = re.findall(r"```python\n(.*?)```", DOC.read_text(), flags=re.S)
    assert len(code) == 4
    ns: dict = {}
    exec(compile("\n".join(code), str(DOC), "exec"), ns)  # noqa: S102
    return ns


def test_writing_blocks_example_runs_and_is_right():
    ns = _doc_namespace()
    res, RateLimiter, Pendulum = ns["res"], ns["RateLimiter"], ns["Pendulum"]
    y, t = res["limit.y"][:, 0], res.time("limit.y")
    assert y.shape == (5001,) and res["pend.theta"].shape == (5001, 2)
    # ramp of slope 2 from t = 0.1 to 0.35, then holds 0.5
    want = np.clip(2.0 * (t - 0.1 + 0.001), 0.0, 0.5)
    assert np.abs(y - want).max() < 1e-12
    # the closed loop settles near the set point (gravity leaves a small offset)
    th = res["pend.theta"][:, 0]
    assert abs(th[-1] - 0.5) < 0.2 and np.abs(np.diff(th[-100:])).max() < 1e-4
    # the parameters are refused with their names
    with pytest.raises(ParameterError, match="RateLimiter: parameter 'rate'"):
        RateLimiter(rate=0.0, period=0.001)
    with pytest.raises(ParameterError, match="RateLimiter: parameter 'x0'"):
        RateLimiter(rate=1.0, period=0.001, x0=math.nan)
    with pytest.raises(ParameterError, match="'n'"):
        RateLimiter(rate=1.0, period=0.001, n=0)
    with pytest.raises(PeriodError):
        RateLimiter(rate=1.0, period=1 / 3)
    with pytest.raises(ParameterError, match="'length'"):
        Pendulum(length=-1.0)
    lim = RateLimiter(rate=1.0, period=0.1, n=2, x0=[0.0, 1.0])
    x = lim.initial_state()
    y0 = lim.output(0.0, x, lim.input_tuple(np.array([5.0, 0.95])))
    assert np.array_equal(y0, [0.1, 0.95]) and np.array_equal(x, [0.0, 1.0])  # x untouched


def test_writing_blocks_pendulum_small_angle_period():
    ns = _doc_namespace()
    d = Diagram("free")
    d.add(p=ns["Pendulum"](length=0.5, x0=(0.01, 0.0)), z=Constant([0.0]))
    d.connect("z.y", "p.tau")
    res = Simulator(d, dt=0.001).run(3.0)
    th = res["p.theta"][:, 0]
    ups = np.flatnonzero((th[:-1] < 0) & (th[1:] >= 0))
    period = np.diff(res.time("p.theta")[ups]).mean()
    assert abs(period - 2 * math.pi * math.sqrt(0.5 / 9.81)) < 2e-3


def test_writing_blocks_one_source_example_agrees_and_compiles():
    """The AlphaBeta of docs/writing_blocks.md: its one update is the numeric and the
    symbolic form (same flat layout), reads its named inputs and state, runs compiled as
    interpreted, and its tunable alpha reaches the compiled run as a parameter."""
    from blocks.named import flatten_state
    from diagrams.compiled import CompiledSimulator

    ns = _doc_namespace()
    ab, u, x1 = ns["ab"], ns["u"], ns["x1"]
    assert type(u).__name__ == "AlphaBetaInputs" and u.z is u[0]
    assert isinstance(x1, ab.X) and np.allclose(x1.pos, 0.5 * np.array([1.0, -0.5]))
    assert np.allclose(x1.vel, [2.0, -2.0])  # 0.1 / 0.01 * r = 10 r, limited to ±vmax = 2
    assert np.array_equal(ns["x1_symbolic"].full().ravel(), flatten_state(x1))

    def diagram(alpha: float) -> Diagram:
        d = Diagram("track")
        d.add(z=TimeFunction(lambda t: np.array([np.sin(t), 0.2 * t]), n=2, period=0.01),
              ab=ns["AlphaBeta"](alpha=alpha, beta=0.1, vmax=2.0, n=2, period=0.01))
        d.connect("z.y", "ab.z")
        return d

    ri = Simulator(diagram(0.5)).run(2.0)
    fast = CompiledSimulator(diagram(0.3), progress=False, tunable=["ab.alpha"])
    fast.layout.block("ab").alpha = 0.5  # a new alpha, no rebuild
    rc = fast.run(2.0)
    for port in ("ab.pos", "ab.vel"):
        assert np.abs(ri[port] - rc[port]).max() < 1e-9
    assert np.ptp(ri["ab.vel"][:, 0]) > 0.5  # the estimate moved
