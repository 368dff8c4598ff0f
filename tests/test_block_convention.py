"""The one block convention (docs/writing_blocks.md), checked on every block class in
`blocks`: ports are class attributes (no block assigns ``self.inputs``/``self.outputs``),
``period`` is keyword-only, every initial state is called ``x0``, and ``output()`` is pure
(it changes nothing on the block: no per-block caches)."""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re
from pathlib import Path

import numpy as np
import pytest

import blocks
from blocks import Block
from blocks.scheme import KinematicController, NullSpace, RRSSwitchingLaw

ROOT = Path(blocks.__file__).parent


def block_classes() -> list[type[Block]]:
    """Every Block subclass defined in a module of the `blocks` package."""
    found = {}
    for info in pkgutil.walk_packages([str(ROOT)], "blocks."):
        mod = importlib.import_module(info.name)
        for obj in vars(mod).values():
            if (isinstance(obj, type) and issubclass(obj, Block) and obj is not Block
                    and obj.__module__ == info.name):
                found[obj.__qualname__] = obj
    return sorted(found.values(), key=lambda c: c.__name__)


CLASSES = block_classes()


def test_the_blocks_are_found():
    names = {c.__name__ for c in CLASSES}
    assert {"Gain", "ZeroOrderHold", "NullSpace", "RobotPlant", "RRSSwitchingLaw"} <= names


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_period_keyword_only_and_x0(cls):
    params = inspect.signature(cls.__init__).parameters
    if "period" in params:
        assert params["period"].kind is inspect.Parameter.KEYWORD_ONLY, cls
    assert not {"initial", "f0", "lam0"} & params.keys(), cls


def test_no_block_assigns_its_ports():
    pattern = re.compile(r"self\.(inputs|outputs)\s*=")
    offenders = [str(p.relative_to(ROOT)) for p in ROOT.rglob("*.py")
                 if pattern.search(p.read_text())]
    assert offenders == []


def test_no_identity_keyed_memo_in_blocks():
    pattern = re.compile(r"_memo\b|\bmemo\[\d\] is\b")
    offenders = [str(p.relative_to(ROOT)) for p in ROOT.rglob("*.py")
                 if pattern.search(p.read_text()) and p.name != "compiled.py"]
    assert offenders == []


def _snapshot(block: Block) -> dict:
    return {k: (id(v), repr(v)) for k, v in vars(block).items()}


def _pure(block: Block, x, u):
    """output() twice on (x, u): equal results, and the block itself unchanged."""
    before = _snapshot(block)
    y1 = block.output(0.0, x, u)
    y2 = block.output(0.0, x, u)
    assert _snapshot(block) == before
    for a, b in zip(y1, y2, strict=True):
        assert np.array_equal(a, b)
    return y1


def test_kinematic_controller_pure_and_state_held():
    calls = []

    def kin(q):
        calls.append(q.copy())
        return np.array([q[0], q[1], 0.0])

    k = KinematicController(kin, 2.0, 2, 3, period=0.001)
    q = np.array([0.1, 0.2])
    u = k.input_tuple(np.ones(3), np.zeros(3), q)
    y = _pure(k, None, u)
    assert len(calls) == 2  # no state: computed at each call
    x = k.update(0.0, None, u)
    calls.clear()
    y_held = _pure(k, x, k.input_tuple(np.ones(3), np.zeros(3), q.copy()))  # same values
    assert calls == [] and all(np.array_equal(a, b) for a, b in zip(y, y_held, strict=True))
    assert k.update(0.0, x, u) is x  # the sensor held q: the state stays
    y_new = _pure(k, x, k.input_tuple(np.ones(3), np.zeros(3), np.array([0.3, 0.2])))
    assert len(calls) == 2 and np.array_equal(y_new[2], [0.3, 0.2, 0.0])


def test_nullspace_pure_and_same_basis_for_a_held_q():
    J0 = np.array([[1.0, 0, 0, 0, 0], [0, 1.0, 0, 0, 0], [0, 0, 1.0, 0, 0]])
    ns = NullSpace(lambda q: J0 + q[0] * np.eye(3, 5, 2), 5, 3, period=0.001)
    q = np.array([0.1, 0.0, 0.0, 0.0, 0.0])
    jp, B = _pure(ns, None, ns.input_tuple(q))
    x = ns.update(0.0, None, ns.input_tuple(q))
    jp2, B2 = _pure(ns, x, ns.input_tuple(q.copy()))
    assert np.array_equal(jp, jp2) and np.array_equal(B, B2)
    assert np.abs((J0 + 0.1 * np.eye(3, 5, 2)) @ B[:, :2]).max() < 1e-12


def test_rrs_law_pure():
    import casadi as ca

    from blocks.constraints import Constraint, ConstraintSet

    q = ca.SX.sym("q", 2)
    cset = ConstraintSet([Constraint("c", q[0] - 0.5, q, 1.0)], q, name="c1")
    law = RRSSwitchingLaw(cset, 2.0, 50.0, m=1, check_bound=False, period=0.001)
    u = law.input_tuple(np.array([0.6, 0.0]), np.zeros(2), np.eye(2), np.zeros((2, 1)),
                        np.zeros(1), np.zeros(2))
    x0 = law.initial_state()
    y = _pure(law, x0, u)
    x = law.update(0.0, x0, u)
    y2 = _pure(law, x, law.input_tuple(*(a.copy() for a in u)))
    assert all(np.array_equal(a, b) for a, b in zip(y, y2, strict=True))
    assert np.array_equal(y[0], [-2.0, 0.0]) and y[1][0] > 0  # active: u = -k A / ||k||


#: One instance of every block class of blocks.library (a new class needs one here: the test
#: below then decides whether it fuses in the compiled mode or is listed as interpreted-only).
def _library_examples() -> dict[str, Block]:
    import control

    from blocks import library as lib

    P = 0.01
    return {
        "Constant": lib.Constant([1.0, 2.0]), "TimeFunction": lib.TimeFunction(np.sin),
        "Gain": lib.Gain([[1.0, 2.0]]), "Sum": lib.Sum("+-"), "Product": lib.Product((1, 2)),
        "Saturation": lib.Saturation(-1.0, 1.0), "Relay": lib.Relay(),
        "DeadZone": lib.DeadZone(-1.0, 1.0), "DiscreteIntegrator": lib.DiscreteIntegrator(
            period=P), "DiscreteDerivative": lib.DiscreteDerivative(period=P),
        "ZeroOrderHold": lib.ZeroOrderHold(period=P), "UnitDelay": lib.UnitDelay(period=P),
        "NoisyZeroOrderHold": lib.NoisyZeroOrderHold(period=P, std=0.1),
        "TransportDelay": lib.TransportDelay(0.03, period=P),
        "RateLimiter": lib.RateLimiter(1.0, period=P),
        "DiscreteLTI": lib.DiscreteLTI(control.tf([1.0], [1.0, 1.0]), period=P),
        "FirstOrderLowPass": lib.FirstOrderLowPass(1.0, period=P),
        "ButterworthLowPass2": lib.ButterworthLowPass2(1.0, period=P),
        "PID": lib.PID(1.0, 1.0, 0.1, Tf=0.01, u_min=-1.0, u_max=1.0, period=P),
        "StateSpace": lib.StateSpace(([[0.0]], [[1.0]], [[1.0]], [[0.0]])),
        "ODE": lib.ODE(lambda t, x, u: -x + u, [0.0], n_in=1),
        "FunctionBlock": lib.FunctionBlock(lambda t, a: 2 * a, {"a": 1}, {"b": 1}),
        "Mux": lib.Mux((1, 2)), "Demux": lib.Demux((1, 2)), "Selector": lib.Selector([1], 2),
        "LookupTable": lib.LookupTable([0.0, 1.0], [0.0, 2.0]),
        "Scope": lib.Scope({"a": 1}, period=P), "BouncingBall": lib.BouncingBall(),
        "HysteresisRelay": lib.HysteresisRelay(),
    }


def test_every_library_block_fuses_or_is_listed_interpreted_only():
    from blocks.core import NotTraceableError
    from blocks.library import INTERPRETED_ONLY
    from blocks.symbolic import check_traceable, has_stream

    examples = _library_examples()
    library = {c.__name__ for c in CLASSES if c.__module__.startswith("blocks.library.")}
    assert set(examples) == library  # every library class has an example, and no other
    assert set(INTERPRETED_ONLY) <= library
    for name, block in examples.items():
        if name in INTERPRETED_ONLY:
            with pytest.raises(NotTraceableError, match=name):
                check_traceable(block)
        else:
            stream = (np.asarray(block.symbolic_stream(1)).shape[1]
                      if has_stream(block) else 0)  # a noise stream (NoisyZeroOrderHold)
            fns = check_traceable(block, stream=stream)  # raises, naming the block, if not
            assert "output" in fns, name
