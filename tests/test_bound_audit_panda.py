"""``smcosim bound-audit --case panda`` (docs/constraints.md, docs/comparison.md): the shipped
audit of the Panda run (docs/figures/panda/bound_audit.json), its ratios as the page quotes
them, one audited row rerun from a fresh snapshot of the Panda loop, and a short audit."""

from __future__ import annotations

import json
import math
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

from diagrams import Simulator
from diagrams.cases.panda import comparison
from diagrams.fig1 import audit as audit_mod
from diagrams.fig1.audit import AuditRow, audit, ratios

DOCS = Path(__file__).resolve().parents[1] / "docs"
SHIPPED = DOCS / "figures" / "panda" / "bound_audit.json"


@pytest.fixture(scope="module")
def shipped():
    data = json.loads(SHIPPED.read_text())
    return data, [AuditRow(**r) for r in data["rows"]]


def test_the_shipped_ratios_are_its_rows_and_the_page_quotes_them(shipped):
    data, rows = shipped
    assert data["case"] == "panda" and data["horizon_s"] == 0.03 and len(rows) == 80
    assert json.loads(json.dumps(ratios(rows))) == data["ratios"]
    page = (DOCS / "constraints.md").read_text()
    for law in ("pca", "rrs"):
        r = data["ratios"][law]["exact_bound"]
        mine = [x for x in rows if x.law == law and x.exact_bound and x.empirical_min]
        within = sum(0.5 <= x.exact_bound / x.empirical_min <= 2 for x in mine)
        line = (f"| {law.upper()} | {r['n']} | {r['median']:.3g}, {r['worst']:.3g} | "
                f"{within} of {r['n']} |")
        assert line in page, line
        assert r["n"] == len(mine)
    rrs, pca = (data["ratios"][law]["exact_bound"] for law in ("rrs", "pca"))
    summary = (f"exact / empirical median {pca['median']:.3g} (PCA) and {rrs['median']:.3g} "
               f"(RRS),\nworst {pca['worst']:.3g} and {rrs['worst']:.3g}")
    assert summary in (DOCS / "comparison.md").read_text()


def test_every_audited_panda_tick_has_one_active_constraint(shipped):
    """So the exact bound is eq (22)/(30) there (to round-off), as the page says."""
    _, rows = shipped
    assert all(len(r.active) == 1 for r in rows)
    for r in rows:
        assert math.isclose(r.exact_bound, r.paper_bound, rel_tol=1e-9)


def test_a_shipped_row_reruns_from_a_fresh_snapshot(shipped):
    """The first RRS row of the p7f slide: the same bisection from a snapshot of a new run of
    the Panda loop gives the same empirical least amplitude."""
    data, rows = shipped
    r = next(x for x in rows if x.law == "rrs" and x.empirical_min)
    build, _ = comparison()
    model = build()
    sim = Simulator(model.diagram, progress=False)
    base = float(sim.base)
    law = model.diagram.blocks["rrs"].blocks["law"]
    fixed = law.amplitude
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim.run(r.t, snapshot_at=[r.t - base])
    snap = sim.snapshots[0]
    phi0 = sim.results[f"{law.name}.phi"][-1]
    cols = np.flatnonzero(phi0 >= 0)
    assert [law.cset.names[j] for j in cols] == r.active
    top = max(4.0 * fixed, 2.0 * r.exact_bound)
    got = audit_mod.empirical_least(sim, snap, law, phi0, r.t, data["horizon_s"], top, 8)
    assert got == r.empirical_min and law.amplitude == fixed


def test_a_short_panda_audit():
    """The first 1.4 s of the Panda run, one near and one control tick per law."""
    build, _ = comparison()
    rows = audit(build(), ticks=1, horizon=0.01, steps=3, t_max=1.4)
    assert {r.law for r in rows} == {"pca", "rrs"}
    for r in rows:
        assert r.active and 0 < r.t <= 1.4
        assert r.exact_bound is not None and r.exact_bound <= r.paper_bound * (1 + 1e-9)


def test_the_page_states_the_panda_audit():
    page = (DOCS / "constraints.md").read_text()
    assert re.search(r"\*\*The Panda\*\* \(`smcosim bound-audit --case panda", page)
