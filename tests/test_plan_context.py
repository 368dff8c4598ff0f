"""The `Plan` (the immutable compiled schedule) and the `Context` (one run's state), and the
one protocol both simulators implement (docs/simulator.md, docs/architecture.md)."""

from __future__ import annotations

import inspect
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from blocks import Constant, DiscreteIntegrator, Gain, ZeroOrderHold
from diagrams import Diagram, DiagramError, Plan, Simulator, SimulatorProtocol
from diagrams.context import Context
from diagrams.logs import run_metadata

ROOT = Path(__file__).resolve().parents[1]


def _ramp(k: float = 2.0) -> Diagram:
    d = Diagram("ramp")
    d.add(c=Constant([1.0]), g=Gain(k), x=DiscreteIntegrator(1, period=0.01),
          s=ZeroOrderHold(1, period=0.03))
    d.connect("c.y", "g.u")
    d.connect("g.y", "x.u")
    d.connect("x.y", "s.u")
    return d


def test_the_plan_holds_the_schedule_once_and_is_immutable():
    plan = Plan(_ramp())
    assert plan.base == Fraction(1, 100) and plan.hyper == 3
    assert [e.name for e in plan.entries] == plan.flat.order
    assert plan.slot_names == ("c.y", "x.y", "g.y", "s.y")  # state-only outputs first
    for s, e in plan.owner.items():
        assert e.o0 <= s < e.o0 + e.no
        assert plan.slot_names[s].startswith(e.name + ".")
    assert plan.tick_pattern(0) == (1, 3) and plan.tick_pattern(1) == (1,)
    with pytest.raises(AttributeError, match="immutable"):
        plan.base = Fraction(1, 10)
    with pytest.raises(TypeError):
        plan.owner[0] = plan.entries[0]  # a read-only mapping
    with pytest.raises(DiagramError, match="until: no output 'x.z'"):
        plan.slot("x.z", "until")


def test_the_fingerprint_tells_diagrams_apart_and_ignores_parameters():
    assert Plan(_ramp(2.0)).fingerprint == Plan(_ramp(3.0)).fingerprint
    other = _ramp()
    other.add(extra=Constant([0.0]))
    assert Plan(other).fingerprint != Plan(_ramp()).fingerprint


def test_a_context_is_one_runs_state_and_reset_makes_a_new_one():
    sim = Simulator(_ramp())
    res = sim.run(0.1)
    ctx = sim.context
    assert isinstance(ctx, Context) and ctx.k == 11 == sim.k
    assert np.array_equal(ctx.vals[sim.plan.slot("x.y", "test")], res["x.y"][-1])
    fresh = sim.reset()
    assert fresh is sim.context and fresh is not ctx and fresh.k == 0


def test_both_simulators_implement_the_protocol():
    from diagrams.compiled import CompiledSimulator

    d = _ramp()
    wanted = inspect.signature(SimulatorProtocol.run).parameters
    assert {"start", "snapshot_at"} <= set(wanted) and hasattr(SimulatorProtocol, "snapshot")
    for sim in (Simulator(d), CompiledSimulator(d)):
        assert isinstance(sim, SimulatorProtocol)
        assert sim.results is None and sim.snapshots == []
        have = inspect.signature(sim.run).parameters
        for name, p in wanted.items():  # every parameter of the protocol, of the same kind
            if name != "self":
                assert have[name].kind == p.kind, (type(sim).__name__, name)
        res = sim.run(0.2, snapshot_at=[0.1])
        assert sim.results is res and sim.plan.fingerprint == Plan(d).fingerprint
        assert [s.tick for s in sim.snapshots] == [11]
        rest = sim.run(0.3, start=sim.snapshots[0])  # continued from the snapshot at 0.1 s
        assert np.array_equal(rest["x.y"][:10], res["x.y"][11:])
        assert sim.snapshot().tick == 31
    assert not isinstance(object(), SimulatorProtocol)


def test_both_modes_write_the_same_metadata_keys():
    from diagrams.compiled import CompiledSimulator

    a = Simulator(_ramp()).run(0.2).metadata
    b = CompiledSimulator(_ramp()).run(0.2).metadata
    assert set(run_metadata(Plan(_ramp()), 1, 0.0, "t_end")) <= set(a) & set(b)
    assert a["blocks"] == b["blocks"] and b["mode"] == "compiled"


def test_the_protocol_example_of_the_simulator_docs_runs():
    text = (ROOT / "docs" / "simulator.md").read_text()
    section = text.split("## One protocol for both simulators", 1)[1].split("\n## ", 1)[0]
    code = section.split("```python\n", 1)[1].split("```", 1)[0]
    env: dict = {"__name__": "docs_simulator_protocol"}
    exec(compile(code, "docs/simulator.md", "exec"), env)
    assert env["res"]["x.y"][-1][0] == pytest.approx(1.0)
