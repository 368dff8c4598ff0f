"""Tunable parameters of the compiled mode (docs/compiled.md, "Tunable parameters"): a value
set between runs gives the run built with that value, and nothing is compiled again."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import blocks.compiled as bc
from blocks import Constant, FunctionBlock, Gain, StateSpace, ZeroOrderHold
from diagrams import Diagram, Simulator
from diagrams.compiled import CompiledSimulator


def _loop(k: float, ref: float) -> Diagram:
    """A sampled double integrator under a gain-scheduled PD (Gain k, Constant reference)."""
    d = Diagram("tunable loop")
    d.add(plant=StateSpace(([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], np.eye(2),
                            [[0.0], [0.0]])),
          sensor=ZeroOrderHold(2, period=0.005),
          err=FunctionBlock(lambda t, xs, r: r[0] - xs[0] - 0.25 * xs[1],
                            inputs={"xs": 2, "r": 1}, outputs={"e": 1}, period=0.001),
          k=Gain(k, period=0.001), ref=Constant([ref], period=0.001))
    for wire in (("plant.y", "sensor.u"), ("sensor.y", "err.xs"), ("ref.y", "err.r"),
                 ("err.e", "k.u"), ("k.y", "plant.u")):
        d.connect(*wire)
    return d


@pytest.fixture
def count_builds(monkeypatch):
    """How many shared libraries get compiled (cache misses of `blocks.compiled`)."""
    calls = []
    real = bc._build_shared_library

    def counting(*args, **kwargs):
        calls.append(args[1])
        return real(*args, **kwargs)

    monkeypatch.setattr(bc, "_build_shared_library", counting)
    return calls


def test_small_loop_tunable_equals_built_with_value(count_builds):
    d = _loop(10.0, 1.0)
    sim = CompiledSimulator(d, progress=False, tunable=["k.k", "ref.value"])
    assert [(t.name, t.shape, t.offset, t.size) for t in sim.layout.tunable] == [
        ("k.k", (), 0, 1), ("ref.value", (1,), 1, 1)]
    sim.run(0.1)
    keys = set(sim._chunks)
    finals, fixed_keys = [], set()
    for k, ref in ((10.0, 1.0), (40.0, 0.5), (3.0, -2.0)):
        d.blocks["k"].k, d.blocks["ref"].value = k, np.array([ref])
        got = sim.run(2.0)
        fixed = CompiledSimulator(_loop(k, ref), progress=False)
        want_c = fixed.run(2.0)
        fixed_keys |= set(fixed._chunks)
        want_i = Simulator(_loop(k, ref), progress=False).run(2.0)
        for n in want_i.names:
            scale = max(1.0, float(np.abs(want_i[n]).max()))
            assert np.abs(got[n] - want_c[n]).max() <= 1e-12 * scale, (k, n)
            assert np.abs(got[n] - want_i[n]).max() <= 1e-9 * scale, (k, n)
        assert got.metadata["tunable"] == {"k.k": k, "ref.value": [ref]}
        finals.append(float(got["plant.y"][-1, 0]))
    assert len(set(finals)) == 3  # the values did change the runs
    assert set(sim._chunks) == keys  # one chunk function served every value, while
    assert len(fixed_keys) == 3 and not fixed_keys & keys  # fixed values are in the code
    d.blocks["k"].k = 7.0
    again = CompiledSimulator(d, progress=False, tunable=["k.k", "ref.value"])
    before = len(count_builds)
    again.run(0.1)
    assert len(count_builds) == before  # another value, same library: nothing compiled
    assert set(again._chunks) == keys


def test_section7_tunable_amplitudes_equal_interpreted(count_builds):
    """u_SMp and u_SMb set between runs of one compiled Section 7 diagram give the
    interpreted run of each value (every signal to 1e-9 relative but the torque of joint 6,
    see test_compiled_scheme), with nothing traced or compiled again."""
    from diagrams.cases.section7.case_study import build_section7

    d = build_section7().diagram
    pca, rrs = d.blocks["pca"].blocks["law"], d.blocks["rrs"].blocks["law"]
    sim = CompiledSimulator(d, progress=False, tunable=["pca.law.amplitude",
                                                        "rrs.law.amplitude"])
    last = None
    for n_run, (a, b) in enumerate(((0.15, 5.0), (0.3, 2.0), (0.05, 20.0))):
        pca.set_amplitude(a)
        rrs.set_amplitude(b)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            rc = sim.run(0.7)
            ri = Simulator(d, progress=False).run(0.7)
        if n_run == 0:
            built, trace = len(count_builds), sim.build_s["trace"]
        assert rc.metadata["ticks"] == ri.metadata["ticks"]
        assert np.all(rc["pca.law.gain"] == a) and np.all(rc["rrs.law.gain"] == b)
        for n in ri.names:
            x, y = ri[n], rc[n]
            if n == "jc.tau":
                x, y = x[:, :5], y[:, :5]
            assert np.abs(x - y).max() <= 1e-9 * max(1.0, float(np.abs(x).max())), (a, n)
        if last is not None:
            for box in ("pca", "rrs"):  # both amplitudes acted
                assert np.abs(rc[f"{box}.law.u"] - last[box]).max() > 0, box
        last = {box: rc[f"{box}.law.u"] for box in ("pca", "rrs")}
    assert len(count_builds) == built and sim.build_s["trace"] == trace
    assert len(sim._chunks) == 1


def test_pid_gains_tunable():
    """A PID's kp, ki, kd set between runs of one compiled servo: the interpreted runs."""
    from blocks import PID, Sum

    d = Diagram("pid servo")
    d.add(plant=StateSpace(([[0.0, 1.0], [0.0, -1.0]], [[0.0], [1.0]], [[1.0, 0.0]],
                            [[0.0]])),
          sensor=ZeroOrderHold(1, period=0.002), ref=Constant([1.0], period=0.002),
          err=Sum("+-", period=0.002),
          pid=PID(4.0, 1.0, 0.5, period=0.002, Tf=0.01, u_min=-5.0, u_max=5.0))
    for wire in (("plant.y", "sensor.u"), ("ref.y", "err.u1"), ("sensor.y", "err.u2"),
                 ("err.y", "pid.e"), ("pid.u", "plant.u")):
        d.connect(*wire)
    sim = CompiledSimulator(d, progress=False, tunable=["pid.kp", "pid.ki", "pid.kd"])
    pid, finals = d.blocks["pid"], set()
    for kp, ki, kd in ((4.0, 1.0, 0.5), (20.0, 5.0, 2.0), (1.0, 0.0, 0.0)):
        pid.kp, pid.ki, pid.kd = kp, ki, kd
        got, want = sim.run(3.0), Simulator(d, progress=False).run(3.0)
        for n in want.names:
            scale = max(1.0, float(np.abs(want[n]).max()))
            assert np.abs(got[n] - want[n]).max() <= 1e-9 * scale, (kp, n)
        finals.add(round(float(got["plant.y"][-1, 0]), 6))
    assert len(finals) == 3 and len(sim._chunks) == 1
