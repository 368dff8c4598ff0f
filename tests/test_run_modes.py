"""Fast by default: ``mode="auto"`` picks the compiled simulator when it can and says so, falls
back to the interpreted one with a warning naming why; a compiled run interrupted keeps its
completed ticks; figures and files are written over forked processes; the paper's filters are
discretised without python-control, to the same bits."""

from __future__ import annotations

import importlib.util
import math
import os
import time
import warnings
from pathlib import Path

import control
import numpy as np
import pytest

from blocks.core import Block, NotTraceableError, Output
from blocks.library.filters import _Continuous, _zoh
from diagrams import SimulationInterrupted, Simulator
from diagrams.compiled import CompiledSimulator
from diagrams.compiled.choose import InterpretedFallbackWarning, choose_simulator
from diagrams.forked import TaskFailed, run_forked

ROOT = Path(__file__).resolve().parents[1]


def _reference(extra: int = 0):
    spec = importlib.util.spec_from_file_location("bench_core", ROOT / "bench" / "core.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.reference_diagram(extra)


def test_auto_compiles_a_traceable_diagram_and_gives_the_interpreted_logs():
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no fallback warning
        chosen = choose_simulator(_reference(), "auto", progress=False)
    assert chosen.mode == "compiled" and isinstance(chosen.sim, CompiledSimulator)
    assert chosen.sim.prepare().fn.fn.is_a("External")  # really machine code
    rc = chosen.sim.run(1.0)
    ri = Simulator(_reference(), progress=False).run(1.0)
    assert rc.metadata["mode"] == "compiled"
    assert np.abs(rc["plant.y"] - ri["plant.y"]).max() < 1e-12


def test_auto_falls_back_with_a_warning_naming_the_block():
    d = _reference()
    d.blocks["ref"].fn = math.sin  # refuses CasADi symbols
    with pytest.warns(InterpretedFallbackWarning, match="'ref'.*TimeFunction"):
        chosen = choose_simulator(d, "auto", progress=False)
    assert chosen.mode == "interpreted" and isinstance(chosen.sim, Simulator)
    assert "ref" in chosen.reason
    assert chosen.sim.run(0.01).metadata["ticks"] == 21
    with pytest.raises(NotTraceableError, match="'ref'"):
        choose_simulator(d, "compiled", progress=False)


def test_auto_without_a_c_compiler_or_with_another_integrator_runs_interpreted(monkeypatch):
    with pytest.warns(InterpretedFallbackWarning, match="integrator 'solve_ivp'"):
        assert choose_simulator(_reference(), "auto", "solve_ivp").mode == "interpreted"
    with pytest.raises(ValueError, match="rk4, not 'solve_ivp'"):
        choose_simulator(_reference(), "compiled", "solve_ivp")
    monkeypatch.setenv("CC", str(ROOT / "no-such-compiler"))
    with pytest.warns(InterpretedFallbackWarning, match="no-such-compiler"):
        assert choose_simulator(_reference(), "auto").mode == "interpreted"
    assert choose_simulator(_reference(), "interpreted").mode == "interpreted"
    with pytest.raises(ValueError, match="'auto', 'compiled', 'interpreted'.*'fast'"):
        choose_simulator(_reference(), "fast")


def test_an_interrupted_compiled_run_keeps_its_completed_ticks():
    sim = CompiledSimulator(_reference(), progress=False, chunk_ticks=1000)
    chunk = sim.prepare()
    calls = []
    real = chunk.fn.trigger

    def trigger():
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        real()
    chunk.fn.trigger = trigger
    try:
        with pytest.raises(SimulationInterrupted, match="2000 completed tick") as info:
            sim.run(10.0)
    finally:
        del chunk.fn.trigger
    res = info.value.results
    assert isinstance(info.value.__cause__, KeyboardInterrupt)
    assert res.metadata["ticks"] == 2000 and res.metadata["stop_reason"] == "interrupted"
    full = sim.run(10.0)
    np.testing.assert_array_equal(res["plant.y"], full["plant.y"][:2000])


def _write(path: Path, text: str) -> None:
    path.write_text(text)


def test_run_forked_runs_every_task_once_and_reports_a_child_failure(tmp_path):
    tasks = [lambda i=i: _write(tmp_path / f"t{i}.txt", str(i)) for i in range(5)]
    run_forked(tasks, jobs=2)
    assert sorted(p.read_text() for p in tmp_path.glob("t*.txt")) == list("01234")

    def boom() -> None:
        raise ValueError("figure 9 has no data")
    with pytest.raises(TaskFailed, match="ValueError: figure 9 has no data"):
        run_forked([lambda: None, boom], jobs=2)  # boom goes to the child
    with pytest.raises(ValueError, match="figure 9"):
        run_forked([boom, lambda: None], jobs=1)  # in this process: raised as it is


def test_run_forked_hands_the_next_task_to_the_process_that_is_free(tmp_path):
    """Task 0 (in this process) waits until tasks 1-4 are done: the child, free after task 1,
    takes all of them (a fixed split would leave 2 and 4 to this process: no end)."""
    done = [tmp_path / f"t{i}.txt" for i in range(5)]

    def first() -> None:
        for _ in range(6000):  # at most 60 s
            if all(p.exists() for p in done[1:]):
                break
            time.sleep(0.01)
        _write(done[0], str(os.getpid()))
    tasks = [first] + [lambda p=p: _write(p, str(os.getpid())) for p in done[1:]]
    run_forked(tasks, jobs=2)
    pids = [p.read_text() for p in done]
    assert pids[0] == str(os.getpid()) and all(p != pids[0] for p in pids[1:]), pids


@pytest.mark.parametrize("alpha, period", [(30.0, 0.005), (7.3, 0.0005), (100.0, 0.01)])
def test_paper_filters_discretised_as_python_control_does(alpha, period):
    second = _Continuous(np.array([[0.0, 1.0], [-alpha**2, -np.sqrt(2) * alpha]]),
                         np.array([[0.0], [alpha**2]]), np.array([[1.0, 0.0]]),
                         np.array([[0.0]]))
    first = _Continuous(np.array([[-alpha]]), np.array([[alpha]]), np.array([[1.0]]),
                        np.array([[0.0]]))
    for sys in (second, first):
        ref = control.sample_system(control.ss(sys.A, sys.B, sys.C, sys.D), period, "zoh")
        got = _zoh(sys, period)
        for m in "ABCD":
            assert np.array_equal(np.asarray(getattr(ref, m)), getattr(got, m)), m
        assert got.dt == period


class _ClosedForm(Block):
    """y = t numerically; symbolically a closed form that stops at t = 0.5 (inf beyond), a
    limit the block declares (``limited``) or not."""

    y = Output(1, doc="t")

    def __init__(self, limited: bool, *, period):
        super().__init__(period=period)
        if limited:
            self.symbolic_limits = {"y": "beyond the closed form of the test"}

    def output(self, t, x, u):
        return np.array([t])

    def symbolic_output(self, t, x, u):
        import casadi as ca

        return ca.if_else(t >= 0.5, ca.inf, t)


def test_auto_repeats_interpreted_a_run_stopped_at_a_declared_symbolic_limit():
    """A compiled run stopped by a non-finite output the block declares in symbolic_limits
    carries the reason (NonFiniteValueError.symbolic_limit); auto reruns it interpreted. An
    undeclared output, or mode="compiled", is raised."""
    from diagrams import Diagram, NonFiniteValueError
    from diagrams.compiled.choose import run_chosen, stopped_at_symbolic_limit

    def diagram(limited):
        d = Diagram("closed form")
        d.add(f=_ClosedForm(limited, period=0.01))
        return d

    with pytest.raises(NonFiniteValueError) as info:
        CompiledSimulator(diagram(True), progress=False).run(1.0)
    err = info.value
    assert err.port == "f.y" and err.symbolic_limit == "beyond the closed form of the test"
    assert stopped_at_symbolic_limit(err) and err.time == pytest.approx(0.5)
    chosen = choose_simulator(diagram(True), "auto", progress=False)
    assert chosen.mode == "compiled"
    with pytest.warns(InterpretedFallbackWarning, match="repeated interpreted"):
        res = run_chosen(chosen, diagram(True), 1.0)
    assert chosen.mode == "interpreted" and res["f.y"][-1, 0] == pytest.approx(1.0)
    assert "beyond the closed form" in chosen.reason
    with pytest.raises(NonFiniteValueError) as info:  # asked for compiled: no fallback
        run_chosen(choose_simulator(diagram(True), "compiled", progress=False), diagram(True),
                   1.0)
    with pytest.raises(NonFiniteValueError) as info:  # not declared: not a symbolic limit
        run_chosen(choose_simulator(diagram(False), "auto", progress=False), diagram(False),
                   1.0)
    assert info.value.symbolic_limit is None and not stopped_at_symbolic_limit(info.value)


def _chained_c(fns, folder):
    """``X -> fns[-1](...fns[0](X) + X...) + X`` (MX calling each SX function) and its
    generated C file in ``folder``."""
    import casadi as ca

    X = ca.MX.sym("X", 3)
    y = X
    for g in fns:
        y = g(y) + X
    whole_fn = ca.Function("chained", [X], [y])
    cg = ca.CodeGenerator("chained.c", {"with_header": False})
    cg.add(whole_fn)
    cg.generate(str(folder) + "/")
    return whole_fn, folder / "chained.c"


def test_split_compile_gives_the_same_library_as_the_whole_file(tmp_path):
    """A generated file of several functions compiled as 2 units at once: same outputs, bit
    for bit, as the file compiled whole; a file of unknown layout is not split."""
    import casadi as ca

    from blocks.compiled import c_compiler
    from blocks.csplit import compile_parallel, split_c

    x = ca.SX.sym("x", 3)
    parts = [ca.Function(f"g{i}", [x], [ca.sin(x * (i + 1)) + ca.cos(x) ** i]) for i in range(4)]
    whole_fn, c_file = _chained_c(parts, tmp_path)
    pieces = split_c(c_file.read_text(), 2)
    assert pieces is not None and len(pieces) == 2
    assert all("casadi_f" in p for p in pieces)
    assert split_c("int main(void) { return 0; }\n", 2) is None
    cc, _ = c_compiler()
    outs = {}
    for n in (1, 2):
        so = tmp_path / f"lib{n}.so"
        compile_parallel(c_file, so, cc, ["-O2", "-fPIC"], n)
        f = ca.external("chained", str(so))
        outs[n] = np.asarray(f(ca.DM([0.1, -0.7, 2.3]))).ravel()
    assert np.array_equal(outs[1], outs[2])
    want = np.asarray(whole_fn(ca.DM([0.1, -0.7, 2.3]))).ravel()
    assert np.abs(outs[1] - want).max() < 1e-12


def test_rare_functions_compile_at_O1_and_their_helpers_at_O0_with_the_same_results(
        tmp_path, monkeypatch):
    """Functions named ``*_rare`` (the branches of blocks.symbolic.only_where) go to a unit
    compiled with -O1 after the caller's flags, the ones only they call to a unit at -O0; the
    library computes the same bits."""
    import subprocess

    import casadi as ca

    import blocks.csplit as csplit
    from blocks.compiled import c_compiler

    x = ca.SX.sym("x", 3)
    fns = [ca.Function(f"g{i}", [x], [ca.sin(x * (i + 1)) + ca.cos(x) ** i]) for i in range(3)]
    helper = ca.Function("helper", [x], [ca.exp(-x) * ca.tanh(x)])  # called only by h_rare
    xm = ca.MX.sym("x", 3)
    fns.append(ca.Function("h_rare", [xm], [helper(xm) + ca.sqrt(1 + xm * xm)]))
    whole_fn, c_file = _chained_c(fns, tmp_path)
    text = c_file.read_text()
    for parts, normal in ((1, 1), (2, 1), (3, 2)):
        pieces = csplit.units(text, parts)
        assert [f for _, f in pieces] == [()] * normal + [("-O1",), ("-O0",)]
        for name, flags in (("h_rare:", ("-O1",)), ("helper:", ("-O0",))):  # helper: h_rare's
            assert [name in s for s, f in pieces] == [f == flags for _, f in pieces]
    assert all(f == () for _, f in csplit.units(text, 2, rare_apart=False))
    cc, _ = c_compiler()
    calls, real = [], subprocess.Popen

    def popen(args, **kw):
        calls.append(list(args))
        return real(args, **kw)

    monkeypatch.setattr(csplit.subprocess, "Popen", popen)
    outs = {}
    for n in (1, 2):
        so = tmp_path / f"lib{n}.so"
        csplit.compile_parallel(c_file, so, cc, ["-O2", "-fPIC"], n)
        f = ca.external("chained", str(so))
        outs[n] = np.asarray(f(ca.DM([0.1, -0.7, 2.3]))).ravel()
    calls = [a for a in calls if "-c" in a]  # the units (not the links)
    rare_calls = [a for a in calls if "-O1" in a]
    helper_calls = [a for a in calls if "-O0" in a]
    assert len(calls) == 3 + 3 and len(rare_calls) == len(helper_calls) == 2
    assert all(a.index(o) > a.index("-O2") for o, c in (("-O1", rare_calls),
                                                         ("-O0", helper_calls))
               for a in c)  # the later flag wins
    np.testing.assert_array_equal(outs[1], outs[2])
    np.testing.assert_array_equal(outs[1], np.asarray(whole_fn(ca.DM([0.1, -0.7, 2.3]))).ravel())


def test_the_chunk_loop_compiles_at_O1_apart_and_the_functions_it_calls_do_not(tmp_path):
    """The functions of a compiled chunk's mapaccum loop (named with blocks.csplit.LOOP_MARK by
    the runner) go to the -O1 units; the hyperperiod functions they call stay with the
    caller's flags (unlike a *_rare function's helpers); the library computes the same
    bits."""
    import casadi as ca

    import blocks.csplit as csplit
    from blocks.compiled import c_compiler
    from diagrams.compiled import runner

    x = ca.SX.sym("x", 3)
    hyper_sx = ca.Function("hyper", [x], [ca.sin(x) * 0.5 + x, ca.cos(x)])
    s, p, w = (ca.MX.sym(n, 3) for n in "spw")

    class Lay:  # what _chunk_function reads of a Layout: no tunable values, no streams
        size, n_tunable, n_stream = 3, 0, 0

    hyper = ca.Function("hyperperiod", [s, p, w], hyper_sx.call([s]))
    chunk = runner._chunk_function(hyper, Lay, 25)
    cg = ca.CodeGenerator("chunk.c", {"with_header": False})
    cg.add(chunk)
    cg.generate(str(tmp_path) + "/")
    c_file = tmp_path / "chunk.c"
    pieces = csplit.units(c_file.read_text(), 2)
    loops = [ln for ln in c_file.read_text().splitlines()
             if ln.startswith("/* ") and csplit.LOOP_MARK in ln.split(":")[0]]
    assert len(loops) >= 2  # the step and the mapaccum tower
    for ln in loops:
        where = [ln in src for src, _ in pieces]
        assert sum(where) == 1 and pieces[where.index(True)][1] == ("-O1",)
    assert any("/* hyper:" in src for src, f in pieces if f == ())
    cc, _ = c_compiler()
    so = tmp_path / "chunk.so"
    csplit.compile_parallel(c_file, so, cc, ["-O2", "-fPIC"], 2)
    got = ca.external("chunk", str(so))(ca.DM([0.1, -0.7, 2.3]), ca.DM(0, 1), ca.DM(0, 25))
    want = chunk(ca.DM([0.1, -0.7, 2.3]), ca.DM(0, 1), ca.DM(0, 25))
    for g, v in zip(got, want, strict=True):
        np.testing.assert_array_equal(np.asarray(g), np.asarray(v))
