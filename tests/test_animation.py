"""The robot's run replayed (`diagrams.fig1.animation`, ``smcosim animate``): the drawn robot
is the chain's forward kinematics at the frame's time (checked on the artists' data), the
RRS characteristic points are red exactly when a constraint of theirs is active, the files
have the frame count and duration asked for, and a bad results file is refused by name.

A short run (0.6 s of the Section 7 case: the initial correction, the spray starting at
t_1mm = 0.28 s and the RRS constraint p2e active from t = 0.45 s) keeps this file fast.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from helpers.seeing import bad_results_files
from PIL import Image

from diagrams.cases.section7 import build_section7
from diagrams.cli import main
from diagrams.fig1.animation import Animation, AnimationError, load_run
from diagrams.fig1.case import run_case
from diagrams.results import Results

T_SHORT = 0.6


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    case = run_case(build_section7, t_max=T_SHORT, progress=False)
    path = tmp_path_factory.mktemp("anim") / "results.npz"
    case.results.save(path)
    return path


@pytest.fixture(scope="module")
def anim(saved):
    return Animation(load_run(saved), fps=40.0)


def test_the_file_names_its_case_and_parameters(saved):
    meta = Results.load(saved).metadata
    assert meta["build"] == "diagrams.cases.section7.params:build_section7"
    assert meta["params_type"] == "diagrams.cases.section7.params:Section7Params"


def test_drawn_robot_is_the_forward_kinematics_at_the_frame_time(saved, anim):
    res, task = Results.load(saved), anim.case.model.task
    kin = task.functions["kinematics"]
    qs = ca.SX.sym("q", task.chain.n)
    origins = ca.Function("origins", [qs], [task.chain.link_origins(qs)])
    assert anim.frames == int(np.floor(res.time("robot.q")[-1] * 40 + 1e-9)) + 1
    for k in (0, 7, anim.frames // 2, anim.frames - 1):
        anim.draw_frame(k)
        t = k / 40.0
        q = res.at("robot.q", t)[: task.n]  # the held state at the frame's time
        p = np.array(kin(q)[0]).ravel()
        np.testing.assert_allclose(np.ravel(anim.tool.get_data_3d()), p, atol=1e-12)
        x, y, z = anim.links.get_data_3d()
        drawn = np.array([x, y, z])
        np.testing.assert_allclose(drawn[:, 0], 0.0)  # the base
        np.testing.assert_allclose(drawn[:, 1:-1], np.array(origins(np.r_[q, task.q_held])),
                                   atol=1e-12)
        # the nozzle, and the dashed line from it to p
        nozzle = np.array(task.functions["endpoints"](q))[:, -1]
        np.testing.assert_allclose([x[-1], y[-1], z[-1]], nozzle, atol=1e-12)
        np.testing.assert_allclose(np.array(anim.nozzle_line.get_data_3d())[:, 1], p,
                                   atol=1e-12)
        assert f"t = {t:6.3f} s" in anim.text.get_text()


def test_points_are_red_while_their_rrs_constraint_is_active(anim):
    case = anim.case
    names = list(case.model.rrs_constraints.names)
    j = names.index("p2e")
    phi = case.sig("phi_rr")[:, j]
    t_phi = case.time("phi_rr")
    seen = set()
    for k in range(anim.frames):
        anim.draw_frame(k)
        i = np.searchsorted(t_phi, k / 40.0 + 1e-12, side="right") - 1
        hot = np.array(anim.hot.get_data_3d())
        p2 = anim.poses.points[k][:, 1]
        is_hot = hot.size > 0 and np.isclose(hot, p2[:, None], atol=0).all(axis=0).any()
        assert is_hot == (phi[i] >= 0), (k, phi[i])
        seen.add(bool(is_hot))
    assert seen == {True, False}


def test_spray_trace_starts_at_t_1mm(anim):
    case = anim.case
    anim.draw_frame(0)
    assert len(anim.trace.get_data_3d()[0]) == 0
    anim.draw_frame(anim.frames - 1)
    x, y, z = anim.trace.get_data_3d()
    i0 = int(np.searchsorted(case.t, case.t_1mm))
    np.testing.assert_allclose([x[0], y[0], z[0]], case.p[i0], atol=1e-12)


def test_mp4_and_gif_have_the_frames_and_duration(saved, tmp_path):
    import imageio_ffmpeg

    assert main(["animate", str(saved), "--out", str(tmp_path / "a.mp4"), "--fps", "20",
                 "--speed", "0.5", "--no-progress"]) == 0
    reader = imageio_ffmpeg.read_frames(str(tmp_path / "a.mp4"))
    meta = next(reader)
    n = sum(1 for _ in reader)
    t_end = Results.load(saved).time("robot.q")[-1]
    expected = int(np.floor(t_end / 0.5 * 20 + 1e-9)) + 1
    assert n == expected
    assert meta["fps"] == 20.0
    assert meta["duration"] == pytest.approx(expected / 20, abs=0.06)

    assert main(["animate", str(saved), "--out", str(tmp_path / "a.gif"), "--fps", "5",
                 "--no-progress"]) == 0
    with Image.open(tmp_path / "a.gif") as gif:
        assert gif.n_frames == int(np.floor(t_end * 5 + 1e-9)) + 1
        assert gif.info["duration"] == 200
    with pytest.warns(UserWarning, match=r"whole 1/100 s; 6 fps is written as 0.17 s"):
        Animation(load_run(saved), fps=6.0, speed=4.0).save(tmp_path / "b.gif")


def test_bad_results_files_are_refused_by_name(saved, tmp_path, capsys):
    for path, says in bad_results_files(saved, tmp_path):
        with pytest.raises(AnimationError, match=says):
            load_run(path)
        assert main(["animate", str(path), "--out", str(tmp_path / "x.mp4")]) == 2
        err = capsys.readouterr().err
        assert str(path) in err and len(err.strip().splitlines()) == 1
        assert not (tmp_path / "x.mp4").exists()
    assert main(["animate", str(saved), "--out", str(tmp_path / "x.avi")]) == 2
    assert "mp4 or .gif" in capsys.readouterr().err


def test_a_file_without_its_build_needs_case(saved, tmp_path, capsys):
    res = Results.load(saved)
    del res.metadata["build"]
    old = res.save(tmp_path / "old.npz")
    with pytest.raises(AnimationError, match="give --case NAME"):
        load_run(old)
    out = tmp_path / "old.gif"
    assert main(["animate", str(old), "--out", str(out), "--fps", "2", "--case", "section7",
                 "--no-progress"]) == 0
    assert out.is_file()


def test_the_readme_gif_is_the_docs_example_and_small(tmp_path):
    """docs/examples/replay_gif.py writes the README's GIF: same frames, under 1 MB."""
    import runpy
    from pathlib import Path

    docs = Path(__file__).resolve().parents[1] / "docs"
    example = runpy.run_path(str(docs / "examples" / "replay_gif.py"))
    fresh = example["write_gif"](tmp_path)
    shipped = docs / "figures" / "replay.gif"
    assert "docs/figures/replay.gif" in (docs.parent / "README.md").read_text()
    with Image.open(fresh) as new, Image.open(shipped) as old:
        assert new.n_frames == old.n_frames > 20
        assert new.size == old.size
        assert new.info["duration"] == old.info["duration"] == round(1000 / example["FPS"])
    assert shipped.stat().st_size < 1_000_000


def test_the_pages_python_example_runs(saved, tmp_path, monkeypatch):
    """docs/seeing.md, "The robot's run, replayed": its Python example, on the short run."""
    import re
    from pathlib import Path

    page = (Path(__file__).resolve().parents[1] / "docs" / "seeing.md").read_text()
    section = page.split("## The robot's run, replayed", 1)[1].split("\n## ", 1)[0]
    code = next(c for c in re.findall(r"```\n(.*?)```", section, re.S)
                if c.startswith("from diagrams.fig1.animation"))
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "results.npz").write_bytes(saved.read_bytes())
    monkeypatch.chdir(tmp_path)
    ns: dict = {}
    exec(compile(code, "docs/seeing.md", "exec"), ns)  # noqa: S102 - the page's example
    assert (tmp_path / "run.mp4").stat().st_size > 0
    assert ns["anim"].frames == int(np.floor(T_SHORT * 30 + 1e-9)) + 1


def test_any_robot_the_panda_is_drawn_from_its_urdf_chain(tmp_path):
    """The Panda (7 joints, a URDF chain): the drawn links and tool point are its own
    forward kinematics at the frame's time."""
    from diagrams.cases.panda import build_panda

    case = run_case(build_panda, t_max=0.3, progress=False)
    anim = Animation(load_run(case.results.save(tmp_path / "panda.npz")), fps=20.0)
    task = anim.case.model.task
    qs = ca.SX.sym("q", task.chain.n)
    origins = ca.Function("origins", [qs], [task.chain.link_origins(qs)])
    assert task.chain.n == 7 and anim.poses.links.shape[2] == task.chain.n + 3
    for k in (0, anim.frames - 1):
        anim.draw_frame(k)
        q = case.results.at("robot.q", k / 20.0)[: task.n]
        np.testing.assert_allclose(np.ravel(anim.tool.get_data_3d()),
                                   np.array(task.functions["kinematics"](q)[0]).ravel(),
                                   atol=1e-12)
        np.testing.assert_allclose(np.array(anim.links.get_data_3d())[:, 1:-1],
                                   np.array(origins(np.r_[q, task.q_held])), atol=1e-12)
