"""FMUs with events and typed variables, FMI 2.0 and 3.0, model exchange and co-simulation,
run through FMUBlock in a diagram and compared with the analytic answers, with the native
blocks and with fmpy.simulate_fmu on the same FMU (fixtures: tests/fmu_fixtures/models.py)."""

from __future__ import annotations

import math

import fmpy
import numpy as np
import pytest
from fmu_fixtures import with_model_description
from fmu_fixtures.models import event_fmu
from helpers.events import ball_impacts, impacts

from blocks import BouncingBall, Constant, TimeFunction
from diagrams import Diagram, SimulationError, Simulator
from fmus import FMUBlock, FMUUnsupportedError, FMUValueError

BALL = {"e": 0.8, "h0": 1.5, "v0": 2.0}


@pytest.fixture(scope="module")
def fmu(tmp_path_factory):
    d = tmp_path_factory.mktemp("event_fmus")
    built = {}

    def get(name: str, fmi: str):
        if (name, fmi) not in built:
            built[name, fmi] = event_fmu(name, fmi, d)
        return built[name, fmi]

    get.dir = d
    return get


def run(block, t_end, dt=0.01, sources=None, **sim):
    d = Diagram("m")
    d.add(m=block)
    for port, src in (sources or {}).items():
        d.add(**{f"src_{port}": src})
        d.connect(f"src_{port}.y", f"m.{port}")
    return Simulator(d, dt=dt, progress=False, **sim).run(t_end=t_end)


def cs(period=0.01):
    return {"mode": "cs", "period": period}


BOTH = pytest.mark.parametrize("fmi", ["2", "3"])


# -- state events: the bouncing ball ---------------------------------------------------------
@BOTH
def test_ball_me_impact_times_match_analytic_and_native(fmu, fmi):
    res = run(FMUBlock(fmu("ball", fmi), mode="me", parameters=BALL), 4.0, dt=0.001)
    got = impacts(res, "m")
    want = ball_impacts(1.5, 2.0, 0.8, 9.81, len(got))
    assert len(got) == 6
    assert max(abs(a - b) for a, b in zip(got, want, strict=True)) < 1e-9
    d = Diagram("native")
    d.add(m=BouncingBall(h0=1.5, v0=2.0, e=0.8))
    native = impacts(Simulator(d, dt=0.001, progress=False).run(t_end=4.0), "m")
    assert max(abs(a - b) for a, b in zip(got, native, strict=True)) < 1e-9
    # fmpy's CVode on the same FMU: the same trajectory at the ticks
    ref = fmpy.simulate_fmu(str(fmu("ball", fmi)), start_values=BALL, stop_time=4.0,
                            output_interval=0.001)
    h = np.interp(res.time("m.h"), ref["time"], ref["h"])
    assert np.max(np.abs(res["m.h"][:, 0] - h)) < 1e-8


@BOTH
def test_ball_cs_matches_fmpy(fmu, fmi):
    res = run(FMUBlock(fmu("ball", fmi), parameters=BALL, **cs(0.001)), 4.0, dt=0.001)
    ref = fmpy.simulate_fmu(str(fmu("ball", fmi)), fmi_type="CoSimulation", start_values=BALL,
                            stop_time=4.0, output_interval=0.001)
    assert len(ref) == len(res["m.h"]) == 4001
    assert np.max(np.abs(res["m.h"][:, 0] - ref["h"])) < 1e-10
    assert np.max(np.abs(res["m.v"][:, 0] - ref["v"])) < 1e-10


# -- time events: the stair counter (integer output) -----------------------------------------
@BOTH
@pytest.mark.parametrize("mode", ["me", "cs"])
def test_stair_counter_steps_every_second(fmu, fmi, mode):
    kw = cs() if mode == "cs" else {"mode": "me"}
    b = FMUBlock(fmu("stair", fmi), **kw)
    assert [p.name for p in b.outputs] == ["counter"]
    res = run(b, 3.5)
    t, c = res.time("m.counter"), res["m.counter"][:, 0]
    assert np.array_equal(c, np.floor(t + 1e-9))
    if mode == "me":
        assert [e["t"] for e in res.metadata["events"]] == [1.0, 2.0, 3.0]
    ref = fmpy.simulate_fmu(str(fmu("stair", fmi)), fmi_type="ModelExchange" if mode == "me"
                            else "CoSimulation", stop_time=3.5, output_interval=0.01)
    ref_t = ref["time"]
    last = [ref["counter"][np.flatnonzero(np.isclose(ref_t, tk))[-1]] for tk in t]
    assert np.array_equal(c, np.array(last, dtype=float))


# -- terminateSimulation ---------------------------------------------------------------------
@BOTH
@pytest.mark.parametrize("mode", ["me", "cs"])
def test_terminate_ends_the_run_normally_with_the_last_sample(fmu, fmi, mode):
    kw = cs() if mode == "cs" else {"mode": "me"}
    blk = FMUBlock(fmu("stop", fmi), **kw)
    res = run(blk, 2.0)
    assert res.metadata["stop_reason"].startswith(
        "stopped by block 'm' at t=0.55 s: the FMU set terminateSimulation")
    t, x = res.time("m.x"), res["m.x"][:, 0]
    assert t[-1] == pytest.approx(0.55) and x[-1] == pytest.approx(0.55, abs=1e-12)
    assert np.max(np.abs(x - t)) < 1e-12 and not blk.running
    ref = fmpy.simulate_fmu(str(fmu("stop", fmi)), fmi_type="ModelExchange" if mode == "me"
                            else "CoSimulation", stop_time=2.0, output_interval=0.01)
    assert ref["x"][-1] == pytest.approx(x[-1], abs=1e-12)


def test_terminate_inside_a_tick_keeps_the_tick_before(fmu):
    res = run(FMUBlock(fmu("stop", "2"), mode="me", parameters={"t_stop": 0.555}), 2.0)
    assert res.metadata["stop_reason"].startswith("stopped by block 'm' at t=0.555 s")
    assert res.time("m.x")[-1] == pytest.approx(0.55)


# -- every scalar type -----------------------------------------------------------------------
TYPED_IN = {"b_in": Constant([1.0]), "i_in": Constant([-3.0]), "f_in": Constant([0.1])}


@BOTH
@pytest.mark.parametrize("mode", ["me", "cs"])
def test_boolean_integer_float32_ports(fmu, fmi, mode):
    kw = cs() if mode == "cs" else {"mode": "me"}
    b = FMUBlock(fmu("types", fmi), **kw)
    outs = ["b_out", "i_out", "f_out", "x", "u8"] + (["big"] if fmi == "3" else [])
    assert [p.name for p in b.inputs] == ["b_in", "i_in", "f_in"]
    assert [p.name for p in b.outputs] == outs
    res = run(b, 1.0, sources=TYPED_IN)
    f = float(np.float32(0.1)) if fmi == "3" else 0.1
    last = {k: res[f"m.{k}"][-1, 0] for k in outs}
    assert last["b_out"] == 0.0 and last["i_out"] == -5.0 and last["u8"] == 253.0
    assert last["f_out"] == (float(np.float32(f) / np.float32(2)) if fmi == "3" else 0.05)
    assert last["x"] == pytest.approx(f - 2.0, abs=1e-12)
    if fmi == "3":
        assert last["big"] == -3 * 2.0**40
    ref = fmpy.simulate_fmu(str(fmu("types", fmi)), fmi_type="ModelExchange" if mode == "me"
                            else "CoSimulation", stop_time=1.0, output_interval=0.01,
                            start_values={"b_in": True, "i_in": -3, "f_in": 0.1})
    for k in outs:
        assert float(ref[k][-1]) == pytest.approx(last[k], abs=1e-9), k


@pytest.mark.parametrize("port,value,msg", [
    ("i_in", 1.5, r"input port 'i_in': 1.5 does not fit the Integer variable 'i_in' \(needs a "
                  r"whole number"),
    ("b_in", 0.5, r"input port 'b_in': 0.5 does not fit the Boolean variable 'b_in' \(needs "
                  r"0 or 1\)"),
    ("i_in", 2.0**40, r"does not fit the Integer variable 'i_in'"),
])
def test_a_value_that_does_not_fit_is_a_named_error(fmu, port, value, msg):
    src = dict(TYPED_IN, **{port: Constant([value])})
    with pytest.raises(SimulationError, match=msg):
        run(FMUBlock(fmu("types", "2"), **cs()), 0.1, sources=src)


def test_int64_beyond_2_53_is_refused_naming_the_output(fmu):
    b = FMUBlock(fmu("types", "3"), **cs(), parameters={"shift": 60})
    with pytest.raises(SimulationError, match=r"output port 'big': Int64 variable 'big' = "
                                              r"-3458764513820540928 does not fit a float64"):
        run(b, 0.1, sources=TYPED_IN)


def test_string_variables_cannot_be_ports(fmu):
    def add_string(text: str) -> str:
        var = ('<ScalarVariable name="label" valueReference="7" causality="output" '
               'variability="discrete" initial="exact"><String start="a"/></ScalarVariable>')
        return text.replace("</ModelVariables>", var + "</ModelVariables>")

    p = with_model_description(fmu("stair", "2"), fmu.dir / "strings.fmu", add_string)
    with pytest.raises(FMUUnsupportedError, match=r"output port 'label': variable 'label' is of "
                                                  r"type String"):
        FMUBlock(p, **cs(), outputs=["counter", "label"], validate=False)
    with pytest.warns(UserWarning, match=r"outputs \['label'\] are strings"):
        b = FMUBlock(p, **cs(), validate=False)
    assert [q.name for q in b.outputs] == ["counter"]


def test_nan_parameter_is_refused_naming_it(fmu):
    with pytest.raises(FMUValueError, match=r"parameter 'e': nan is not a valid Real value for "
                                            r"'e' \(a finite number is required\)"):
        FMUBlock(fmu("ball", "2"), mode="me", parameters={"e": float("nan")})


# -- discrete inputs in model exchange -------------------------------------------------------
@BOTH
def test_discrete_input_is_set_in_event_mode_at_its_sample_instants(fmu, fmi):
    step = TimeFunction(lambda t: np.array([math.floor(10 * t + 1e-9) / 10]), period=0.1)
    me = run(FMUBlock(fmu("dinput", fmi), mode="me"), 1.0, sources={"r": step})
    step = TimeFunction(lambda t: np.array([math.floor(10 * t + 1e-9) / 10]), period=0.1)
    co = run(FMUBlock(fmu("dinput", fmi), **cs()), 1.0, sources={"r": step})
    x = 0.0  # exact: x' = r_k - x on [k/10, (k+1)/10)
    for k in range(10):
        x = k / 10 + (x - k / 10) * math.exp(-0.1)
    assert me["m.x"][-1, 0] == pytest.approx(x, abs=1e-10)
    assert co["m.x"][-1, 0] == pytest.approx(x, abs=1e-10)


# -- FMI 3 arrays sized by a structural parameter --------------------------------------------
@pytest.mark.parametrize("mode", ["me", "cs"])
@pytest.mark.parametrize("n", [None, 5])
def test_array_sized_by_a_structural_parameter(fmu, mode, n):
    kw = cs() if mode == "cs" else {"mode": "me"}
    b = FMUBlock(fmu("arr3", "3"), parameters={} if n is None else {"n": n}, **kw)
    k = 3 if n is None else n
    assert [(p.name, b.port_shape(p)) for p in b.inputs + b.outputs] == [("u", (k,)), ("y", (k,))]
    u = np.arange(1.0, k + 1)
    res = run(b, 1.0, dt=0.002, sources={"u": Constant(u)})
    assert np.max(np.abs(res["m.y"][-1] - u * (1 - math.exp(-2.0)))) < 1e-9


def test_structural_parameter_must_be_a_whole_number(fmu):
    with pytest.raises(FMUValueError, match=r"structural parameter 'n'"):
        FMUBlock(fmu("arr3", "3"), mode="me", parameters={"n": 2.5})


def test_completed_integrator_step_is_called_when_the_fmu_needs_it(fmu):
    p = with_model_description(
        fmu("ball", "2"), fmu.dir / "needs_step.fmu",
        lambda s: s.replace('completedIntegratorStepNotNeeded="true"',
                            'completedIntegratorStepNotNeeded="false"'))
    b = FMUBlock(p, mode="me", parameters=BALL)
    assert b._needs_step and b.has_events
    calls = []
    b.initial_state()
    inst = b._need()
    real = inst.completed_integrator_step
    inst.completed_integrator_step = lambda t: calls.append(t) or real(t)
    x = inst.get_states(2)
    assert b.step_completed(0.01, x, []) is False and calls == [0.01]
    b.close()
    res = run(FMUBlock(p, mode="me", parameters=BALL), 4.0, dt=0.001)
    assert impacts(res, "m") == impacts(
        run(FMUBlock(fmu("ball", "2"), mode="me", parameters=BALL), 4.0, dt=0.001), "m")
