"""``adaptive-exact`` on the Panda (docs/comparison.md): up to t = 4.8 s of the run, where the
loop is lost. Until t ≈ 4.76 s one RRS constraint at a time is active and the gain follows
twice the exact bound; there `p7f` and `or` become active together, the exact bound jumps to
thousands of times the fixed gain, the gain follows it and q̇_d leaves any sane range."""

from __future__ import annotations

import numpy as np
import pytest

from diagrams.cases.panda import comparison
from diagrams.fig1.compare import run_variant
from diagrams.fig1.variants import EXACT_MARGIN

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
