"""Faults of the ``smcosim`` command line (issue 8): bad --out, bad --fmu, a failed run, an
interrupted run (a real SIGINT to a real process), build-fmu's output path. Every case checks
the exit status and that the one line on stderr names the culprit; nothing is left half-done
in --out."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from helpers.processes import (
    catches_sigint,
    leftovers,
    one_line,
    sigint_blocked,
    sigint_default,
    signal_state,
)
from helpers.reference import build_reference

import diagrams.cases.section7.run as section7_run
from diagrams import SimulationError, Simulator
from diagrams.cli import main
from diagrams.results import Results

ROOT = Path(__file__).resolve().parents[2]


def smcosim(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "diagrams.cli", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=timeout)


# ----------------------------------------------------------------------------- --out refused
def test_empty_out_is_refused_before_the_run(no_run, capsys):
    assert main(["run", "--out", ""]) == 2
    assert "--out must name a folder, got ''" in one_line(capsys.readouterr().err)


def test_out_naming_an_existing_file_is_refused(no_run, tmp_path, capsys):
    f = tmp_path / "results.txt"
    f.write_text("keep me")
    assert main(["run", "--out", str(f)]) == 2
    line = one_line(capsys.readouterr().err)
    assert str(f) in line and "existing file" in line
    assert f.read_text() == "keep me" and leftovers(tmp_path) == []


def test_out_below_a_file_is_refused(no_run, tmp_path, capsys):
    f = tmp_path / "afile"
    f.write_text("")
    assert main(["run", "--out", str(f / "sub" / "out")]) == 2
    line = one_line(capsys.readouterr().err)
    assert "OutputFolderError" in line and str(f) in line


def test_out_on_an_unwritable_file_system_is_refused(no_run, capsys):
    assert main(["run", "--out", "/proc/smcosim_out"]) == 2  # /proc takes no new folders
    line = one_line(capsys.readouterr().err)
    assert "/proc/smcosim_out" in line and "cannot write" in line


# ----------------------------------------------------------------------------- --fmu refused
def test_missing_fmu_is_refused(no_run, tmp_path, capsys):
    assert main(["run", "--fmu", str(tmp_path / "none.fmu"), "--out", str(tmp_path / "o")]) == 2
    assert f"--fmu {str(tmp_path / 'none.fmu')!r}: no such file" in one_line(
        capsys.readouterr().err)
    assert not (tmp_path / "o").exists()


def test_fmu_with_plant_native_is_refused(no_run, tmp_path, capsys):
    f = tmp_path / "x.fmu"
    f.write_bytes(b"PK")
    assert main(["run", "--fmu", str(f), "--plant", "native", "--out", str(tmp_path)]) == 2
    assert "--plant native" in one_line(capsys.readouterr().err)


def test_a_file_that_is_not_an_fmu_is_named(tmp_path, capsys):
    f = tmp_path / "bad.fmu"
    f.write_text("not a zip")
    out = tmp_path / "o"
    assert main(["run", "--fmu", str(f), "--out", str(out)]) == 2
    line = one_line(capsys.readouterr().err)
    assert "FMUArchiveError" in line and str(f) in line
    assert not out.exists() and leftovers(tmp_path) == []


def test_debug_shows_the_traceback():
    r = smcosim("run", "--out", "", "--debug", timeout=60)
    assert r.returncode != 0 and "Traceback" in r.stderr and "OutputFolderError" in r.stderr
    r = smcosim("run", "--out", "", timeout=60)
    assert r.returncode == 2 and "--out must name a folder" in one_line(r.stderr)


# ----------------------------------------------------------------------------- in-run failure
@pytest.fixture(scope="module")
def small_results() -> Results:
    return Simulator(build_reference(), progress=False).run(0.05)


def test_a_failed_run_keeps_the_old_out_and_saves_what_it_computed(monkeypatch, tmp_path,
                                                                   capsys, small_results):
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").write_text("old")

    def fail(**kw):
        raise SimulationError("block 'robot' failed at t = 0.05 s", block="robot", time=0.05,
                              inputs={}, results=small_results)
    monkeypatch.setattr(section7_run, "run_case_study", fail)
    assert main(["run", "--out", str(out)]) == 1
    line = one_line(capsys.readouterr().err)
    assert "SimulationError" in line and "'robot'" in line
    partial = tmp_path / "out.partial" / "results.npz"
    assert str(partial) in line and partial.is_file()
    np.testing.assert_array_equal(Results.load(partial)["plant.y"], small_results["plant.y"])
    assert sorted(p.name for p in out.iterdir()) == ["summary.json"]
    assert (out / "summary.json").read_text() == "old" and leftovers(tmp_path) == []


def test_a_finished_run_replaces_the_old_out_whole(monkeypatch, tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "stale.png").write_text("old")

    def fake_run(folder, **kw):
        (folder / "summary.json").write_text("{}")
        return f"wrote summary.json to {folder}\n"
    monkeypatch.setattr(section7_run, "run", fake_run)
    assert main(["run", "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["summary.json"]
    assert f"to {out}" in capsys.readouterr().out and leftovers(tmp_path) == []


# ----------------------------------------------------------------------------- Ctrl-C
@pytest.mark.parametrize("started", [sigint_default, sigint_blocked],
                         ids=["sigint-default", "sigint-blocked-by-the-parent"])
def test_sigint_mid_run_leaves_out_old_and_partial_results_where_stated(tmp_path, started):
    """A real SIGINT to a real `smcosim run` once the simulation runs (its progress bar shows;
    interpreted, whose run lasts long enough to be interrupted; the compiled run's interrupt
    is tests/test_run_modes.py's); also when the command was started with SIGINT blocked (as
    from a thread that blocks it: the command unblocks it)."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").write_text("old complete result")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-m", "diagrams.cli", "run", "--out", str(out),
                             "--progress", "--mode", "interpreted"], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, preexec_fn=started)
    seen = b""
    deadline = time.monotonic() + 240
    while b"t=" not in seen and time.monotonic() < deadline:  # the bar: "... t=   0.123 s"
        chunk = proc.stderr.read1(256)
        if not chunk:
            break
        seen += chunk
    assert b"t=" in seen, seen.decode(errors="replace")
    time.sleep(0.5)
    state = signal_state(proc.pid)  # what the child does with a SIGINT now
    assert catches_sigint(state), state
    proc.send_signal(signal.SIGINT)
    rest_out, rest_err = proc.communicate(timeout=120)
    err = (seen + rest_err).decode(errors="replace")
    assert proc.returncode == 130, f"{err}\nthe child's signal masks at the SIGINT: {state}"
    assert sorted(p.name for p in out.iterdir()) == ["summary.json"]
    assert (out / "summary.json").read_text() == "old complete result"
    assert leftovers(tmp_path) == [] and "Traceback" not in err
    partial = tmp_path / "out.partial" / "results.npz"
    assert f"partial results in {partial}" in err
    res = Results.load(partial)
    t = res.time("robot.q")
    assert 0 < t[-1] < 9.8 and np.isfinite(res["robot.q"]).all()


def test_the_sigint_check_sees_a_child_that_would_not_raise_keyboardinterrupt():
    """`catches_sigint` on real children: Python's own handler is seen; a SIGINT blocked in
    the forking thread (inherited by the child: it would stay pending for the whole run) or
    ignored is not; `sigint_default` undoes both."""
    def block() -> None:
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})

    def block_then_default() -> None:
        block()
        sigint_default()

    def ignore() -> None:
        signal.signal(signal.SIGINT, signal.SIG_IGN)

    ready = "import signal, sys, time; print(flush=True); time.sleep(60)"
    seen = {}
    for name, pre in (("default", sigint_default), ("blocked", block),
                      ("blocked, then sigint_default", block_then_default), ("ignored", ignore)):
        with subprocess.Popen([sys.executable, "-c", ready], stdout=subprocess.PIPE,
                              preexec_fn=pre) as proc:
            proc.stdout.readline()  # Python is up: its handlers are in place
            seen[name] = catches_sigint(signal_state(proc.pid))
            proc.kill()
    assert seen == {"default": True, "blocked": False, "blocked, then sigint_default": True,
                    "ignored": False}
    assert signal_state(2**22 + 12345) == {}  # no such process


# ----------------------------------------------------------------------------- build-fmu
def test_build_fmu_into_a_folder_says_the_file_it_wrote(tmp_path, capsys):
    assert main(["build-fmu", "--out", str(tmp_path)]) == 0
    wrote = tmp_path / "smcosim_puma560.fmu"
    assert capsys.readouterr().out.strip() == f"wrote {wrote}"
    assert wrote.is_file() and sorted(p.name for p in tmp_path.iterdir()) == [wrote.name]


@pytest.mark.parametrize(("out", "words"), [("", "output path is empty"),
                                            ("/proc/x/puma.fmu", "cannot create the folder")])
def test_build_fmu_bad_out_is_one_named_line(tmp_path, capsys, out, words):
    assert main(["build-fmu", "--out", out]) == 1
    line = one_line(capsys.readouterr().err)
    assert words in line and (out == "" or out in line)


def test_export_fmu_refuses_a_bad_step_or_diagram_in_one_line(tmp_path, capsys):
    base = ["export-fmu", "--out", str(tmp_path / "x.fmu")]
    assert main([*base, "--diagram", "tests.helpers.fmu_diagrams:pd_controller",
                 "--step", "0.00075"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("smcosim export-fmu: FMUExportError: ") and err.count("\n") == 1
    assert "communication step 0.00075 s" in err and "base tick 0.0005 s" in err
    assert main([*base, "--diagram", "no_such_module:thing"]) == 2
    err = capsys.readouterr().err
    assert "--diagram 'no_such_module:thing'" in err and err.count("\n") == 1
    assert main([*base, "--diagram", "tests.helpers.fmu_diagrams"]) == 2
    assert "expected MODULE:ATTRIBUTE" in capsys.readouterr().err
    assert not (tmp_path / "x.fmu").exists()
