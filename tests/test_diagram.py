"""Diagram wiring and validation: every error triggered with its message checked, periods,
sub-diagrams, and an evaluation order that is a function of the graph alone."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from helpers.reference import build_reference

from blocks import (
    Constant,
    DiscreteIntegrator,
    FunctionBlock,
    Gain,
    PeriodError,
    Sum,
    UnitDelay,
    ZeroOrderHold,
    as_period,
)
from diagrams import (
    AlgebraicLoopError,
    Diagram,
    DiagramError,
    MultipleDriversError,
    ShapeMismatchError,
    Simulator,
    UnconnectedInputError,
    UnknownPortError,
)


def _pair() -> Diagram:
    d = Diagram("pair")
    d.add(src=Constant([1.0, 2.0]), g=Gain(3.0, n=2, period=0.01), h=Gain(1.0, period=0.01))
    return d


# ------------------------------------------------------------------ unknown names
def test_unknown_block_named_with_choices():
    d = _pair()
    with pytest.raises(UnknownPortError) as info:
        d.connect("nosuch.y", "g.u")
    msg = str(info.value)
    assert "no block 'nosuch'" in msg and "'nosuch.y'" in msg and "['g', 'h', 'src']" in msg
    with pytest.raises(UnknownPortError, match="no block 'zz'"):
        d.connect("src.y", "zz.u")


def test_unknown_port_named_with_choices():
    d = _pair()
    with pytest.raises(UnknownPortError) as info:
        d.connect("src.y", "g.v")
    assert "block 'g' (Gain) has no input 'v'; inputs: ['u']" in str(info.value)
    with pytest.raises(UnknownPortError, match=r"has no output 'out'; outputs: \['y'\]"):
        d.connect("src.out", "g.u")
    with pytest.raises(UnknownPortError, match="not of the form 'block.port'"):
        d.connect("src", "g.u")
    assert isinstance(UnknownPortError("x"), KeyError)  # still catchable as a KeyError


# ------------------------------------------------------------------ connection errors
def test_shape_mismatch_names_both_ports():
    d = _pair()
    with pytest.raises(ShapeMismatchError) as info:
        d.connect("src.y", "h.u")
    msg = str(info.value)
    assert "'src.y'" in msg and "'h.u'" in msg and "(2,)" in msg and "(1,)" in msg


def test_unconnected_input_named():
    d = _pair()
    d.connect("src.y", "g.u")
    with pytest.raises(UnconnectedInputError, match=r"unconnected input\(s\): h\.u$"):
        Simulator(d)
    d2 = Diagram("two")
    d2.add(s=Sum("+-", period=0.1))
    with pytest.raises(UnconnectedInputError, match=r"s\.u1, s\.u2"):
        d2.flatten()


def test_input_driven_twice_names_both_drivers():
    d = _pair()
    d.add(k=Constant([0.0, 0.0]))
    d.connect("src.y", "g.u")
    d.connect("k.y", "g.u")
    with pytest.raises(MultipleDriversError) as info:
        d.flatten()
    assert "input g.u is driven twice, by src.y and by k.y" in str(info.value)


def test_algebraic_loop_gives_full_port_path():
    d = Diagram("loop")
    d.add(a=Gain(1.0, period=0.1), b=Gain(2.0, period=0.1), c=Sum("++", period=0.1),
          one=Constant([1.0]))
    d.connect("a.y", "b.u")
    d.connect("b.y", "c.u1")
    d.connect("one.y", "c.u2")
    d.connect("c.y", "a.u")
    with pytest.raises(AlgebraicLoopError) as info:
        Simulator(d)
    msg = str(info.value)
    assert "a.y -> b.u, b.y -> c.u1, c.y -> a.u" in msg
    assert "unit delay" in msg
    # the same loop through a sub-diagram names the leaf ports, and the exposed ones wired
    sub = Diagram("inner")
    sub.add(b=Gain(2.0, period=0.1))
    sub.expose_input("u", "b.u")
    sub.expose_output("y", "b.y")
    d2 = Diagram("loop2")
    d2.add(a=Gain(1.0, period=0.1), s=sub)
    d2.connect("a.y", "s.u")
    d2.connect("s.y", "a.u")
    with pytest.raises(AlgebraicLoopError,
                       match=r"a\.y -> s\.u \(-> s\.b\.u\), s\.y \(= s\.b\.y\) -> a\.u"):
        d2.flatten()


def test_loop_through_state_only_output_is_accepted():
    for breaker in (UnitDelay(period=0.1), DiscreteIntegrator(period=0.1)):
        d = Diagram("ok")
        d.add(a=Gain(0.5, period=0.1), z=breaker)
        d.connect("a.y", "z.u")
        d.connect("z.y", "a.u")
        flat = d.flatten()
        assert flat.order == ["z", "a"]  # state-only first, then dataflow


def test_add_refuses_bad_names_and_duplicates():
    d = Diagram("adds")
    g = d.add(Gain(1.0), "g")
    assert isinstance(g, Gain) and g.name == "g"
    with pytest.raises(DiagramError, match="exists already"):
        d.add(g=Gain(2.0))
    with pytest.raises(DiagramError, match="added twice"):
        d.add(g2=g)
    with pytest.raises(DiagramError, match="identifier"):
        d.add(Gain(1.0), "not a name")
    with pytest.raises(DiagramError, match="needs a name"):
        d.add(Gain(1.0))
    with pytest.raises(DiagramError, match="not a Block"):
        d.add(x=42)
    with pytest.raises(DiagramError, match="at least one destination"):
        d.connect("g.y")


# ------------------------------------------------------------------ periods
@pytest.mark.parametrize(
    ("value", "what"),
    [(0, "positive"), (0.0, "positive"), (-0.001, "positive"), (math.nan, "finite"),
     (math.inf, "finite"), (1 / 3, "exact decimal"), (Fraction(1, 3), "exact decimal"),
     ("abc", "number of seconds"), (True, "number of seconds"), (None, "number of seconds"),
     (1.5e-10, "exact decimal")],
)
def test_period_must_be_positive_exact_decimal(value, what):
    with pytest.raises(PeriodError, match=what):
        as_period(value)
    if value is not None:  # None means "continuous" for a block
        with pytest.raises(PeriodError, match="Gain period"):
            Gain(1.0, period=value)
    with pytest.raises(PeriodError, match="Simulator dt"):
        d = Diagram("dt")
        d.add(c=Constant([0.0]))
        Simulator(d, dt=value if value is not None else "x")


def test_period_exact_values():
    assert as_period(0.0005) == Fraction(1, 2000)
    assert as_period(0.1 + 0.2) == Fraction(3, 10)
    assert as_period("0.0003") == Fraction(3, 10000)
    assert as_period(2) == Fraction(2)
    assert as_period(1e-9) == Fraction(1, 10**9)
    assert isinstance(PeriodError("x"), ValueError)


def test_period_changed_after_construction_is_revalidated():
    d = _pair()
    d.connect("src.y", "g.u")
    d.add(c1=Constant([0.0]))
    d.connect("c1.y", "h.u")
    d.blocks["h"].period = 1 / 3
    with pytest.raises(PeriodError, match="period of block 'h'"):
        d.flatten()


# ------------------------------------------------------------------ sub-diagrams
def test_subdiagram_ports_and_errors():
    d = build_reference("subdiagram")
    sub = d.blocks["ctrl"]
    assert [p.name for p in sub.inputs] == ["xs", "r"]
    assert [sub.shape_of("kx.u", "input")] == [(2,)] and sub.outputs[0].name == "u"
    with pytest.raises(UnknownPortError, match="exposes no input 'zz'"):
        d.connect("ref.y", "ctrl.zz")
    with pytest.raises(ShapeMismatchError, match="'ref.y'.*'ctrl.xs'"):
        d.connect("ref.y", "ctrl.xs")
    with pytest.raises(ShapeMismatchError, match="exposed input 'both'"):
        sub.expose_input("both", "kx.u", "kr.u")
    flat = d.flatten()
    assert set(flat.blocks) == {"plant", "sensor", "ref", "ctrl.kx", "ctrl.kr", "ctrl.add"}
    assert flat.blocks["ctrl.kx"].name == "ctrl.kx"


def test_nested_subdiagrams_equal_flat():
    def chain(name: str, inner: Diagram | None) -> Diagram:
        d = Diagram(name)
        d.add(g=Gain(2.0, period=0.01))
        if inner is None:
            d.expose_input("u", "g.u")
        else:
            d.add(inner=inner)
            d.connect("inner.y", "g.u")
            d.expose_input("u", "inner.u")
        d.expose_output("y", "g.y")
        return d

    top = Diagram("top")
    top.add(c=Constant([1.5]), s=chain("outer", chain("mid", chain("leaf", None))))
    top.connect("c.y", "s.u")
    res = Simulator(top).run(0.05)
    assert np.array_equal(res["s.g.y"][:, 0], np.full(6, 12.0))  # 1.5 * 2^3
    assert np.array_equal(res["s.inner.inner.g.y"][:, 0], np.full(6, 3.0))


# ------------------------------------------------------------------ evaluation order
def test_order_is_a_function_of_the_graph_alone():
    a = build_reference("blocks").flatten()
    b = build_reference("blocks", reverse=True).flatten()
    assert a.order == b.order
    # state-only outputs first (by name), then feedthrough blocks in dataflow order
    assert a.order == ["plant", "ref", "kr", "sensor", "kx", "add"]
    assert a.drivers == b.drivers


def test_feedthrough_chain_ordered_by_dataflow_not_name():
    d = Diagram("chain")
    names = ["zz", "yy", "bb", "aa"]  # data flows zz -> yy -> bb -> aa
    d.add(src=Constant([1.0]))
    prev = "src.y"
    for n in names:
        d.add(FunctionBlock(lambda t, u: u + 1, {"u": 1}, {"y": 1}, period=0.01), n)
        d.connect(prev, f"{n}.u")
        prev = f"{n}.y"
    d.add(fb=ZeroOrderHold(period=0.01))
    d.connect(prev, "fb.u")
    assert d.flatten().order == ["src", "zz", "yy", "bb", "aa", "fb"]
    res = Simulator(d).run(0.0)
    assert res["aa.y"][0, 0] == 5.0 and res["fb.y"][0, 0] == 5.0


def test_output_misdeclared_as_state_only_is_refused_before_the_run():
    from blocks import Constant, FunctionBlock, UnitDelay
    from diagrams import DiagramError, Simulator

    d = Diagram("lag")
    d.add(src=Constant([1.0], period=0.001),
          f=FunctionBlock(lambda t, u: 2 * u, inputs={"u": 1}, outputs={"y": 1},
                          feedthrough=False, period=0.001),
          sink=UnitDelay(period=0.001))
    d.connect("src.y", "f.u")
    d.connect("f.y", "sink.u")
    with pytest.raises(DiagramError, match="'f': output 'y' changes with the block's inputs"):
        Simulator(d).run(0.01)
