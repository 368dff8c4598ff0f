"""The later library blocks in the compiled mode: PID, RateLimiter, DeadZone, TransportDelay,
Mux/Demux/Selector, LookupTable (every kind and extrapolation) and Scope give the interpreted
simulator's logged signals to 1e-12 in one multirate diagram, with their edge cases exercised
(the checks below prove each one was hit); a lookup query out of range stops the compiled run
naming the table, as the interpreted run does; the hybrid blocks are refused by name."""

from __future__ import annotations

import numpy as np
import pytest
from helpers.logs import same_logs

from blocks import (
    ODE,
    PID,
    BouncingBall,
    Constant,
    DeadZone,
    Demux,
    Gain,
    HysteresisRelay,
    LookupTable,
    Mux,
    RateLimiter,
    Scope,
    Selector,
    Sum,
    TimeFunction,
    TransportDelay,
)
from blocks.core import NotTraceableError, ParameterError
from blocks.library.lookup import LookupRangeError
from blocks.symbolic import check_traceable
from diagrams import Diagram, NonFiniteValueError, Simulator
from diagrams.compiled import CompiledSimulator
from diagrams.errors import SimulationError

T = 0.001
BP = [-2.0, -1.0, 0.0, 0.5, 2.0]
VAL = [1.0, -0.5, 0.25, 2.0, -1.0]
#: Exactly at every breakpoint, at the midpoints (the ties of "nearest"), inside and beyond.
EDGES = BP + [-1.5, -0.5, 0.25, 1.25, 0.1, 1.9]
KINDS = ("linear", "nearest", "previous", "next", "cubic")
DZ_EDGES = [-2.0, -0.5, 0.0, 1.0, 2.0]  # below, at lower, inside, at upper, above [-0.5, 1]


def library_diagram() -> Diagram:
    """A PID-controlled lag, and every later library block on its signals (1 and 2 ms)."""
    d = Diagram("library")
    nq = len(EDGES) + 1
    d.add(
        ref=TimeFunction(lambda t: 3.0 * np.sin(5.0 * t)),
        plant=ODE(lambda t, x, u: -x + 2.0 * u, [0.0], n_in=1),
        err=Sum("+-", period=T),
        pid=PID(2.0, 20.0, 0.05, Tf=0.01, u_min=-1.0, u_max=1.0, period=T),
        pid_bc=PID(2.0, 20.0, 0.05, N=8.0, u_min=-1.0, u_max=1.0,
                   anti_windup="back_calculation", period=T),
        pid_none=PID(2.0, 20.0, 0.0, u_min=-1.0, u_max=1.0, anti_windup="none", period=T),
        pid_i=PID(0.0, ki=5.0, period=2 * T, x0=0.1),  # no feedthrough: closes a loop
        pid_pd=PID(1.0, kd=0.02, n=2, period=T),  # unfiltered: the backward difference
        loop=Sum("+-", period=2 * T),
        rate=RateLimiter(5.0, 2.0, period=T, x0=0.5),
        delay=TransportDelay(0.006, period=2 * T, x0=0.7),
        edges=Constant(DZ_EDGES),
        both=Mux((5, 1), period=T),
        dz=DeadZone(-0.5, 1.0, n=6, period=T),
        split=Demux((2, 3, 1), period=T),
        pick=Selector([5, 0, 5, 3], n=6, period=T),
        qs=Constant(EDGES),
        queries=Mux((len(EDGES), 1), period=T),
        inside=Gain(0.6, period=T),
        q_in=Mux((len(EDGES), 1), period=T),
        lut_err=LookupTable(BP, VAL, n=nq, kind="cubic", period=T),
        scope=Scope({"e": 1, "picked": 4}, period=4 * T),
    )
    for kind in KINDS:
        for ext in ("hold", "linear"):
            if not (ext == "linear" and kind in ("previous", "next")):  # refused
                d.add(**{f"lut_{kind}_{ext}": LookupTable(BP, VAL, n=nq, kind=kind,
                                                          extrapolate=ext, period=T)})
    d.add(lut_prev_err=LookupTable(BP, VAL, n=nq, kind="previous", period=T))
    d.connect("ref.y", "err.u1", "rate.u", "delay.u", "both.u2", "queries.u2", "inside.u")
    d.connect("plant.x", "err.u2")
    d.connect("err.y", "pid.e", "pid_bc.e", "pid_none.e", "scope.e")
    d.connect("pid.u", "plant.u")
    d.connect("pid_i.u", "loop.u2")
    d.connect("pid_bc.u", "loop.u1")
    d.connect("loop.y", "pid_i.e")
    d.connect("edges.y", "both.u1")
    d.connect("both.y", "dz.u", "pick.u", "split.u")
    d.connect("split.y1", "pid_pd.e")
    d.connect("pick.y", "scope.picked")
    d.connect("qs.y", "queries.u1", "q_in.u1")
    d.connect("inside.y", "q_in.u2")
    d.connect("q_in.y", "lut_err.u", "lut_prev_err.u")
    for name in d.blocks:
        if name.startswith("lut_") and name not in ("lut_err", "lut_prev_err"):
            d.connect("queries.y", f"{name}.u")
    return d


@pytest.fixture(scope="module")
def runs():
    ri = Simulator(library_diagram(), progress=False).run(1.0)
    rc = CompiledSimulator(library_diagram(), progress=False, chunk_ticks=256).run(1.0)
    return ri, rc


def test_library_blocks_compiled_equal_interpreted(runs):
    ri, rc = runs
    assert rc.metadata["ticks"] == ri.metadata["ticks"] == 1001
    same_logs(rc, ri, 1e-12)


def test_pid_limits_and_anti_windup_were_exercised(runs):
    ri, rc = runs
    for name in ("pid", "pid_bc", "pid_none"):
        assert set(np.unique(rc[f"{name}.saturated"])) == {0.0, 1.0}, name
        assert np.abs(rc[f"{name}.u"]).max() == 1.0, name
    # the three schemes differ only while saturated: clamping, tracking and windup part ways
    assert np.abs(rc["pid_none.u"] - rc["pid_bc.u"]).max() > 0.1
    assert rc["pid_i.u"][0, 0] == 0.1 and np.ptp(rc["pid_i.u"]) > 0.01  # i_0 = x0, then moves
    e = rc["split.y1"]  # constant [-2, -0.5]: the derivative kicks once, from e_{-1} = 0
    assert np.array_equal(rc["pid_pd.u"][0], e[0] + 0.02 * e[0] / T)
    assert np.array_equal(rc["pid_pd.u"][1:], e[1:])


def test_rate_limiter_saturated_both_ways(runs):
    _, rc = runs
    slope = np.diff(np.concatenate([[0.5], rc["rate.y"][:, 0]])) / T
    assert np.isclose(slope.max(), 5.0, atol=1e-9) and np.isclose(slope.min(), -2.0, atol=1e-9)
    following = (slope < 5.0 - 1e-6) & (slope > -2.0 + 1e-6)
    assert following.any()  # and followed the input in between
    assert np.abs(rc["rate.y"][following] - rc["ref.y"][following]).max() < 1e-12


def test_transport_delay_buffer_start(runs):
    _, rc = runs
    y, u = rc["delay.y"][:, 0], rc["ref.y"][::2, 0]  # the delay samples every 2 ms
    assert np.array_equal(y[:3], [0.7, 0.7, 0.7])  # 6 ms = 3 periods of x0
    assert np.array_equal(y[3:], u[:-3])


def test_dead_zone_boundaries_and_routing(runs):
    _, rc = runs
    dz = rc["dz.y"][0]
    assert np.array_equal(dz[:5], [-1.5, 0.0, 0.0, 0.0, 1.0])  # zero at both boundaries
    assert np.array_equal(rc["pick.y"][5], rc["both.y"][5][[5, 0, 5, 3]])
    assert np.array_equal(np.concatenate([rc[f"split.y{i}"][7] for i in (1, 2, 3)]),
                          rc["both.y"][7])
    assert rc.time("scope.picked")[1] == pytest.approx(4 * T)


def test_lookup_kinds_at_breakpoints_and_beyond(runs):
    ri, rc = runs
    q = rc["queries.y"][0]
    for kind in KINDS:
        ref = LookupTable(BP, VAL, n=len(q), kind=kind, extrapolate="hold")
        clipped = ref.input_tuple(np.clip(q, -2.0, 2.0))
        diff = rc[f"lut_{kind}_hold.y"][0] - ref.output(0.0, None, clipped)
        # bit-equal: the same comparisons and arithmetic; the cubic's polynomial pieces and
        # scipy's B-spline evaluation agree to rounding
        assert np.abs(diff).max() <= (1e-14 if kind == "cubic" else 0.0), kind
    assert np.array_equal(rc["lut_linear_hold.y"][0][:5], VAL)  # at the breakpoints
    beyond = np.abs(rc["ref.y"][:, 0]) > 2.0
    assert beyond.any()  # the last query left the table: hold and linear extrapolation ran
    held = rc["lut_nearest_hold.y"][beyond, -1]
    assert set(np.unique(held)) == {VAL[0], VAL[-1]}


def test_lookup_out_of_range_stops_compiled_run_naming_the_table():
    def build() -> Diagram:
        d = Diagram("lut_range")
        d.add(ramp=TimeFunction(lambda t: t, period=0.01),
              table=LookupTable([0.0, 1.0, 4.0], [0.0, 2.0, 3.0], period=0.01),
              after=Gain(-1.0, period=0.01), seen=Gain(1.0, period=0.01))
        d.connect("ramp.y", "table.u", "seen.u")
        d.connect("table.y", "after.u")
        return d

    with pytest.raises(SimulationError, match="'table'") as ie:
        Simulator(build(), progress=False).run(5.0)
    assert isinstance(ie.value.__cause__, LookupRangeError)
    # the table's output is checked though not logged, and named before the -inf it causes
    # downstream at the same tick (after.y, logged)
    sim = CompiledSimulator(build(), progress=False, chunk_ticks=64, log=["seen.y", "after.y"])
    with pytest.raises(NonFiniteValueError,
                       match=r"'table.y' of block 'table' at t=4\.01 s.*outside the table "
                             r"\[0, 4\].*LookupRangeError") as ce:
        sim.run(5.0)
    assert ce.value.time == pytest.approx(ie.value.time)
    assert sorted(ce.value.results.names) == ["after.y", "seen.y"]
    assert ce.value.results["seen.y"][400, 0] == pytest.approx(4.0)


def test_hybrid_blocks_refused_by_name():
    for block in (BouncingBall(), HysteresisRelay()):
        with pytest.raises(NotTraceableError,
                           match=f"'{type(block).__name__}'.*events.*Simulator"):
            check_traceable(block)
    d = Diagram("thermostat")
    d.add(room=ODE(lambda t, x, u: -x + 3.0 * u, [0.0], n_in=1), relay=HysteresisRelay())
    d.connect("room.x", "relay.u")
    d.connect("relay.y", "room.u")
    with pytest.raises(NotTraceableError, match="'relay'.*HysteresisRelay.*events"):
        CompiledSimulator(d, dt=0.01)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("extrapolate", ["error", "hold", "linear"])
def test_lookup_symbolic_equals_numeric_everywhere(kind, extrapolate):
    """At and one float either side of every breakpoint and midpoint, and beyond the table:
    the numeric value, or +inf where the numeric block refuses the query. A step kind with
    linear extrapolation (no value on one side of the table) is refused when built."""
    if extrapolate == "linear" and kind in ("previous", "next"):
        with pytest.raises(ParameterError, match=f"'extrapolate' 'linear'.*{kind!r}"):
            LookupTable(BP, VAL, kind=kind, extrapolate=extrapolate)
        return
    lut = LookupTable(BP, VAL, kind=kind, extrapolate=extrapolate)
    f = check_traceable(lut)["output"]
    mids = [(a + b) / 2 for a, b in zip(BP[:-1], BP[1:], strict=True)]
    pts = np.array(BP + mids + [-3.0, -2.5, 2.5, 3.0, 0.3, 1.7])
    pts = np.concatenate([pts, np.nextafter(pts, -np.inf), np.nextafter(pts, np.inf)])
    for q in pts:
        sym = float(f(0.0, [], [q]))
        try:
            num = float(lut.output(0.0, None, lut.input_tuple(np.array([q])))[0])
        except LookupRangeError:
            num = np.nan
        if np.isnan(num):
            assert sym == np.inf, q
        else:
            tol = 1e-14 * max(1.0, abs(num)) if kind == "cubic" else 0.0
            assert abs(sym - num) <= tol, (q, sym, num)
    assert (lut.symbolic_failure is None) == (extrapolate != "error")
