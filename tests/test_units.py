"""Units compared on connect (diagrams.units): a test per refused pair and per accepted pair,
the message names both ports and units, and the case diagrams connect."""

from __future__ import annotations

import pytest

from blocks.core import Block, Input, Output
from diagrams import Diagram
from diagrams.units import UnitMismatchError, parse_unit, same_unit


def _pair(src_unit: str, dst_unit: str) -> Diagram:
    class Src(Block):
        y = Output(1, unit=src_unit)

        def output(self, t, x, u):
            return [0.0]

    class Dst(Block):
        u = Input(1, unit=dst_unit)

    d = Diagram("units")
    d.add(a=Src(), b=Dst())
    return d


REFUSED = [("rad", "deg"), ("N m", "m"), ("m", "rad"), ("m/s", "m"), ("rad/s", "rad/s²"),
           ("mm", "m"), ("rad/s", "1/s"), ("N.m", "N"), ("deg", "rpm")]
ACCEPTED = [("rad", "rad"), ("rad/s2", "rad/s²"), ("rad/s^2", "rad s^-2"), ("N m", "N.m"),
            ("N m", "J"), ("N*m", "kg m2/s2"), ("m/s", "m s-1"), ("", "rad"), ("N m", ""),
            ("1", "m"), ("-", "rad/s"), ("1/s", "Hz"), ("rpm", "rev/min")]


@pytest.mark.parametrize(("src", "dst"), REFUSED)
def test_connect_refuses_a_unit_mismatch_naming_both_ports_and_units(src, dst):
    d = _pair(src, dst)
    with pytest.raises(UnitMismatchError) as err:
        d.connect("a.y", "b.u")
    msg = str(err.value)
    assert "'a.y'" in msg and "'b.u'" in msg and f"[{src}]" in msg and f"[{dst}]" in msg
    assert d.connections == []  # nothing wired


@pytest.mark.parametrize(("src", "dst"), ACCEPTED)
def test_connect_accepts_the_same_unit_undeclared_or_dimensionless(src, dst):
    d = _pair(src, dst)
    d.connect("a.y", "b.u")
    assert d.connections == [("a.y", "b.u")]
    assert same_unit(dst, src)  # symmetric


def test_units_outside_the_table_connect_only_to_the_identical_string():
    assert parse_unit("degC") is None
    _pair("degC", "degC").connect("a.y", "b.u")
    with pytest.raises(UnitMismatchError, match="'degC' is not in diagrams.units' table"):
        _pair("degC", "degF").connect("a.y", "b.u")


def test_the_table_scales_and_dimensions():
    assert parse_unit("deg")[0] == pytest.approx(3.141592653589793 / 180)
    assert parse_unit("N m") == parse_unit("kg m^2/s^2")
    assert parse_unit("a/b/c") is None  # ambiguous: not guessed


def test_units_reach_through_sub_diagrams_and_exposed_ports():
    inner = _pair("rad", "rad")
    inner.connect("a.y", "b.u")
    inner.expose_output("angle", "a.y")
    assert inner.outputs[0].unit == "rad"  # the exposed port carries the unit

    class Deg(Block):
        u = Input(1, unit="deg")

    outer = Diagram("outer")
    outer.add(sub=inner, meter=Deg())
    with pytest.raises(UnitMismatchError, match=r"'sub.angle' \[rad\] to input 'meter.u' \[deg\]"):
        outer.connect("sub.angle", "meter.u")


def _declared_pairs(diagram: Diagram) -> int:
    """Connections (at any depth) whose two ports both declare a unit."""
    n = sum(1 for s, t in diagram.connections
            if diagram._unit(s, "output") and diagram._unit(t, "input"))
    return n + sum(_declared_pairs(b) for b in diagram.blocks.values() if isinstance(b, Diagram))


def test_the_case_diagrams_connect_with_their_units_checked():
    from diagrams.cases.panda.params import build_panda
    from diagrams.cases.section7.params import build_section7

    for model in (build_section7(), build_panda()):
        assert _declared_pairs(model.diagram) >= 4  # robot <-> joint controllers at least


def test_replace_checks_the_new_blocks_units_and_keeps_the_old_on_refusal():
    d = _pair("rad", "rad")
    d.connect("a.y", "b.u")
    old = d.blocks["b"]

    class DegIn(Block):
        u = Input(1, unit="deg")

    with pytest.raises(UnitMismatchError, match=r"'a.y' \[rad\] to input 'b.u' \[deg\]"):
        d.replace("b", DegIn())
    assert d.blocks["b"] is old

    class Free(Block):
        u = Input(1)

    d.replace("b", Free())  # an undeclared unit connects freely
