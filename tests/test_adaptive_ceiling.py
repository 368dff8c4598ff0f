"""The ceiling study of docs/comparison.md (`diagrams.fig1.ceiling`), at a reduced size: the
Section 7 run up to t = 4.1 s, which includes the first interval (t ≈ 4.04 s, p2e and or
active) where the RRS bound of eqs (30)-(31) is ~60 times the fixed amplitude."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from diagrams.cases.section7 import comparison
from diagrams.fig1.ceiling import ceiling_table
from diagrams.fig1.compare import record, run_variant

T_MAX = 4.1
EXAMPLE = Path(__file__).resolve().parent.parent / "docs" / "examples" / "adaptive_ceiling.py"


def _example():
    spec = importlib.util.spec_from_file_location("adaptive_ceiling", EXAMPLE)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def study():
    return _example().main(ceilings=(2.0, None), t_max=T_MAX)


def _logged_below(res, box: str) -> np.ndarray:
    """Active, transversal ticks with the applied amplitude below the bound, from the logs."""
    g = res[f"{box}.law.gain"][:, 0]
    b = res[f"{box}.law.bound"][:, 0]
    trans = res[f"{box}.law.transversal"][:, 0] > 0.5
    active = (res[f"{box}.law.phi"] >= 0).any(axis=1)
    return active & trans & (g < b)


def test_rows_count_the_ticks_below_the_bound_as_the_logs_do(study):
    build, analyse = comparison()
    rows = {(r["variant"], r["ceiling"]): r for r in study["rows"]}
    for variant, ceiling in (("fixed", None), ("adaptive", 2.0), ("adaptive", None)):
        opts = {} if variant == "fixed" else {"ceiling": ceiling}
        run = run_variant(variant, build, analyse, t_max=T_MAX, timed=False, **opts)
        res = run.analysis.results
        below = [_logged_below(res, box) for box in ("pca", "rrs")]
        row = rows[variant, ceiling]
        assert row["ticks_below"] == sum(int(b.sum()) for b in below)
        if row["ticks_below"]:
            r = _logged_below(res, "rrs")
            ratio = res["rrs.law.bound"][r, 0] / res["rrs.law.gain"][r, 0]
            assert row["worst_bound_over_gain"] == pytest.approx(ratio.max(), rel=1e-12)
        rec = record(run)
        assert row["tracking_error_max"] == rec["tracking_error_after"]["max"]
        assert row["claims_held"] == rec["claims_held"]


def test_the_bound_is_met_only_without_a_ceiling_and_then_the_loop_is_lost(study):
    fixed, two, none = study["rows"]
    assert fixed["variant"] == "fixed" and fixed["ticks_below"] > 0
    assert 0 < two["ticks_below"] < fixed["ticks_below"] + 60
    assert two["worst_bound_over_gain"] > 10  # the RRS bound is >10x twice the fixed gain
    assert none["ticks_below"] == 0 and none["worst_bound_over_gain"] == 1.0
    # following the bound all the way: the joints leave their limits by orders of magnitude
    assert none["max_joint_speed_over_limit"] > 10 * fixed["max_joint_speed_over_limit"]


def test_table_has_a_row_per_run(study):
    table = ceiling_table(study["rows"])
    lines = table.strip().splitlines()
    assert len(lines) == 2 + len(study["rows"])
    assert lines[2].startswith("| fixed gains | ") and lines[-1].startswith("| none | 0 (0) |")
    assert table == study["table"]
