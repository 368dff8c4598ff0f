"""``adaptive-exact`` on the Panda (docs/comparison.md): up to t = 4.8 s of the run, where the
loop is lost. Until t ≈ 4.76 s one RRS constraint at a time is active and the gain follows
twice the exact bound; there `p7f` and `or` become active together, the exact bound jumps to
thousands of times the fixed gain, the gain follows it and q̇_d leaves any sane range. What
the bound is there (the geometry, the LP, the loop from a snapshot of that instant) is
checked from the run's logs and reruns."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from blocks.constraints.bounds import GRAD_TOL, rr_terms
from blocks.constraints.checks import RRBoundCheck
from blocks.constraints.exact import exact_amplitude_highs, switched_columns
from blocks.constraints.exact_lp import subsets
from diagrams.cases.panda import comparison
from diagrams.fig1.audit import amplitude_held, empirical_least
from diagrams.fig1.compare import run_variant
from diagrams.fig1.variants import EXACT_MARGIN, EXACT_RELEASE, use_exact_adaptive_gains
from diagrams.simulator import Simulator

T_MAX = 4.8


@pytest.fixture(scope="module")
def run():
    build, analyse = comparison()
    return run_variant("adaptive-exact", build, analyse, t_max=T_MAX, timed=False)


def test_the_gain_follows_the_exact_bound_into_the_loss_of_the_loop(run):
    res = run.analysis.results
    law = run.model.diagram.blocks["rrs"].blocks["law"]
    names = law.cset.names
    t = res.time("rrs.law.gain")
    gain, exact = res["rrs.law.gain"][:, 0], res["rrs.law.exact_bound"][:, 0]
    feasible = res["rrs.law.exact_feasible"][:, 0] > 0.5
    phi = res["rrs.law.phi"]
    active = (phi >= 0).any(axis=1)
    fixed = run.model.params.u_SMb
    # the jump: the first tick whose exact bound exceeds 1000 times the fixed gain
    jump = int(np.flatnonzero(active & feasible & (exact > 1000 * fixed))[0])
    assert 4.7 < t[jump] < T_MAX
    assert {names[j] for j in np.flatnonzero(phi[jump] >= 0)} == {"p7f", "or"}
    # before it: one constraint at a time, the gain at least twice the bound
    before = active & (t < t[jump])
    assert (phi[before] >= 0).sum(axis=1).max() == 1
    on = before & feasible
    assert on.sum() > 500
    assert (gain[on] >= (1 + EXACT_MARGIN) * exact[on] * (1 - 1e-12)).all()
    assert exact[on].max() < 2 * fixed  # the bound stays near the fixed gain until then
    # at the jump the gain follows the bound (no ceiling) ...
    assert gain[jump] >= (1 + EXACT_MARGIN) * exact[jump] * (1 - 1e-12)
    # ... and the joint-velocity command leaves any sane range within 5 ms
    tq = res.time("rrs.resolve.qd_d")
    qd = np.linalg.norm(res["rrs.resolve.qd_d"], axis=1)
    assert qd[tq < t[jump]].max() < 10.0
    assert qd[(tq >= t[jump]) & (tq <= t[jump] + 0.005)].max() > 100.0



@pytest.fixture(scope="module")
def corner(run):
    """The jump tick of the run, the law's logged inputs there, and an interpreted snapshot of
    a fresh adaptive-exact run at the end of the tick before (the state the audit reruns)."""
    res = run.analysis.results
    law = run.model.diagram.blocks["rrs"].blocks["law"]
    t = res.time("rrs.law.gain")
    exact = res["rrs.law.exact_bound"][:, 0]
    feasible = res["rrs.law.exact_feasible"][:, 0] > 0.5
    active = (res["rrs.law.phi"] >= 0).any(axis=1)
    jump = int(np.flatnonzero(active & feasible & (exact > 1000 * run.model.params.u_SMb))[0])
    tj = float(t[jump])

    def at(name, k=jump):
        times = res.time(name)
        return res[name][np.flatnonzero(times <= t[k] + 1e-12)[-1]]

    n = law.n
    inputs = {"q": at("sensor_q.y")[:n], "qd": at("sensor_qd.y")[:n],
              "B": at("rrs.nullspace.B").reshape(n, n),
              "jpinv_pd_dot": at("rrs.nullspace.jpinv").reshape(n, -1) @ at("kin.pd_dot"),
              "b_c": at("rrs.b_c.y"), "qd_d_before": at("rrs.resolve.qd_d", jump - 1)}
    model = use_exact_adaptive_gains(comparison()[0]())
    sim = Simulator(model.diagram, progress=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim.run(float(t[jump - 1]))
    return {"t": tj, "exact": float(exact[jump]), "phi": res["rrs.law.phi"][jump],
            "inputs": inputs, "sim": sim, "snap": sim.snapshot(), "model": model,
            "law": model.diagram.blocks["rrs"].blocks["law"]}


def test_the_bound_at_the_corner_is_the_lp_of_two_nearly_opposite_fields(corner, run):
    """docs/comparison.md ("What the bound is at t = 4.76 s"): not a defect of the LP or its
    solvers, the active set or the logged inputs: the projected gradients of p7f and or are
    nearly opposite, both drifts point out, and the pseudo-code's normalised fields reach the
    corner only through a Filippov combination that cancels almost all of itself."""
    law = run.model.diagram.blocks["rrs"].blocks["law"]
    cs, x = law.cset, corner["inputs"]
    check = RRBoundCheck(cs, law.alpha)
    r = check(x["q"], x["qd"], x["B"], x["jpinv_pd_dot"], x["b_c"])
    assert r.names == ("p7f", "or")
    assert r.exact == pytest.approx(corner["exact"], rel=1e-9)  # the logged bound, recomputed
    idx = [cs.names.index(nm) for nm in r.names]
    P = x["B"].T @ cs.evaluate(x["q"], x["qd"])[1][:, idx]  # Bᵀ∇σ of the two
    gram = P.T @ P
    F = r.terms
    assert (F > 0).all()  # both drifts point out of the set
    cos = P[:, 0] @ P[:, 1] / np.prod(np.linalg.norm(P, axis=0))
    assert cos < -0.999  # more than 177.4 degrees apart
    assert exact_amplitude_highs(F, gram, GRAD_TOL) == pytest.approx(r.exact, rel=1e-7)
    # the optimum: about half the weight on {p7f} and half on {p7f, or}, whose unit fields
    # nearly cancel: the combination keeps a few percent of the amplitude
    from scipy.optimize import linprog

    C = switched_columns(gram, GRAD_TOL)
    nu = linprog(np.ones(3), A_ub=-C, b_ub=-F, bounds=(0, None), method="highs").x
    assert nu[1] < 1e-6 * nu.sum() and min(nu[0], nu[2]) > 0.45 * nu.sum()
    fields = [P[:, list(s)].sum(axis=1) for s in subsets(2)]
    mean = sum(w * k / np.linalg.norm(k) for w, k in zip(nu, fields, strict=True)) / nu.sum()
    assert np.linalg.norm(mean) < 0.05
    # a law free to choose its direction would need min ‖u‖ s.t. Pᵀu <= -F: u = -P Γ⁻¹ F
    lam = np.linalg.solve(gram, F)
    assert (lam > 0).all()  # both constraints bind: the KKT point is the optimum
    free = float(np.sqrt(F @ lam))
    fixed = run.model.params.u_SMb
    assert 30 * fixed < free < r.exact / 30
    # with q̇ ≈ q̇_d (the kinematic assumption, q̇_d of the tick before) it stays huge
    # (the drift terms of eq 31 for the same two constraints, with q̇_d for q̇)
    qd_d = x["qd_d_before"]
    assert np.linalg.norm(qd_d - x["qd"]) > 0.1 * np.linalg.norm(x["qd"])
    G = cs.evaluate(x["q"], qd_d)[1][:, idx]
    F_d = rr_terms(G, cs.curvature(x["q"], qd_d)[idx], np.asarray(cs.K)[idx], law.alpha, qd_d,
                   x["jpinv_pd_dot"] + x["B"] @ x["b_c"])
    assert rr_terms(G, cs.curvature(x["q"], x["qd"])[idx], np.asarray(cs.K)[idx], law.alpha,
                    x["qd"], x["jpinv_pd_dot"] + x["B"] @ x["b_c"]) == pytest.approx(F, rel=1e-9)
    # σ_or -> c σ_or changes the law's k_S and the bound, never to near the fixed gain
    def scaled(c):
        D = np.diag([1.0, c])
        return exact_amplitude_highs(D @ F, D @ gram @ D, GRAD_TOL)

    assert min(scaled(c) for c in np.geomspace(0.01, 10.0, 61)) > 30 * fixed
    bound_d = exact_amplitude_highs(F_d, gram, GRAD_TOL)
    assert bound_d > 1000 * fixed
    # the page quotes these numbers
    from pathlib import Path

    page = (Path(__file__).resolve().parents[1] / "docs" / "comparison.md").read_text()
    part = page[page.index("#### What the bound is at t = 4.76 s"):]

    def spaced(v, fmt):
        return format(v, fmt).replace(",", " ")

    for quoted in (f"({spaced(r.exact, ',.2f')})", f"{np.degrees(np.arccos(cos)):.1f}° apart",
                   f"F = ({F[0]:.3f}, {F[1]:.3f})", f"√(Fᵀ Γ⁻¹ F) = {free:.0f}",
                   f"= {np.linalg.norm(mean):.4f}", f"and the bound {spaced(bound_d, ',.0f')}",
                   f"({F_d[0]:.3f}, {F_d[1]:.3f})", f"between\n  {scaled(0.19):.0f} (c = 0.19",
                   f"{spaced(scaled(5.0), ',.0f')} (c = 5)",
                   f"‖q̇_d − q̇‖ = {np.linalg.norm(qd_d - x['qd']):.2f} rad/s",
                   f"ν = {spaced(nu[0], ',.0f')} on the region {{p7f}} and "
                   f"{spaced(nu[2], ',.0f')} on"):
        assert quoted in part, quoted


def test_in_the_loop_no_amplitude_holds_the_corner_and_the_fixed_one_holds_the_constraints(
        corner):
    """From the snapshot, the amplitude held (`diagrams.fig1.audit.amplitude_held`): no
    amplitude up to twice the exact bound brings both φ back into the band (the bound audit's
    criterion, 30 ms), twice the bound takes q̇_d past 100 rad/s, while the fixed amplitude
    keeps every C-space σ below 0 for 100 ms with q̇_d below 10 rad/s."""
    sim, snap, law, t = corner["sim"], corner["snap"], corner["law"], corner["t"]
    fixed, exact = corner["model"].params.u_SMb, corner["exact"]
    assert law.adaptive is not None
    for top in (fixed, 10 * fixed, 2 * exact):
        assert empirical_least(sim, snap, law, corner["phi"], t, 0.03, top, steps=4) is None
    assert law.adaptive is not None and law.amplitude == fixed  # restored

    def rerun(amplitude, horizon):
        with amplitude_held(law, amplitude), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return sim.run(t + horizon, start=snap)

    res = rerun(2 * exact, 0.03)
    assert np.linalg.norm(res["rrs.resolve.qd_d"], axis=1).max() > 100.0
    res = rerun(fixed, 0.1)
    assert np.linalg.norm(res["rrs.resolve.qd_d"], axis=1).max() < 10.0
    sigma = np.array([law.cset.sigma(q[: law.n]) for q in res["robot.q"]])
    assert sigma.max() < 0.0


def test_the_pages_panda_numbers_are_the_shipped_comparison():
    """docs/comparison.md's goal table for the Panda quotes the full run's record
    (docs/figures/panda/comparison.json, written by ``smcosim compare --case panda``)."""
    import json
    from pathlib import Path

    docs = Path(__file__).resolve().parents[1] / "docs"
    data = json.loads((docs / "figures" / "panda" / "comparison.json").read_text())
    assert data["case"] == "panda"
    fixed, ex = data["variants"]["fixed"], data["variants"]["adaptive-exact"]
    page = (docs / "comparison.md").read_text()
    part = page[page.index("### `adaptive-exact` on the Panda"):]
    e = ex["tracking_error_after"]
    quoted = (f"t = {ex['t_finish']:.4g} s (fixed: {fixed['t_finish']:.3g} s)",
              f"max {1e3 * e['max']:,.0f} mm".replace(",", " "),
              f"RMS {1e3 * e['rms']:.0f} against {1e3 * fixed['tracking_error_after']['rms']:.3g}",
              f"{ex['chattering']['qd_d_total_variation']:,.0f} against ".replace(",", " ")
              + f"{fixed['chattering']['qd_d_total_variation']:.1f} rad/s",
              f"by {1e3 * ex['max_violation']['workspace at p']:.0f} mm",
              f"`q` by {ex['max_violation']['C-space q']:.3g} rad",
              f"{ex['claims_held']} of 13 claims against {fixed['claims_held']}")
    for q in quoted:
        assert q in part, q
    assert ex["u_plus"]["rrs"]["exact_ticks_below"] == 0 and ex["finished"]
    assert all(v == 0 for k, v in fixed["max_violation"].items() if k.startswith("C-space"))


def test_no_margin_or_release_keeps_the_loop_on_the_panda():
    """docs/comparison.md, "Other margins and releases": the shipped rows
    (docs/figures/panda/until_lost.json) are all lost, the page quotes their range, and the
    default setting rerun (docs/examples/adaptive_exact_panda_lost.py) gives its row."""
    import json
    import runpy
    from pathlib import Path

    docs = Path(__file__).resolve().parents[1] / "docs"
    rows = json.loads((docs / "figures" / "panda" / "until_lost.json").read_text())
    script = runpy.run_path(str(docs / "examples" / "adaptive_exact_panda_lost.py"))
    assert [(r["margin"], r["release"], r["floor"]) for r in rows] == [
        tuple(s) for s in script["SETTINGS"]]
    assert all(r["lost"] and not r["lam_end_reached"] and r["first_two_active"] for r in rows)
    ends = [r["t_end"] for r in rows]
    firsts = [r["first_two_active"] for r in rows]
    lag = max(r["t_end"] - r["first_two_active"] for r in rows)
    bounds = [r["max_exact"] for r in rows]
    page = (docs / "comparison.md").read_text()
    part = page[page.index("#### Other margins and releases"):]
    part = " ".join(part.split())
    for quoted in (f"at t = {min(ends):.3f}-{max(ends):.3f} s", f"at most {1e3 * lag:.0f} ms",
                   f"(t = {min(firsts):.3f}-{max(firsts):.3f} s)",
                   f"reaches {min(bounds):.0f}-{max(bounds):,.0f}".replace(",", " ")):
        assert quoted in part, quoted
    default = (EXACT_MARGIN, EXACT_RELEASE, 0.01)
    got = script["main"]([default])[0]
    shipped = next(r for r in rows if (r["margin"], r["release"], r["floor"]) == default)
    assert got["lost"] and got["t_end"] == pytest.approx(shipped["t_end"], abs=1e-9)
    assert got["first_two_active"] == pytest.approx(shipped["first_two_active"], abs=1e-9)
    assert got["max_exact"] == pytest.approx(shipped["max_exact"], rel=1e-9)


def test_with_a_reach_the_run_finishes_below_the_bound_at_the_corner():
    """docs/comparison.md, "Not following it": the shipped rows (docs/figures/panda/reach.json,
    `with_reach` of docs/examples/adaptive_exact_panda_lost.py) are the page's table, and the
    default setting with the reach rerun gives its row: it finishes, and its gain is below the
    exact bound exactly at the ticks where the bound is past the reach."""
    import json
    import re
    import runpy
    from pathlib import Path

    from diagrams.fig1.margin import margin_table

    docs = Path(__file__).resolve().parents[1] / "docs"
    rows = json.loads((docs / "figures" / "panda" / "reach.json").read_text())
    script = runpy.run_path(str(docs / "examples" / "adaptive_exact_panda_lost.py"))
    assert [(r["margin"], r["release"], r["floor"]) for r in rows[1:]] == [
        tuple(s) for s in script["REACH_SETTINGS"]]
    page = (docs / "comparison.md").read_text()
    block = re.search(r"<!-- BEGIN generated:reach -->\n(.*?)<!-- END generated:reach", page,
                      re.S)
    assert block is not None and block.group(1) == margin_table(rows)
    from diagrams.fig1.margin import goals, row_of

    setting, reach = script["REACH_SETTINGS"][0], script["REACH"]
    assert setting == (EXACT_MARGIN, EXACT_RELEASE, 0.01)
    build, analyse = comparison()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        run = run_variant("adaptive-exact", build, analyse, timed=False, mode="interpreted",
                          reach=reach)
    row = row_of(run, setting)
    assert {**row, "reach": reach, "goals": goals(row, rows[0])} == rows[1]
    assert row["finished"] and row["exact_ticks_below"] > 0
    # below the bound exactly where the bound is past the reach, and there the fixed gain
    res = run.analysis.results
    past_ticks = {}
    for law, fixed in (("pca", run.model.params.u_SMp), ("rrs", run.model.params.u_SMb)):
        gain, exact = res[f"{law}.law.gain"][:, 0], res[f"{law}.law.exact_bound"][:, 0]
        on = (res[f"{law}.law.phi"] >= 0).any(axis=1) & (res[f"{law}.law.exact_feasible"][:, 0]
                                                         > 0.5)
        past = on & (exact > reach * fixed)
        assert ((gain < exact) & on).sum() == past.sum() and (gain[past] == fixed).all()
        assert (gain[on & ~past] >= (1 + EXACT_MARGIN) * exact[on & ~past] * (1 - 1e-12)).all()
        past_ticks[law] = int(past.sum())
    assert past_ticks["pca"] == 0 and past_ticks["rrs"] == row["exact_ticks_below"]
    # the goal table's column for the default setting with the reach quotes its row
    d, f = rows[1], rows[0]
    column = page[page.index("| goal (Panda) |"):page.index("\nWhy, measured on that run")]
    tv = d["qd_d_total_variation"] / f["qd_d_total_variation"] - 1
    for quoted in (f"| t = {d['t_finish']:.4g} s | yes |",
                   f"| {d['exact_ticks_below']} RRS ticks below: those where the bound is past "
                   f"{d['reach']:g} x {run.model.params.u_SMb:g} | **no** |",
                   f"max {1e3 * d['tracking_error_max']:.3g} / RMS "
                   f"{1e3 * d['tracking_error_rms']:.3g} mm", f"{d['qd_d_total_variation']:.3g} "
                   f"({100 * tv:+.1f}%) | **no** |",
                   f"tool point {1e3 * d['max_violation']['workspace at p']:.3g} mm, C-space `pe` "
                   f"{1e3 * d['max_violation']['C-space pe']:.3g} mm (fixed: 0); "
                   f"{d['claims_held']} of 13 claims"):
        assert quoted in column, quoted
    assert d["goals"]["finishes"] and d["goals"]["tracking_within_10_percent"]
    assert not (d["goals"]["never_below_exact_bound"] or d["goals"]["total_variation_lower"]
                or d["goals"]["constraints_as_fixed"])
    assert f["max_violation"]["C-space pe"] == 0.0
