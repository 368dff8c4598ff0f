"""Named inputs and states, and the equations written once for both paths (blocks.named,
blocks.xp): the numeric and the symbolic form of the library blocks agree, twins included."""

from __future__ import annotations

import pickle

import control as ct
import numpy as np
import pytest

from blocks import (
    ODE,
    PID,
    ButterworthLowPass2,
    Constant,
    DeadZone,
    Demux,
    DiscreteDerivative,
    DiscreteIntegrator,
    DiscreteLTI,
    FirstOrderLowPass,
    Gain,
    LookupTable,
    Mux,
    Product,
    RateLimiter,
    Relay,
    Saturation,
    Scope,
    Selector,
    StateSpace,
    Sum,
    TimeFunction,
    TransportDelay,
    UnitDelay,
    ZeroOrderHold,
)
from blocks.core import Block, Input, Output
from blocks.named import State, flatten_state
from blocks.symbolic import check_traceable
from diagrams import Diagram, Simulator
from diagrams.compiled import CompiledSimulator
from diagrams.snapshot import Snapshot

RNG = np.random.default_rng(7)


def _cases():
    """(block, inputs, state) pairs: every input drawn at random, states from a few steps."""
    pid = PID(2.0, ki=1.0, kd=0.1, n=3, period=0.001, Tf=0.01, u_min=-0.5, u_max=0.5)
    pid_x = pid.X(np.array([0.1, -0.4, 0.45]), RNG.normal(size=3), RNG.normal(size=3))
    deriv = DiscreteDerivative(2, period=0.01)
    return [
        (Gain(2.5, n=3), [RNG.normal(size=3)], None),
        (Gain(RNG.normal(size=(2, 3))), [RNG.normal(size=3)], None),
        (Sum("+-+", n=2), [RNG.normal(size=2) for _ in range(3)], None),
        (Product((3, 1, 3)), [RNG.normal(size=3), RNG.normal(size=1), RNG.normal(size=3)],
         None),
        (Saturation([-1.0, 0.0], [1.0, 0.5], n=2), [np.array([-3.0, 0.2])], None),
        (DeadZone(-0.5, 1.0, n=4), [np.array([-2.0, -0.5, 0.3, 1.7])], None),
        (Relay(0.2, on=3.0, off=-1.0), [np.array([0.2])], None),
        (Relay(0.2, on=3.0, off=-1.0), [np.array([0.1])], None),
        (RateLimiter(5.0, 2.0, n=2, period=0.01, x0=0.5), [np.array([9.0, -9.0])],
         np.array([0.5, 0.5])),
        (StateSpace((np.array([[0.0, 1.0], [-4.0, -0.4]]), np.array([[0.0], [1.0]]),
                     np.array([[1.0, 0.0]]), np.array([[0.5]]))),
         [RNG.normal(size=1)], RNG.normal(size=2)),
        (Constant(RNG.normal(size=(2, 2))), [], None),
        (DiscreteIntegrator(2, period=0.01), [RNG.normal(size=2)], RNG.normal(size=2)),
        (deriv, [RNG.normal(size=2)], deriv.initial_state()),
        (deriv, [RNG.normal(size=2)], deriv.X(1.0, RNG.normal(size=2))),
        (UnitDelay(2, period=0.01), [RNG.normal(size=2)], RNG.normal(size=2)),
        (ZeroOrderHold(n=3, period=0.01), [RNG.normal(size=3)], None),
        (pid, [np.array([0.3, -0.2, 0.9])], pid_x),
        (pid, [np.array([0.0, 5.0, -5.0])], pid.initial_state()),
        (TransportDelay(0.03, n=2, period=0.01), [RNG.normal(size=2)], RNG.normal(size=(3, 2))),
        (Mux((2, 1, 3)), [RNG.normal(size=2), RNG.normal(size=1), RNG.normal(size=3)], None),
        (Demux((2, 1, 3)), [RNG.normal(size=6)], None),
        (Selector([3, 0, 0], n=4), [RNG.normal(size=4)], None),
        (Scope({"a": 2, "b": 1}, period=0.01), [RNG.normal(size=2), RNG.normal(size=1)], None),
        (FirstOrderLowPass(20.0, n=1, period=0.001), [RNG.normal(size=1)], np.array([[0.3]])),
        (FirstOrderLowPass(20.0, n=3, period=0.001), [RNG.normal(size=3)],
         RNG.normal(size=(1, 3))),
        (ButterworthLowPass2(20.0, n=2, period=0.001), [RNG.normal(size=2)],
         RNG.normal(size=(2, 2))),
        (DiscreteLTI(ct.ss([[0.0, 1.0], [-4.0, -0.4]], [[0.0, 1.0], [1.0, 0.0]], np.eye(2),
                           [[0.5, 0.0], [0.0, 0.0]]), period=0.01),
         [RNG.normal(size=2)], RNG.normal(size=(2, 1))),
        (DiscreteLTI(ct.tf([1.0], [0.1, 1.0]), period=0.01, channels=3, updated_output=True),
         [RNG.normal(size=3)], RNG.normal(size=(1, 3))),
        (LookupTable([0.0, 1.0, 2.0, 3.0], [1.0, -1.0, 0.5, 2.0], n=3, kind="cubic"),
         [np.array([0.2, 1.5, 2.9])], None),
        (ODE(lambda t, x, u: -x + np.sin(u), [0.2, 0.1], n_in=2), [RNG.normal(size=2)],
         RNG.normal(size=2)),
    ]


def _flat(x):
    if x is None:
        return np.zeros(0)
    return flatten_state(x) if isinstance(x, tuple) else np.asarray(x, float).ravel()


def _symbolic_state(block, x):
    conv = getattr(block, "symbolic_state_from", None)
    return conv(x) if callable(conv) else _flat(x)


@pytest.mark.parametrize("case", range(len(_cases())))
def test_numeric_and_symbolic_forms_agree(case):
    """One source or twin: the block's numeric methods and its symbolic Functions (the
    compiled mode's, from the same state layout) give the same numbers."""
    block, ins, x = _cases()[case]
    u = block.input_tuple(*ins)
    fns = check_traceable(block)
    xs = _symbolic_state(block, x)
    flat_ins = [np.asarray(v, float).ravel() for v in ins]
    ys = block.output(0.0, x, u)
    ys = (ys,) if len(block.outputs) == 1 else ys
    got = fns["output"](0.0, xs, *flat_ins)
    got = (got,) if len(block.outputs) == 1 else got
    for want, sym in zip(ys, got, strict=True):
        assert np.allclose(np.ravel(want), sym.full().ravel(), rtol=1e-13, atol=1e-14), block
    for what in ("update", "derivative"):
        if what in fns:
            want = getattr(block, what)(0.0, x, u)
            sym = fns[what](0.0, xs, *flat_ins).full().ravel()
            assert np.allclose(_symbolic_state(block, want), sym, rtol=1e-13, atol=1e-14)


def test_the_one_source_blocks_say_so():
    """The library blocks written once: their symbolic methods are derived (blocks.xp), not
    a second text; the twins that stay are listed here with their one-line reason."""
    one = {Gain: ("output",), PID: ("output", "update"), Saturation: ("output",),
           DeadZone: ("output",), RateLimiter: ("output", "update"), Constant: ("output",),
           StateSpace: ("output", "derivative"), DiscreteDerivative: ("output", "update"),
           ZeroOrderHold: ("output",), UnitDelay: ("update",), Mux: ("output",),
           Demux: ("output",), Scope: ("output",), ODE: ("output",)}
    for cls, methods in one.items():
        for m in methods:
            assert getattr(getattr(cls, f"symbolic_{m}"), "single_source", False), (cls, m)
    assert Sum.symbolic_output is Sum.output  # plain arithmetic: the same function
    assert not getattr(Relay.symbolic_output, "single_source", False)  # a twin (no alloc)


class _Reader(Block):
    """Reads its inputs and its state by name, in both paths."""

    a = Input(2)
    b = Input((2, 2))
    y = Output(2, feedthrough=True)
    X = State("count", "last")

    def __init__(self, *, period):
        super().__init__(period=period)

    def initial_state(self):
        return self.X(np.zeros(1), np.zeros(2))

    def output(self, t, x, u):
        assert type(u).__name__ == "_ReaderInputs" and u.a is u[0]
        return u.b @ u.a + x.last

    def update(self, t, x, u):
        return self.X(x.count + 1.0, u.a)

    symbolic_output = output  # the same code: @ and + trace, the matrix port is a matrix
    symbolic_update = update


def test_named_inputs_and_state_in_both_modes(tmp_path):
    def diagram():
        d = Diagram("named")
        d.add(a=TimeFunction(lambda t: np.array([np.sin(t), t]), n=2, period=0.01),
              b=Constant(np.array([[1.0, 2.0], [-3.0, 0.5]])), r=_Reader(period=0.01))
        d.connect("a.y", "r.a")
        d.connect("b.y", "r.b")
        return d

    sim = Simulator(diagram())
    ri = sim.run(0.5)
    rc = CompiledSimulator(diagram(), progress=False).run(0.5)
    assert np.abs(ri["r.y"] - rc["r.y"]).max() < 1e-12
    t = ri.time("r.y")
    b = np.array([[1.0, 2.0], [-3.0, 0.5]])
    a = np.stack([np.sin(t), t], axis=1)
    want = a @ b.T + np.vstack([np.zeros(2), a[:-1]])
    assert np.abs(ri["r.y"] - want).max() < 1e-12
    snap = sim.snapshot()  # the state goes through the snapshot's plain tuples
    d = diagram()
    whole = Simulator(d).run(1.0)
    again = Simulator(d)
    rest = again.run(1.0, start=Snapshot.load(snap.save(tmp_path / "snap")))  # reads x.count
    assert np.array_equal(rest["r.y"], whole["r.y"][-len(rest["r.y"]):])
    x = again.states[[e.name for e in again.entries].index("r")]
    assert isinstance(x, _Reader.X) and x.count[0] == 101.0


def test_named_states_and_inputs_pickle():
    pid = PID(1.0, ki=1.0, period=0.01)
    x = pickle.loads(pickle.dumps(pid.initial_state()))
    assert type(x) is PID.X and x._fields == ("i", "e_prev", "d_prev")
    u = pickle.loads(pickle.dumps(pid.input_tuple(e=np.ones(1))))
    assert type(u) is type(pid.input_tuple(np.ones(1))) and u.e[0] == 1.0


def test_tunable_parameters_are_passed_not_set():
    """Tracing a tunable gain sets nothing on the block: the symbol comes in as ``p``."""

    class Frozen(Gain):
        def __setattr__(self, name, value):
            if getattr(self, "_frozen", False):
                raise AssertionError(f"{name} set while tracing")
            super().__setattr__(name, value)

    g = Frozen(np.array([[1.0, 2.0], [3.0, 4.0]]))
    g._frozen = True
    f = check_traceable(g, tunable=["k"])["output"]
    k = np.array([[0.5, -1.0], [2.0, 0.25]])
    got = f(0.0, np.zeros(0), np.array([1.0, 3.0]), k.ravel()).full().ravel()
    assert np.array_equal(got, k @ np.array([1.0, 3.0]))  # the matrix row by row, as k
