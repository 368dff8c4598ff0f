"""docs/sweeps.md's gain-study figure (docs/figures/sweep_gain_study.png): the numbers behind
it (sweep_gain_study.json, written with it by docs/examples/sweep_gain_study.py) are those of
its table (sweep_gain_study.csv), the figure draws the exact bound beside eq (22)/(30) at those
numbers, one point of the table reruns alone to the same row, and the page quotes them."""

from __future__ import annotations

import json
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

from diagrams.cases.section7.study_figures import (
    GAIN_PANELS,
    draw_gain_study,
    gain_study_numbers,
    spec_path,
)

DOCS = Path(__file__).resolve().parents[1] / "docs"
FIG = DOCS / "figures"


@pytest.fixture(scope="module")
def table():
    import pandas as pd

    return pd.read_csv(FIG / "sweep_gain_study.csv")


@pytest.fixture(scope="module")
def numbers():
    return json.loads((FIG / "sweep_gain_study.json").read_text())


def test_the_figures_numbers_are_its_tables(table, numbers):
    assert numbers == json.loads(json.dumps(gain_study_numbers(table), default=float))
    assert numbers["points"] == 24 and numbers["failed"] == 0
    for ts in ("T_s=0.0005", "T_s=0.001"):
        entry = numbers[ts]
        part = table[table.T_s == float(ts.split("=")[1])]
        for box in ("pca", "rrs"):
            assert entry[f"u_plus_{box}_exact_median"] == part[f"study.u_plus_{box}_exact"].median()
            # the exact bound is never above eq (22)/(30): run by run
            assert (part[f"study.u_plus_{box}_exact"]
                    <= part[f"study.u_plus_{box}"] * (1 + 1e-9)).all()


def test_the_figure_draws_the_exact_bound_beside_eq_22_30(numbers):
    fig = draw_gain_study(numbers)
    rows = [k for k in numbers if k.startswith("T_s=")]
    axes = [ax for ax in fig.axes if ax.get_title()]  # the maps (not their colour bars)
    assert len(axes) == len(rows) * len(GAIN_PANELS)
    for ax in axes:
        key = ax.get_title().splitlines()[-1].removesuffix(" s")
        entry = numbers[key]
        lines = {(ln.get_linestyle(), ln.get_color()): ln for ln in ax.get_lines()}
        assert set(lines) == {("--", "w"), ("--", "r"), (":", "w"), (":", "r")}
        assert lines["--", "w"].get_xdata()[0] == entry["u_plus_pca_median"]
        assert lines[":", "w"].get_xdata()[0] == entry["u_plus_pca_exact_median"]
        assert lines["--", "r"].get_ydata()[0] == entry["u_plus_rrs_median"]
        assert lines[":", "r"].get_ydata()[0] == entry["u_plus_rrs_exact_median"]
        lo, hi = ax.get_ylim()  # both RRS lines on the axes
        assert lo < min(entry["u_plus_rrs_exact_median"], entry["u_plus_rrs_median"])
        assert hi > max(entry["u_plus_rrs_exact_median"], entry["u_plus_rrs_median"])


def test_a_point_of_the_table_reruns_alone_to_its_row(table, tmp_path):
    from diagrams.sweep import SweepSpec, read_table, run_sweep

    row = table[(table.u_SMp == 0.2) & (table.u_SMb == 10.0) & (table.T_s == 0.0005)]
    spec = SweepSpec.from_toml(spec_path("gain_study"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rep = run_sweep(spec, tmp_path / "alone", workers=0, only=[int(row.point.item())])
    alone = read_table(tmp_path / "alone")
    assert rep.ran == 1 and alone.status.item() == "ok"
    for col in spec.metrics:
        np.testing.assert_allclose(float(alone[col].item()), float(row[col].item()),
                                   rtol=1e-9, err_msg=col)


def test_the_page_quotes_the_exact_bound_medians(numbers):
    page = (DOCS / "sweeps.md").read_text()
    for ts, ms in (("T_s=0.0005", "0.5"), ("T_s=0.001", "1")):
        e = numbers[ts]
        quoted = re.search(rf"T_s = {ms} ms: exact ([\d.]+) \(PCA\) and ([\d.]+) \(RRS\)", page)
        assert quoted is not None, ts
        assert quoted.groups() == (f"{e['u_plus_pca_exact_median']:.3g}",
                                   f"{e['u_plus_rrs_exact_median']:.3g}")
