"""The margin study of docs/comparison.md (`diagrams.fig1.margin`): the default setting of the
``adaptive-exact`` variant, from this session's Section 7 run, meets the goals of gains that
follow the bound; its numbers are those of the logs; the page's table rows for the fixed gains
and the default setting are this run's."""

from __future__ import annotations

import json
import re
import runpy
from pathlib import Path

import numpy as np
import pytest

from diagrams.fig1 import compare, margin
from diagrams.fig1.variants import EXACT_MARGIN, EXACT_RELEASE

DOCS = Path(__file__).resolve().parents[1] / "docs"
DEFAULT = (EXACT_MARGIN, EXACT_RELEASE, 0.01)


@pytest.fixture(scope="module")
def rows(section7_runs):
    fixed = margin.row_of(section7_runs("fixed"))
    default = margin.row_of(section7_runs("adaptive-exact"), DEFAULT)
    return fixed, {**default, "goals": margin.goals(default, fixed)}


def test_the_default_setting_meets_every_goal_on_section7(rows):
    fixed, default = rows
    assert default["goals"] == {k: True for k in default["goals"]}  # and within_band
    # what the goals say, restated from the numbers
    assert default["finished"] and default["exact_ticks_below"] == 0
    assert default["tracking_error_max"] <= 1.1 * fixed["tracking_error_max"]
    assert default["qd_d_total_variation"] < fixed["qd_d_total_variation"]
    assert default["claims_held"] == fixed["claims_held"]
    for group, v in default["max_violation"].items():
        assert v <= fixed["max_violation"][group], group


def test_the_row_is_the_logs(rows, section7_runs):
    _, default = rows
    run = section7_runs("adaptive-exact")
    res = run.analysis.results
    for law in ("pca", "rrs"):
        lw = run.model.diagram.blocks[law].blocks["law"]
        assert (lw.adaptive.margin, lw.adaptive.release) == DEFAULT[:2]
        assert lw.adaptive.floor == pytest.approx(0.01 * getattr(run.model.params, {
            "pca": "u_SMp", "rrs": "u_SMb"}[law]))
        active = (res[f"{law}.law.phi"] >= 0).any(axis=1)
        feasible = res[f"{law}.law.exact_feasible"][:, 0] > 0.5
        gain, exact = res[f"{law}.law.gain"][:, 0], res[f"{law}.law.exact_bound"][:, 0]
        on = active & feasible
        assert on.sum() > 100 and not (gain[on] < exact[on]).any()
        assert (gain[on] >= (1 + EXACT_MARGIN) * exact[on] * (1 - 1e-12)).all()
    a = run.analysis
    qd = res["rrs.resolve.qd_d"][res.time("rrs.resolve.qd_d") >= a.t_1mm]
    assert default["qd_d_total_variation"] == pytest.approx(
        np.abs(np.diff(qd, axis=0)).sum(), rel=1e-12)
    assert default["max_violation"] == compare.violations(a)


def test_the_page_table_rows_are_this_runs(rows):
    page = (DOCS / "comparison.md").read_text()
    block = re.search(r"<!-- BEGIN generated:margin -->\n(.*?)<!-- END generated:margin",
                      page, re.S)
    assert block is not None
    lines = block.group(1).strip().splitlines()
    assert len(lines) == 2 + 1 + len(margin.SETTINGS)
    mine = margin.margin_table(list(rows)).strip().splitlines()
    assert lines[:2] == mine[:2] and lines[2] == mine[2]  # header, fixed gains
    assert mine[3] in lines and mine[3].endswith("| yes |")


def test_goals_name_what_is_missed():
    fixed = {"finished": True, "exact_ticks_below": 20, "tracking_error_max": 4e-3,
             "tracking_error_rms": 1e-3, "qd_d_total_variation": 500.0,
             "max_violation": {"C-space pf": 0.0, "workspace at p": 2e-3}, "claims_failed": ["x"]}
    row = {**fixed, "exact_ticks_below": 0, "qd_d_total_variation": 400.0}
    assert margin.goals(row, fixed)["all"]
    # within the band but not as well as the fixed gains: the strict goal is missed
    band = margin.goals({**row, "max_violation": {"C-space pf": 0.9e-3, "workspace at p": 0.0}},
                        fixed)
    assert band["within_band"] and not band["constraints_as_fixed"] and not band["all"]
    for change, goal in (({"max_violation": {"C-space pf": 1.1e-3, "workspace at p": 0.0}},
                          "constraints_as_fixed"),
                         ({"max_violation": {"C-space pf": 0.0, "workspace at p": 2.1e-3}},
                          "constraints_as_fixed"),
                         ({"claims_failed": ["x", "y"]}, "constraints_as_fixed"),
                         ({"tracking_error_rms": 1.2e-3}, "tracking_within_10_percent"),
                         ({"qd_d_total_variation": 500.0}, "total_variation_lower"),
                         ({"exact_ticks_below": 1}, "never_below_exact_bound"),
                         ({"finished": False}, "finishes")):
        got = margin.goals({**row, **change}, fixed)
        assert not got["all"] and [k for k, v in got.items()
                                   if not v and k != "within_band"] == [goal, "all"]


def test_example_writes_its_rows(tmp_path):
    """docs/examples/adaptive_exact_margin.py on a 1 s horizon, one setting."""
    main = runpy.run_path(str(DOCS / "examples" / "adaptive_exact_margin.py"))["main"]
    got = main(settings=[DEFAULT], t_max=1.0, out=tmp_path / "rows.json")
    rows = json.loads((tmp_path / "rows.json").read_text())
    assert [r["variant"] for r in rows] == ["fixed", "adaptive-exact"]
    assert rows[1]["margin"] == EXACT_MARGIN and not rows[1]["finished"]
    assert got["table"] == margin.margin_table(got["rows"])
    assert got["table"].count("\n") == 4 and "| no: finishes" in got["table"]
