"""The last faults of the bad-input audit (issue 19, part 4): each case checks what the fault
gives now (docs/errors.md): the exception, the name in its message, what is kept."""

from __future__ import annotations

import os
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers.processes import leftovers, one_line
from helpers.reference import build_reference

import diagrams.cases.section7.run as section7_run
import diagrams.outfolder as outfolder
from blocks import Block, Constant, Gain, Output
from diagrams import Diagram, DiagramError, OutputShapeError, Results, ResultsFormatError, Simulator
from diagrams.cli import main
from diagrams.compiled import CompiledSimulator

ROOT = Path(__file__).resolve().parents[2]


class ShapeChange(Block):
    """Declares 2 outputs, returns 3 from t = 1 s (every 1 ms)."""

    y = Output(2, feedthrough=False)

    def __init__(self) -> None:
        super().__init__(period=0.001)

    def output(self, t, x, u):
        return np.zeros(3) if t >= 1.0 else np.full(2, t)


class ThreeForTwo(Block):
    """A continuous block with 2 states whose derivative returns 3 values."""

    y = Output(2, feedthrough=False)

    def __init__(self) -> None:
        super().__init__(period=None)

    def initial_state(self):
        return np.zeros(2)

    def output(self, t, x, u):
        return x.copy()

    def derivative(self, t, x, u):
        return np.ones(3)


# ----------------------------------------------------------------------------- the simulator
def test_a_failed_check_window_keeps_the_downstream_logs_up_to_the_bad_sample():
    d = Diagram("shape")
    d.add(src=ShapeChange(), g=Gain(2.0, n=2, period=0.001), sink=Gain(1.0, n=2, period=0.001))
    d.connect("src.y", "g.u")
    d.connect("g.y", "sink.u")
    with pytest.raises(OutputShapeError, match=r"'src' .*output 'y' at t=1 s has shape \(3,\)"):
        Simulator(d, progress=False).run(3.0)
    try:
        Simulator(d, progress=False).run(3.0)
    except OutputShapeError as err:
        res = err.results
    for name in ("src.y", "g.y", "sink.y"):  # every block up to t = 0.999 s, none beyond
        assert len(res[name]) == 1000, name
        assert res.time(name)[-1] == pytest.approx(0.999)
    np.testing.assert_allclose(res["sink.y"][:, 0], 2 * res.time("sink.y"))


def test_a_derivative_of_the_wrong_shape_is_named_with_its_block():
    d = Diagram("der")
    d.add(p=ThreeForTwo())
    with pytest.raises(OutputShapeError, match=r"block 'p' \(ThreeForTwo\) derivative\(\) at "
                       r"t=0 s returned shape \(3,\) for its 2 continuous state") as info:
        Simulator(d, dt=0.01, progress=False).run(1.0)
    assert info.value.block == "p" and info.value.results is not None


def test_a_dt_that_does_not_divide_every_period_is_refused_naming_the_blocks():
    d = build_reference()  # 0.5 ms and 5 ms blocks
    with pytest.raises(DiagramError, match=r"Simulator dt=0.0003 s does not divide the period "
                       r"of block\(s\) .*give a dt that divides every period \(e.g. 0.0005 s\)"):
        Simulator(d, dt=0.0003)
    assert Simulator(d, dt=0.0001).plan.base == Simulator(d, dt="0.0001").plan.base


@pytest.mark.parametrize("t_end", [True, False, np.bool_(True)])
def test_run_refuses_a_bool_for_t_end(t_end):
    with pytest.raises(ValueError, match=r"t_end must be a finite time >= 0, got"):
        Simulator(build_reference(), progress=False).run(t_end)


def test_a_matrix_constant_keeps_its_shape_in_both_modes():
    m = [[1.0, 2.0], [3.0, 4.0]]
    d = Diagram("m")
    d.add(c=Constant(m, period=0.01))
    assert Constant(m).shape == (2, 2) and Constant(5.0).shape == (1,)
    ri = Simulator(d, progress=False).run(0.05)
    rc = CompiledSimulator(d, progress=False).run(0.05)
    assert ri["c.y"].shape == rc["c.y"].shape == (6, 2, 2)
    np.testing.assert_array_equal(ri["c.y"][3], m)
    np.testing.assert_array_equal(rc["c.y"], ri["c.y"])


def test_results_at_refuses_a_nan_time():
    res = Simulator(build_reference(), progress=False).run(0.05)
    for bad in (float("nan"), float("inf"), "0.01", True):
        with pytest.raises(ValueError, match=r"Results.at\('plant.y', .*\): t must be a finite"):
            res.at("plant.y", bad)
    np.testing.assert_array_equal(res.at("plant.y", 0.05), res["plant.y"][-1])


def test_loading_a_text_file_never_advises_unpickling(tmp_path):
    text = tmp_path / "results.npz"
    text.write_text("t,y\n0,1\n")
    with pytest.raises(ResultsFormatError) as info:
        Results.load(text)
    assert "pickle" not in str(info.value) and "not a results file" in str(info.value)
    obj = tmp_path / "objects.npz"
    np.savez(obj, __head__=np.array([{"a": 1}], dtype=object))  # a pickled member
    with pytest.raises(ResultsFormatError, match="holds pickled") as info:
        Results.load(obj)
    assert "allow_pickle" not in str(info.value)


# ----------------------------------------------------------------------------- the command
def test_out_on_a_mount_point_is_refused_before_the_run(no_run, capsys):
    assert os.path.ismount("/proc")
    before = sorted(os.listdir("/"))
    assert main(["run", "--out", "/proc"]) == 2
    line = one_line(capsys.readouterr().err)
    assert "'/proc' is a mount point" in line and "give a folder inside it" in line
    assert sorted(os.listdir("/")) == before  # no hidden staging folder beside it


def test_a_failed_replacement_puts_the_old_out_back_and_leaves_nothing_leftovers(
        monkeypatch, tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").write_text("old")

    def fake_run(folder, **kw):
        (folder / "summary.json").write_text("new")
        return f"wrote summary.json to {folder}\n"
    real_replace = os.replace

    def busy(src, dst):  # the rename of the staged folder into place fails (EBUSY)
        if Path(dst) == out and Path(src).name.endswith(".tmp"):
            raise OSError(16, "Device or resource busy")
        return real_replace(src, dst)
    monkeypatch.setattr(section7_run, "run", fake_run)
    monkeypatch.setattr(outfolder.os, "replace", busy)
    assert main(["run", "--out", str(out)]) == 2
    line = one_line(capsys.readouterr().err)
    assert "cannot be replaced (Device or resource busy); left as it was" in line
    assert (out / "summary.json").read_text() == "old" and leftovers(tmp_path) == []
    assert (tmp_path / "out.partial" / "summary.json").read_text() == "new"
    assert str(tmp_path / "out.partial") in line


@pytest.mark.parametrize("umask", [0o022, 0o027])
def test_out_and_results_take_their_modes_from_the_umask(monkeypatch, tmp_path, capsys, umask):
    small = Simulator(build_reference(), progress=False).run(0.05)

    def fake_run(folder, **kw):
        small.save(folder / "results.npz")
        return f"wrote results.npz to {folder}\n"
    monkeypatch.setattr(section7_run, "run", fake_run)
    old = os.umask(umask)
    try:
        assert main(["run", "--out", str(tmp_path / "out")]) == 0
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "out").stat().st_mode) == 0o777 & ~umask
    assert stat.S_IMODE((tmp_path / "out" / "results.npz").stat().st_mode) == 0o666 & ~umask


def test_ctrl_c_during_the_start_up_imports_is_one_line_and_exit_130():
    """A KeyboardInterrupt raised while the console script imports the package (NumPy is
    the first heavy import), as a Ctrl-C in the first seconds would."""
    child = (
        "import sys, importlib.abc\n"
        "class CtrlC(importlib.abc.MetaPathFinder):\n"
        "    def find_spec(self, name, path, target=None):\n"
        "        if name == 'numpy':\n"
        "            raise KeyboardInterrupt\n"
        "sys.meta_path.insert(0, CtrlC())\n"
        "import diagrams.cli\n"
        "sys.exit(diagrams.cli.main(['run', '--out', 'never']))\n")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    done = subprocess.run([sys.executable, "-c", child], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 130, done.stderr
    assert one_line(done.stderr) == "smcosim run: interrupted while starting; nothing was written"
    assert not (ROOT / "never").exists()


def test_ctrl_c_during_a_commands_own_imports_is_one_line_and_exit_130(monkeypatch, capsys):
    def interrupted(name):
        raise KeyboardInterrupt
    monkeypatch.setattr(sys.modules["diagrams.cli.run"], "case_runner", interrupted)
    assert main(["run", "--out", "never"]) == 130
    assert one_line(capsys.readouterr().err) == ("smcosim run: interrupted while starting; "
                                                 "nothing was written")
