"""``smcosim bound-audit`` (diagrams/fig1/audit.py): the picked ticks, the bisection's
bracket checked by rerunning from the snapshots, the JSON and the ratios."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

from diagrams import Simulator
from diagrams.cases.section7 import comparison
from diagrams.fig1 import audit as audit_mod
from diagrams.fig1.audit import AuditRow, audit, pick_ticks, ratios, write_audit


@pytest.fixture(scope="module")
def short():
    """The first 1.2 s of Section 7 audited at one near and one control tick per law."""
    build, _ = comparison()
    model = build()
    rows = audit(model, ticks=1, horizon=0.01, steps=4, t_max=1.2)
    return model, rows


def test_rows_are_active_ticks_with_both_bounds(short):
    model, rows = short
    assert {r.law for r in rows} == {"pca", "rrs"} and all(r.active for r in rows)
    for r in rows:
        assert r.kind in ("near", "control") and 0 < r.t <= 1.2
        if r.exact_bound is not None and r.paper_bound is not None:
            assert r.exact_bound <= r.paper_bound * (1 + 1e-9)  # h <= 2 on this run


def test_the_bisection_bracket_holds_from_the_snapshot(short):
    """Rerun from a fresh snapshot: the reported least amplitude holds, and the amplitude one
    bisection step below it does not (when it is neither 0 nor unreached)."""
    model, rows = short
    sim = Simulator(model.diagram, progress=False)
    base = float(sim.base)
    checked = 0
    for r in rows:
        if not r.empirical_min:
            continue
        box = model.diagram.blocks[r.law].blocks["law"]
        fixed = box.amplitude
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sim.run(r.t, snapshot_at=[r.t - base])
        snap = sim.snapshots[0]
        res = sim.results
        phi0 = res[f"{box.name}.phi"][-1]
        cols = np.flatnonzero(phi0 >= 0)
        limit = np.maximum(audit_mod.BAND, phi0[cols])
        top = max(4.0 * fixed, 2.0 * (r.exact_bound or 0.0))
        step = top / 2**4
        try:
            assert audit_mod._held(sim, snap, box, r.empirical_min, r.t + 0.01, cols, limit,
                                   r.t + 0.02 / 3)
            below = max(r.empirical_min - step, 1e-12 * top)  # the bracket's lower end
            assert not audit_mod._held(sim, snap, box, below, r.t + 0.01, cols, limit,
                                       r.t + 0.02 / 3)
        finally:
            box.set_amplitude(fixed)
        checked += 1
    assert checked >= 1


def test_json_figure_and_ratios(short, tmp_path):
    _, rows = short
    data = write_audit(rows, tmp_path, "section7", 0.01)
    got = json.loads((tmp_path / "bound_audit.json").read_text())
    assert got == json.loads(json.dumps(data)) and len(got["rows"]) == len(rows)
    assert set(got["rows"][0]) == {"t", "law", "active", "paper_bound", "exact_bound",
                                   "empirical_min", "kind"}
    assert (tmp_path / "bound_audit.png").stat().st_size > 10_000


def test_ratios_median_and_worst():
    rows = [AuditRow(0.1 * i, "rrs", ["x"], p, e, m, "near")
            for i, (p, e, m) in enumerate([(4.0, 2.0, 1.0), (10.0, 1.0, 2.0), (None, 3.0, 1.0),
                                           (1.0, 1.0, None), (1.0, 1.0, 0.0)])]
    r = ratios(rows)["rrs"]
    assert r["paper_bound"] == {"n": 2, "median": 4.5, "worst": 5.0}
    assert r["exact_bound"]["n"] == 3 and r["exact_bound"]["median"] == 2.0
    assert r["exact_bound"]["worst"] == 3.0  # largest |log ratio| among 2, 0.5, 3
    assert ratios(rows)["pca"] == {"paper_bound": None, "exact_bound": None}


def test_pick_ticks_near_and_control():
    class Res(dict):
        pass

    n = 40
    phi = -np.ones((n, 2))
    phi[5:35, 0] = 0.1
    bound = np.zeros((n, 1))
    bound[10:15] = 6.0
    res = Res({"rrs.law.phi": phi, "rrs.law.transversal": np.ones((n, 1)),
               "rrs.law.bound": bound, "rrs.law.exact_bound": bound * 0.5})
    picked = pick_ticks(res, "rrs", 5.0, 3)
    near = [i for i, k in picked if k == "near"]
    control = [i for i, k in picked if k == "control"]
    assert near == [10, 12, 14] and len(control) == 1 and 5 <= control[0] < 35
