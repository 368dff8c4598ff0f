"""The multirate simulator: exactness on the reference diagram, determinism, multirate
bookkeeping, ordering at coincident ticks, integrators, failures and NaN reports."""

from __future__ import annotations

import copy
import math
from fractions import Fraction

import numpy as np
import pytest
from helpers.reference import build_reference, exact_reference

from blocks import (
    ODE,
    Block,
    Constant,
    FunctionBlock,
    Gain,
    Output,
    StateSpace,
    Sum,
    TimeFunction,
    UnitDelay,
    ZeroOrderHold,
)
from diagrams import (
    BaseTickWarning,
    Diagram,
    DiagramError,
    NonFiniteValueError,
    Results,
    SimulationError,
    Simulator,
)


class Counter(Block):
    """y = number of earlier firings (a cheap block for schedule bookkeeping)."""

    y = Output(1, doc="firings so far")

    def __init__(self, period) -> None:
        super().__init__(period=period)

    def initial_state(self) -> int:
        return 0

    def output(self, t, x, u):
        return np.array([float(x)])

    def update(self, t, x, u):
        return x + 1


class Clock(Block):
    """y = t at its firings."""

    y = Output(1, doc="the time passed to output()")

    def __init__(self, period) -> None:
        super().__init__(period=period)

    def output(self, t, x, u):
        return np.array([t])


# ------------------------------------------------------------------ reference diagram
def test_reference_equals_exact_zoh_sampled_system(exact10):
    res = Simulator(build_reference()).run(10.0)
    x, xs, u = res["plant.y"], res["sensor.y"], res["ctrl.u"][:, 0]
    assert x.shape == (20001, 2) and xs.shape == (2001, 2) and u.shape == (20001,)
    assert np.abs(x - exact10["x"]).max() < 1e-9
    assert np.abs(xs - exact10["xs"]).max() < 1e-9
    assert np.abs(u - exact10["u"]).max() < 1e-9
    # a real trajectory: x follows r = sin t with the lag of a 5 ms sampled PD loop
    assert np.abs(x[:, 0]).max() > 0.9
    assert abs(x[-1, 0] - math.sin(10.0)) < 0.3
    # the sensor holds: xs at 5 ms ticks equals x at those ticks
    assert np.array_equal(xs, x[::10])


def test_reference_bit_identical_across_runs_reset_and_copies():
    d = build_reference()
    sim = Simulator(d)
    a = sim.run(2.0)
    b = sim.run(2.0)
    sim.reset()
    c = sim.run(2.0)
    e = Simulator(copy.deepcopy(d)).run(2.0)
    assert a.names == b.names == c.names == e.names
    for name in a.names:
        for other in (b, c, e):
            assert np.array_equal(a[name], other[name]), name
    assert a["plant.y"].shape == (4001, 2)


def test_solve_ivp_matches_exact():
    exact = exact_reference(1.0)
    res = Simulator(build_reference(), integrator="solve_ivp").run(1.0)
    assert np.abs(res["plant.y"] - exact["x"]).max() < 1e-8
    assert np.abs(res["ctrl.u"][:, 0] - exact["u"]).max() < 1e-8
    assert res.metadata["integrator"] == "solve_ivp"
    assert res.metadata["integrator_options"] == {"method": "RK45", "rtol": 1e-8, "atol": 1e-10}
    assert res.metadata["integrator_step"] is None


def test_rk4_is_one_classical_step_per_base_tick():
    # x' = -x: one RK4 step multiplies x by 1 - h + h^2/2 - h^3/6 + h^4/24, exactly
    d = Diagram("decay")
    d.add(p=ODE(lambda t, x, u: -x, [1.0], n_in=1), z=Constant([0.0]))
    d.connect("z.y", "p.u")
    h = 0.05
    res = Simulator(d, dt=h).run(2.0)
    g = 1 - h + h**2 / 2 - h**3 / 6 + h**4 / 24
    want = g ** np.arange(41)
    assert np.allclose(res["p.x"][:, 0], want, rtol=1e-13, atol=0)
    assert abs(res["p.x"][-1, 0] - math.exp(-2.0)) > 1e-8  # RK4, not the exact flow
    assert abs(res["p.x"][-1, 0] - math.exp(-2.0)) < 1e-6  # ... and 4th-order accurate
    assert res.metadata["integrator_step"] == h


def test_continuous_blocks_are_evaluated_at_rk4_stages():
    # u = Gain(x) feeds x' = u continuously: the gain is re-evaluated at each stage, so the
    # loop is x' = -2 x integrated by RK4 (not by Euler with a held gain output).
    d = Diagram("stages")
    d.add(p=ODE(lambda t, x, u: u, [1.0], n_in=1), g=Gain(-2.0))
    d.connect("p.x", "g.u")
    d.connect("g.y", "p.u")
    h = 0.01
    res = Simulator(d, dt=h).run(1.0)
    z = -2 * h
    g = 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24
    assert np.allclose(res["p.x"][:, 0], g ** np.arange(101), rtol=1e-13, atol=0)
    assert np.allclose(res["g.y"][:, 0], -2 * res["p.x"][:, 0], rtol=1e-15)


def test_discrete_inputs_held_over_the_step():
    # x' = u with u a 10 ms held ramp sample: x is piecewise linear, exact with RK4
    d = Diagram("hold")
    d.add(p=ODE(lambda t, x, u: u, [0.0], n_in=1), clk=TimeFunction(lambda t: t),
          zoh=ZeroOrderHold(period=0.01))
    d.connect("clk.y", "zoh.u")
    d.connect("zoh.y", "p.u")
    res = Simulator(d, dt=0.001).run(0.1)
    k = np.arange(101)
    held = 0.01 * (k // 10)  # value of the hold over [t_k, t_k+1)
    want = np.concatenate([[0.0], np.cumsum(held[:-1] * 0.001)])
    assert np.allclose(res["p.x"][:, 0], want, rtol=0, atol=1e-15)


# ------------------------------------------------------------------ multirate bookkeeping
def test_million_ticks_5ms_block_fires_every_10th_tick():
    d = Diagram("count")
    d.add(fast=Counter(0.0005), slow=ZeroOrderHold(period=0.005))
    d.connect("fast.y", "slow.u")
    sim = Simulator(d)
    assert sim.base == Fraction(1, 2000) and sim.hyper == 10
    res = sim.run(500.0)  # 1e6 ticks
    assert res.metadata["ticks"] == 1_000_001
    fast, slow = res["fast.y"][:, 0], res["slow.y"][:, 0]
    assert np.array_equal(fast, np.arange(1_000_001))
    # the slow block saw the fast counter at exactly every 10th tick, never one off
    assert np.array_equal(slow, 10.0 * np.arange(100_001))
    assert res.stride("slow.y") == 10
    assert res.time("slow.y")[-1] == 500.0
    assert np.array_equal(res.time("slow.y"), res.time("fast.y")[::10])


def test_base_tick_is_exact_gcd():
    d = Diagram("gcd")
    d.add(a=Counter(0.0003), b=Counter(0.0005))
    sim = Simulator(d)
    assert sim.base == Fraction(1, 10000)  # 0.1 ms
    assert (sim.entries[0].stride, sim.entries[1].stride) == (3, 5)
    res = sim.run(0.003)  # 31 ticks
    assert np.array_equal(res.time("a.y"), np.arange(11) * 3 / 10000)
    assert np.array_equal(res.time("b.y"), np.arange(7) * 5 / 10000)
    assert Simulator(d, dt="0.00005").base == Fraction(1, 20000)  # a dt dividing every period
    with pytest.raises(DiagramError, match="does not divide the period"):
        Simulator(d, dt="0.00004")  # 0.0003 / 0.00004 = 7.5


def test_tick_times_never_drift():
    # periods 0.1 and 0.1 + 0.2 (= 0.30000000000000004 as a float): base 0.1 s exactly
    d = Diagram("drift")
    d.add(c1=Clock(0.1), c3=Clock(0.1 + 0.2), n1=Counter(0.1), n3=Counter(0.1 + 0.2))
    sim = Simulator(d)
    assert sim.base == Fraction(1, 10)
    res = sim.run(10_000.0)  # 100 001 ticks
    k = np.arange(100_001)
    exact = np.array([float(Fraction(int(i), 10)) for i in k])  # nearest double to k/10
    assert np.array_equal(res["c1.y"][:, 0], exact)
    assert np.array_equal(res["c3.y"][:, 0], exact[::3])
    assert np.array_equal(res.time("c3.y"), exact[::3])
    assert np.array_equal(res["n3.y"][:, 0], np.arange(len(exact[::3])))
    # accumulating the float period drifts; the simulator's integer ticks do not
    acc = np.cumsum(np.full(100_000, 0.1))
    assert np.abs(acc - exact[1:]).max() > 1e-8
    assert np.count_nonzero(acc != exact[1:]) > 90_000


def test_long_hyperperiod_falls_back_to_modulo_schedule():
    d = Diagram("hyper")
    d.add(a=Counter(0.001), b=Counter(0.0010011), fast=Counter(0.0001))
    with pytest.warns(BaseTickWarning, match=r"the period\(s\) 0.0010011 s \(b\)"):
        sim = Simulator(d)  # legal, and slow: the warning says which period causes it
    assert sim.base == Fraction(1, 10**7) and sim.hyper > 2**20
    res = sim.run(0.003)  # 30 001 ticks
    assert np.array_equal(res.time("a.y"), np.arange(4) * 10000 / 10**7)
    assert np.array_equal(res.time("b.y"), np.arange(3) * 10011 / 10**7)
    assert np.array_equal(res["fast.y"][:, 0], np.arange(31))


# ------------------------------------------------------------------ coincident ticks
def test_fast_block_reads_held_value_of_slow_block():
    # names chosen so that alphabetical order is the opposite of dataflow order
    d = Diagram("holds")
    d.add(a_fast=ZeroOrderHold(period=0.0005), z_slow=ZeroOrderHold(period=0.005), clk=TimeFunction(
        lambda t: t), b_fast=ZeroOrderHold(period=0.0005), y_count=Counter(0.005))
    d.connect("clk.y", "z_slow.u")
    d.connect("z_slow.y", "a_fast.u")
    d.connect("y_count.y", "b_fast.u")
    res = Simulator(d).run(0.05)
    k = np.arange(101)
    # at a coincident tick the fast block sees the slow block's *new* value (dataflow
    # order); in between, the value held since the slow block's last firing
    assert np.array_equal(res["a_fast.y"][:, 0], (10 * (k // 10)) / 2000)
    assert np.array_equal(res["b_fast.y"][:, 0], (k // 10).astype(float))


def test_unit_delay_gives_last_ticks_value():
    d = Diagram("delay")
    d.add(clk=Clock(0.0005), dly=UnitDelay(x0=-1.0, period=0.0005), rd=ZeroOrderHold(period=0.0005),
          slow_dly=UnitDelay(x0=-1.0, period=0.005), rd2=ZeroOrderHold(period=0.0005))
    d.connect("clk.y", "dly.u", "slow_dly.u")
    d.connect("dly.y", "rd.u")
    d.connect("slow_dly.y", "rd2.u")
    res = Simulator(d).run(0.05)
    t = res["clk.y"][:, 0]
    assert np.array_equal(res["rd.y"][:, 0], np.concatenate([[-1.0], t[:-1]]))
    # a 5 ms delay, read at 0.5 ms: the value its input had at its previous firing
    k = np.arange(101)
    want = np.where(k < 10, -1.0, (10 * (k // 10 - 1)) / 2000)
    assert np.array_equal(res["rd2.y"][:, 0], want)


def test_loop_broken_by_unit_delay_counts_ticks():
    d = Diagram("counter")
    d.add(dly=UnitDelay(period=0.001), inc=Sum("++", period=0.001), one=Constant([1.0]))
    d.connect("dly.y", "inc.u1")
    d.connect("one.y", "inc.u2")
    d.connect("inc.y", "dly.u")
    res = Simulator(d).run(0.1)
    assert np.array_equal(res["dly.y"][:, 0], np.arange(101.0))
    assert np.array_equal(res["inc.y"][:, 0], np.arange(1.0, 102.0))


def test_discrete_block_samples_continuous_state_at_the_tick():
    d = Diagram("sample")
    d.add(p=ODE(lambda t, x, u: np.array([1.0]), [0.0], n_in=1), z=Constant([0.0]),
          s=ZeroOrderHold(period=0.01))
    d.connect("z.y", "p.u")
    d.connect("p.x", "s.u")
    res = Simulator(d, dt=0.001).run(0.1)
    assert np.allclose(res["s.y"][:, 0], np.arange(11) * 0.01, rtol=0, atol=1e-15)


def test_order_does_not_depend_on_insertion_order():
    fwd = Simulator(build_reference("blocks"))
    rev = Simulator(build_reference("blocks", reverse=True))
    assert fwd.plan.flat.order == rev.plan.flat.order
    a, b = fwd.run(2.0), rev.run(2.0)
    assert a.names == b.names
    for name in a.names:
        assert np.array_equal(a[name], b[name]), name


def test_subdiagram_controller_equals_flat_and_function_block():
    flat = Simulator(build_reference("blocks")).run(2.0)
    sub = Simulator(build_reference("subdiagram")).run(2.0)
    fun = Simulator(build_reference("function")).run(2.0)
    assert np.array_equal(sub["ctrl.add.y"], flat["add.y"])
    assert np.array_equal(sub["plant.y"], flat["plant.y"])
    assert np.array_equal(sub["sensor.y"], flat["sensor.y"])
    assert np.abs(sub["plant.y"] - fun["plant.y"]).max() < 1e-12
    assert np.abs(sub["ctrl.add.y"] - fun["ctrl.u"]).max() < 1e-12


# ------------------------------------------------------------------ failures
def _failing_reference() -> Diagram:
    d = build_reference()

    def check(t, x):
        if t >= 1.0:
            raise ValueError("monitor tripped")
        return x

    d.add(mon=FunctionBlock(check, inputs={"x": 2}, outputs={"x": 2}, period=0.0005))
    d.connect("plant.y", "mon.x")
    return d


def test_block_failure_names_block_time_inputs_and_keeps_results(tmp_path):
    sim = Simulator(_failing_reference())
    with pytest.raises(SimulationError) as info:
        sim.run(10.0)
    err = info.value
    assert err.block == "mon" and err.time == 1.0
    msg = str(err)
    assert "'mon'" in msg and "FunctionBlock" in msg and "t=1 s" in msg
    assert "monitor tripped" in msg and "inputs: x=[" in msg
    assert isinstance(err.__cause__, ValueError)
    assert set(err.inputs) == {"x"}
    exact = exact_reference(1.0)
    assert np.abs(err.inputs["x"] - exact["x"][2000]).max() < 1e-9
    res = err.results
    # 1 s of data: every tick t < 1 for the failing block; the blocks evaluated before it
    # at the failing tick t = 1 keep that tick too
    assert res.time("mon.x")[-1] == 0.9995 and len(res["mon.x"]) == 2000
    assert len(res["plant.y"]) == 2001 and res.time("plant.y")[-1] == 1.0
    assert np.abs(res["plant.y"] - exact["x"]).max() < 1e-9
    assert res.metadata["stop_reason"] == "error"
    path = res.save(tmp_path / "failed.npz")
    back = Results.load(path)
    assert back.names == res.names
    for name in res.names:
        assert np.array_equal(back[name], res[name])
        assert np.array_equal(back.time(name), res.time(name))
    assert back.metadata == res.metadata and back.metadata["ticks"] == 2000


def test_failure_at_first_tick_names_the_block():
    d = Diagram("t0")
    d.add(c=Constant([1.0]), bad=FunctionBlock(lambda t, a: 1 / 0, {"a": 1}, {"y": 1},
                                               period=0.01))
    d.connect("c.y", "bad.a")
    with pytest.raises(SimulationError) as info:
        Simulator(d).run(1.0)
    assert info.value.block == "bad" and info.value.time == 0.0
    assert "ZeroDivisionError" in str(info.value) and "a=[1.]" in str(info.value)


def test_nan_output_reported_with_block_and_time():
    d = Diagram("nan")
    d.add(c=Clock(0.001), f=FunctionBlock(lambda t, a: math.nan if t >= 0.25 else a,
                                          {"a": 1}, {"y": 1}, period=0.001))
    d.connect("c.y", "f.a")
    with pytest.raises(NonFiniteValueError) as info:
        Simulator(d).run(5.0)
    err = info.value
    assert err.block == "f" and err.time == 0.25
    assert "'f.y'" in str(err) and "t=0.25 s" in str(err)
    assert np.isnan(err.results["f.y"][250, 0]) and err.results["f.y"][249, 0] == 0.249


def test_nan_input_to_plant_names_the_producer_not_the_plant():
    d = build_reference()
    d.blocks["ctrl"].fn = lambda t, xs, r: math.nan if t >= 0.5 else -20.0 * (xs[0] - r[0])
    with pytest.raises(NonFiniteValueError) as info:
        Simulator(d).run(2.0)
    assert info.value.block == "ctrl" and info.value.time == 0.5
    assert info.value.results["plant.y"].shape[0] >= 1001


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
def test_nonfinite_continuous_state_names_the_plant():
    d = Diagram("blowup")
    d.add(p=ODE(lambda t, x, u: x * x, [1.0], n_in=1), z=Constant([0.0]))
    d.connect("z.y", "p.u")
    with pytest.raises(NonFiniteValueError) as info:
        Simulator(d, dt=0.01).run(5.0)  # x = 1/(1 - t) blows up near t = 1
    assert info.value.block == "p" and 0.9 < info.value.time < 1.2
    assert "continuous state" in str(info.value)
    assert np.isfinite(info.value.results["p.x"]).all()


def test_wrong_output_shape_refused_before_the_run():
    d = Diagram("shape")
    d.add(c=Constant([1.0]), f=FunctionBlock(lambda t, a: a, {"a": 1}, {"y": 1}, period=0.1))
    d.connect("c.y", "f.a")
    d.blocks["f"].output = lambda t, x, u: np.zeros(3)
    with pytest.raises(DiagramError, match=r"block 'f' output 'y' has shape \(3,\), declared"):
        Simulator(d).run(1.0)


def test_finalize_called_once_on_success_and_on_failure():
    calls = []

    class Res(Block):
        y = Output(1)

        def __init__(self, fail_at: float) -> None:
            super().__init__(period=0.01)
            self.fail_at = fail_at

        def output(self, t, x, u):
            if t >= self.fail_at:
                raise RuntimeError("boom")
            return np.array([t])

        def finalize(self, x) -> None:
            calls.append(self.fail_at)

    for fail_at in (10.0, 0.5):
        d = Diagram("fin")
        d.add(r=Res(fail_at))
        try:
            Simulator(d).run(1.0)
        except SimulationError as err:
            assert err.time == 0.5
    assert calls == [10.0, 0.5]


def test_bad_run_arguments():
    sim = Simulator(build_reference())
    for bad in (-1.0, math.nan, math.inf, "1"):
        with pytest.raises(ValueError, match="t_end"):
            sim.run(bad)
    with pytest.raises(ValueError, match="integrator"):
        Simulator(build_reference(), integrator="euler")
    d = Diagram("nodt")
    d.add(p=StateSpace(([[-1.0]], [[1.0]], [[1.0]], [[0.0]])), z=Constant([0.0]))
    d.connect("z.y", "p.u")
    with pytest.raises(DiagramError, match="dt"):
        Simulator(d)
    assert Simulator(d, dt=0.1).run(1.0)["p.y"].shape == (11, 1)
    d2 = Diagram("gain_only")
    d2.add(g=Gain(2.0, period=0.1), c=Constant([1.5]))
    d2.connect("c.y", "g.u")
    assert np.array_equal(Simulator(d2).run(0.3)["g.y"][:, 0], [3.0] * 4)
