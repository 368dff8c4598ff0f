"""Faults during a run (issue 8): each case asserts the exception type and that the message
names the culprit (block, port, time, or function), and that what was computed is kept."""

from __future__ import annotations

import math
import signal
import traceback
import warnings

import numpy as np
import pytest
from helpers.processes import sigint_default
from helpers.reference import build_reference

from blocks import ODE, Block, Constant, Gain, Input, Output, PeriodError
from diagrams import (
    Diagram,
    DiagramError,
    NonFiniteValueError,
    SimulationError,
    Simulator,
)
from diagrams.errors import BaseTickWarning, LogSizeError, OutputShapeError, SimulationInterrupted


class Src(Block):
    """y = fn(t) as returned (no conversion), every 1 ms: a block that can misbehave."""

    y = Output("n", feedthrough=True)

    def __init__(self, fn, n: int = 3, period: float = 0.001) -> None:
        super().__init__(period=period)
        self.fn, self.n = fn, n

    def output(self, t, x, u):
        return self.fn(t)


class Reader(Block):
    """y = sum(u) every 1 ms; optionally writes into its input."""

    u = Input("n")
    y = Output(1, feedthrough=True)

    def __init__(self, n: int = 3, write_at: float = math.inf) -> None:
        super().__init__(period=0.001)
        self.n, self.write_at = n, write_at

    def output(self, t, x, u):
        if t >= self.write_at:
            u[0][:] = -1.0
        return np.array([float(np.sum(u[0]))])


def _src_reader(fn, **kw) -> Diagram:
    d = Diagram("faulty")
    d.add(src=Src(fn), rd=Reader(**kw))
    d.connect("src.y", "rd.u")
    return d


# ------------------------------------------------------------------ wrong outputs
def test_wrong_shape_from_t1_names_block_port_time_and_keeps_results():
    d = _src_reader(lambda t: np.ones(2) if t >= 1.0 else np.ones(3))
    with pytest.raises(OutputShapeError) as info:
        Simulator(d).run(3.0)
    err = info.value
    msg = str(err)
    assert err.block == "src" and err.time == 1.0
    assert "'src' (Src) output 'y'" in msg and "shape (2,), declared (3,)" in msg
    assert "t=1 s" in msg
    assert len(err.results["src.y"]) >= 1000 and np.all(err.results["src.y"] == 1.0)


def test_one_element_output_at_a_batch_boundary_is_not_broadcast():
    # from tick 1024 on (one whole log batch) the output has shape (1,); nobody reads it
    d = Diagram("bcast")
    d.add(src=Src(lambda t: np.ones(1) if t >= 1.024 else np.ones(3)))
    with pytest.raises(OutputShapeError) as info:
        Simulator(d).run(3.0)
    err = info.value
    assert err.block == "src" and err.time == pytest.approx(1.024)
    assert "shape (1,), declared (3,)" in str(err) and "'src'" in str(err)
    assert err.results["src.y"].shape == (1024, 3)  # the good samples, none broadcast
    assert np.all(err.results["src.y"] == 1.0)


def test_python_list_output_blames_the_producer_not_its_reader():
    d = _src_reader(lambda t: [1.0, 2.0, 3.0])
    with pytest.raises(OutputShapeError) as info:
        Simulator(d).run(1.0)
    assert info.value.block == "src" and info.value.time == 0.0
    assert "'src' (Src) output 'y'" in str(info.value) and "is a list" in str(info.value)


def test_reader_that_stumbles_on_a_short_output_blames_its_producer():
    d = _src_reader(lambda t: np.ones(2) if t >= 0.5 else np.ones(3))
    d.blocks["rd"].output = lambda t, x, u: np.array([u[0][2]])  # IndexError on (2,)
    with pytest.raises(OutputShapeError) as info:
        Simulator(d).run(1.0)
    msg = str(info.value)
    assert info.value.block == "src" and info.value.time == 0.5
    assert "shape (2,), declared (3,)" in msg and "its reader 'rd' (Reader) then failed" in msg


def test_python_list_output_later_in_the_run_blames_the_producer():
    d = _src_reader(lambda t: [1.0, 2.0, 3.0] if t >= 0.5 else np.ones(3))
    with pytest.raises(OutputShapeError) as info:
        Simulator(d).run(1.0)
    assert info.value.block == "src" and info.value.time == 0.5
    assert "is a list" in str(info.value)


def test_complex_output_refused_with_its_dtype():
    d = _src_reader(lambda t: np.ones(3) * 1j)
    with pytest.raises(OutputShapeError, match=r"'src' \(Src\) output 'y'.*dtype complex128"):
        Simulator(d).run(1.0)


def test_block_writing_into_its_input_is_named_and_the_producers_log_stays_right():
    d = _src_reader(lambda t: np.full(3, t), write_at=0.25)
    with pytest.raises(SimulationError) as info:
        Simulator(d).run(1.0)
    err = info.value
    assert err.block == "rd" and err.time == 0.25
    assert "read-only" in str(err) and "'rd' (Reader)" in str(err)
    src = err.results["src.y"]
    assert np.array_equal(src[:, 0], np.arange(len(src)) / 1000)  # never overwritten by -1


# ------------------------------------------------------------------ the right place
def test_exception_in_a_derivative_names_that_block():
    d = Diagram("der")

    def rhs(t, x, u):
        if t >= 0.3:
            raise ZeroDivisionError("rhs blew up")
        return -x

    d.add(p=ODE(rhs, [1.0], n_in=1), z=Constant([0.0]))
    d.connect("z.y", "p.u")
    with pytest.raises(SimulationError) as info:
        Simulator(d, dt=0.01).run(1.0)
    err = info.value
    assert err.block == "p" and "'p' (ODE) failed in derivative()" in str(err)
    assert "rhs blew up" in str(err) and "<integrator>" not in str(err)
    assert err.time == pytest.approx(0.29)  # the step from 0.29 s reaches 0.3 s
    assert "integrating the continuous states from t=0.29 s" in "".join(err.__notes__)
    assert len(err.results["p.x"]) == 30


def test_exception_in_one_of_two_derivatives_names_the_right_one():
    d = Diagram("two")

    def bad(t, x, u):
        if t > 0.2:
            raise ValueError("second plant")
        return u

    d.add(a=ODE(lambda t, x, u: -x, [1.0], n_in=1), b=ODE(bad, [0.0], n_in=1))
    d.connect("a.x", "b.u")
    d.connect("b.x", "a.u")
    with pytest.raises(SimulationError) as info:
        Simulator(d, dt=0.01).run(1.0)
    assert info.value.block == "b" and "'b' (ODE) failed in derivative()" in str(info.value)


def test_exception_in_until_names_the_predicate():
    def pred(y):
        if y[0] > 0.1:
            raise KeyError("no such field")
        return False

    with pytest.raises(SimulationError) as info:
        Simulator(build_reference()).run(5.0, until=("plant.y", pred))
    err = info.value
    assert err.block == "until plant.y"
    assert "until function on 'plant.y'" in str(err) and "no such field" in str(err)
    assert "<integrator>" not in str(err) and err.results["plant.y"][-1, 0] > 0.1


class Scaled(Block):
    """A state-only output y = k * x, x a discrete state fed by u (k a parameter)."""

    u = Input(1)
    y = Output(1)

    def __init__(self, k: float) -> None:
        super().__init__(period=0.01)
        self.k = k  # not validated: as an FMU parameter may come in

    def initial_state(self):
        return np.zeros(1)

    def output(self, t, x, u):
        return self.k * x + 1.0

    def update(self, t, x, u):
        return u[0].copy()


def test_exception_in_progress_of_names_that_function():
    def frac(y):
        raise ValueError("bad fraction")

    with pytest.raises(SimulationError) as info:
        Simulator(build_reference()).run(1.0, progress_of=("plant.y", frac))
    err = info.value
    assert err.block == "progress_of plant.y" and "bad fraction" in str(err)
    assert "progress_of function on 'plant.y'" in str(err) and err.time == pytest.approx(0.5115)


def test_nan_parameter_of_a_state_only_block_is_non_finite_not_misdeclared():
    d = Diagram("nanpar")
    d.add(c=Constant([1.0]), dly=Scaled(math.nan))
    d.connect("c.y", "dly.u")
    with pytest.raises(NonFiniteValueError) as info:
        Simulator(d).run(1.0)
    msg = str(info.value)
    assert info.value.block == "dly" and "'dly.y'" in msg and "t=0 s" in msg
    assert "feedthrough" not in msg


def test_traceback_shows_the_tick_functions_real_source():
    d = _src_reader(lambda t: 1 / 0 if t >= 0.01 else np.ones(3))
    with pytest.raises(SimulationError) as info:
        Simulator(d).run(1.0)
    text = "".join(traceback.format_exception(info.value.__cause__))
    assert "<smcosim tick" in text and "y = out_src(t, states[" in text
    assert "<schedule of" not in text


# ------------------------------------------------------------------ interrupts, clean-up
class Finalized(Block):
    """Counts its finalize calls; raises ``exc`` from t = fail_at."""

    y = Output(1)
    calls: list[str] = []

    def __init__(self, fail_at: float = math.inf, exc: type = RuntimeError,
                 fail_finalize: bool = False) -> None:
        super().__init__(period=0.01)
        self.fail_at, self.exc, self.fail_finalize = fail_at, exc, fail_finalize

    def output(self, t, x, u):
        if t >= self.fail_at:
            raise self.exc("stop here")
        return np.array([t])

    def finalize(self, x) -> None:
        Finalized.calls.append(self.name)
        if self.fail_finalize:
            raise OSError("could not close the device")


def test_keyboard_interrupt_gives_partial_results_and_finalizes_every_block():
    Finalized.calls = []
    d = Diagram("ctrl_c")
    d.add(a=Finalized(), b=Finalized(fail_at=0.5, exc=KeyboardInterrupt), c=Finalized())
    with pytest.raises(SimulationInterrupted) as info:
        Simulator(d).run(10.0)
    err = info.value
    assert isinstance(err, SimulationError) and isinstance(err.__cause__, KeyboardInterrupt)
    assert "interrupted at t=0.5 s" in str(err)
    assert sorted(Finalized.calls) == ["a", "b", "c"]
    res = err.results
    assert res.metadata["stop_reason"] == "interrupted" and res.metadata["ticks"] == 50
    for name in ("a.y", "b.y", "c.y"):  # only complete ticks, for every block alike
        assert np.array_equal(res[name][:, 0], np.arange(50) / 100)


def test_system_exit_still_finalizes():
    Finalized.calls = []
    d = Diagram("exit")
    d.add(a=Finalized(fail_at=0.1, exc=SystemExit))
    with pytest.raises(SystemExit):
        Simulator(d).run(1.0)
    assert Finalized.calls == ["a"]


def test_failing_finalize_is_named_and_the_others_still_run():
    Finalized.calls = []
    d = Diagram("fin")
    d.add(a=Finalized(fail_finalize=True), b=Finalized())
    with pytest.raises(SimulationError) as info:
        Simulator(d).run(0.1)
    assert info.value.block == "a" and "finalize() failed" in str(info.value)
    assert "could not close the device" in str(info.value)
    assert sorted(Finalized.calls) == ["a", "b"] and len(info.value.results["a.y"]) == 11


# ------------------------------------------------------------------ warnings
class Warner(Block):
    """Warns in output (once) and in summarize, each with stacklevel=2."""

    y = Output(1)

    def __init__(self) -> None:
        super().__init__(period=0.01)

    def output(self, t, x, u):
        if t == 0.05:
            warnings.warn("odd input", RuntimeWarning, stacklevel=2)
        return np.array([t])

    def summarize(self, logs):
        warnings.warn("summary says so", UserWarning, stacklevel=2)
        return {"n": len(logs["y"][0])}


def test_block_warnings_point_at_the_callers_run_whatever_the_depth():
    d = Diagram("warn")
    d.add(w=Warner())
    with pytest.warns(Warning) as rec:
        res = Simulator(d).run(0.1)
    assert {str(w.message) for w in rec} == {"odd input", "summary says so"}
    assert all(w.filename == __file__ for w in rec)
    assert res.summary["w"] == {"n": 11}


def test_error_filter_still_raises_inside_the_block():
    d = Diagram("warn_err")
    d.add(w=Warner())
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        with pytest.raises(SimulationError) as info:
            Simulator(d).run(0.1)
    assert info.value.block == "w" and "odd input" in str(info.value)


# ------------------------------------------------------------------ refused before the run
def test_diagram_inside_itself_is_refused_by_name():
    d = Diagram("loop_d")
    with pytest.raises(DiagramError, match=r"loop_d: cannot add diagram 'loop_d' as 'me': it is "
                                           r"this diagram"):
        d.add(me=d)
    a, b = Diagram("a"), Diagram("b")
    a.add(inner=b)
    with pytest.raises(DiagramError, match=r"b: cannot add diagram 'a' as 'outer': it contains "
                                           r"'b'"):
        b.add(outer=a)


def test_one_block_instance_in_two_sub_diagrams_is_refused():
    g = Constant([1.0])
    s1, s2 = Diagram("s1"), Diagram("s2")
    s1.add(g=g)
    s2.add(g=g)
    top = Diagram("top")
    top.add(left=s1, right=s2)
    with pytest.raises(DiagramError, match=r"one block instance appears twice, as 'left.g' and "
                                           r"'right.g'"):
        Simulator(top)


def test_period_error_inside_a_sub_diagram_names_the_instance():
    sub = Diagram("sub")
    sub.add(k=Constant([1.0]), g=Gain(2.0, period=0.01))
    sub.connect("k.y", "g.u")
    top = Diagram("top")
    top.add(box=sub)
    sub.blocks["g"].period = 1 / 3
    with pytest.raises(PeriodError, match=r"period of block 'box.g'"):
        Simulator(top)


def test_ruinous_base_tick_warns_naming_the_period_that_causes_it():
    d = Diagram("fine")
    d.add(a=Gain(1.0, period=0.0005), b=Gain(1.0, period=0.0005),
          odd=Gain(1.0, period=0.0003333), c=Constant([0.0]))
    d.connect("c.y", "a.u", "b.u", "odd.u")
    with pytest.warns(BaseTickWarning) as rec:
        Simulator(d)
    msg = str(rec[0].message)
    assert rec[0].filename == __file__
    assert "base tick 1e-07 s" in msg and "3333x below the smallest period" in msg
    assert "0.0003333 s (odd)" in msg and "would be 0.0005 s" in msg
    assert "hyperperiod 16665000 ticks" in msg
    with warnings.catch_warnings():
        warnings.simplefilter("error", BaseTickWarning)  # a sane diagram does not warn
        Simulator(build_reference())


def test_logs_that_do_not_fit_are_refused_naming_the_biggest_signals():
    sim = Simulator(build_reference())
    with pytest.raises(LogSizeError) as info:
        sim.run(1e7)  # 2e10 ticks: ~600 GiB of logs
    msg = str(info.value)
    assert "plant.y" in msg and "GiB" in msg and "log=[...]" in msg and "log=None" in msg
    assert isinstance(info.value, DiagramError) and isinstance(info.value, MemoryError)
    small = Simulator(build_reference(), max_log_bytes=10_000)
    with pytest.raises(LogSizeError, match=r"allowed \(max_log_bytes\); biggest: plant.y"):
        small.run(1.0)
    assert Simulator(build_reference(), log=None).run(1.0).metadata["ticks"] == 2001


# ------------------------------------------------------------------ a real Ctrl-C
_SIGINT_SCRIPT = r'''
import json, os, sys, time
import numpy as np
sys.path.insert(0, sys.argv[2])
from blocks import Block, Output
from diagrams import Diagram, Simulator
from diagrams.errors import SimulationInterrupted

class Slow(Block):
    y = Output(1)
    def __init__(self):
        super().__init__(period=0.01)
        self.finalized = 0
    def output(self, t, x, u):
        if t == 0.5:
            open(sys.argv[1], "w").close()
        time.sleep(0.002)
        return np.array([t])
    def finalize(self, x):
        self.finalized += 1

d = Diagram("slow")
a, b = Slow(), Slow()
d.add(a=a, b=b)
try:
    Simulator(d, progress=False).run(1000.0)
    print(json.dumps({"outcome": "finished"}))
except SimulationInterrupted as err:
    r = err.results
    print(json.dumps({"outcome": "interrupted", "na": len(r["a.y"]), "nb": len(r["b.y"]),
                      "ticks": r.metadata["ticks"], "last": float(r["a.y"][-1, 0]),
                      "reason": r.metadata["stop_reason"], "fin": [a.finalized, b.finalized],
                      "msg": str(err)}))
'''


def test_real_sigint_gives_partial_results_and_finalizes(tmp_path):
    import json
    import os
    import subprocess
    import sys
    import time
    from pathlib import Path

    root = str(Path(__file__).resolve().parents[2])
    script = tmp_path / "run.py"
    script.write_text(_SIGINT_SCRIPT)
    marker = tmp_path / "at_half_second"
    proc = subprocess.Popen([sys.executable, str(script), str(marker), root],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=sigint_default)
    try:
        deadline = time.monotonic() + 120
        while not marker.exists():
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "the run never reached t = 0.5 s"
            time.sleep(0.02)
        os.kill(proc.pid, signal.SIGINT)
        out, errtext = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, errtext
    rep = json.loads(out)
    assert rep["outcome"] == "interrupted" and rep["reason"] == "interrupted"
    assert rep["fin"] == [1, 1]  # every block finalized exactly once
    assert rep["na"] == rep["nb"] == rep["ticks"] >= 50  # complete ticks only, alike
    assert rep["last"] == pytest.approx((rep["ticks"] - 1) / 100)
    assert "run interrupted at t=" in rep["msg"]


def test_ctrl_c_during_clean_up_still_finalizes_the_other_blocks():
    calls = []

    class Stubborn(Finalized):
        def finalize(self, x) -> None:
            calls.append(self.name)
            raise KeyboardInterrupt

    class Plain(Finalized):
        def finalize(self, x) -> None:
            calls.append(self.name)

    d = Diagram("fin_ctrl_c")
    d.add(a=Stubborn(), b=Plain())
    with pytest.raises(KeyboardInterrupt):
        Simulator(d).run(0.1)
    assert sorted(calls) == ["a", "b"]
