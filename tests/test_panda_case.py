"""The Panda case (docs/panda.md): one full run shared by every test of this module.

The run is analysed, summarised and plotted by the Section 7 code; these tests check what is
new with the Panda: it completes, the claims come from the same function, the 3-D null-space
basis logged at every tick is orthonormal, in null(J) and moves only as J does, the initial
configuration and the limits are what the docs say, and the gains clear the u+ bounds.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from diagrams.cases.panda import PandaParams, panda, run_panda
from diagrams.fig1.analysis import SIGNALS, held
from diagrams.fig1.claims import claims


@pytest.fixture(scope="module")
def case():
    return run_panda(progress=False)


def test_the_panda_case_completes(case):
    lam = case.results["lam.lam"][:, 0]
    assert case.summary["finished"] and lam[-1] >= 2 * math.pi
    assert case.model.task.n == 6 and case.model.task.m == 3  # n − m = 3
    assert case.model.task.chain.n == 7
    assert np.abs(case.results["robot.q"][:, 6]).max() < 1e-12  # joint 7 held (q̇_d7 = 0)


def test_claims_are_the_section7_claims_evaluated_on_the_panda(case):
    again = claims(case, case.numbers())
    assert [c["claim"] for c in again] == [c["claim"] for c in case.summary["claims"]]
    assert [c["holds"] for c in again] == [c["holds"] for c in case.summary["claims"]]
    assert len(again) == 13


def _jacobian_function(case) -> ca.Function:
    task = case.model.task
    return ca.Function("J", [task.q], [task.J])


def test_null_space_basis_at_every_tick(case):
    """B(q) of eq (5), as logged: orthonormal, in null(J), and no jump J does not explain.

    Between ticks the null space turns by at most ||ΔJ|| / σ_min(J) (first order), and the
    closest orthonormal basis moves by at most √2 times that; we allow 2x plus rounding.
    """
    res = case.results
    B = res[SIGNALS["B"]][:, :, :3]
    q = held(res, "q.y", res.time(SIGNALS["B"]))  # the sensed q the basis was made of
    Jf = _jacobian_function(case).map(len(q), "thread", 2)
    J = np.array(Jf(q.T)).reshape(3, len(q), 6).transpose(1, 0, 2)
    orth = np.abs(np.einsum("nki,nkj->nij", B, B) - np.eye(3)).max()
    null = np.abs(np.einsum("nij,njk->nik", J, B)).max()
    assert orth < 1e-12 and null < 1e-12, (orth, null)
    smin = np.linalg.svd(J, compute_uv=False)[:, -1]
    dB = np.linalg.norm(np.diff(B, axis=0), axis=(1, 2))
    dJ = np.linalg.norm(np.diff(J, axis=0), axis=(1, 2))
    allowed = 2.0 * dJ / smin[1:] + 1e-12
    assert (dB <= allowed).all(), float((dB / allowed).max())
    assert dB.max() > 0  # the basis does move along the run


def test_initial_configuration_and_limits_are_the_documented_ones(case):
    p = case.model.params
    task = case.model.task
    f = ca.Function("f", [task.q], [task.p, task.beta])
    p0, beta0 = (np.array(v).ravel() for v in f(p.q0))
    flower_eq40 = np.array([0.7818, -0.1501, 0.0266])  # eq (40) at lambda = 0
    target = flower_eq40 + np.array(p.shift) - np.array(p.e_p0)
    np.testing.assert_allclose(p0, target, atol=1e-9)
    assert abs(beta0[0]) < 1e-9
    lim = panda().qlim[:6]
    np.testing.assert_array_equal(p.q_mid, lim.mean(axis=1))
    np.testing.assert_array_equal(p.dq_max, lim[:, 1] - lim[:, 0])
    np.testing.assert_array_equal(p.qdot_max, panda().qd_max[:6])
    assert isinstance(p, PandaParams)


def test_gains_clear_the_u_plus_bounds_with_margin(case):
    """u_SMp and u_SMb above the largest amplitude bound of eqs (22)-(23), (30)-(31) met on
    the run (docs/panda.md: 10% over the PCA's, 5% over the RRS's at least)."""
    res, p = case.results, case.model.params
    pc, rr = res[SIGNALS["bound_pc"]][:, 0], res[SIGNALS["bound_rr"]][:, 0]
    assert p.u_SMp >= 1.1 * np.nanmax(pc)
    assert p.u_SMb >= 1.05 * np.nanmax(rr)
    for key in ("pca", "rrs"):
        rep = case.summary["u_plus"][key]
        assert rep["min_margin"] > 0 and rep["intervals_below"] == [], rep
        assert rep["transversality_failures"] == []


def test_the_compiled_panda_reports_the_interpreted_exact_bound(case):
    """summary.json's ``u_plus.<law>.exact`` of the compiled run (the fixture, mode auto)
    equals the interpreted run's, to the tolerances of tests/helpers/summary_tolerance.py."""
    from helpers.summary_tolerance import assert_same_summary

    interpreted = run_panda(progress=False, mode="interpreted")
    assert case.results.metadata["mode"] == "compiled"
    assert interpreted.results.metadata["mode"] == "interpreted"
    for law in ("pca", "rrs"):
        e_c = case.summary["u_plus"][law]["exact"]
        assert_same_summary(e_c, interpreted.summary["u_plus"][law]["exact"])
        assert e_c["unavailable"] == [] and e_c["max_bound"] > 0
        np.testing.assert_allclose(case.results[f"{law}.law.exact_bound"],
                                   interpreted.results[f"{law}.law.exact_bound"],
                                   rtol=1e-9, atol=1e-12)


def test_figures_draw_the_panda_end_points(case):
    from diagrams.fig1.figures import _static, _twins, fig5, fig10

    ends = case.endpoints
    assert ends.shape[1:] == (3, 7)
    assert _static(ends) == [0] and _twins(ends) == {}  # p1 on joint 1's axis; no twins
    lines = fig10(case).axes[0].get_lines()
    drawn = [ln for ln in lines if ln.get_label().startswith("$p_")]
    assert len(drawn) == 6  # p2..p7
    for ln, i in zip(drawn, range(1, 7), strict=True):
        np.testing.assert_array_equal(ln.get_xdata(), ends[:, 0, i])
    robot = [ln for ln in fig5(case).axes[0].get_lines() if "robot links" in ln.get_label()]
    np.testing.assert_array_equal(robot[0].get_data_3d()[1], ends[0, 1])


def test_fig12c_draws_each_panda_joints_own_speed_limit(case):
    from diagrams.fig1.figures import fig12

    c = fig12(case).axes[2]
    qmax, qd = case.qdot_max, case.signals["qd"]
    assert sorted(set(qmax)) == [2.175, 2.61]  # the URDF limits of the six task joints
    labels = {ln.get_label(): ln for ln in c.get_lines()}
    for name, value in ((r"1-4", 2.175), (r"5-6", 2.61)):
        line = labels[rf"$\pm\dot q_{{max}}$ = {value:g} rad/s: joints {name}"]
        assert line.get_ydata()[0] == value
    assert {round(ln.get_ydata()[0], 3) for ln in c.get_lines() if len(ln.get_xdata()) == 2
            } == {-2.61, -2.175, 2.175, 2.61}
    over = {k for k in labels if k.endswith("above its own limit")}
    exceeding = np.flatnonzero((np.abs(qd) > qmax).any(axis=0))
    assert over == {rf"$\dot q_{j + 1}$ above its own limit" for j in exceeding}


def test_cli_runs_the_panda_case(case, tmp_path):
    from diagrams.cli import main

    assert main(["run", "--case", "panda", "--out", str(tmp_path), "--no-progress"]) == 0
    written = json.loads((tmp_path / "summary.json").read_text())
    assert [c["holds"] for c in written["claims"]] == [c["holds"] for c in
                                                       case.summary["claims"]]
    assert written["t_finish"] == case.summary["t_finish"]
    assert sorted(f.name for f in tmp_path.glob("fig*.png")) == [
        f"fig{k:02d}.png" for k in range(5, 13)]


def test_docs_claims_table_is_this_run(case):
    """docs/panda.md's claims table: one row per claim, in order, with this run's verdict."""
    text = (Path(__file__).resolve().parents[1] / "docs" / "panda.md").read_text()
    table = text.split("## The claims, measured on the Panda run", 1)[1].split("\n## ", 1)[0]
    rows = [ln.split("|")[1:-1] for ln in table.splitlines() if ln.startswith("| ")]
    rows = [[c.strip() for c in r] for r in rows[1:]]  # drop the header
    ours = case.summary["claims"]
    assert len(rows) == len(ours)
    for row, c in zip(rows, ours, strict=True):
        assert row[0] == c["figure"]
        assert row[2] == ("yes" if c["holds"] else "no"), (row, c["claim"])
    assert f"t = {case.summary['t_finish']}" in text
