"""The Section 7 case study's summary (summary.json) against the raw logged signals.

The case study runs once per test session (`run_case_study` caches the default run). Every
number the summary reports is recomputed here from the logged signals, with the robot's
geometry recomputed by an independent NumPy standard-DH forward kinematics (RTB 7.1 puma560
table), and each Section 7.4 claim's ``holds`` is checked against those recomputed numbers.
The tests assert that our *measurement* is right, not that the paper's claims hold.
"""

from __future__ import annotations

import itertools
import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from helpers.numpy_puma import dh_pdot, dh_points
from helpers.summary_tolerance import assert_same_summary

from diagrams.cases.section7.case_study import run_case_study

TOL = 1e-3  # the summary's "fulfilled" band (FULFILLED_TOL)


def runs(t: np.ndarray, flag: np.ndarray, dt: float) -> list[list[float]]:
    """Maximal runs of ``flag`` as [t_first, t_last + dt]."""
    idx = np.flatnonzero(flag)
    if idx.size == 0:
        return []
    cut = np.flatnonzero(np.diff(idx) > 1)
    starts = np.concatenate([[idx[0]], idx[cut + 1]])
    ends = np.concatenate([idx[cut], [idx[-1]]])
    return [[float(t[a]), float(t[b]) + dt] for a, b in zip(starts, ends, strict=True)]


def same_intervals(got: list, want: list) -> None:
    g, w = np.asarray(got, float).reshape(-1, 2), np.asarray(want, float).reshape(-1, 2)
    assert g.shape == w.shape
    np.testing.assert_allclose(g, w, rtol=0, atol=1e-9)


@pytest.fixture(scope="module")
def case():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the RRS u+ BoundWarning is part of what we measure
        return run_case_study(progress=False)


@pytest.fixture(scope="module")
def raw(case):
    """Quantities recomputed from the raw logs with the NumPy DH model."""
    res, prm = case.results, case.model.params
    t = res.time("robot.q")
    q, qd = res["robot.q"][:, :5], res["robot.qd"][:, :5]
    ends, p, z6 = dh_points(q)
    p_star = res["pca.add.y"]
    assert len(p_star) == len(t)
    e = np.linalg.norm(p_star - p, axis=1)
    below_cm, below_mm = np.flatnonzero(e < 0.01), np.flatnonzero(e < 0.001)
    t1cm = float(t[below_cm[0]]) if below_cm.size else None
    t1mm = float(t[below_mm[0]]) if below_mm.size else None
    qn = (q - np.asarray(prm.q_mid)) / (np.asarray(prm.dq_max) / 2)
    sig_rrs = np.column_stack([ends[:, 1, :] - prm.y_e, -(ends[:, 1, :] - prm.y_f),
                               np.abs(qn) - 1, np.arccos(np.clip(z6[:, 0], -1, 1))
                               - prm.beta_max])
    return {
        "t": t, "q": q, "qd": qd, "ends": ends, "p": p, "z6": z6, "p_star": p_star, "e": e,
        "t1cm": t1cm, "t1mm": t1mm, "q_norm": qn, "sigma_rrs": sig_rrs,
        "speed_ratio": np.linalg.norm(dh_pdot(q, qd), axis=1) / prm.pdot_max,
        "after": t >= (t1mm if t1mm is not None else np.inf),
        "before": t < (t1cm if t1cm is not None else np.inf),
    }


def test_dh_oracle_matches_the_casadi_task(case, raw):
    """Our independent DH reproduces the derived signals, and p(q(0)) of Section 7.3 (xiii)
    (p_ref(0) − e_p(0) = [0.7318, −0.2501, 0.0766] m)."""
    s = case.signals
    assert np.abs(raw["ends"] - s["endpoints"]).max() < 1e-12
    assert np.abs(raw["p"] - s["p"]).max() < 1e-12
    assert np.abs(np.arccos(raw["z6"][:, 0]) - s["beta"]).max() < 2e-6  # beta_eps smoothing
    assert np.abs(raw["speed_ratio"] - s["speed_ratio"]).max() < 1e-6
    assert np.allclose(raw["p"][0], [0.7318, -0.2501, 0.0766], atol=5e-4)


# ----------------------------------------------------------------------------- summary.json
@pytest.fixture(scope="module")
def cli_out(case, tmp_path_factory):
    """`smcosim run --out DIR` (reuses the cached run) and its summary.json."""
    from diagrams.cli import main

    out = tmp_path_factory.mktemp("run")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main(["run", "--out", str(out), "--no-progress"]) == 0
    return out, json.loads((out / "summary.json").read_text())


def test_cli_writes_figures_results_and_summary(cli_out):
    out, _ = cli_out
    for n in range(5, 13):
        png = out / f"fig{n:02d}.png"
        assert png.stat().st_size > 20_000, png
    assert (out / "results.npz").stat().st_size > 1_000_000


#: summary.json of `smcosim run` with the smooth Coulomb law (docs/choices.md, "Friction at
#: rest"), regenerated from that run when the law became the default.
REFERENCE = Path(__file__).parent / "data" / "section7_summary.json"
#: summary.json of `smcosim run` on main before the issue-9 redesign (commit 1fb4c89), with the
#: exact Coulomb step: the same run but for the torques of joints 3, 4 and 6.
PRE_REDESIGN = Path(__file__).parent / "data" / "section7_summary_pre_redesign.json"
#: What the smooth Coulomb law changed: the torque peaks (joint 6 held at rest, joints 3 and
#: 4 near a zero crossing of their speed); nothing else moved by more than 1e-9.
FRICTION_LAW_CHANGED = ("torque_peak", "torque_peak_after")


def _without_wall_time(summary: dict) -> dict:
    out = dict(summary)
    assert out.pop("wall_s_simulation") > 0  # measured wall time: differs from run to run
    assert out.pop("mode", "compiled") in ("compiled", "interpreted")  # which simulator ran
    return out


def _without_exact(summary: dict) -> dict:
    """Added since the pre-redesign reference (issue 18): the exact bound's entry of each
    law's u_plus (in REFERENCE; checked against the logs in test_exact_bound_summary)."""
    out = dict(summary)
    out["u_plus"] = {k: {kk: vv for kk, vv in v.items() if kk != "exact"}
                     for k, v in out["u_plus"].items()}
    return out


def test_summary_equals_the_reference(cli_out):
    """Every number of summary.json against the reference, to the tolerances of
    tests/helpers/summary_tolerance.py (tick counts equal, times to the tick, values to 1e-9)."""
    _, s = cli_out
    assert_same_summary(_without_wall_time(s), _without_wall_time(json.loads(
        REFERENCE.read_text())))


def test_summary_equals_the_pre_redesign_run_but_for_the_friction_law(cli_out):
    """The redesign changed no number, the Coulomb law only the torque peaks: the summary of
    1fb4c89 holds for everything else; its torques differ where the law says."""
    _, s = cli_out
    got, want = _without_exact(_without_wall_time(s)), _without_wall_time(json.loads(
        PRE_REDESIGN.read_text()))
    for key in FRICTION_LAW_CHANGED:
        g, w = got.pop(key), want.pop(key)
        assert len(g) == len(w) == 6
        assert abs(g[5]) < 0.01 < 0.8 < w[5]  # joint 6 at rest: no Coulomb torque of 0.80 N m
        assert_same_summary([g[0], g[1], g[4]], [w[0], w[1], w[4]])
    assert_same_summary(got, want)


def test_summary_structure(cli_out, case):
    _, s = cli_out
    names = case.model.rrs_constraints.names
    for key in ("t_finish", "steps", "initial_error", "tracking_error_after", "pca", "rrs",
                "saa", "torque_peak", "torque_peak_after", "u_plus",
                "claims"):
        assert key in s, key
    assert isinstance(s["t_finish"], float) and isinstance(s["steps"], int)
    assert set(s["initial_error"]) >= {"t_below_1cm", "t_below_1mm",
                                       "lambda_dot_max_before_1cm"}
    assert set(s["tracking_error_after"]) >= {"max", "rms"}
    assert set(s["pca"]) == {"a", "b", "c", "d"}
    for v in s["pca"].values():
        assert set(v) >= {"active_intervals", "max_violation_p_ref_star", "max_violation_p"}
    assert set(s["rrs"]) == set(names) | {"simultaneous"} and len(names) == 18
    for v in (v for k, v in s["rrs"].items() if k != "simultaneous"):
        assert set(v) >= {"active_intervals", "max_violation"}
    assert set(s["saa"]) >= {"max_workspace_speed_ratio_after", "max_joint_speed_after"}
    assert len(s["torque_peak"]) == 6 and len(s["torque_peak_after"]) == 6
    for k in ("pca", "rrs"):
        assert set(s["u_plus"][k]) >= {"min_margin", "intervals_below"}
    assert s["claims"] and all(set(c) >= {"claim", "holds", "numbers"} for c in s["claims"])
    assert all(isinstance(c["holds"], bool) for c in s["claims"])
    # The JSON round trip keeps the in-memory summary.
    assert s["t_finish"] == case.summary["t_finish"]
    assert [c["holds"] for c in s["claims"]] == [c["holds"] for c in case.summary["claims"]]


# ----------------------------------------------------------------------------- the numbers
def test_run_length_and_stop(case):
    res, s = case.results, case.summary
    lam = res["lam.lam"][:, 0]
    assert s["steps"] == len(lam) == res.metadata["ticks"]
    assert lam[-1] >= 2 * math.pi > lam[-2]
    assert s["t_finish"] == pytest.approx(res.time("lam.lam")[-1], abs=1e-12)
    assert s["finished"] is True


def test_initial_error_and_tracking(case, raw):
    s = case.summary
    ie = s["initial_error"]
    assert ie["e_p0"] == pytest.approx(raw["e"][0], abs=1e-12)
    assert ie["t_below_1cm"] == pytest.approx(raw["t1cm"], abs=1e-12)
    assert ie["t_below_1mm"] == pytest.approx(raw["t1mm"], abs=1e-12)
    lam = case.results["saa.scale.y"][:, 0]
    assert ie["lambda_dot_max_before_1cm"] == pytest.approx(lam[raw["before"]].max(), abs=1e-12)
    e_after = raw["e"][raw["after"]]
    assert s["tracking_error_after"]["max"] == pytest.approx(e_after.max(), abs=1e-12)
    assert s["tracking_error_after"]["rms"] == pytest.approx(
        np.sqrt(np.mean(e_after**2)), abs=1e-12)


def test_pca_intervals_and_violations(case, raw):
    res, prm = case.results, case.model.params
    t, phi = res.time("pca.law.phi"), res["pca.law.phi"]
    y, z = raw["p_star"][:, 1], raw["p_star"][:, 2]
    star = [y - prm.y_a, prm.y_b - y, z - prm.z_c, prm.z_d - z]
    py, pz = raw["p"][:, 1], raw["p"][:, 2]
    at_p = [py - prm.y_a, prm.y_b - py, pz - prm.z_c, prm.z_d - pz]
    for i, name in enumerate("abcd"):
        rep = case.summary["pca"][name]
        same_intervals(rep["active_intervals"], runs(t, phi[:, i] >= 0, prm.T_s))
        assert rep["max_violation_p_ref_star"] == pytest.approx(max(star[i].max(), 0), abs=1e-12)
        assert rep["max_violation_p"] == pytest.approx(max(at_p[i].max(), 0), abs=1e-12)


def test_rrs_intervals_violations_and_pairs(case, raw):
    res, prm = case.results, case.model.params
    names = case.model.rrs_constraints.names
    t, act = res.time("rrs.law.phi"), res["rrs.law.phi"] >= 0
    for i, name in enumerate(names):
        rep = case.summary["rrs"][name]
        same_intervals(rep["active_intervals"], runs(t, act[:, i], prm.T_s))
        assert rep["max_violation"] == pytest.approx(max(raw["sigma_rrs"][:, i].max(), 0),
                                                     abs=2e-6)
    pairs = {f"{names[i]}+{names[j]}": (act[:, i] & act[:, j]).sum() * prm.T_s
             for i, j in itertools.combinations(range(len(names)), 2)
             if (act[:, i] & act[:, j]).any()}
    assert case.summary["rrs"]["simultaneous"] == pytest.approx(pairs, abs=1e-9)


def test_saa_and_torque_numbers(case, raw):
    s, res = case.summary, case.results
    after, before = raw["after"], raw["before"]
    assert s["saa"]["max_workspace_speed_ratio_after"] == pytest.approx(
        raw["speed_ratio"][after].max(), abs=1e-6)
    assert s["saa"]["max_joint_speed_after"] == pytest.approx(
        np.abs(raw["qd"][after]).max(axis=0), abs=1e-12)
    assert s["saa"]["max_workspace_speed_ratio_before_1cm"] == pytest.approx(
        raw["speed_ratio"][before].max(), abs=1e-6)
    tau = res["jc.tau"]
    assert np.isfinite(tau).all()
    assert s["torque_peak"] == pytest.approx(np.abs(tau).max(axis=0), abs=1e-12)
    assert s["torque_peak_after"] == pytest.approx(np.abs(tau[after]).max(axis=0), abs=1e-12)


@pytest.mark.parametrize("law,amp", [("pca", "u_SMp"), ("rrs", "u_SMb")])
def test_u_plus_margins(case, law, amp):
    """min_margin = amplitude − largest amplitude bound over active, transversal ticks; the
    intervals below the bound cover exactly the ticks where the bound exceeds the amplitude."""
    res, prm = case.results, case.model.params
    a = float(getattr(prm, amp))
    t = res.time(f"{law}.law.phi")
    active = (res[f"{law}.law.phi"] >= 0).any(axis=1)
    trans = res[f"{law}.law.transversal"][:, 0] > 0.5
    bound = res[f"{law}.law.bound"][:, 0]
    rec = active & trans
    rep = case.summary["u_plus"][law]
    assert rep["min_margin"] == pytest.approx(a - bound[rec].max(), abs=1e-9)
    below = rec & (a - bound <= 0)
    covered = np.zeros(len(t), dtype=bool)
    for t0, t1, m in rep["intervals_below"]:
        sel = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
        assert below[sel & active].all()
        assert m == pytest.approx((a - bound[sel & rec]).min(), abs=1e-9)
        covered |= sel
    assert not (below & ~covered).any()
    names = case.model.rrs_constraints.names if law == "rrs" else ("a", "b", "c", "d")
    phi = res[f"{law}.law.phi"]
    for fail in rep["transversality_failures"]:
        sel = (t >= fail["t0"] - 1e-9) & (t <= fail["t1"] + 1e-9) & active
        assert not trans[sel].any()
        act_names = {names[j] for j in np.flatnonzero((phi[sel] >= 0).any(axis=0))}
        assert set(fail["names"]) <= act_names


# ----------------------------------------------------------------------------- the claims
# Each claim of the summary against its own independent computation: φ_PC of eq (17) from
# the logged p*_ref with the plane formulas of eqs (32)-(35); geometry from the NumPy DH
# oracle (`raw`); switching signals from the raw desired velocities of eqs (11)-(12).
def claim(case, text: str) -> dict:
    found = [c for c in case.summary["claims"] if text in c["claim"]]
    assert len(found) == 1, text
    return found[0]


def test_thirteen_claims_in_the_papers_order(case):
    figs = [c["figure"] for c in case.summary["claims"]]
    assert figs == ["7", "7-8", "7", "9", "9", "9", "10", "11", "11", "12", "12", "12", "case"]


def phi_pc_from_p_star(case) -> np.ndarray:
    """φ_PC,a..d = σ + K ∇σ·ṗ*, eq (17), at the p*_ref and ṗ*_ref the law saw (previous tick)."""
    prm, ps = case.model.params, case.results["pca.add.y"]
    prev = np.vstack([ps[:1], ps[:-1]])
    rate = np.vstack([np.zeros((2, 3)), np.diff(ps, axis=0)[:-1] / prm.T_s])
    y, z, yd, zd = prev[:, 1], prev[:, 2], rate[:, 1], rate[:, 2]
    k = prm.K_PC
    return np.column_stack([y - prm.y_a + k * yd, prm.y_b - y - k * yd,
                            z - prm.z_c + k * zd, prm.z_d - z - k * zd])


def test_phi_pc_recomputed_from_p_star_is_the_logged_one(case):
    np.testing.assert_allclose(phi_pc_from_p_star(case), case.results["pca.law.phi"],
                               rtol=0, atol=1e-12)


def test_claims_of_fig7_8(case, raw):
    prm, act = case.model.params, phi_pc_from_p_star(case) >= 0
    active = [n for n, col in zip("abcd", act.T, strict=True) if col.any()]
    c = claim(case, "all four workspace constraints")
    assert c["numbers"]["active"] == active and c["holds"] == (len(active) == 4)
    y, z = raw["p_star"][:, 1], raw["p_star"][:, 2]
    worst = [max(float(v.max()), 0.0) for v in (y - prm.y_a, prm.y_b - y, z - prm.z_c,
                                                 prm.z_d - z)]
    c = claim(case, "keeps p*_ref within")
    assert list(c["numbers"]["max_violation_p_ref_star"].values()) == pytest.approx(worst,
                                                                                   abs=1e-12)
    assert c["holds"] == (max(worst) <= TOL)
    f = np.linalg.norm(case.results["pca.filt.y"], axis=1)
    on = act.any(axis=1)
    c = claim(case, "f_PC is non-zero")
    assert c["holds"] == bool((f[on] > 0).all() and (f[: np.argmax(on)] == 0).all())
    assert c["numbers"]["ticks_active"] == int(on.sum())
    assert c["numbers"]["min_norm_f_pc_when_active"] == pytest.approx(f[on].min(), rel=1e-12)


def test_claims_of_fig9_10(case, raw):
    res = case.results
    names = case.model.rrs_constraints.names
    act = res["rrs.law.phi"] >= 0
    active = [n for n, col in zip(names, act.T, strict=True) if col.any()]
    c = claim(case, "four different RRS")
    assert c["numbers"] == {"active": active, "count": len(active)}
    assert c["holds"] == (len(active) == 4)
    pairs = {f"{names[i]}+{names[j]}" for i, j in itertools.combinations(range(len(names)), 2)
             if (act[:, i] & act[:, j]).any()}
    c = claim(case, "simultaneously active")
    assert set(c["numbers"]["pairs"]) == pairs and c["holds"] == bool(pairs)
    f = np.linalg.norm(res["rrs.filt.y"], axis=1)
    on = act.any(axis=1)
    c = claim(case, "f_RR is non-zero")
    assert c["holds"] == bool((f[on] > 0).all() and (f[: np.argmax(on)] == 0).all())
    assert c["numbers"]["ticks_active"] == int(on.sum())
    worst = np.maximum(raw["sigma_rrs"].max(axis=0), 0)  # DH oracle, exact arccos angle
    c = claim(case, "RRS constraints are fulfilled")
    assert c["holds"] == (worst.max() <= TOL)
    got = c["numbers"]["max_violation"]  # the violated ones (the oracle's angle: ±2e-6 rad)
    assert {n for n, v in zip(names, worst, strict=True) if v > 2e-6} <= set(got)
    for n, v in got.items():
        assert v == pytest.approx(worst[names.index(n)], abs=2e-6)


def test_claims_of_fig11(case, raw):
    res, prm = case.results, case.model.params
    lam_t, lam = res.time("saa.scale.y"), res["saa.scale.y"][:, 0]
    t_start = float(lam_t[np.flatnonzero(lam > 1e-3)[0]])
    e_start = float(np.interp(t_start, raw["t"], raw["e"]))
    c = claim(case, "lambda_dot is zero while")
    assert c["holds"] == bool(lam[raw["before"]].max() < 1e-3)
    assert c["numbers"]["t_lambda_dot_starts"] == pytest.approx(t_start, abs=1e-12)
    assert c["numbers"]["error_when_lambda_dot_starts"] == pytest.approx(e_start, abs=1e-9)
    assert c["numbers"]["kp_error_over_pdot_max"] == pytest.approx(
        e_start * prm.K_p / prm.pdot_max, rel=1e-9)
    # eqs (11)-(12) from the raw desired velocities, not the logged switching signals
    qmax = np.full(5, prm.qdot_max)
    free = (np.linalg.norm(res["kin.pd_dot"], axis=1) < prm.pdot_max) & \
        (np.abs(res["rrs.resolve.qd_d"]) < qmax).all(axis=1)
    settle = round(5 / prm.alpha_SA / prm.T_s)
    run = np.zeros(len(free), int)  # length of the unconstrained run ending at each tick
    for k in np.flatnonzero(free):
        run[k] = run[k - 1] + 1 if k else 1
    settled = run >= settle
    c = claim(case, "desired motion rate is achieved")
    assert c["numbers"]["ticks_unconstrained_settled"] == int(settled.sum())
    assert c["holds"] == bool(settled.any() and (lam[settled] >= 0.99 * prm.lam_dot_d).all())


def test_claims_of_fig12_and_the_task(case, raw):
    prm, after, before = case.model.params, raw["after"], raw["before"]
    qmax, lim = np.full(5, prm.qdot_max), 1.0 + 10 * TOL
    c = claim(case, "initial position error is made zero")
    assert c["holds"] == (raw["t1mm"] is not None)
    assert c["numbers"]["max_error_after"] == pytest.approx(raw["e"][after].max(), abs=1e-12)
    ratio, joints = raw["speed_ratio"][after].max(), np.abs(raw["qd"][after]).max(axis=0)
    c = claim(case, "within limits after the initial")
    assert c["holds"] == bool(ratio <= lim and (joints <= lim * qmax).all())
    assert c["numbers"]["max_joint_speed_after"] == pytest.approx(joints, abs=1e-12)
    ratio, joints = raw["speed_ratio"][before].max(), np.abs(raw["qd"][before]).max(axis=0)
    c = claim(case, "exceeded at the beginning")
    assert c["holds"] == bool(ratio > 1 or (joints > qmax).any())
    assert c["numbers"]["max_workspace_speed_ratio_before_1cm"] == pytest.approx(ratio, abs=1e-6)
    lam = case.results["lam.lam"][:, 0]
    c = claim(case, "task completes")
    assert c["holds"] == bool(lam[-1] >= 2 * math.pi)
    assert c["numbers"]["t_finish"] == pytest.approx(case.results.time("lam.lam")[-1], abs=1e-12)


@pytest.mark.parametrize("law,amp", [("pca", "u_SMp"), ("rrs", "u_SMb")])
def test_exact_bound_summary(case, law, amp):
    """``u_plus.<law>.exact`` against the logged exact bound and gain; for the RRS, the
    README's statements about the default run's warning."""
    res, prm = case.results, case.model.params
    a = float(getattr(prm, amp))
    active = (res[f"{law}.law.phi"] >= 0).any(axis=1)
    feasible = res[f"{law}.law.exact_feasible"][:, 0] > 0.5
    exact, paper = res[f"{law}.law.exact_bound"][:, 0], res[f"{law}.law.bound"][:, 0]
    trans = res[f"{law}.law.transversal"][:, 0] > 0.5
    rep = case.summary["u_plus"][law]["exact"]
    rec = active & feasible
    assert rep["ticks_below"] == int((rec & (exact > a)).sum())
    assert rep["max_bound"] == pytest.approx(exact[rec].max(), rel=1e-12)
    assert rep["min_margin"] == pytest.approx(a - exact[rec].max(), abs=1e-12)
    assert rep["undefined"] == [] and rec.sum() == active.sum()  # the LP is always feasible
    assert (exact[active & trans] <= paper[active & trans] * (1 + 1e-9)).all()  # h <= 2 here
    if law == "pca":
        assert rep["ticks_below"] == 0 and rep["intervals_below"] == []
        return
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    t = res.time("rrs.law.phi")
    below_paper = active & trans & (paper >= a)
    assert f"{rep['ticks_below']} tick(s) below [" in readme and rep["ticks_below"] == 20
    assert f"{int(below_paper.sum())} tick(s) below;" in readme
    (t0, t1), = rep["intervals_below"]
    assert f"[{t0:.4g}, {t1:.4g}] s" in readme and f"worst margin {-rep['max_bound'] + a:.4g}" \
        in readme
    assert f"largest exact bound of the run is\n{rep['max_bound']:.3g}" in readme
    # the "least amplitude 2.3-5.7 where eq (30) asks for 5.2-1130": 2.19-5.71
    assert exact[below_paper].min() == pytest.approx(2.19, abs=0.01)
    assert exact[below_paper].max() == pytest.approx(5.71, abs=0.01)
    undefined = active & ~trans
    lo, hi = exact[undefined].min(), exact[undefined].max()
    assert f"({lo:.2f}-{hi:.2f})" in readme and hi < a
    assert t[below_paper].min() <= t0 and t0 == pytest.approx(3.96)
