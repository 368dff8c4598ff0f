"""Snapshots (docs/simulator.md, "Snapshots"): a run split at any tick into two runs, the
second started from a snapshot of the first, equals the uninterrupted run exactly; snapshots
are saved as one checked file; a snapshot of another diagram is refused."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
from helpers.reference import build_reference

from blocks import (
    ODE,
    BouncingBall,
    Constant,
    DiscreteIntegrator,
    Gain,
    HysteresisRelay,
    NoisyZeroOrderHold,
    TimeFunction,
)
from diagrams import Diagram, Simulator
from diagrams.snapshot import Snapshot, SnapshotError, SnapshotFormatError


def assert_split_equals_whole(whole, first, second):
    """Every logged signal of ``first`` then ``second`` is ``whole``'s, bit for bit, at the
    same times; the event logs too."""
    assert first.names == second.names == whole.names
    for n in whole.names:
        joined = np.concatenate([first[n], second[n]])
        assert joined.shape == whole[n].shape, n
        assert np.array_equal(joined, whole[n]), n
        assert np.array_equal(np.concatenate([first.time(n), second.time(n)]), whole.time(n)), n
    ev = [first.metadata.get("events", []), second.metadata.get("events", [])]
    assert ev[0] + ev[1] == whole.metadata.get("events", [])
    assert second.metadata["ticks"] == whole.metadata["ticks"]


def split_run(d, t_end, t_split, **kw):
    """(whole, first, second): the uninterrupted run, and the run cut after the tick at
    t_split, its second part started from ``snapshot()``."""
    whole = Simulator(d, **kw).run(t_end)
    sim = Simulator(d, **kw)
    first = sim.run(t_split)
    second = Simulator(d, **kw).run(t_end, start=sim.snapshot())
    return whole, first, second


@pytest.mark.parametrize("t_split", [0.0, 0.0005, 0.7, 0.7035, 1.9995])
def test_the_reference_loop_split_at_any_tick_equals_the_whole_run(t_split):
    assert_split_equals_whole(*split_run(build_reference(), 2.0, t_split))


def test_snapshot_at_is_the_snapshot_of_a_run_to_that_time():
    d = build_reference()
    sim = Simulator(d)
    sim.run(2.0, snapshot_at=[1.2, 0.3])
    assert [s.tick for s in sim.snapshots] == [601, 2401]
    other = Simulator(d)
    other.run(0.3)
    ref = other.snapshot()
    snap = sim.snapshots[0]
    assert snap.head == ref.head and snap.arrays.keys() == ref.arrays.keys()
    assert all(np.array_equal(snap.arrays[k], ref.arrays[k]) for k in ref.arrays)
    assert snap.time == 0.3
    with pytest.raises(ValueError, match="snapshot_at"):
        sim.run(1.0, snapshot_at=[1.5])


def test_a_snapshot_file_continues_the_run_and_is_checked_on_load(tmp_path):
    d = build_reference()
    sim = Simulator(d)
    first = sim.run(0.5)
    path = sim.snapshot().save(tmp_path / "snap")
    assert path.name == "snap.npz"
    loaded = Snapshot.load(path)
    assert_split_equals_whole(Simulator(d).run(2.0), first,
                              Simulator(d).run(2.0, start=loaded))
    (tmp_path / "cut.npz").write_bytes(path.read_bytes()[:200])
    with pytest.raises(SnapshotFormatError, match="cut.npz.*truncated or corrupted"):
        Snapshot.load(tmp_path / "cut.npz")

    def write(name, head, arrays):
        np.savez(tmp_path / name, __head__=np.array(json.dumps(head)), **arrays)
        return tmp_path / name

    arrays = dict(loaded.arrays)
    arrays.pop(next(iter(arrays)))
    with pytest.raises(SnapshotFormatError, match="missing.npz: the state names arrays"):
        Snapshot.load(write("missing.npz", loaded.head, arrays))
    with pytest.raises(SnapshotFormatError, match="other.npz.*not a snapshot file"):
        Snapshot.load(write("other.npz", {"format": "smcosim-results"}, {}))
    with pytest.raises(SnapshotFormatError, match="v99.npz: format version 99"):
        Snapshot.load(write("v99.npz", dict(loaded.head, version=99), loaded.arrays))
    with pytest.raises(SnapshotFormatError, match="notick.npz: header field 'tick'"):
        Snapshot.load(write("notick.npz", dict(loaded.head, tick="3"), loaded.arrays))
    with pytest.raises(FileNotFoundError, match="no snapshot file"):
        Snapshot.load(tmp_path / "absent.npz")


def test_a_snapshot_of_another_diagram_or_before_the_end_is_refused():
    sim = Simulator(build_reference())
    sim.run(0.5)
    snap = sim.snapshot()
    other = Diagram("other")
    other.add(c=Constant([1.0]), x=DiscreteIntegrator(1, period=0.001))
    other.connect("c.y", "x.u")
    with pytest.raises(SnapshotError, match="a snapshot of diagram 'reference' cannot start "
                                            "a run of diagram 'other'"):
        Simulator(other).run(1.0, start=snap)
    with pytest.raises(ValueError, match="t_end is before the tick after the snapshot"):
        Simulator(build_reference()).run(0.2, start=snap)
    with pytest.raises(SnapshotError, match="no run ended between two ticks"):
        Simulator(build_reference()).snapshot()


def _ramp(k: float) -> Diagram:
    d = Diagram("ramp")
    d.add(c=Constant([1.0]), g=Gain(k, period=0.01), x=DiscreteIntegrator(1, period=0.01))
    d.connect("c.y", "g.u")
    d.connect("g.y", "x.u")
    return d


def test_a_gain_changed_between_snapshot_and_restart_takes_effect_from_there():
    d = _ramp(2.0)
    sim = Simulator(d)
    first = sim.run(0.5)
    snap = sim.snapshot()
    d.blocks["g"].k = 3.0
    second = Simulator(d).run(1.0, start=snap)
    x = np.concatenate([first["x.y"], second["x.y"]])[:, 0]
    slope = np.diff(x) / 0.01
    assert np.allclose(slope[:51], 2.0, rtol=0, atol=1e-9)
    assert np.allclose(slope[51:], 3.0, rtol=0, atol=1e-9)  # the gain of tick 50 onwards


def _thermostat() -> Diagram:
    d = Diagram("thermostat")
    d.add(plant=ODE(lambda t, x, u: -x + 2.0 - 3.0 * u, x0=[0.0]),
          relay=HysteresisRelay(u_on=1.0, u_off=0.0),
          src=TimeFunction(lambda t: np.array([0.3 if t >= 1.0 else 0.0]), period=0.05),
          step=HysteresisRelay(u_on=0.2, u_off=0.1),
          ball=BouncingBall(h0=1.5, v0=2.0, e=0.8))
    d.connect("src.y", "step.u")  # a discrete input that jumps: an event at the tick
    d.connect("plant.x", "relay.u")
    d.connect("relay.y", "plant.u")
    return d


@pytest.mark.parametrize("t_split", [0.001, 0.693, 1.0, 2.5])
def test_a_diagram_with_events_split_at_any_tick_equals_the_whole_run(t_split):
    whole, first, second = split_run(_thermostat(), 4.0, t_split, dt=0.001, progress=False)
    assert len(whole.metadata["events"]) > 10
    assert_split_equals_whole(whole, first, second)


def test_the_noise_of_a_split_run_continues_its_sequence():
    d = Diagram("noisy")
    d.add(c=TimeFunction(lambda t: np.array([np.sin(t)]), period=0.01),
          n=NoisyZeroOrderHold(1, period=0.02, std=0.5, seed=3))
    d.connect("c.y", "n.u")
    whole, first, second = split_run(d, 1.0, 0.33)
    assert np.std(whole["n.y"][:, 0] - np.sin(whole.time("n.y"))) > 0.3
    assert_split_equals_whole(whole, first, second)


@pytest.fixture(scope="module")
def section7():
    """The Section 7 diagram, its ``until`` and its uninterrupted interpreted run."""
    from diagrams.cases.section7 import build_section7

    model = build_section7()
    until = ("lam.lam", lambda v, end=model.lam_end: v[0] >= end)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the run's u+ BoundWarning: a result, not this test's
        whole = Simulator(model.diagram, progress=False).run(60.0, until=until)
    return model, until, whole


@pytest.mark.parametrize("t_split", [0.0125, 4.2345])  # off the 5 ms grid, and late
def test_section7_split_at_a_tick_equals_the_whole_run(section7, t_split):
    model, until, whole = section7
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim = Simulator(model.diagram, progress=False)
        first = sim.run(t_split)
        second = Simulator(model.diagram, progress=False).run(60.0, until=until,
                                                              start=sim.snapshot())
    assert second.metadata["stop_reason"] == "until lam.lam"
    assert_split_equals_whole(whole, first, second)


def test_the_snapshot_example_of_the_simulator_docs_runs():
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "simulator.md").read_text()
    section = text.split("## Snapshots", 1)[1].split("\n## ", 1)[0]
    code = section.split("```python\n", 1)[1].split("```", 1)[0]
    env: dict = {"__name__": "docs_simulator_snapshots"}
    exec(compile(code, "docs/simulator.md", "exec"), env)
    x = np.concatenate([env["first"]["x.y"], env["faster"]["x.y"]])[:, 0]
    assert x[-1] == pytest.approx(0.02 * 51 + 0.03 * 49, abs=1e-12)  # ticks 0-50 at 2, then 3


@pytest.fixture(scope="module")
def puma_fmu(tmp_path_factory):
    from diagrams.cases.section7.puma560 import puma560
    from fmus import build_chain_fmu

    return build_chain_fmu(tmp_path_factory.mktemp("fmu") / "puma560.fmu", puma560())


def _joint_loop(plant):
    """The joint-control loop of Section 7.3 (i) around a plant block."""
    from blocks.robot import InverseDynamicsJointController
    from diagrams.cases.section7.puma560 import puma560

    d = Diagram("joint_loop")
    d.add(ref=Constant([0.5, -0.3, 0.2, 0.4, -0.2, 0.0]),
          ctrl=InverseDynamicsJointController(puma560(), kd=100.0, period=0.005),
          plant=plant)
    d.connect("ref.y", "ctrl.qd_d")
    d.connect("plant.q", "ctrl.q")
    d.connect("plant.qd", "ctrl.qd")
    d.connect("ctrl.tau", "plant.tau")
    return d


@pytest.mark.parametrize("mode", ["cs", "me"])
def test_a_diagram_with_an_fmu_plant_split_at_a_tick_equals_the_whole_run(puma_fmu, mode):
    from fmus import FMUBlock

    q0 = {"q0": [0.1, 0.2, -0.3, 0.0, 0.4, 0.0], "qd0": [0.0] * 6}
    plant = FMUBlock(puma_fmu, mode=mode, parameters=q0,
                     **({"period": 0.0005} if mode == "cs" else {}))
    d = _joint_loop(plant)
    whole = Simulator(d, dt=0.0005, progress=False).run(0.3)
    sim = Simulator(d, dt=0.0005, progress=False)
    with pytest.raises(SnapshotError, match="block 'plant'.*FMU.*not instantiated"):
        sim.run(0.1)
        sim.snapshot()  # the run closed the FMU: its state is gone
    sim.run(0.3, snapshot_at=[0.1235])
    second = Simulator(d, dt=0.0005, progress=False).run(0.3, start=sim.snapshots[0])
    first = Simulator(d, dt=0.0005, progress=False).run(0.1235)
    assert np.max(np.abs(whole["plant.q"][-1] - q0["q0"])) > 0.05  # the loop moved the arm
    assert_split_equals_whole(whole, first, second)
    assert not plant.running


def test_an_fmu_that_cannot_save_its_state_is_named(tmp_path):
    from fmu_fixtures import pythonfmu_fmu

    from fmus import FMUBlock

    lag = FMUBlock(pythonfmu_fmu("Lag", tmp_path), period=0.01)
    d = Diagram("lagged")
    d.add(c=Constant([1.0]), lag=lag)
    d.connect("c.y", "lag.u")
    with pytest.raises(SnapshotError, match=r"block 'lag' \(FMUCoSimulationBlock\).*cannot "
                                            "save its state.*canSerializeFMUstate"):
        Simulator(d).run(0.1, snapshot_at=[0.05])  # refused before the run starts
    assert not lag.running


# ----------------------------------------------------------------------------- compiled mode
def compiled_reference() -> Diagram:
    """The reference loop of bench/core.py (traceable: the compiled mode's own test loop)."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "bench" / "core.py"
    spec = importlib.util.spec_from_file_location("bench_core", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.reference_diagram(0)


def compiled_split(d, t_end, t_split, **kw):
    """(whole, first, second) in the compiled mode, as `split_run`."""
    from diagrams.compiled import CompiledSimulator

    sim = CompiledSimulator(d, **kw)
    whole = sim.run(t_end)
    first = sim.run(t_split)
    snap = sim.snapshot()
    second = sim.run(t_end, start=snap)
    return whole, first, second, snap


@pytest.mark.parametrize("t_split", [0.0, 0.0035, 0.7, 0.7035, 1.2345, 1.9995])
def test_the_compiled_reference_loop_split_at_any_tick_equals_the_whole_run(t_split):
    whole, first, second, snap = compiled_split(compiled_reference(), 2.0, t_split,
                                                chunk_ticks=200)
    assert snap.mode == "compiled" and snap.tick == round(t_split / 0.0005) + 1
    assert_split_equals_whole(whole, first, second)


def test_compiled_snapshot_at_inside_a_chunk_equals_the_snapshot_after_a_run():
    from diagrams.compiled import CompiledSimulator

    sim = CompiledSimulator(compiled_reference(), chunk_ticks=200)
    sim.run(2.0, snapshot_at=[0.0035, 1.2345])
    other = CompiledSimulator(compiled_reference(), chunk_ticks=200)
    for snap, t in zip(sim.snapshots, (0.0035, 1.2345), strict=True):
        other.run(t)
        assert np.array_equal(snap.arrays["S"], other.snapshot().arrays["S"])


def test_a_compiled_snapshot_is_refused_by_the_interpreted_mode_and_vice_versa(tmp_path):
    from diagrams.compiled import CompiledSimulator

    d = compiled_reference()
    sim = CompiledSimulator(d)
    sim.run(0.5)
    path = sim.snapshot().save(tmp_path / "c.npz")
    with pytest.raises(SnapshotError, match="a snapshot of the compiled mode cannot start an? "
                                            "interpreted run"):
        Simulator(d).run(1.0, start=Snapshot.load(path))
    isim = Simulator(d)
    isim.run(0.5)
    with pytest.raises(SnapshotError, match="snapshot of the interpreted mode cannot start a "
                                            "compiled run"):
        sim.run(1.0, start=isim.snapshot())


def test_a_tunable_parameter_changed_between_compiled_snapshot_and_restart():
    from diagrams.compiled import CompiledSimulator

    d = _ramp(2.0)
    sim = CompiledSimulator(d, tunable=["g.k"])
    first = sim.run(0.5)
    snap = sim.snapshot()
    d.blocks["g"].k = 3.0
    second = sim.run(1.0, start=snap)
    x = np.concatenate([first["x.y"], second["x.y"]])[:, 0]
    slope = np.diff(x) / 0.01
    assert np.allclose(slope[:51], 2.0, rtol=0, atol=1e-9)
    assert np.allclose(slope[51:], 3.0, rtol=0, atol=1e-9)
    assert len(sim._chunks) == 1  # the same compiled code ran both values


def test_the_compiled_noise_stream_continues_after_a_split():
    d = Diagram("noisy")
    d.add(c=Constant([0.5]), n=NoisyZeroOrderHold(1, period=0.02, std=0.5, seed=3),
          x=DiscreteIntegrator(1, period=0.01))
    d.connect("c.y", "n.u")
    d.connect("n.y", "x.u")
    whole, first, second, _ = compiled_split(d, 1.0, 0.33, chunk_ticks=20)
    assert np.std(whole["n.y"][:, 0]) > 0.3
    assert_split_equals_whole(whole, first, second)


@pytest.mark.parametrize("t_split", [0.0125, 4.2345])
def test_compiled_section7_split_at_a_tick_equals_the_whole_run(section7, t_split):
    from diagrams.compiled import CompiledSimulator

    model, until, _ = section7
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim = CompiledSimulator(model.diagram, progress=False)
        whole = sim.run(60.0, until=until)
        first = sim.run(t_split)
        second = sim.run(60.0, until=until, start=sim.snapshot())
    assert second.metadata["stop_reason"] == "until lam.lam"
    assert_split_equals_whole(whole, first, second)
