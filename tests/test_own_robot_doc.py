"""docs/own_robot.md, executed: its task files and example are the files it shows, the command
runs the Panda URDF end to end, the KR 16-2 (6 joints, tests/data) runs as a third-party case
with gains from the bound check (both boxes are active by 0.5 s); the inverse kinematics and
the chosen points are checked against the numbers the run reports. Short runs (t_max < 1 s):
the whole study is `smcosim run --robot ...`, not run here."""

from __future__ import annotations

import json
import re
import sys
import warnings
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from blocks import ParameterError
from blocks.robot import SerialChain, SprayTask
from blocks.robot.points import choose_endpoints, collinear_triples
from blocks.robot.urdf import URDFPlaceholderWarning
from diagrams import cli, registry
from diagrams.cases.robot import TaskSpec, robot_params, robot_task

ROOT = Path(__file__).resolve().parents[1]
DOCS, DATA = ROOT / "docs", ROOT / "tests" / "data"
PAGE = (DOCS / "own_robot.md").read_text()
PANDA_URDF = ROOT / "diagrams" / "cases" / "panda" / "panda.urdf"
PANDA_TASK, KR16_TASK = DOCS / "examples" / "panda_task.toml", DATA / "kuka_kr16_2.toml"
KR16_URDF = DATA / "kuka_kr16_2.urdf"


@pytest.mark.parametrize("path, lang", [(PANDA_TASK, "toml"), (KR16_TASK, "toml"),
                                        (DOCS / "examples" / "my_robot_case.py", "python")])
def test_the_page_shows_the_files_verbatim(path, lang):
    assert f"```{lang}\n{path.read_text()}```" in PAGE


def _short(task: Path, tmp: Path, t_max: float, **gains: str) -> Path:
    """A copy of a task file with [scheme] t_max (and [gains] replaced)."""
    text = task.read_text()
    if gains:
        text = re.sub(r"\[gains\][^\[]*", "[gains]\n" + "".join(
            f'{k} = "{v}"\n' for k, v in gains.items()) + "\n", text)
    out = tmp / task.name
    out.write_text(text + f"\n[scheme]\nt_max = {t_max}\n")
    return out


def _check_outputs(out: Path) -> dict:
    assert sorted(p.name for p in out.glob("fig*.png")) == [f"fig{k:02d}.png"
                                                            for k in range(5, 13)]
    assert all(p.stat().st_size > 10_000 for p in out.glob("fig*.png"))
    assert (out / "results.npz").is_file()
    summary = json.loads((out / "summary.json").read_text())
    assert len(summary["claims"]) == 13
    return summary


def _start_is_what_the_task_asks(summary: dict, urdf: Path, task: Path) -> None:
    """The reported q(0) puts p(0) at p_ref(0) − e_p(0) with the gun along +x, inside the
    joint limits, and the chosen points have no collinear triple."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", URDFPlaceholderWarning)
        p, _ = robot_params(str(urdf), TaskSpec.from_toml(task))
        t = robot_task(p)
    ik = summary["robot"]["initial_configuration"]
    q0 = np.asarray(p.q0)
    pos, _ = t.compiled.kinematics(q0)
    assert np.abs(np.asarray(pos).ravel() - ik["target_p"]).max() < 1e-9
    axis = np.asarray(ca.Function("a", [t.q], [t.tool_axis])(q0)).ravel()
    assert np.abs(axis - [1.0, 0.0, 0.0]).max() < 1e-9
    lim = t.chain.qlim[: t.n]
    assert ((q0 > lim[:, 0]) & (q0 < lim[:, 1])).all()
    assert summary["robot"]["points"]["frames"] == p.endpoint_frames
    f = ca.Function("e", [t.q], [t.endpoints])
    Q = np.random.default_rng(1).uniform(lim[:, 0], lim[:, 1], size=(16, t.n))
    pts = np.stack([np.asarray(f(q)) for q in Q])
    assert collinear_triples(pts, [str(k) for k in range(pts.shape[2])]) == []


def test_the_command_runs_the_panda_urdf_end_to_end(tmp_path, capsys):
    task = _short(PANDA_TASK, tmp_path, 0.5)
    out = tmp_path / "out"
    assert cli.main(["run", "--robot", str(PANDA_URDF), "--task", str(task), "--out", str(out),
                     "--no-progress"]) == 0
    report = capsys.readouterr().out
    assert "claims of Section 7.4" in report and str(out) in report
    summary = _check_outputs(out)
    assert summary["t_finish"] == pytest.approx(0.5, abs=1e-3) and not summary["finished"]
    rob = summary["robot"]
    assert rob["joints"][-1] == "panda_joint7" and rob["gun_joint"] == "panda_joint7"
    assert rob["points"]["frames"] == [3, 4, 5]
    assert rob["points"]["dropped"]["o7"].startswith("coincides with wrist")
    assert rob["joint_speed"]["limits"] == [2.175] * 4 + [2.61] * 2
    assert rob["gains"]["u_SMb"] == {"value": 3.5, "from": "task file"}
    _start_is_what_the_task_asks(summary, PANDA_URDF, task)


def test_the_kr16_runs_as_a_third_party_case_with_gains_from_the_bound_check(tmp_path,
                                                                              monkeypatch,
                                                                              capsys):
    task = _short(KR16_TASK, tmp_path, 0.6, u_SMp="from the bound check",
                  u_SMb="from the bound check")
    site = tmp_path / "site"
    (site / "kr16-1.0.dist-info").mkdir(parents=True)
    (site / "kr16-1.0.dist-info" / "METADATA").write_text("Metadata-Version: 2.1\nName: kr16"
                                                          "\nVersion: 1.0\n")
    (site / "kr16-1.0.dist-info" / "entry_points.txt").write_text(
        "[smcosim.cases]\nkr16 = kr16_short:CASE\n")
    (site / "kr16_short.py").write_text(
        "from diagrams.cases.robot import robot_case\n"
        f"CASE = robot_case('kr16', {str(KR16_URDF)!r}, {str(task)!r})\n")
    monkeypatch.syspath_prepend(str(DOCS / "examples"))
    monkeypatch.syspath_prepend(str(site))
    registry.cases(refresh=True)
    try:
        import my_robot_case  # the page's example module: a Case on the same files

        assert my_robot_case.CASE.name == "kr16" and callable(my_robot_case.CASE.run)
        assert registry.case("kr16").origin == "entry point of kr16"
        out = tmp_path / "out"
        assert cli.main(["run", "--case", "kr16", "--out", str(out), "--no-progress"]) == 0
    finally:
        sys.modules.pop("kr16_short", None)
        sys.modules.pop("my_robot_case", None)
        monkeypatch.undo()
        registry.cases(refresh=True)
    err = capsys.readouterr().err
    assert "URDFPlaceholderWarning" in err and "placeholder inertials" in err
    summary = _check_outputs(out)
    rob = summary["robot"]
    assert rob["chain"] == "kuka_kr16_2" and len(rob["joints"]) == 6
    assert rob["points"]["frames"] == [2, 3]
    for amp in ("u_SMp", "u_SMb"):
        g = rob["gains"][amp]
        assert "bound check of a pilot run" in g["from"]
        assert g["value"] == g["pilot"]["u_plus_10pct"] > 0
    assert rob["gains"]["u_SMp"]["pilot"]["amplitude"] == 0.15
    _start_is_what_the_task_asks(summary, KR16_URDF, task)


def test_an_unreachable_start_is_refused_before_anything_runs(tmp_path, capsys):
    task = tmp_path / "far.toml"
    task.write_text(KR16_TASK.read_text().replace("centre = [1.6, -0.15, 1.0]",
                                                  "centre = [3.5, -0.15, 1.0]"))
    out = tmp_path / "out"
    assert cli.main(["run", "--robot", str(KR16_URDF), "--task", str(task), "--out",
                     str(out)]) == 2
    err = capsys.readouterr().err
    assert "inverse kinematics: no configuration within the joint limits reaches p(0) = " \
           "[3.45, -0.25, 1.05] m" in err
    assert not out.exists()


def test_bad_task_files_are_refused_naming_the_key(tmp_path):
    base = {"tool": {"wrist_to_nozzle": 0.3}, "path": {"centre": [1, 0, 1]},
            "joint_speed": {"limits": "urdf", "source": "datasheet"}}
    with pytest.raises(ParameterError, match=r"\[joint_speed\] source is required"):
        TaskSpec.from_dict({**base, "joint_speed": {"limits": "urdf"}})
    with pytest.raises(ParameterError, match=r"\[tool\] has unknown keys \['p5'\]"):
        TaskSpec.from_dict({**base, "tool": {"wrist_to_nozzle": 0.3, "p5": 0.1}})
    with pytest.raises(ParameterError, match=r"\[gains\] u_SMp \(a number or \"from the "):
        TaskSpec.from_dict({**base, "gains": {"u_SMp": "large"}})


URDF_4 = """<robot name="r4">
  <link name="l0"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="l4"/>
  <joint name="j1" type="revolute"><parent link="l0"/><child link="l1"/>
    <origin xyz="0 0 0.4"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" velocity="{v}" effort="10"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.1 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" velocity="{v}" effort="11"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" {vel3} effort="12"/></joint>
  <joint name="j4" type="revolute"><parent link="l3"/><child link="l4"/>
    <origin xyz="0.2 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-2" upper="2" velocity="{v}" effort="13"/></joint>
</robot>"""


def test_placeholder_speed_limits_are_flagged():
    with pytest.warns(URDFPlaceholderWarning, match=r"every joint has <limit velocity=10>"):
        SerialChain.from_urdf(URDF_4.format(v=10, vel3='velocity="10"'))
    with pytest.warns(URDFPlaceholderWarning, match=r"joints \['j3'\] have no <limit velocity>"):
        chain = SerialChain.from_urdf(URDF_4.format(v=2, vel3=""))
    assert np.isinf(chain.qd_max[2])


def test_a_frame_on_the_gun_axis_is_dropped_as_collinear():
    """Joint 4 (the gun) sits 0.2 m along its own axis from frame 3's origin: o3, the wrist
    and the nozzle are on one line in every configuration."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", URDFPlaceholderWarning)
        chain = SerialChain.from_urdf(URDF_4.format(v=2, vel3='velocity="3"'))
    choice = choose_endpoints(chain, 0.15, chain.qlim[:3])
    assert choice.dropped["o3"] == ("collinear with nozzle and wrist in every configuration: "
                                    "the three side-plane gradients would be dependent")
    assert choice.frames == (2,)
    task = SprayTask(chain, tool_to_point=0.4, wrist_to_nozzle=0.15, endpoint_frames=(2, 3))
    f = ca.Function("e", [task.q], [task.endpoints])
    Q = np.random.default_rng(0).uniform(-2, 2, size=(8, 3))
    pts = np.stack([np.asarray(f(q)) for q in Q])
    assert collinear_triples(pts, ["o2", "o3", "wrist", "nozzle"]) == [("o3", "wrist",
                                                                         "nozzle")]
