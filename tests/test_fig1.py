"""The Fig. 1 diagram: its boxes and rates, bad parameters, the FMU swap, the CLI."""

from __future__ import annotations

import json
import warnings
from fractions import Fraction

import numpy as np
import pytest

from blocks import ParameterError, PeriodError
from diagrams import Simulator
from diagrams.cases.section7 import Section7Params, build_section7


@pytest.fixture(scope="module")
def model():
    return build_section7()


def test_every_box_of_fig1_is_a_block_with_its_rate(model):
    flat = model.diagram.flatten()
    blocks = flat.blocks
    # Fig. 1 boxes, and the sub-blocks of Figs 2-4
    for name in ("lam", "path", "pca.law", "pca.filt", "pca.add", "p_star_dot", "kin",
                 "rrs.nullspace", "rrs.law", "rrs.filt", "rrs.add", "rrs.resolve",
                 "saa.law_w", "saa.law_j", "saa.filt_w", "saa.filt_j", "saa.scale",
                 "hold", "jc", "robot", "sensor_q", "sensor_qd"):
        assert name in blocks, name
    algorithms = ("lam", "path", "pca.law", "kin", "rrs.law", "saa.scale", "rrs.resolve")
    assert {blocks[n].period for n in algorithms} == {Fraction(1, 2000)}
    assert {blocks[n].period for n in ("hold", "sensor_q", "sensor_qd")} == {Fraction(1, 200)}
    assert blocks["robot"].period is None and blocks["jc"].period is None
    assert Simulator(model.diagram).base == Fraction(1, 2000)


@pytest.mark.parametrize(("field", "value", "match"), [
    ("K_p", -20.0, "'K_p' must be finite and > 0"),
    ("alpha_PC", 2000.0, "alpha_PC=2000.0 rad/s is too fast"),
    ("q_mid", [0.0, 1.0], "'q_mid' must be 5 finite values"),
    ("qdot_max", [1.0, 1.0, -1.0, 1.0, 1.0], "'qdot_max' must be > 0"),
    ("u_SMb", float("nan"), "'u_SMb' must be finite"),
])
def test_bad_parameters_are_refused_before_anything_is_built(field, value, match):
    p = Section7Params(**{field: value})
    with pytest.raises(ParameterError, match=match):
        build_section7(p)


def test_bad_period_is_refused():
    with pytest.raises(PeriodError, match="T_s"):
        build_section7(Section7Params(T_s=1 / 3000))


def _short_run(plant):
    m = build_section7(plant=plant)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return Simulator(m.diagram, progress=False).run(1.5)


def test_fmu_plant_swaps_in_with_the_same_trajectories():
    native, fmu = _short_run("native"), _short_run("fmu")
    assert fmu.metadata["blocks"]["robot"]["type"].startswith("FMU")
    for name in ("robot.q", "robot.qd", "jc.tau", "pca.add.y", "rrs.resolve.qd_d"):
        assert native[name].shape == fmu[name].shape
        assert np.abs(native[name] - fmu[name]).max() <= 1e-6, name
    for name in ("pca.law.phi", "rrs.law.phi"):  # the same active sets, tick by tick
        assert ((native[name] >= 0) == (fmu[name] >= 0)).all()
    assert ((native["pca.law.phi"] >= 0).any(axis=0)).sum() >= 1  # the run reaches the canvas


def test_a_given_fmu_file_is_the_plant(tmp_path):
    """`smcosim run --fmu PATH` / `build_section7(plant=Path)`: a plant FMU built elsewhere."""
    from pathlib import Path

    from diagrams.cases.section7 import puma560
    from fmus import build_chain_fmu

    path = build_chain_fmu(tmp_path / "given.fmu", puma560())
    m = build_section7(plant=Path(path))
    assert type(m.diagram.blocks["robot"]).__name__.startswith("FMU")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        given = Simulator(m.diagram, progress=False).run(0.2)
    native = _short_run("native")
    n = len(given["robot.q"])
    assert np.abs(given["robot.q"] - native["robot.q"][:n]).max() <= 1e-6


def test_cli_run_writes_figures_results_and_summary(tmp_path, capsys):
    from diagrams.cases.section7.case_study import run_case_study
    from diagrams.cli import main
    from diagrams.results import Results

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main(["run", "--out", str(tmp_path), "--no-progress"]) == 0
    case = run_case_study()  # the same (cached) run
    for k in range(5, 13):
        assert (tmp_path / f"fig{k:02d}.png").stat().st_size > 10_000
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["t_finish"] == pytest.approx(case.summary["t_finish"])
    assert summary["steps"] == case.results.metadata["ticks"]
    assert [c["holds"] for c in summary["claims"]] == [c["holds"] for c in case.summary["claims"]]
    res = Results.load(tmp_path / "results.npz")
    np.testing.assert_array_equal(res["robot.q"], case.results["robot.q"])
    assert "lambda reached 2*pi" in capsys.readouterr().out


def test_bound_monitor_from_results_gives_the_smallest_gain_with_a_margin():
    from diagrams.cases.section7.case_study import run_case_study

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        case = run_case_study()
    res = case.results
    pca_law = case.model.diagram.blocks["pca"].blocks["law"]
    mon = pca_law.bound_monitor(res)
    active = (res["pca.law.phi"] >= 0).any(axis=1)
    ok = active & (res["pca.law.transversal"][:, 0] > 0.5)
    assert len(mon) == int(active.sum())
    want = res["pca.law.bound"][ok, 0].max() * 1.2
    assert mon.smallest_gain(margin=0.2) == pytest.approx(want, rel=1e-12)
    # the same numbers as the run's own summary (10 % margin)
    assert res.summary["pca.law"]["smallest_gain"] == pytest.approx(want / 1.2 * 1.1)
    assert mon.min_margin() == pytest.approx(res.summary["pca.law"]["min_margin"])


def test_bound_warning_points_at_the_callers_run():
    from blocks.constraints.monitor import BoundWarning

    m = build_section7()
    sim = Simulator(m.diagram, progress=False)
    with pytest.warns(BoundWarning, match="rrs.law") as rec:
        sim.run(3.98)  # the exact bound above the gain at t = 3.96 s
    assert rec[0].filename == __file__
    assert len(rec) == 1 and "exact bound" in str(rec[0].message)
    # eq (30)'s transversality failure near t = 1.31 s (p4f, p5f) is quoted, not warned on
    assert "transversality failed in 1 interval(s): [1.305, 1.315] s" in str(rec[0].message)


def test_replace_the_robot_of_a_built_diagram_by_the_fmu():
    from blocks.robot.plant import RobotPlant
    from diagrams import ShapeMismatchError
    from diagrams.cases.section7 import puma560
    from fmus.plant import plant_fmu_block

    m = build_section7()
    q0 = np.concatenate([m.params.q0, [0.0]])
    old = m.diagram.replace("robot", plant_fmu_block(puma560(), q0=q0))
    assert isinstance(old, RobotPlant)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fmu = Simulator(m.diagram, progress=False).run(0.3)
    native = _short_run("native")
    n = len(fmu["robot.q"])
    assert np.abs(fmu["robot.q"] - native["robot.q"][:n]).max() <= 1e-6
    with pytest.raises(ShapeMismatchError, match="has no input 'tau'"):
        m.diagram.replace("robot", m.diagram.blocks["kin"])


def test_p5_offset_moves_p5_along_the_tool_axis_and_is_validated():
    import casadi as ca

    m = build_section7(Section7Params(p5_offset=0.056))
    task = m.task
    f = ca.Function("f", [task.q], [task.endpoints, task.tool_axis])
    q = np.array(m.params.q0)
    ends, z6 = (np.array(v) for v in f(q))
    np.testing.assert_allclose(ends[:, 4], ends[:, 3] + 0.056 * z6[:, 0], atol=1e-15)
    np.testing.assert_allclose(ends[:, 5], ends[:, 3] + 0.2 * z6[:, 0], atol=1e-15)
    with pytest.raises(ParameterError, match="'p5_offset' must be in"):
        build_section7(Section7Params(p5_offset=0.3))


def test_cli_build_fmu_passes_its_options_through(tmp_path, capsys):
    from fmpy.validation import validate_fmu

    from diagrams.cli import main

    out = tmp_path / "puma.fmu"
    assert main(["build-fmu", "--out", str(out), "--substeps", "2"]) == 0
    assert validate_fmu(str(out)) == []
    assert str(out) in capsys.readouterr().out
