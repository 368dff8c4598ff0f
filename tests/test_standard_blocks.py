"""The standard blocks of blocks.library (PID, rate limiter, dead zone, transport delay,
mux/demux/selector, lookup table, scope), each against an independent computation:
scipy.signal.dlsim, hand-stepped loops, numpy.roll, numpy.interp, numpy indexing."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.signal

from blocks import (
    PID,
    Constant,
    DeadZone,
    Demux,
    DiscreteIntegrator,
    LookupTable,
    Mux,
    ParameterError,
    RateLimiter,
    Scope,
    Selector,
    Sum,
    TimeFunction,
    TransportDelay,
)
from blocks.library.lookup import LookupRangeError
from blocks.library.scope import scope_log
from diagrams import Diagram, Simulator
from diagrams.errors import SimulationError

T = 0.001
RNG = np.random.default_rng(9)


def drive(block, samples: np.ndarray, period: float = T, port: str = "u",
          out: str = "y") -> np.ndarray:
    """Feed ``samples`` (k, n) to ``block.<port>`` one per period in a diagram; its output."""
    k = samples.shape[0]
    d = Diagram("drive")
    d.add(src=TimeFunction(lambda t: samples[min(int(round(t / period)), k - 1)],
                           n=samples.shape[1], period=period), blk=block)
    d.connect("src.y", f"blk.{port}")
    res = Simulator(d).run((k - 1) * period)
    return res[f"blk.{out}"]


# ---------------------------------------------------------------------------------- PID
def _dlsim(num, den, e):
    return scipy.signal.dlsim((np.atleast_1d(num), np.atleast_1d(den), T), e)[1][:, 0]


def test_pid_is_its_transfer_function():
    kp, ki, kd, Tf = 2.0, 30.0, 0.05, 0.004
    e = RNG.standard_normal(400)
    u = drive(PID(kp, ki, kd, Tf=Tf, period=T), e[:, None], port="e", out="u")[:, 0]
    # C(z) = kp + ki T / (z - 1) + kd (z - 1) / ((Tf + T) z - Tf), term by term
    want = (kp * e + _dlsim([ki * T], [1.0, -1.0], e)
            + _dlsim([kd, -kd], [Tf + T, -Tf], e))
    assert np.abs(u - want).max() < 1e-9 * np.abs(want).max()


def test_pid_N_and_feedthrough():
    assert PID(2.0, kd=0.1, N=10.0, period=T).Tf == pytest.approx(0.1 / (2.0 * 10.0))
    pure_i = PID(0.0, ki=5.0, period=T)
    assert not any(p.feedthrough for p in pure_i.outputs)  # i_k does not read e_k
    assert all(p.feedthrough for p in PID(1.0, period=T).outputs)
    with pytest.raises(ParameterError, match="'Tf', 'N'"):
        PID(1.0, kd=0.1, Tf=0.01, N=5.0, period=T)
    with pytest.raises(ParameterError, match="PID: parameter 'kp'"):
        PID(True, period=T)
    with pytest.raises(ParameterError, match="'anti_windup'"):
        PID(1.0, anti_windup="yes", period=T)


def _pi_loop(scheme: str, kp=1.0, ki=10.0, lim=1.0, Tt=0.05, steps=300):
    """Hand-stepped: a PI on the integrator plant y' = u (forward Euler, T), set-point 3
    then 0; returns (u, i) per tick."""
    y, i, us, iis = 0.0, 0.0, [], []
    for k in range(steps):
        r = 3.0 if k < steps // 2 else 0.0
        e = r - y
        v = kp * e + i
        u = min(max(v, -lim), lim)
        us.append(u)
        iis.append(i)
        rate = ki * e
        if scheme == "clamping" and u != v and (rate > 0) == (v > u) and rate != 0:
            rate = 0.0
        elif scheme == "back_calculation":
            rate += (u - v) / Tt
        i += T * 10 * rate  # the loop runs at 10 ms
        y += T * 10 * u
    return np.array(us), np.array(iis)


@pytest.mark.parametrize("scheme", ["none", "clamping", "back_calculation"])
def test_pid_anti_windup_matches_a_hand_stepped_loop(scheme):
    Ts = 10 * T
    d = Diagram("loop")
    d.add(r=TimeFunction(lambda t: 3.0 if t < 1.5 - 1e-9 else 0.0, period=Ts),
          err=Sum("+-", period=Ts),
          pid=PID(1.0, 10.0, u_min=-1.0, u_max=1.0, anti_windup=scheme, Tt=0.05, period=Ts),
          plant=DiscreteIntegrator(period=Ts))
    d.connect("r.y", "err.u1")
    d.connect("plant.y", "err.u2")
    d.connect("err.y", "pid.e")
    d.connect("pid.u", "plant.u")
    res = Simulator(d).run(299 * Ts)
    u_want, _ = _pi_loop(scheme)
    assert np.abs(res["pid.u"][:, 0] - u_want).max() < 1e-12
    assert np.array_equal(res["pid.saturated"][:, 0], (np.abs(u_want) == 1.0).astype(float))


def test_windup_costs_saturated_time():
    """Without anti-windup the output stays at its limit longest after the set-point drops."""
    at_limit = {s: int((_pi_loop(s)[0][150:] == 1.0).sum()) for s in
                ("none", "clamping", "back_calculation")}
    assert at_limit["none"] > at_limit["back_calculation"] >= at_limit["clamping"]


# ------------------------------------------------------------------------- rate limiter
def test_rate_limiter_against_a_hand_loop():
    u = np.concatenate([np.zeros(5), np.ones(300), -np.ones(300)])[:, None]
    y = drive(RateLimiter(rising=20.0, falling=5.0, period=T), u)[:, 0]
    want, prev = [], 0.0
    for v in u[:, 0]:
        prev = prev + np.clip(v - prev, -5.0 * T, 20.0 * T)
        want.append(prev)
    assert np.abs(y - want).max() < 1e-12
    assert np.diff(y).max() == pytest.approx(20.0 * T) and np.diff(y).min() == pytest.approx(
        -5.0 * T)
    with pytest.raises(ParameterError, match="'rising'"):
        RateLimiter(0.0, period=T)


# ---------------------------------------------------------------------------- dead zone
def test_dead_zone():
    dz5 = DeadZone(-1.0, 2.0, n=5)
    y = dz5.output(0.0, None, dz5.input_tuple(np.array([-3.0, -1.0, 0.0, 2.0, 3.5])))
    assert y.tolist() == [-2.0, 0.0, 0.0, 0.0, 1.5]
    with pytest.raises(ParameterError, match="'lower', 'upper'"):
        DeadZone(1.0, 0.0)


# ---------------------------------------------------------------------- transport delay
def test_transport_delay_is_numpy_roll():
    u = RNG.standard_normal((200, 2))
    y = drive(TransportDelay(0.007, n=2, period=T, x0=[5.0, -5.0]), u)
    want = np.roll(u, 7, axis=0)
    want[:7] = [5.0, -5.0]
    assert np.array_equal(y, want)
    assert not TransportDelay(0.003, period=T).outputs[0].feedthrough  # breaks loops


def test_transport_delay_refuses_a_fraction_of_a_period():
    with pytest.raises(ParameterError, match="'delay'.*2.5 periods"):
        TransportDelay(0.0025, period=T)
    with pytest.raises(ValueError, match="TransportDelay parameter 'delay'"):
        TransportDelay(-0.001, period=T)


# --------------------------------------------------------------------- mux, demux, pick
def test_mux_demux_selector_against_numpy():
    a, b = np.array([1.0, 2.0]), np.array([3.0, 4.0, 5.0])
    mux = Mux((2, 3))
    assert [p.name for p in mux.inputs] == ["u1", "u2"]
    assert [mux.port_shape(p) for p in mux.inputs] == [(2,), (3,)]
    y = mux.output(0.0, None, mux.input_tuple(a, b))
    assert np.array_equal(y, np.concatenate([a, b]))
    demux = Demux((1, 4))
    assert [(p.name, demux.port_shape(p)) for p in demux.outputs] == [("y1", (1,)), ("y2", (4,))]
    y1, y2 = demux.output(0.0, None, demux.input_tuple(y))
    assert np.array_equal(y1, y[:1]) and np.array_equal(y2, y[1:])
    sel = Selector([4, 0, 0], n=5)
    assert np.array_equal(sel.output(0.0, None, sel.input_tuple(y)), y[[4, 0, 0]]) and sel.m == 3
    with pytest.raises(ParameterError, match="'indices'"):
        Selector([5], n=5)
    with pytest.raises(ParameterError, match="'indices'"):
        Selector([True], n=5)


# ------------------------------------------------------------------------- lookup table
BP, VAL = np.array([0.0, 1.0, 2.5, 4.0]), np.array([0.0, 2.0, -1.0, 3.0])


def test_lookup_is_numpy_interp_inside_the_table():
    q = np.linspace(0.0, 4.0, 57)
    lut = LookupTable(BP, VAL, n=q.size)
    assert np.abs(lut.output(0.0, None, lut.input_tuple(q)) - np.interp(q, BP, VAL)).max() < 1e-14


def test_lookup_refuses_out_of_range_unless_told():
    lut = LookupTable(BP, VAL)
    with pytest.raises(LookupRangeError, match=r"outside the table \[0, 4\]"):
        lut.output(0.0, None, lut.input_tuple(np.array([4.5])))
    hold = LookupTable(BP, VAL, n=2, extrapolate="hold")
    assert np.array_equal(hold.output(0.0, None, hold.input_tuple(np.array([-1.0, 9.0]))),
                          np.interp([-1.0, 9.0], BP, VAL))  # numpy.interp holds the ends
    lin = LookupTable(BP, VAL, extrapolate="linear")
    slope = (VAL[-1] - VAL[-2]) / (BP[-1] - BP[-2])
    y = lin.output(0.0, None, lin.input_tuple(np.array([5.0])))
    assert y[0] == pytest.approx(VAL[-1] + slope)
    with pytest.raises(ParameterError, match="'breakpoints'"):
        LookupTable([0.0, 0.0, 1.0], [1.0, 2.0, 3.0])


def test_lookup_out_of_range_in_a_run_names_the_block():
    d = Diagram("lut")
    d.add(ramp=TimeFunction(lambda t: t, period=0.01), table=LookupTable(BP, VAL, period=0.01))
    d.connect("ramp.y", "table.u")
    with pytest.raises(SimulationError, match="table") as err:
        Simulator(d).run(5.0)
    res = err.value.results
    assert res is not None and res.time("table.y")[-1] == pytest.approx(4.0)


# -------------------------------------------------------------------------------- scope
def test_scope_records_a_decimated_subset():
    d = Diagram("scoped")
    d.add(src=TimeFunction(lambda t: [t, 2 * t], n=2, period=T), k=Constant([7.0]),
          scope=Scope({"ramp": 2, "seven": 1}, period=10 * T))
    d.connect("src.y", "scope.ramp")
    d.connect("k.y", "scope.seven")
    assert scope_log(d) == ["scope.ramp", "scope.seven"]
    res = Simulator(d, log=scope_log(d)).run(0.1)
    assert sorted(res.names) == ["scope.ramp", "scope.seven"]
    t = res.time("scope.ramp")
    assert np.allclose(t, np.arange(11) * 10 * T)
    assert np.allclose(res["scope.ramp"], np.column_stack([t, 2 * t]), atol=1e-15)
    assert np.array_equal(res["scope.seven"][:, 0], np.full(11, 7.0))
    with pytest.raises(ParameterError, match="no Scope"):
        scope_log(Diagram("empty"))
    assert math.isclose(float(d.blocks["scope"].period), 0.01)
