"""Names survive flattening: a sub-diagram's exposed ports can be logged, read from the
results (and their files) and are the names errors use."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers.reference import build_reference

from blocks import Constant, FunctionBlock, Gain, Sum
from diagrams import (
    AlgebraicLoopError,
    Diagram,
    DiagramError,
    MultipleDriversError,
    NonFiniteValueError,
    Results,
    Simulator,
    UnconnectedInputError,
)


def test_flat_diagram_knows_the_exposed_names():
    flat = build_reference("subdiagram").flatten()
    assert {a: str(lp) for a, lp in flat.aliases.items()} == {"ctrl.u": "ctrl.add.y"}
    assert {str(lp): n for lp, n in flat.exposed_inputs.items()} == {
        "ctrl.kx.u": ["ctrl.xs"], "ctrl.kr.u": ["ctrl.r"]}


def test_exposed_output_logged_and_read_by_its_name(tmp_path):
    full = Simulator(build_reference("subdiagram")).run(1.0)
    sub = Simulator(build_reference("subdiagram"), log=["ctrl.u", "plant.y"]).run(1.0)
    assert sub.names == ["ctrl.add.y", "plant.y"] and sub.aliases == {"ctrl.u": "ctrl.add.y"}
    assert "ctrl.u" in sub and "ctrl.add.y" in sub
    assert np.array_equal(sub["ctrl.u"], full["ctrl.add.y"])
    assert np.array_equal(sub.time("ctrl.u"), full.time("ctrl.add.y"))
    assert sub.stride("ctrl.u") == 1
    assert np.array_equal(sub.at("ctrl.u", 0.5), full.at("ctrl.add.y", 0.5))
    back = Results.load(sub.save(tmp_path / "sub"))
    assert back.aliases == {"ctrl.u": "ctrl.add.y"}
    assert np.array_equal(back["ctrl.u"], sub["ctrl.u"])
    with pytest.raises(KeyError, match=r"no logged signal 'ctrl.v'.*exposed names: \['ctrl.u'\]"):
        sub["ctrl.v"]


def test_until_on_an_exposed_output():
    a = Simulator(build_reference("subdiagram")).run(5.0, until=("ctrl.u", lambda u: u[0] < -1))
    b = Simulator(build_reference("subdiagram")).run(5.0,
                                                     until=("ctrl.add.y", lambda u: u[0] < -1))
    assert a.metadata["stop_reason"] == "until ctrl.u"
    assert a.metadata["ticks"] == b.metadata["ticks"] < 10001


def _amplifier(name: str) -> Diagram:
    """A sub-diagram of one 2x gain at 10 ms, exposing input u and output y."""
    sub = Diagram(name)
    sub.add(g=Gain(2.0, period=0.01))
    sub.expose_input("u", "g.u")
    sub.expose_output("y", "g.y")
    return sub


def test_nested_exposure_has_a_name_per_level():
    inner = _amplifier("inner")
    outer = Diagram("outer")
    outer.add(core=inner)
    outer.expose_input("a", "core.u")
    outer.expose_output("b", "core.y")
    top = Diagram("top")
    top.add(c=Constant([1.5]), box=outer)
    top.connect("c.y", "box.a")
    res = Simulator(top, log=["box.b"]).run(0.05)
    assert res.aliases == {"box.b": "box.core.g.y", "box.core.y": "box.core.g.y"}
    assert np.array_equal(res["box.b"][:, 0], [3.0] * 6)


def test_unconnected_exposed_input_is_named_as_wired():
    d = build_reference("subdiagram")
    d.connections = [c for c in d.connections if c[1] != "ctrl.r"]
    with pytest.raises(UnconnectedInputError) as info:
        Simulator(d)
    assert "ctrl.r (-> ctrl.kr.u)" in str(info.value)


def test_input_driven_twice_through_an_exposed_port_names_it():
    d = build_reference("subdiagram")
    d.add(c=Constant([0.0]))
    d.connect("c.y", "ctrl.r")
    with pytest.raises(MultipleDriversError, match=r"input ctrl.r \(-> ctrl.kr.u\) is driven "):
        d.flatten()


def test_nonfinite_exposed_output_named_by_its_exposed_name():
    sub = Diagram("pd")
    sub.add(f=FunctionBlock(lambda t, a: math.nan if t >= 0.1 else a, {"a": 1}, {"y": 1},
                            period=0.01))
    sub.expose_input("x", "f.a")
    sub.expose_output("u", "f.y")
    d = Diagram("top")
    d.add(c=Constant([1.0]), ctrl=sub, s=Sum("++", period=0.01))
    d.connect("c.y", "ctrl.x", "s.u1")
    d.connect("ctrl.u", "s.u2")
    with pytest.raises(NonFiniteValueError) as info:
        Simulator(d).run(1.0)
    assert "'ctrl.u (= ctrl.f.y)'" in str(info.value) and info.value.block == "ctrl.f"


def test_unknown_exposed_name_in_log_is_refused():
    with pytest.raises(DiagramError, match=r"unknown output\(s\): \['ctrl.v'\]"):
        Simulator(build_reference("subdiagram"), log=["ctrl.v"])


def test_the_sub_diagram_example_of_the_simulator_docs_runs():
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "simulator.md").read_text()
    section = text.split("## Sub-diagrams", 1)[1].split("\n## ", 1)[0]
    code = section.split("```python\n", 1)[1].split("```", 1)[0]
    env: dict = {"__name__": "docs_simulator"}
    exec(compile(code, "docs/simulator.md", "exec"), env)
    ref = Simulator(build_reference("subdiagram"), log=["ctrl.u"]).run(2.0)
    assert np.array_equal(env["res"]["ctrl.u"], ref["ctrl.u"])  # the same loop as the tests'
    assert env["u_at_1s"].shape == (1,)


def test_algebraic_loop_through_a_sub_diagram_names_its_exposed_ports():
    d = Diagram("top")
    d.add(amp=_amplifier("amp"), s=Sum("++", period=0.01), c=Constant([1.0]))
    d.connect("c.y", "s.u1")
    d.connect("amp.y", "s.u2")
    d.connect("s.y", "amp.u")
    with pytest.raises(AlgebraicLoopError) as info:
        d.flatten()
    msg = str(info.value)
    assert "amp.y (= amp.g.y) -> s.u2" in msg and "s.y -> amp.u (-> amp.g.u)" in msg
