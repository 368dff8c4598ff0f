"""The Section 7 loop as two exported FMUs cut where the pseudo-code sends q̇_d to the joint
controllers (docs/compiled.md, "Reproducing the native run"): the algorithm
(`diagrams.cases.section7.export.algorithm`, output ``qd_cmd``) and the PUMA-560 with its
joint controllers (`servoed_robot`), both exported with ``feedthrough=True``.

- In our simulator (``FMUBlock(..., feedthrough=True)`` for the algorithm): the whole run is
  the native Section 7 run: the same t_finish (to 1e-6), the same activity intervals of every
  constraint, q to 1e-9.
- In libcosim (a Jacobi master: outputs passed on after every slave stepped) the same two FMUs
  give, for 0.5 s, what our simulator gives with the algorithm read as a Jacobi master reads it
  (``feedthrough=False``), to 1e-9.
- `fmpy validate` finds no problem in either FMU.
"""

from __future__ import annotations

import subprocess
import sys
import warnings

import numpy as np
import pytest
from helpers.libcosim_loop import libcosim_run

from diagrams import Simulator
from diagrams.cases.section7 import Section7Params, build_section7
from diagrams.cases.section7.export import CONTROLLER_STEP, algorithm, initial_state, servoed_robot
from diagrams.export import export_fmu
from diagrams.fig1.analysis import Fig1Analysis
from diagrams.fig1.loop import ServoLoopAnalysis, servo_loop
from fmus import FMUBlock

LAM_END = Section7Params().lam_end


@pytest.fixture(scope="module")
def fmus_built(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("servo")
    spec = algorithm()
    alg = export_fmu(spec.diagram, tmp / "algorithm.fmu", step=CONTROLLER_STEP,
                     feedthrough=True, **spec.options())
    rob = export_fmu(servoed_robot(), tmp / "robot.fmu", step=CONTROLLER_STEP,
                     dt=CONTROLLER_STEP, feedthrough=True)
    return alg, rob


def _loop(fmus_built, feedthrough: bool = True):
    alg, rob = fmus_built
    return servo_loop(FMUBlock(alg, period=CONTROLLER_STEP, feedthrough=feedthrough),
                      FMUBlock(rob, period=CONTROLLER_STEP))


def _run(diagram, lam: str, t_end: float = 60.0):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the u+ bound reports of the native laws
        return Simulator(diagram, progress=False).run(
            t_end, until=(lam, lambda v: v[0] >= LAM_END))


def _intervals(numbers):
    rrs = {k: v for k, v in numbers["rrs"].items() if k != "simultaneous"}
    return {k: v["active_intervals"] for k, v in {**numbers["pca"], **rrs}.items()}


def test_the_two_fmus_reproduce_the_native_section7_run(fmus_built):
    native_model = build_section7()
    native = _run(native_model.diagram, "lam.lam")
    fmu = _run(_loop(fmus_built), "controller.lam")
    a = ServoLoopAnalysis(native_model, fmu).numbers()
    b = Fig1Analysis(native_model, native).numbers()
    assert a["finished"] and b["finished"]
    assert b["t_finish"] == pytest.approx(9.8615, abs=1e-9)  # the default run's summary.json
    assert abs(a["t_finish"] - b["t_finish"]) < 1e-6
    assert _intervals(a) == _intervals(b)
    assert sum(len(v) for v in _intervals(a).values()) > 100  # constraints were active
    assert fmu["robot.q"].shape == native["robot.q"].shape
    assert np.abs(fmu["robot.q"] - native["robot.q"]).max() < 1e-9
    # the robot FMU's τ port (not feedthrough: read after the step, before the new command is
    # set) is the servo's torque with the previous command: the native τ wherever the held
    # command did not change at that tick (every 5 ms it does)
    cmd = fmu["controller.qd_cmd"]
    same = np.r_[False, (cmd[1:] == cmd[:-1]).all(axis=1)]
    tau, ref = fmu["robot.tau"], native["jc.tau"]
    assert 0.85 < same.mean() < 0.95
    # every joint, the held joint 6 included (the smooth Coulomb law: docs/choices.md)
    assert np.abs(tau[same] - ref[same]).max() < 1e-6 * np.abs(ref).max()
    assert np.abs(tau[~same] - ref[~same]).max() > 1e-3 * np.abs(ref).max()


def test_both_fmus_pass_fmpy_validate(fmus_built):
    for path in fmus_built:
        out = subprocess.run([sys.executable, "-m", "fmpy.cli", "validate", str(path)],
                             capture_output=True, text=True, check=False)
        assert "No problems found" in out.stdout, out.stdout + out.stderr


def _libcosim_run(alg_path, rob_path, steps):
    """The two FMUs in libcosim's fixed-step master; q of the robot after each step."""
    return libcosim_run(alg_path, rob_path, CONTROLLER_STEP, steps, ("q", "qd"), ("qd_cmd",))


def test_libcosim_runs_the_two_fmus_as_our_jacobi_reading_to_1e_9(fmus_built):
    steps = 1000  # 0.5 s of the Section 7 run
    theirs = _libcosim_run(*fmus_built, steps)
    jacobi = _run(_loop(fmus_built, feedthrough=False), "controller.lam",
                  t_end=steps * CONTROLLER_STEP)["robot.q"]
    exact = _run(_loop(fmus_built), "controller.lam", t_end=steps * CONTROLLER_STEP)["robot.q"]
    assert jacobi.shape == (steps + 1, 6) and theirs.shape == (steps, 6)
    assert np.abs(jacobi[1:] - jacobi[0]).max() > 1e-3  # the robot moved
    assert np.abs(theirs - jacobi[1:]).max() < 1e-9
    # read as a Jacobi master reads it, the algorithm's command reaches the robot a step late
    assert np.abs(jacobi - exact).max() > 1e-6
    q0, _ = initial_state()
    assert np.array_equal(exact[0], q0)


def test_the_command_line_exports_the_same_fmus(fmus_built, tmp_path, capsys):
    from diagrams import cli

    for (spec, extra), built in zip(
            (("algorithm", []), ("servoed_robot", ["--dt", str(CONTROLLER_STEP)])),
            fmus_built, strict=True):
        out = tmp_path / f"{spec}.fmu"
        argv = ["export-fmu", "--diagram", f"diagrams.cases.section7.export:{spec}",
                "--feedthrough", "--out", str(out), *extra]
        assert cli.main(argv) == 0
        assert out.read_bytes() == built.read_bytes()
    assert capsys.readouterr().out.count("wrote ") == 2
