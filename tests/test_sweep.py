"""The sweep machinery (diagrams.sweep): specs and seeds, failures, resuming, and real Dask
clusters (a LocalCluster, and a `dask scheduler` with two `dask worker` processes)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from helpers.processes import sigint_default

from diagrams.sweep import SpecError, SweepProgress, SweepSpec, read_table, run_sweep
from diagrams.sweep.demo import PDLoop

ROOT = Path(__file__).resolve().parents[1]
VOLATILE = ["wall_s", "cpu_s", "worker", "traceback"]  # where and how fast, not what


def demo_spec(**kw) -> SweepSpec:
    base = dict(target="diagrams.sweep.demo:PDLoop", fixed={"t_end": 0.6},
                grid={"kp": [-5.0, 10.0, 40.0], "kd": [2.0, 8.0]}, samples=2,
                distributions={"noise": {"dist": "uniform", "low": 0.0, "high": 0.01}},
                metrics=["pd.max_error_late", "pd.final_error"],
                metric_functions={"overshoot": "diagrams.sweep.demo:overshoot"})
    base.update(kw)
    return SweepSpec(**base)


def stable(df: pd.DataFrame) -> pd.DataFrame:
    return df.drop(columns=[c for c in VOLATILE if c in df]).reset_index(drop=True)


@pytest.fixture(scope="module")
def serial_table(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    rep = run_sweep(demo_spec(), out, workers=0, progress=False)
    return rep, read_table(out)


# ------------------------------------------------------------------------------ the spec
def test_grid_is_the_full_factorial_times_the_samples():
    pts = demo_spec().points()
    assert len(pts) == 3 * 2 * 2
    assert {(p.params["kp"], p.params["kd"]) for p in pts} == {
        (kp, kd) for kp in (-5.0, 10.0, 40.0) for kd in (2.0, 8.0)}
    assert len({p.seed for p in pts}) == len(pts) and len({p.key for p in pts}) == len(pts)


def test_each_point_is_reproducible_from_its_seed_alone():
    spec = demo_spec()
    for p in spec.points():
        assert spec.draw(p.seed) == {"noise": p.params["noise"]}
    expect = np.random.SeedSequence(0).spawn(12)[5].generate_state(1, np.uint64)[0] >> 1
    assert spec.points()[5].seed == int(expect)
    assert [p.seed for p in demo_spec(seed=1).points()] != [p.seed for p in spec.points()]


def test_latin_hypercube_puts_one_sample_in_every_stratum():
    spec = SweepSpec("diagrams.sweep.demo:PDLoop", lhs={"kp": [10.0, 50.0], "kd": [0.0, 4.0]},
                     samples=8)
    pts = spec.points()
    kp = np.array([p.params["kp"] for p in pts])
    kd = np.array([p.params["kd"] for p in pts])
    assert sorted(np.floor((kp - 10.0) / 5.0).astype(int)) == list(range(8))
    assert sorted(np.floor(kd / 0.5).astype(int)) == list(range(8))


@pytest.mark.parametrize("bad, names", [
    (dict(grid={"kp": []}), "grid 'kp'"),
    (dict(lhs={"kp": [2.0, 1.0]}), "lhs 'kp'"),
    (dict(distributions={"noise": {"dist": "cauchy"}}), "distribution 'noise'"),
    (dict(distributions={"noise": {"dist": "normal", "loc": 0}}), "distribution 'noise'"),
    (dict(samples=0), "'samples'"),
    (dict(grid={"seed": [1]}), "'seed'"),
])
def test_bad_spec_entries_are_named(bad, names):
    with pytest.raises(SpecError, match=names):
        demo_spec(**bad).validate()


def test_toml_spec_and_unknown_keys(tmp_path):
    good = tmp_path / "s.toml"
    good.write_text('target = "diagrams.sweep.demo:PDLoop"\nmetrics = ["pd.final_error"]\n'
                    '[grid]\nkp = [1.0, 2.0]\n')
    assert [p.params for p in SweepSpec.from_toml(good).points()] == [{"kp": 1.0},
                                                                     {"kp": 2.0}]
    bad = tmp_path / "b.toml"
    bad.write_text('target = "x:y"\ngird = 1\n')
    with pytest.raises(SpecError, match=r"b.toml: unknown key\(s\) \['gird'\]"):
        SweepSpec.from_toml(bad)


# ------------------------------------------------------------------------------ serial runs
def test_failed_points_are_recorded_and_the_rest_complete(serial_table):
    rep, df = serial_table
    assert (rep.points, rep.ran, rep.failed) == (12, 12, 4)
    failed = df[df.status == "failed"]
    assert (failed.kp == -5.0).all() and len(failed) == 4
    assert failed.error.str.contains("ParameterError: PDLoop: parameter 'kp'").all()
    assert failed.traceback.str.contains("raise ParameterError").all()
    assert failed["pd.final_error"].isna().all()
    ok = df[df.status == "ok"]
    assert len(ok) == 8 and ok["pd.final_error"].notna().all()


def test_metrics_are_those_of_the_run_itself(serial_table):
    _, df = serial_table
    row = df[(df.status == "ok")].iloc[3]
    res = PDLoop(t_end=0.6)({"kp": row.kp, "kd": row.kd, "noise": row.noise}, int(row.seed))
    assert row["pd.max_error_late"] == res.summary["pd"]["max_error_late"]
    assert row["pd.final_error"] == res.summary["pd"]["final_error"]
    assert row["overshoot"] == res.summary["pd"]["peak"] - 1.0
    assert set(df.columns) >= {"point", "key", "seed", "kp", "kd", "noise", "status", "error",
                               "wall_s", "cpu_s", "worker"}


def test_unknown_metric_fails_the_point_with_its_name(tmp_path):
    rep = run_sweep(demo_spec(grid={"kp": [10.0]}, samples=1, metrics=["pd.nope"]),
                    tmp_path, workers=0, progress=False)
    df = read_table(tmp_path)
    assert rep.failed == 1 and "metric 'pd.nope'" in df.error[0]


def test_progress_bar_shows_done_failed_rate_and_eta(capsys):
    bar = SweepProgress(4, enabled=True)
    bar.update(True)
    bar.update(False)
    bar.close()
    err = capsys.readouterr().err
    assert "2/4 points, 1 failed" in err and "/s, ETA" in err


def test_rerun_skips_done_points_and_retry_failed_reruns_failures(tmp_path, serial_table):
    spec = demo_spec()
    run_sweep(spec, tmp_path, workers=0, progress=False)
    again = run_sweep(spec, tmp_path, workers=0, progress=False)
    assert (again.ran, again.skipped) == (0, 12)
    retry = run_sweep(spec, tmp_path, workers=0, progress=False, retry_failed=True)
    assert (retry.ran, retry.failed) == (4, 4)
    assert len(read_table(tmp_path)) == 12


def test_interrupted_sweep_resumes_without_redoing_finished_points(tmp_path):
    """A real SIGINT to a running `smcosim sweep`; the rerun runs only what is missing."""
    spec = tmp_path / "spec.toml"
    spec.write_text('target = "diagrams.sweep.demo:PDLoop"\nmetrics = ["pd.final_error"]\n'
                    'samples = 150\n[fixed]\nt_end = 0.4\n'
                    '[lhs]\nkp = [5.0, 50.0]\nkd = [1.0, 9.0]\n')
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "diagrams.cli", "sweep", str(spec), "--out",
                             str(out), "--workers", "0", "--no-progress"], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=sigint_default)
    deadline = time.monotonic() + 120
    while not list((out / "rows").glob("part-*.parquet")) and time.monotonic() < deadline:
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted" in err and str(out) in err
    before = read_table(out)
    assert 0 < len(before) < 150 and (before.status == "ok").all()
    rep = run_sweep(SweepSpec.from_toml(spec), out, workers=0, progress=False)
    assert (rep.skipped, rep.ran) == (len(before), 150 - len(before))
    after = read_table(out)
    assert len(after) == 150 and after.point.tolist() == list(range(150))
    kept = after.set_index("key").loc[before.key, "wall_s"].to_numpy()
    np.testing.assert_array_equal(kept, before.wall_s.to_numpy())  # not run again


# ------------------------------------------------------------------------------ on Dask
def test_local_cluster_sweep_gives_the_serial_table(tmp_path, serial_table):
    _, serial = serial_table
    rep = run_sweep(demo_spec(), tmp_path, workers=2, progress=False)
    assert rep.where == "LocalCluster(2 processes)" and rep.failed == 4
    df = read_table(tmp_path)
    pd.testing.assert_frame_equal(stable(df), stable(serial))
    assert df.worker.str.startswith("tcp://127.0.0.1:").all()


def test_scheduler_with_two_dask_workers_gives_the_serial_table(tmp_path, serial_table):
    """`dask scheduler` + two `dask worker` on the loopback, the sweep sent by --scheduler."""
    _, serial = serial_table
    sched_file = tmp_path / "scheduler.json"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    common = ["--no-dashboard"]
    procs = [subprocess.Popen([sys.executable, "-m", "dask", "scheduler", "--host", "127.0.0.1",
                               "--port", "0", "--scheduler-file", str(sched_file), *common],
                              cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)]
    try:
        deadline = time.monotonic() + 60
        while not sched_file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        for k in range(2):
            procs.append(subprocess.Popen(
                [sys.executable, "-m", "dask", "worker", address, "--nthreads", "1", "--no-nanny",
                 "--name", f"w{k}", "--host", "127.0.0.1", "--local-directory",
                 str(tmp_path / f"w{k}"), *common],
                cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        from distributed import Client

        with Client(address, timeout="60s") as c:
            c.wait_for_workers(2, timeout=120)
        spec = tmp_path / "spec.toml"
        spec.write_text(
            'target = "diagrams.sweep.demo:PDLoop"\n'
            'metrics = ["pd.max_error_late", "pd.final_error"]\nsamples = 2\n'
            '[metric_functions]\novershoot = "diagrams.sweep.demo:overshoot"\n'
            '[fixed]\nt_end = 0.6\n[grid]\nkp = [-5.0, 10.0, 40.0]\nkd = [2.0, 8.0]\n'
            '[distributions.noise]\ndist = "uniform"\nlow = 0.0\nhigh = 0.01\n')
        from diagrams.cli import main

        out = tmp_path / "out"
        assert main(["sweep", str(spec), "--out", str(out), "--scheduler", address,
                     "--no-progress"]) == 1  # 1: some points failed (kp = -5)
        df = read_table(out)
        pd.testing.assert_frame_equal(stable(df), stable(serial))
        assert df.worker.str.startswith("tcp://127.0.0.1:").all()
        assert address not in set(df.worker)  # run by the workers, not the scheduler
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
