"""FMU inputs as FMI masters treat them (docs/fmu.md, "Unconnected inputs", "Events in model
exchange"), on test FMUs with the variables of the Reference-FMUs Feedthrough and StateSpace
models (tests/fmu_fixtures):

- an FMU input left unconnected holds its start value (the variable's, or ``start=``), with
  one `UnconnectedInputWarning` per diagram naming every such input; ``strict_wiring``
  refuses them; a native block's unconnected input is an `UnconnectedInputError` as before;
- a discrete Real input of a model-exchange FMU takes its new value at the tick where its
  driver changes it, and a direct-feedthrough output shows it at that same tick.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from fmu_fixtures.models import event_fmu

from blocks import Gain, TimeFunction
from diagrams import Diagram, Simulator, UnconnectedInputError, UnconnectedInputWarning
from fmus import FMUBlock

FT_INPUTS = ("Boolean_input", "Float64_continuous_input", "Float64_discrete_input",
             "Int32_input")


@pytest.fixture(scope="module")
def fmu(tmp_path_factory):
    d = tmp_path_factory.mktemp("reference_like")
    built = {}

    def get(name: str, fmi: str = "2"):
        if (name, fmi) not in built:
            built[name, fmi] = event_fmu(name, fmi, d)
        return built[name, fmi]

    return get


def _alone(block, name="m"):
    d = Diagram("alone")
    d.add(block, name=name)
    return d


def _run(d, t_end, dt=0.01):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = Simulator(d, dt=dt, progress=False).run(t_end)
    return res, [w for w in caught if issubclass(w.category, UnconnectedInputWarning)]


@pytest.mark.parametrize("fmi", ["2", "3"])
@pytest.mark.parametrize("mode", ["cs", "me"])
def test_feedthrough_inputs_left_unconnected_hold_their_start_values(fmu, fmi, mode):
    kw = {"period": 0.01} if mode == "cs" else {}
    block = FMUBlock(fmu("feedthrough", fmi), mode=mode,
                     start={"Float64_continuous_input": 2.5, "Int32_input": 7}, **kw)
    assert sorted(p.name for p in block.inputs) == sorted(FT_INPUTS)
    res, warned = _run(_alone(block), 0.1)
    assert len(warned) == 1
    text = str(warned[0].message)
    for name in FT_INPUTS:  # every one named, with its value
        assert f"m.{name}" in text
    assert "m.Float64_continuous_input = [2.5]" in text and "m.Int32_input = [7.0]" in text
    assert (res["m.Float64_continuous_output"] == 2.5).all()
    assert (res["m.Int32_output"] == 7).all()
    assert (res["m.Float64_discrete_output"] == 0).all() and (res["m.Boolean_output"] == 0).all()


def test_statespace_input_left_unconnected_holds_its_start_values(fmu):
    block = FMUBlock(fmu("statespace"), mode="me")
    assert [(p.name, block.port_shape(p)) for p in block.inputs] == [("u", (3,))]
    res, warned = _run(_alone(block), 1.0, dt=0.001)
    assert len(warned) == 1 and "m.u = [1.0, 2.0, 3.0]" in str(warned[0].message)
    a = np.array([1.0, 2.0, 3.0])  # x' = -a x + u, u = (1, 2, 3) held: x = u/a (1 - e^-at)
    want = np.array([1.0, 2.0, 3.0]) / a * (1 - np.exp(-a * 1.0))
    assert np.abs(res["m.y"][-1] - want).max() < 1e-9


def test_the_warning_comes_once_per_diagram(fmu):
    d = _alone(FMUBlock(fmu("statespace"), mode="cs", period=0.01))
    _, first = _run(d, 0.05)
    _, again = _run(d, 0.05)
    assert len(first) == 1 and again == []


def test_strict_wiring_refuses_them_by_name(fmu):
    d = _alone(FMUBlock(fmu("feedthrough"), mode="cs", period=0.01))
    d.strict_wiring = True
    with pytest.raises(UnconnectedInputError) as info:
        Simulator(d, progress=False)
    for name in FT_INPUTS:
        assert f"m.{name}" in str(info.value)
    assert "strict_wiring" in str(info.value)


def test_connected_inputs_are_not_reported_and_native_blocks_keep_the_rule(fmu):
    d = Diagram("wired")
    d.add(m=FMUBlock(fmu("statespace"), mode="cs", period=0.01),
          src=TimeFunction(lambda t: np.array([0.0, 0.0, 1.0]), n=3))
    d.connect("src.y", "m.u")
    _, warned = _run(d, 0.05)
    assert warned == []
    native = Diagram("native")
    native.add(g=Gain(2.0))
    with pytest.raises(UnconnectedInputError, match=r"unconnected input\(s\): g\.u$"):
        Simulator(native, progress=False)


@pytest.mark.parametrize("fmi", ["2", "3"])
def test_a_discrete_real_input_switches_at_its_own_tick_in_model_exchange(fmu, fmi):
    # r steps to k/10 at t = k/10; the direct-feedthrough discrete output follows at once
    d = Diagram("dinput")
    d.add(m=FMUBlock(fmu("feedthrough", fmi), mode="me",
                     inputs=["Float64_discrete_input"], outputs=["Float64_discrete_output"]),
          r=TimeFunction(lambda t: np.array([math.floor(10 * t + 1e-9) / 10]), period=0.1))
    d.connect("r.y", "m.Float64_discrete_input")
    res, _ = _run(d, 0.5, dt=0.01)
    t, y = res.time("m.Float64_discrete_output"), res["m.Float64_discrete_output"][:, 0]
    want = np.floor(10 * t + 1e-9) / 10
    assert np.array_equal(y, want)  # at t = 0.1 already 0.1, not from t = 0.11 on
    assert y[np.argmin(np.abs(t - 0.1))] == 0.1
