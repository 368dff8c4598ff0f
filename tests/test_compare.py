"""``smcosim compare``: the Section 7 case with fixed gains, adaptive gains and the QP, each
run once per session (`section7_runs` in conftest); the numbers checked against the logs."""

from __future__ import annotations

import json
import re
import runpy
from pathlib import Path

import numpy as np
import pytest

from diagrams import cli
from diagrams.fig1 import compare

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


@pytest.fixture(scope="module")
def runs(section7_runs):
    return {n: section7_runs(n) for n in compare.VARIANTS}


@pytest.fixture(scope="module")
def example(runs, tmp_path_factory):
    out = tmp_path_factory.mktemp("comparison")
    main = runpy.run_path(str(DOCS / "examples" / "comparison.py"))["main"]
    return out, main(out, runs)


def test_example_writes_a_record_per_variant_the_table_and_the_figure(example):
    out, got = example
    data = json.loads((out / "comparison.json").read_text())
    assert data["case"] == "section7" and set(data["variants"]) == {
        "fixed", "adaptive", "adaptive-exact", "qp"}
    for rec in data["variants"].values():
        assert {"tracking_error_after", "max_violation", "joint_speed_after", "chattering",
                "cost", "claims"} <= rec.keys()
        assert rec["finished"] is True
    assert (out / "comparison.md").read_text().endswith(got["table"])
    assert (out / "comparison.png").stat().st_size > 10_000


def test_docs_page_table_is_the_examples(example):
    page = (DOCS / "comparison.md").read_text()
    block = re.search(r"<!-- BEGIN generated:comparison -->\n(.*?)<!-- END generated:comparison",
                      page, re.S)
    assert block is not None and block.group(1) == example[1]["table"]


def test_figure_numbers_are_the_records(example, runs):
    got = example[1]
    for n, fig in got["figure"].items():
        rec = got["records"][n]
        assert fig["max_error_after"] == pytest.approx(rec["tracking_error_after"]["max"])
        assert fig["final_lambda"] >= runs[n].model.lam_end
        raw = runs[n].analysis.results[runs[n].analysis.name_of("qd_d")]
        assert fig["max_norm_qd_d"] == pytest.approx(np.linalg.norm(raw, axis=1).max())


def test_chattering_measure_from_the_raw_command(runs):
    for n, run in runs.items():
        a = run.analysis
        name = "rrs.resolve.qd_d" if n != "qp" else "rrs.law.qd_d"
        t, qd = a.results.time(name), a.results[name]
        after = t >= a.t_1mm
        tv = np.abs(np.diff(qd[after], axis=0)).sum()
        assert compare.chattering(a)["qd_d_total_variation"] == pytest.approx(tv, rel=1e-12)


def test_adaptive_gains_chatter_less_and_track_within_10_percent(example):
    rec = example[1]["records"]
    fixed, adaptive = rec["fixed"], rec["adaptive"]
    tv_f = fixed["chattering"]["qd_d_total_variation"]
    tv_a = adaptive["chattering"]["qd_d_total_variation"]
    assert tv_a < tv_f  # docs/comparison.md states by how much
    for k in ("max", "rms"):
        e_f, e_a = fixed["tracking_error_after"][k], adaptive["tracking_error_after"][k]
        assert abs(e_a - e_f) <= 0.10 * e_f


def test_gains_following_the_exact_bound(example, runs):
    """adaptive-exact (docs/comparison.md) with its default margin: finishes, never below the
    exact bound, tracks within 10% of the fixed gains with a lower total variation of q̇_d,
    and crosses no constraint group by more than the fixed gains or the 1 mm band
    (tests/test_adaptive_exact_margin.py checks the goals themselves)."""
    from diagrams.fig1.variants import EXACT_MARGIN

    rec = example[1]["records"]
    fixed, ex = rec["fixed"], rec["adaptive-exact"]
    assert ex["finished"] is True
    run = runs["adaptive-exact"]
    res = run.analysis.results
    for law in ("pca", "rrs"):
        assert ex["u_plus"][law]["exact_ticks_below"] == 0
        lw = run.model.diagram.blocks[law].blocks["law"]
        assert lw.adaptive.ceiling is None and lw.adaptive.follow == "exact"
        active = (res[f"{law}.law.phi"] >= 0).any(axis=1)
        gain, exact = res[f"{law}.law.gain"][:, 0], res[f"{law}.law.exact_bound"][:, 0]
        assert (gain[active] >= (1 + EXACT_MARGIN) * exact[active] * (1 - 1e-12)).all()
    assert fixed["u_plus"]["rrs"]["exact_ticks_below"] == 20
    assert ex["chattering"]["qd_d_total_variation"] < fixed["chattering"]["qd_d_total_variation"]
    for k in ("max", "rms"):
        e_f, e_x = fixed["tracking_error_after"][k], ex["tracking_error_after"][k]
        assert abs(e_x - e_f) <= 0.10 * e_f
    for group, v in ex["max_violation"].items():
        assert v <= max(fixed["max_violation"][group], 1e-3), group


def test_violations_against_the_constraint_sets(runs):
    for run in runs.values():
        a = run.analysis
        v = compare.violations(a)
        every = slice(None, None, 97)
        mine = max(max(float(a.model.pca_constraints.sigma(p).max()), 0.0) for p in a.p[every])
        assert mine <= v["workspace at p"] + 1e-12
        q = a.q[int(np.argmax(a.sigma_rr.max(axis=1)))]
        worst = float(a.model.rrs_constraints.sigma(q).max())
        assert max(worst, 0.0) == pytest.approx(max(v[k] for k in v if k.startswith("C-space")))


def test_qp_keeps_the_joint_speeds_and_tool_point_within_limits(example):
    qp = example[1]["records"]["qp"]
    assert max(qp["joint_speed_after"]["max_over_limit"]) <= 1.01  # QP_SPEED_HEADROOM
    assert qp["max_violation"]["workspace at p"] < 1e-3


def test_cli_compare_writes_the_files(runs, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(compare, "run_variants", lambda build, analyse, names, t_max, mode: {
        n: runs[n] for n in names})
    assert cli.main(["compare", "--out", str(tmp_path), "--variants", "fixed,qp"]) == 0
    data = json.loads((tmp_path / "comparison.json").read_text())
    assert set(data["variants"]) == {"fixed", "qp"}
    assert "PCA box, µs per tick" in (tmp_path / "comparison.md").read_text()
    assert "claims hold" in capsys.readouterr().out


@pytest.mark.parametrize("argv, match", [
    (["--variants", "fixed,pid"], r"--variants: unknown variant\(s\) \['pid'\]"),
    (["--case", "nosuch"], "--case: no case 'nosuch'; the cases: "),
])
def test_cli_compare_refuses_bad_input_by_name(argv, match, tmp_path, capsys):
    assert cli.main(["compare", "--out", str(tmp_path / "out"), *argv]) == 2
    err = capsys.readouterr().err
    assert re.search(match, err) and err.startswith("smcosim compare: ")
    assert not (tmp_path / "out").exists()  # refused before anything is written


def test_the_panda_case_takes_part_in_the_comparison():
    """The 7-joint case: its comparison() entry, and both variants build on its diagram (the
    whole three-run comparison is `smcosim compare --case panda`, not run here)."""
    from diagrams.cases import panda
    from diagrams.fig1.case import CaseStudy

    build, analyse = panda.comparison()
    assert analyse is CaseStudy
    for name in ("adaptive", "adaptive-exact", "qp"):
        model = compare.VARIANTS[name](build())
        law = model.diagram.blocks["rrs"].blocks["law"]
        assert law.n == model.task.n and model.task.chain.n == 7


def test_a_compiled_variant_stopped_by_a_non_finite_bound_runs_again_interpreted(monkeypatch):
    """auto mode: more active constraints than the compiled u+ bound's closed forms stop a
    compiled run (adaptive-exact on the Panda); the variant then runs interpreted and says so.
    A forced mode, or another non-finite output, is raised."""
    from blocks.scheme.rrs import RRSSwitchingLaw
    from diagrams.cases.section7 import comparison
    from diagrams.compiled import choose
    from diagrams.compiled.run import non_finite_output
    from diagrams.errors import NonFiniteValueError

    class Stops:
        def __init__(self, what: str) -> None:
            self.what = what

        def run(self, *args, **kwargs):  # the compiled engine's error, for the real law
            raise non_finite_output(RRSSwitchingLaw, "rrs.law", self.what, 0.1)

    build, analyse = comparison()
    for what, mode, falls_back in (("rrs.law.bound", "auto", True),
                                   ("rrs.law.bound", "compiled", False),
                                   ("rrs.law.u", "auto", False)):
        monkeypatch.setattr(choose, "choose_simulator", lambda d, m, what=what, **k: (
            choose.Chosen(Stops(what), "compiled", None)))
        if not falls_back:
            with pytest.raises(NonFiniteValueError, match=what):
                compare.run_variant("fixed", build, analyse, t_max=0.3, timed=False, mode=mode)
            continue
        run = compare.run_variant("fixed", build, analyse, t_max=0.3, timed=False, mode=mode)
        assert run.analysis.results.metadata["mode"] == "interpreted"
        assert run.analysis.results.time("robot.q")[-1] == pytest.approx(0.3)
        assert any("this variant ran interpreted" in w for w in run.warnings)
