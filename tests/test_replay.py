"""The browser replay's numbers (`diagrams.fig1.replay`, ``smcosim replay``), read back from
the written page's embedded data (not from pixels): at every frame time the robot is the
chain's forward kinematics of the logged q held there, the RRS points are flagged exactly
when a constraint of theirs is active, the decimated signals keep every bin's extremes, the
page needs nothing from the network, and bad files and a missing plotly are refused by name.

The browser itself (Chromium opening the page) is tests/test_replay_browser.py.
"""

from __future__ import annotations

import base64
import re
import sys

import casadi as ca
import numpy as np
import pytest
from helpers.seeing import bad_results_files

from diagrams.cases.section7 import build_section7
from diagrams.fig1.animation import AnimationError
from diagrams.fig1.case import run_case
from diagrams.fig1.replay import PlotlyNotFoundError, read_page_data, write_replay
from diagrams.fig1.replay_data import envelope
from diagrams.results import Results

T_SHORT = 0.6  # the initial correction, spraying from t_1mm = 0.28 s, RRS p2e active at 0.45 s
FPS = 30.0  # frame times k/30 s fall between the 0.5 ms base ticks: the held state is read


def f4(o: dict) -> np.ndarray:
    return np.frombuffer(base64.b64decode(o["f4"]), dtype="<f4").reshape(o["shape"])


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    case = run_case(build_section7, t_max=T_SHORT, progress=False)
    return case.results.save(tmp_path_factory.mktemp("replay") / "results.npz")


@pytest.fixture(scope="module")
def page(saved):
    path, data = write_replay(saved, saved.parent / "out", fps=FPS)
    assert path == saved.parent / "out" / "replay.html"
    return path


@pytest.fixture(scope="module")
def data(page):
    return read_page_data(page)


def test_frames_are_the_forward_kinematics_of_the_held_q(saved, data):
    from diagrams.fig1.animation import load_run

    res, task = Results.load(saved), load_run(saved).model.task
    fr = data["frames"]
    t_end = res.time("robot.q")[-1]
    assert len(fr["t"]) == int(np.floor(t_end * FPS + 1e-9)) + 1
    qs = ca.SX.sym("q", task.chain.n)
    origins = ca.Function("origins", [qs], [task.chain.link_origins(qs)])
    for k in (0, 1, 7, len(fr["t"]) // 2, len(fr["t"]) - 1):
        t = k / FPS
        assert fr["t"][k] == pytest.approx(t, abs=1e-15)
        q = res.at("robot.q", t)[: task.n]
        i = int(np.searchsorted(res.time("robot.q"), t + 1e-12, side="right")) - 1
        assert fr["t_sample"][k] == res.time("robot.q")[i] <= t
        links = np.array(fr["links"][k])
        np.testing.assert_allclose(links[:, 0], 0.0)  # the base
        np.testing.assert_allclose(links[:, 1:-1], np.array(origins(np.r_[q, task.q_held])),
                                   rtol=0, atol=1e-12)
        ends = np.array(task.functions["endpoints"](q))
        np.testing.assert_allclose(links[:, -1], ends[:, -1], rtol=0, atol=1e-12)  # nozzle
        np.testing.assert_allclose(np.array(fr["points"][k]), ends, rtol=0, atol=1e-12)
        p = np.array(task.functions["kinematics"](q)[0]).ravel()
        np.testing.assert_allclose(fr["tool"][k], p, rtol=0, atol=1e-12)
        p_star = res.at("pca.p_star", t)
        assert fr["error_mm"][k] == pytest.approx(1e3 * np.linalg.norm(p_star - p), rel=1e-9)
        assert fr["lam"][k] == res.at("lam.lam", t)[0]
    # a frame between ticks holds the earlier tick: t = 1/30 s lies in (33.0, 33.5) ms
    assert fr["t_sample"][1] == pytest.approx(0.033, abs=1e-12)


def test_points_are_flagged_exactly_while_an_rrs_constraint_of_theirs_is_active(saved,
                                                                                tmp_path):
    """p2e is active for 15 ms (t = 0.45 .. 0.4645 s): 200 frames a second see it."""
    from diagrams.fig1.animation import load_run

    res = Results.load(saved)
    _, data = write_replay(saved, tmp_path / "fine.html", fps=200.0)
    names = list(load_run(saved).model.rrs_constraints.names)
    phi, t_phi = res["rrs.phi"], res.time("rrs.phi")
    act = np.array(data["frames"]["active"])
    seen = set()
    for k, t in enumerate(data["frames"]["t"]):
        row = phi[int(np.searchsorted(t_phi, t + 1e-12, side="right")) - 1]
        for i in range(act.shape[1]):
            want = any(row[j] >= 0 for j, n in enumerate(names)
                       if re.fullmatch(rf"p{i + 1}[a-z]*", n))
            assert act[k, i] == want, (k, i)
            seen.add(want)
    assert seen == {True, False}  # p2e becomes active in this run


def test_envelope_keeps_each_bins_extremes_in_order():
    rng = np.random.default_rng(7)
    t = np.arange(1000) * 0.5e-3
    y = rng.normal(size=(1000, 2))
    tt, yy = envelope(t, y, bins=10)
    assert tt.shape == (20,) and yy.shape == (20, 2)
    for b in range(10):
        seg = y[100 * b: 100 * (b + 1)]
        assert (tt[2 * b], tt[2 * b + 1]) == (t[100 * b], t[100 * b + 99])
        for j in range(2):
            lo, hi = seg[:, j].argmin(), seg[:, j].argmax()
            want = (seg[lo, j], seg[hi, j]) if lo <= hi else (seg[hi, j], seg[lo, j])
            assert (yy[2 * b, j], yy[2 * b + 1, j]) == want
    same_t, same_y = envelope(t[:20], y[:20], bins=10)  # short: as it is
    np.testing.assert_array_equal(same_y, y[:20])


def test_every_logged_signal_is_in_the_page_decimated_by_its_envelope(saved, tmp_path):
    res = Results.load(saved)
    _, data = write_replay(saved, tmp_path / "r.html", fps=FPS, bins=100)
    by_name = {s["signal"]: s for s in data["signals"]}
    assert sorted(by_name) == res.names
    for name in ("robot.qd", "rrs.nullspace.B", "sensor_q.y"):
        v = res[name].reshape(len(res[name]), -1)
        tt, yy = envelope(res.time(name), v, bins=100)
        s = by_name[name]
        np.testing.assert_array_equal(f4(s["t"]), tt.astype("<f4"))
        np.testing.assert_array_equal(f4(s["y"]), yy.astype("<f4"))
    assert by_name["robot.qd"]["unit"] == "rad/s" and by_name["pca.add.y"]["also"]
    speeds = data["panels"]["speed_ratio"]
    qd = res["robot.qd"][:, :5] / np.array(data["panels"]["qdot_max"])
    np.testing.assert_array_equal(f4(speeds["y"]),
                                  envelope(res.time("robot.qd"), qd, 100)[1].astype("<f4"))
    act = data["panels"]["activity"]
    z = f4(act["z"])  # (constraints, bins): 1 where active anywhere in the bin
    assert z.shape[0] == len(act["names"]) == res["pca.phi"].shape[1] + res["rrs.phi"].shape[1]
    j = act["names"].index("RRS p2e")
    assert z[j].max() == 1.0 and z[j, 0] == 0.0
    assert [g["names"][0] for g in data["panels"]["gains"]] == ["pca.law.gain", "rrs.law.gain"]


def test_the_page_loads_nothing_from_outside(page):
    text = page.read_text(encoding="utf-8")
    assert not re.findall(r"<(?:script|link|img|iframe)\b[^>]*\b(?:src|href)=\"(?!data:)", text)
    assert "plotly.js v" in text[:20000]  # embedded, from the Python package
    assert text.count('id="replay-data"') == 1


def test_bad_results_files_are_refused_by_name(saved, tmp_path, capsys):
    from diagrams.cli import main

    for path, says in bad_results_files(saved, tmp_path):
        with pytest.raises(AnimationError, match=says):
            write_replay(path, tmp_path / "out")
        assert main(["replay", str(path), "--out", str(tmp_path / "out")]) == 2
        err = capsys.readouterr().err
        assert str(path) in err and len(err.strip().splitlines()) == 1
        assert not (tmp_path / "out" / "replay.html").exists()


def test_bad_options_are_refused_before_reading(tmp_path, capsys):
    from diagrams.cli import main

    missing = tmp_path / "nothing.npz"  # never read: the options are refused first
    for argv, says in (([ "--fps", "0"], "--fps must be > 0"),
                       (["--out", str(tmp_path / "no" / "dir" / "x")], "no folder"),
                       (["--out", str(tmp_path / "page.png")], "ending in .html")):
        full = ["replay", str(missing), "--out", str(tmp_path / "o")] + argv
        assert main(full) == 2
        assert says in capsys.readouterr().err


def test_without_plotly_one_error_names_what_to_install(saved, tmp_path, monkeypatch, capsys):
    from diagrams.cli import main

    monkeypatch.setitem(sys.modules, "plotly", None)
    monkeypatch.setitem(sys.modules, "plotly.offline", None)
    with pytest.raises(PlotlyNotFoundError, match=r"pip install plotly"):
        write_replay(saved, tmp_path / "o")
    assert main(["replay", str(saved), "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pip install plotly" in err[0]
    assert not (tmp_path / "o" / "replay.html").exists()


def test_run_replay_writes_the_page_into_the_runs_folder(saved, tmp_path, monkeypatch, capsys):
    """``smcosim run --replay``: after the run's folder is complete, ``replay.html`` in it (the
    case's runner is stood in for by one that writes the short run's results)."""
    from diagrams import cli
    from diagrams.cli import run

    def runner(out, **_):
        (out / "results.npz").write_bytes(saved.read_bytes())
        return f"ran into {out}\n"

    monkeypatch.setattr(run, "case_runner", lambda name: runner)
    out = tmp_path / "out"
    assert cli.main(["run", "--out", str(out), "--replay", "--no-progress"]) == 0
    assert capsys.readouterr().out == f"ran into {out}\nwrote {out / 'replay.html'}\n"
    frames = read_page_data(out / "replay.html")["frames"]
    assert len(frames["t"]) == int(np.floor(T_SHORT * 30 + 1e-9)) + 1
