"""Zero crossings, time and step events in the simulator (diagrams.events), against analytic
event times, and StopSimulation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers.events import ball_impacts, impacts

from blocks import ODE, BouncingBall, Constant, HysteresisRelay, TimeFunction
from blocks.core import Block, Input, Output, StopSimulation
from diagrams import Diagram, SimulationError, Simulator


@pytest.mark.parametrize("integrator", ["rk4", "solve_ivp"])
def test_bouncing_ball_impact_times_match_analytic(integrator):
    d = Diagram("ball")
    d.add(ball=BouncingBall(h0=1.5, v0=2.0, e=0.8))
    res = Simulator(d, dt=0.001, integrator=integrator, progress=False).run(t_end=4.0)
    got = impacts(res)
    want = ball_impacts(1.5, 2.0, 0.8, 9.81, len(got))
    assert len(got) == 6
    assert max(abs(a - b) for a, b in zip(got, want, strict=True)) < 1e-9
    t = res.time("ball.h")  # events do not move the tick grid
    assert len(t) == 4001 and np.array_equal(t, np.arange(4001) / 1000)
    h = res["ball.h"][:, 0]
    assert h.min() >= -1e-9  # never below the ground at a tick
    # the height between impacts is the analytic parabola
    k = np.searchsorted(t, got[0]) + 50
    v1 = -9.81 * (t[k] - got[0]) + 0.8 * math.sqrt(4.0 + 2 * 9.81 * 1.5)
    assert res["ball.v"][k, 0] == pytest.approx(v1, abs=1e-9)


def test_bouncing_ball_comes_to_rest():
    d = Diagram("ball")
    d.add(ball=BouncingBall(h0=1.0, e=0.5, v_min=0.05))
    res = Simulator(d, dt=0.001, progress=False).run(t_end=3.0)
    n = len(impacts(res))
    want = ball_impacts(1.0, 0.0, 0.5, 9.81, n)
    assert abs(impacts(res)[-1] - want[-1]) < 1e-9
    assert res["ball.h"][-1, 0] == 0.0 and res["ball.v"][-1, 0] == 0.0
    assert 0.5 ** (n - 1) * math.sqrt(2 * 9.81) * 0.5 < 0.05  # the last bounce was too slow


def test_relay_switches_exactly_at_the_thresholds_of_a_continuous_input():
    d = Diagram("relay")
    d.add(src=TimeFunction(lambda t: np.array([math.sin(t)])),
          r=HysteresisRelay(u_on=0.5, u_off=-0.5, y_on=2.0, y_off=-1.0))
    d.connect("src.y", "r.u")
    res = Simulator(d, dt=0.01, progress=False).run(t_end=10.0)
    ev = res.metadata["events"]
    a = math.asin(0.5)
    want = [a, math.pi + a, 2 * math.pi + a, 3 * math.pi + a]
    assert [e["directions"] for e in ev] == [[1], [-1], [1], [-1]]
    assert max(abs(e["t"] - w) for e, w in zip(ev, want, strict=True)) < 1e-9
    y, t = res["r.y"][:, 0], res.time("r.y")
    assert np.all(y[(t > want[0] + 1e-6) & (t < want[1])] == 2.0)
    assert np.all(y[t < want[0]] == -1.0)


def test_thermostat_loop_switching_times_match_analytic():
    # x' = -x + 2 - 3y; relay on above 1, off at 0: each phase lasts ln 2 exactly
    d = Diagram("thermostat")
    d.add(plant=ODE(lambda t, x, u: -x + 2.0 - 3.0 * u, x0=[0.0]),
          relay=HysteresisRelay(u_on=1.0, u_off=0.0))
    d.connect("plant.x", "relay.u")
    d.connect("relay.y", "plant.u")
    res = Simulator(d, dt=0.001, progress=False).run(t_end=5.0)
    got = [e["t"] for e in res.metadata["events"]]
    want = [k * math.log(2) for k in range(1, 8)]
    assert len(got) == 7
    assert max(abs(a - b) for a, b in zip(got, want, strict=True)) < 1e-9
    x = res["plant.x"][:, 0]
    assert x.max() < 1 + 1e-9 and x.min() > -1e-9


def test_a_discrete_input_jump_is_an_event_at_the_tick():
    d = Diagram("stepped")
    d.add(src=TimeFunction(lambda t: np.array([2.0 if t >= 0.25 else 0.0]), period=0.05),
          r=HysteresisRelay(u_on=1.0, u_off=0.0))
    d.connect("src.y", "r.u")
    res = Simulator(d, dt=0.01, progress=False).run(t_end=0.5)
    assert res.metadata["events"] == [{"t": 0.25, "block": "r", "kind": "input",
                                       "indicators": [0], "directions": [1]}]
    y, t = res["r.y"][:, 0], res.time("r.y")
    assert np.all(y[t <= 0.25] == 0.0) and np.all(y[t > 0.255] == 1.0)


class Stair(Block):
    """A counter that steps at t = 1, 2, 3... by time events (state: the count)."""

    y = Output(1)

    def initial_state(self):
        return np.zeros(1)

    def output(self, t, x, u):
        return x.copy()

    def derivative(self, t, x, u):
        return np.zeros(1)

    def next_event_time(self, t):
        return float(math.floor(t + 1e-9) + 1)  # the next whole second after t

    def handle_event(self, t, x, u, crossed):
        assert crossed is None
        if x[0] >= 3:
            raise StopSimulation("three steps done")
        return x + 1


def test_time_events_and_a_stop_at_a_tick_keep_the_last_sample():
    d = Diagram("stair")
    d.add(s=Stair())
    res = Simulator(d, dt=0.3, progress=False).run(t_end=10.0)
    ev = res.metadata["events"]
    assert [e["t"] for e in ev] == pytest.approx([1.0, 2.0, 3.0, 4.0], abs=1e-12)
    assert all(e["kind"] == "time" for e in ev)
    assert res.metadata["stop_reason"] == "stopped by block 's' at t=4 s: three steps done"
    t, y = res.time("s.y"), res["s.y"][:, 0]
    assert t[-1] == pytest.approx(3.9)  # the stop (t = 4) fell inside the tick after 3.9
    assert y[t < 1].tolist() == [0] * 4 and y[-1] == 3.0


def test_a_stop_exactly_at_a_tick_logs_that_tick():
    d = Diagram("stair")
    d.add(s=Stair())
    res = Simulator(d, dt=0.5, progress=False).run(t_end=10.0)
    assert res.time("s.y")[-1] == 4.0 and res["s.y"][-1, 0] == 3.0
    assert res.metadata["stop_reason"].startswith("stopped by block 's' at t=4 s")


class Stopper(Block):
    u = Input(1)
    y = Output(1, feedthrough=True)

    def output(self, t, x, u):
        if u[0][0] > 0.3:
            raise StopSimulation("input above 0.3")
        return u[0].copy()


def test_stop_simulation_from_a_block_output_ends_the_run_normally():
    d = Diagram("stop")
    d.add(src=TimeFunction(lambda t: np.array([t])), s=Stopper())
    d.connect("src.y", "s.u")
    res = Simulator(d, dt=0.1, progress=False).run(t_end=1.0)
    assert res.metadata["stop_reason"] == "stopped by block 's' at t=0.4 s: input above 0.3"
    assert res["s.y"][:, 0].tolist() == pytest.approx([0.0, 0.1, 0.2, 0.3])
    assert len(res["src.y"]) == 5  # the source's output at 0.4 was logged before the stop


class Stepper(Block):
    """Asks for a step event after every accepted step from t = 0.5 on (counts them)."""

    y = Output(1)

    def initial_state(self):
        return np.zeros(1)

    def output(self, t, x, u):
        return x.copy()

    def derivative(self, t, x, u):
        return np.zeros(1)

    def step_completed(self, t, x, u):
        return t > 0.5 - 1e-12

    def handle_event(self, t, x, u, crossed):
        return x + 1


def test_step_events_after_accepted_steps():
    d = Diagram("steps")
    d.add(s=Stepper())
    res = Simulator(d, dt=0.1, progress=False).run(t_end=1.0)
    assert [e["kind"] for e in res.metadata["events"]] == ["step"] * 6
    assert res["s.y"][:, 0].tolist() == [0, 0, 0, 0, 0, 1, 2, 3, 4, 5, 6]


class Chatter(Block):
    y = Output(1)
    n_events = 1

    def initial_state(self):
        return np.array([1.0])

    def output(self, t, x, u):
        return x.copy()

    def derivative(self, t, x, u):
        return np.array([-1.0])

    def event_indicators(self, t, x, u):
        return np.array([x[0]])

    def handle_event(self, t, x, u, crossed):
        return x  # does not leave the new domain, and the state keeps falling


class BadGuards(Chatter):
    def event_indicators(self, t, x, u):
        return np.array([x[0], 1.0])


def test_bad_event_blocks_are_named():
    d = Diagram("bad")
    d.add(bad=BadGuards())
    with pytest.raises(SimulationError, match=r"'bad'.*event_indicators.*returned shape \(2,\)"):
        Simulator(d, dt=0.1, progress=False).run(t_end=1.0)


def test_discrete_block_events_are_ignored_and_plain_runs_unchanged():
    d = Diagram("plain")
    d.add(c=Constant([1.0]), plant=ODE(lambda t, x, u: u, x0=[0.0]))
    d.connect("c.y", "plant.u")
    res = Simulator(d, dt=0.1, progress=False).run(t_end=1.0)
    assert "events" not in res.metadata and res["plant.x"][-1, 0] == pytest.approx(1.0)
