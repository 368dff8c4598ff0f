"""The Section 7 controller exported as an FMU and closed around the PUMA-560 plant FMU
(docs/compiled.md, "The Section 7 controller as an FMU").

- In our simulator (two `FMUBlock`s, co-simulation, 0.5 ms): the whole run reproduces the
  native diagram with the same semantics (`controller_loop(..., delay=T_s)`): the same
  t_finish and constraint intervals (`LoopAnalysis`), q to 1e-9.
- In libcosim (the Open Simulation Platform's engine, `libcosimpy`), the same two FMUs for
  0.5 s give our trajectory to 1e-9.
- `fmpy validate` finds no problem in the exported FMU.
"""

from __future__ import annotations

import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from helpers.libcosim_loop import libcosim_run

from blocks.robot.plant import RobotPlant
from diagrams import Simulator
from diagrams.cases.section7 import Section7Params
from diagrams.cases.section7.export import CONTROLLER_STEP, controller, initial_state
from diagrams.cases.section7.params import build_section7_controller
from diagrams.cases.section7.puma560 import puma560
from diagrams.export import export_fmu
from diagrams.fig1.loop import LoopAnalysis, controller_loop
from fmus import FMUBlock
from fmus.plant import cached_plant_fmu, plant_fmu_block

DOC = Path(__file__).resolve().parents[1] / "docs" / "compiled.md"


@pytest.fixture(scope="module")
def fmus_built(tmp_path_factory):
    spec = controller()
    ctl = export_fmu(spec.diagram, tmp_path_factory.mktemp("s7") / "controller.fmu",
                     step=CONTROLLER_STEP, **spec.options())
    return ctl, cached_plant_fmu(puma560())


def _fmu_loop(ctl_path):
    q0, _ = initial_state()
    return controller_loop(FMUBlock(ctl_path, period=CONTROLLER_STEP),
                           plant_fmu_block(puma560(), q0=q0, mode="cs",
                                           period=CONTROLLER_STEP), q0)


def _run(diagram, t_end=60.0):
    lam_end = Section7Params().lam_end
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the u+ bound reports of the native laws
        return Simulator(diagram, progress=False).run(
            t_end, until=("controller.lam", lambda v: v[0] >= lam_end))


def _intervals(numbers):
    rrs = {k: v for k, v in numbers["rrs"].items() if k != "simultaneous"}
    return {k: v["active_intervals"] for k, v in {**numbers["pca"], **rrs}.items()}


def test_fmu_loop_reproduces_the_native_run_with_the_same_sampling(fmus_built):
    model = build_section7_controller()
    fmu = _run(_fmu_loop(fmus_built[0]))
    q0, _ = initial_state()
    native = _run(controller_loop(controller().diagram, RobotPlant(puma560(), q0=q0), q0,
                                  delay=CONTROLLER_STEP))
    a, b = LoopAnalysis(model, fmu).numbers(), LoopAnalysis(model, native).numbers()
    assert a["finished"] and b["finished"]
    assert abs(a["t_finish"] - b["t_finish"]) < 1e-6
    assert _intervals(a) == _intervals(b)
    assert sum(len(v) for v in _intervals(a).values()) > 100  # constraints were active
    assert fmu["robot.q"].shape == native["robot.q"].shape
    assert np.abs(fmu["robot.q"] - native["robot.q"]).max() < 1e-9
    # the numbers docs/compiled.md quotes for this run
    row = next(ln for ln in DOC.read_text().splitlines() if ln.startswith("| controller FMU"))
    assert float(re.findall(r"[\d.]+", row.split("|")[2])[0]) == a["t_finish"]
    _check_status_outputs(fmu, native)


def _check_status_outputs(fmu, native):
    """The conditions the native run goes through, seen through the FMU's status outputs:
    the same code at every tick (`BOUND_STATUS`), the bounds finite and equal where defined."""
    for role in ("pc", "rr"):
        st, ref = fmu[f"controller.status_{role}"][:, 0], native[f"controller.status_{role}"][:, 0]
        assert np.array_equal(st, ref), role
        b, b_ref = fmu[f"controller.bound_{role}"], native[f"controller.bound_{role}"]
        assert np.isfinite(b).all() and np.isfinite(b_ref).all()
        ok = st < 2
        assert np.abs(b[ok] - b_ref[ok]).max() <= 1e-9 * max(np.abs(b_ref).max(), 1.0)
        assert (b[~ok] == 0).all()
    for role in ("pc", "rr"):  # the exact bound (blocks.constraints.exact) at every tick
        feas = fmu[f"controller.exact_feasible_{role}"][:, 0]
        assert np.array_equal(feas, native[f"controller.exact_feasible_{role}"][:, 0])
        e, e_ref = fmu[f"controller.exact_{role}"][:, 0], native[f"controller.exact_{role}"][:, 0]
        assert np.abs(e - e_ref).max() <= 1e-9 * max(np.abs(e_ref).max(), 1.0)
        assert e.max() > 0 and (feas == 1).all()
    st = fmu["controller.status_rr"][:, 0]
    assert (st == 1).sum() > 10  # the bound above the gain u_SMb
    assert (st == 2).sum() > 10  # transversality fails


def test_exported_controller_passes_fmpy_validate(fmus_built):
    out = subprocess.run([sys.executable, "-m", "fmpy.cli", "validate", str(fmus_built[0])],
                         capture_output=True, text=True, check=False)
    assert "No problems found" in out.stdout, out.stdout + out.stderr


def _libcosim_run(ctl_path, plant_path, steps):
    """The two FMUs in libcosim's fixed-step master; q of the robot after each step."""
    q0, _ = initial_state()
    return libcosim_run(ctl_path, plant_path, CONTROLLER_STEP, steps, ("q", "qd"), ("tau",),
                        {f"q0[{i + 1}]": v for i, v in enumerate(q0)})


def test_libcosim_runs_the_same_loop_to_1e_9(fmus_built):
    steps = 1000  # 0.5 s of the Section 7 run
    theirs = _libcosim_run(*fmus_built, steps)
    ours = _run(_fmu_loop(fmus_built[0]), t_end=steps * CONTROLLER_STEP)["robot.q"]
    assert ours.shape == (steps + 1, 6) and theirs.shape == (steps, 6)
    assert np.abs(ours[1:] - q0_moved(ours)).max() > 1e-3  # the robot moved
    assert np.abs(theirs - ours[1:]).max() < 1e-9


def q0_moved(q: np.ndarray) -> np.ndarray:
    return np.broadcast_to(q[0], q[1:].shape)


def test_the_switching_amplitudes_and_saa_limits_are_tunable_fmu_parameters(fmus_built):
    from fmpy import read_model_description

    md = read_model_description(str(fmus_built[0]))
    params = {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter"
              and v.variability == "tunable"}
    p = Section7Params()
    assert params == {"pca.law.amplitude": p.u_SMp, "rrs.law.amplitude": p.u_SMb,
                      "saa.law_w.pdot_max": p.pdot_max,
                      **{f"saa.law_j.qdot_max[{i}]": p.qdot_max for i in range(1, 6)}}
    # u_SMb = 4 set in the FMU gives the native run built with u_SMb = 4 (0.5 s of it)
    q0, _ = initial_state()
    fmu = controller_loop(FMUBlock(fmus_built[0], period=CONTROLLER_STEP,
                                   parameters={"rrs.law.amplitude": 4.0}),
                          plant_fmu_block(puma560(), q0=q0, mode="cs", period=CONTROLLER_STEP),
                          q0)
    native = controller_loop(build_section7_controller(Section7Params(u_SMb=4.0)).diagram,
                             RobotPlant(puma560(), q0=q0), q0, delay=CONTROLLER_STEP)
    a, b = _run(fmu, t_end=0.5), _run(native, t_end=0.5)
    assert np.abs(a["robot.q"] - b["robot.q"]).max() < 1e-9
    norm = np.linalg.norm(a["controller.u_rr"], axis=1)
    assert norm.max() == pytest.approx(4.0, rel=1e-12)  # ‖u_RR‖ = the new amplitude
