"""Figs 5-12: the docs examples run, write their figures, and the numbers behind each figure
are right (recomputed here from the raw logged signals); docs/case_study.md embeds each
example verbatim and its generated tables match a fresh run.

The case study runs once per session (`run_case_study` caches it); the examples reuse it.
"""

from __future__ import annotations

import math
import re
import runpy
import warnings
from pathlib import Path

import numpy as np
import pytest
from helpers.numpy_puma import dh_points
from matplotlib.image import imread

from diagrams.cases.section7 import doc_tables as T
from diagrams.cases.section7.case_study import run_case_study
from diagrams.fig1 import figures as F
from diagrams.fig1.saving import save_figure

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
EXAMPLES = DOCS / "examples"
MD = DOCS / "case_study.md"
KEYS = [f"fig{n:02d}" for n in range(5, 13)]

def flower(lam: np.ndarray) -> np.ndarray:
    """Eq (40)."""
    r = 0.255 * np.sin(4 * lam)
    return np.column_stack([np.full_like(lam, 0.7818), -0.1501 + r * np.cos(lam - np.pi / 8),
                            0.0266 + r * np.sin(lam - np.pi / 8)])


def lowpass(u: np.ndarray, alpha: float, T: float) -> np.ndarray:
    """Eqs (15)/(27) discretised exactly; the output is the updated state, f_{-1} = 0."""
    a = math.exp(-alpha * T)
    f = np.zeros_like(u, dtype=float)
    prev = np.zeros(u.shape[1:])
    for k in range(len(u)):
        prev = a * prev + (1 - a) * u[k]
        f[k] = prev
    return f


def episodes(flag: np.ndarray, dt: float) -> list:
    """Runs of consecutive True ticks: count, median length, median start gap (< 0.25 s)."""
    idx = np.flatnonzero(flag)
    cut = np.flatnonzero(np.diff(idx) > 1)
    starts = np.concatenate([[idx[0]], idx[cut + 1]])
    lengths = np.concatenate([idx[cut], [idx[-1]]]) - starts + 1
    gaps = np.diff(starts) * dt
    return [len(starts), float(np.median(lengths)) * dt, float(np.median(gaps[gaps < 0.25]))]


@pytest.fixture(scope="module")
def case():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the RRS u+ BoundWarning is measured, not a failure
        return run_case_study(progress=False)


@pytest.fixture(scope="module")
def geo(case):
    """Robot geometry from the raw joint log with the NumPy DH model, and the times."""
    res, prm = case.results, case.model.params
    t = res.time("robot.q")
    ends, p, z6 = dh_points(res["robot.q"][:, :5])
    e = np.linalg.norm(res["pca.add.y"] - p, axis=1)
    t1mm = float(t[np.argmax(e < 1e-3)])
    t1cm = float(t[np.argmax(e < 1e-2)])
    return {"t": t, "ends": ends, "p": p, "z6": z6, "e": e, "t1mm": t1mm, "t1cm": t1cm,
            "after": t >= t1mm, "before": t < t1cm, "T": float(prm.T_s)}


@pytest.fixture(scope="module")
def examples(case, tmp_path_factory):
    """Run every docs example's main(out_dir): {"figNN": (numbers, png path)}."""
    out = tmp_path_factory.mktemp("figures")
    got = {}
    for path in sorted(EXAMPLES.glob("fig*.py")):
        ns = runpy.run_path(str(path), run_name="__example__")
        got[path.name[:5]] = (ns["main"](out), out / f"{path.name[:5]}.png")
    return got


# ----------------------------------------------------------------------------- examples, PNGs
def test_one_example_per_figure_and_each_writes_its_png(examples):
    assert sorted(examples) == KEYS
    for key, (numbers, png) in examples.items():
        assert isinstance(numbers, dict) and numbers, key
        img = imread(png)
        assert img.shape[0] > 500 and img.shape[1] > 700, (key, img.shape)
        assert img[..., :3].std() > 0.05, f"{key}: blank image"


def test_figures_have_labelled_panels(case):
    for key, make in F.FIGURES.items():
        fig = make(case)
        axes = [ax for ax in fig.axes if ax.lines]
        assert axes, key
        for ax in axes:
            assert ax.get_ylabel().strip(), (key, ax.get_title())
            if hasattr(ax, "get_zlabel"):
                assert "[m]" in ax.get_zlabel() and "[m]" in ax.get_xlabel()
            if ax.get_xlabel():
                assert "[" in ax.get_xlabel(), (key, ax.get_xlabel())  # units
        assert any(ax.get_legend() for ax in fig.axes) or key == "fig06" and all(
            ax.get_legend() for ax in axes), key
        assert "time [s]" in [ax.get_xlabel() for ax in fig.axes] or key in ("fig05", "fig08")


@pytest.mark.parametrize("key", ["fig07", "fig10", "fig12"])
def test_a_png_laid_out_once_has_the_pixels_of_savefig(case, key, tmp_path):
    """`save_figure` (the run's figure tasks) skips savefig's layout-only draw: same pixels."""
    F.FIGURES[key](case).savefig(tmp_path / "savefig.png", dpi=F.DPI)
    fig = F.FIGURES[key](case)
    own_dpi = fig.dpi
    save_figure(fig, tmp_path / "once.png", F.DPI)
    a, b = imread(tmp_path / "savefig.png"), imread(tmp_path / "once.png")
    assert a.shape == b.shape and np.array_equal(a, b), key
    assert fig.get_layout_engine() is not None and fig.dpi == own_dpi  # restored


def test_fig6_line_styles(case):
    fig = F.fig6(case)
    styles = {ln.get_label(): ln.get_linestyle() for ax in fig.axes for ln in ax.lines}
    assert styles[r"$\tau_1$"] == styles[r"$\tau_4$"] == "-"
    assert styles[r"$\tau_2$"] == styles[r"$\tau_5$"] == "--"
    assert styles[r"$\tau_3$"] == styles[r"$\tau_6$"] == "-."


# ----------------------------------------------------------------------------- per figure
def test_fig5_initial_configuration(case, geo, examples):
    res, prm = case.results, case.model.params
    n = examples["fig05"][0]
    ends0, p0, _ = dh_points(np.asarray(prm.q0))
    assert n["p(0) [m]"] == pytest.approx(p0[0], abs=1e-12)
    assert n["p(0) [m]"] == pytest.approx([0.7318, -0.2501, 0.0766], abs=5e-4)
    assert n["p6 (nozzle) at t = 0 [m]"] == pytest.approx(ends0[0, :, 5], abs=1e-12)
    assert n["nozzle p6 to p at t = 0 [m]"] == pytest.approx(0.25, abs=1e-12)
    assert n["largest displacement of p1 over the run [m]"] == 0.0
    assert np.abs(geo["ends"][:, :, 0]).max() < 1e-15  # p1 = o1 at the base origin
    # p_ref is eq (40) of the logged λ, and p*_ref = p_ref + f_PC (eq 18)
    assert np.abs(res["path.p_ref"] - flower(res["lam.lam"][:, 0])).max() < 1e-12
    assert n["p_ref(0) [m]"] == pytest.approx([0.7818, -0.1501, 0.0266], abs=1e-15)
    assert np.abs(res["pca.add.y"] - res["path.p_ref"] - res["pca.filt.y"]).max() < 1e-15
    assert n["max ‖p*_ref − p_ref‖ = max ‖f_PC‖ [m]"] == pytest.approx(
        np.linalg.norm(res["pca.filt.y"], axis=1).max(), abs=1e-15)


def test_fig6_torques(case, geo, examples):
    n = examples["fig06"][0]
    tau = case.results["jc.tau"]
    assert n["all torques finite"] is True and np.isfinite(tau).all()
    peak = np.abs(tau).max(axis=0)
    after = np.abs(tau[geo["after"]]).max(axis=0)
    assert n["peak |τ_i| [N m]"] == pytest.approx(peak, abs=1e-12)
    assert n["peak |τ_i| after t_1mm [N m]"] == pytest.approx(after, abs=1e-12)
    assert n["rms τ_i over the run [N m]"] == pytest.approx(np.sqrt((tau**2).mean(axis=0)))
    # the initial correction dominates the arm joints: their later peaks are much lower
    assert (after[:3] < 0.5 * peak[:3]).all()
    assert max(n["time of the peak |τ_i| [s]"][:2]) < 0.01


def test_fig7_pca(case, geo, examples):
    res, prm = case.results, case.model.params
    n = examples["fig07"][0]
    t, phi = res.time("pca.law.phi"), res["pca.law.phi"]
    act = phi >= 0
    assert act.any(axis=0).all()  # all four become active
    firsts = [float(t[np.argmax(act[:, i])]) for i in range(4)]
    assert n["first activation a, b, c, d [s]"] == pytest.approx(firsts, abs=1e-12)
    assert n["time active a, b, c, d [s]"] == pytest.approx(act.sum(axis=0) * geo["T"])
    any_act = act.any(axis=1)
    assert n["ticks with some φ_PC,i >= 0"] == int(any_act.sum())
    f = np.linalg.norm(res["pca.filt.y"], axis=1)
    first = int(np.argmax(any_act))
    assert first > 0 and (f[:first] == 0).all()  # zero before the first activation
    assert (f[any_act] > 0).all()  # non-zero whenever a constraint is active
    assert n["min ‖f_PC‖ while a constraint is active [m]"] == pytest.approx(f[any_act].min())
    assert n["max over the run of max_i φ_PC,i [m]"] == pytest.approx(phi.max(), abs=1e-15)
    key = "active episodes: number, median length, median start-to-start gap [s]"
    assert n[key] == pytest.approx(episodes(any_act, geo["T"]), abs=1e-12)
    # u_PC = 0 exactly when nothing is active; amplitude ‖u_SMp‖ otherwise (eq 20)
    u = np.linalg.norm(res["pca.law.u"], axis=1)
    assert (u[~any_act] == 0).all()
    assert u[any_act] == pytest.approx(prm.u_SMp, rel=1e-12)
    bound = res["pca.law.bound"][any_act, 0]
    assert n["largest amplitude bound for ‖u_SMp‖ while active (eqs 22-23)"] == pytest.approx(
        np.nanmax(bound))


def test_fig8_front_view(case, geo, examples):
    prm = case.model.params
    n = examples["fig08"][0]

    def sig(pts):
        y, z = pts[:, 1], pts[:, 2]
        return np.column_stack([y - prm.y_a, prm.y_b - y, z - prm.z_c, prm.z_d - z])

    star, at_p = sig(case.results["pca.add.y"]), sig(geo["p"])
    assert star.max() < 1e-3  # p*_ref within a sub-millimetre band of the canvas
    assert n["max violation by p*_ref of a, b, c, d [m]"] == pytest.approx(
        np.maximum(star.max(axis=0), 0), abs=1e-15)
    assert n["max violation by p of a, b, c, d [m]"] == pytest.approx(
        np.maximum(at_p.max(axis=0), 0), abs=1e-12)
    assert n["max_t max_i σ_PC,i(p) [m]"] == pytest.approx(at_p.max(), abs=1e-12)
    # p leaves the canvas only after the initial phase, and by no more than p*_ref's
    # overshoot plus the tracking error there
    e_after = geo["e"][geo["after"]].max()
    assert at_p[~geo["after"]].max() < 0
    assert at_p.max() <= star.max() + e_after
    assert n["max tracking error ‖p*_ref − p‖ after t_1mm [m]"] == pytest.approx(e_after)


def test_fig9_rrs(case, geo, examples):
    res, prm = case.results, case.model.params
    names = case.model.rrs_constraints.names
    n = examples["fig09"][0]
    act = res["rrs.law.phi"] >= 0
    ever = [names[i] for i in range(len(names)) if act[:, i].any()]
    assert n["constraints ever active"] == ", ".join(ever)
    assert n["number of constraints ever active"] == len(ever)
    # p4 and p5 are one point (the wrist centre o4 = o5)
    p45 = np.linalg.norm(geo["ends"][:, :, 3] - geo["ends"][:, :, 4], axis=1).max()
    assert p45 < 1e-12 and n["max ‖p4 − p5‖ over the run [m] (same point: the wrist centre)"] \
        == pytest.approx(p45, abs=1e-12)
    i4, i5 = names.index("p4f"), names.index("p5f")
    assert (act[:, i4] == act[:, i5]).all()
    # u_RR (eq 28) is non-zero only while some constraint is active; f_RR is its eq (27)
    u = res["rrs.law.u"]
    on = np.abs(u).sum(axis=1) > 0
    assert not (on & ~act.any(axis=1)).any()
    assert n["ticks with u_RR != 0"] == int(on.sum())
    assert np.abs(lowpass(u, prm.alpha_RR, geo["T"]) - res["rrs.filt.y"]).max() < 1e-12
    first = int(np.argmax(act.any(axis=1)))
    assert (res["rrs.filt.y"][:first] == 0).all()
    assert n["max ‖f_RR‖ [rad/s]"] == pytest.approx(
        np.linalg.norm(res["rrs.filt.y"], axis=1).max())
    key = "active episodes: number, median length, median start-to-start gap [s]"
    assert n[key] == pytest.approx(episodes(act.any(axis=1), geo["T"]), abs=1e-12)
    bound = res["rrs.law.bound"][act.any(axis=1), 0]
    assert n["largest amplitude bound for ‖u_SMb‖ while active (eqs 30-31)"] == pytest.approx(
        np.nanmax(bound))


def test_fig10_rrs_fulfilment(case, geo, examples):
    prm = case.model.params
    n = examples["fig10"][0]
    y = geo["ends"][:, 1, :]
    to_e, to_f = (y - prm.y_e).max(axis=0), (prm.y_f - y).max(axis=0)
    assert to_e[1:].max() <= 1e-3 and to_f[1:].max() <= 1e-3  # p2..p6 within the side planes
    assert n["max_t (y_i − y_e), i = 1..6 [m]"] == pytest.approx(to_e, abs=1e-12)
    assert n["max_t (y_f − y_i), i = 1..6 [m]"] == pytest.approx(to_f, abs=1e-12)
    q = case.results["robot.q"][:, :5]
    qn = (q - np.asarray(prm.q_mid)) / (np.asarray(prm.dq_max) / 2)
    assert np.abs(qn).max() <= 1 + 1e-3
    assert n["max |q_norm,i|"] == pytest.approx(np.abs(qn).max(axis=0), abs=1e-12)
    beta = np.arccos(np.clip(geo["z6"][:, 0], -1, 1))
    assert beta.max() - prm.beta_max <= 1e-3
    assert n["max σ_or = max β − β_max [rad]"] == pytest.approx(beta.max() - prm.beta_max,
                                                               abs=2e-6)
    assert n["max β [rad]"] == pytest.approx(beta.max(), abs=2e-6)


def test_fig11_saa(case, geo, examples):
    res, prm = case.results, case.model.params
    n = examples["fig11"][0]
    lam = res["saa.scale.y"][:, 0]
    # eqs (11)-(13) from the raw desired velocities, eq (15) per subsignal, eq (14)
    u_w = (np.linalg.norm(res["kin.pd_dot"], axis=1) < prm.pdot_max).astype(float)
    u_j = (np.abs(res["rrs.resolve.qd_d"]) < prm.qdot_max).all(axis=1).astype(float)
    f_w = lowpass(u_w[:, None], prm.alpha_SA, geo["T"])[:, 0]
    f_j = lowpass(u_j[:, None], prm.alpha_SA, geo["T"])[:, 0]
    assert np.abs(f_w - res["saa.filt_w.y"][:, 0]).max() < 1e-12
    assert np.abs(f_j - res["saa.filt_j.y"][:, 0]).max() < 1e-12
    assert np.abs(lam - res["saa.filt_w.y"][:, 0] * res["saa.filt_j.y"][:, 0]
                  * prm.lam_dot_d).max() <= 1e-12
    assert n["max |λ̇ − f_SA,W f_SA,J λ̇_d| [rad/s]"] <= 1e-12
    # λ̇ = 0 exactly until both speed constraints are first met; then ‖ṗ_d‖ = K_p‖e_p‖
    i0 = int(np.argmax((u_w > 0) & (u_j > 0)))
    assert i0 > 0 and (lam[:i0] == 0).all() and lam[i0] > 0
    t = res.time("saa.scale.y")
    assert n["λ̇ = 0 exactly until [s]"] == pytest.approx(t[i0], abs=1e-12)
    assert (res["p_star_dot.y"][i0] == 0).all()
    pd = np.linalg.norm(res["kin.pd_dot"][i0])
    assert pd == pytest.approx(prm.K_p * np.linalg.norm(res["kin.e_p"][i0]), rel=1e-12)
    assert n["‖ṗ_d‖ = K_p‖e_p‖ at that tick [m/s]"] == pytest.approx(pd) and pd < prm.pdot_max
    assert n["max λ̇ before ‖p*_ref − p‖ < 1 cm [rad/s]"] == pytest.approx(
        lam[geo["before"]].max())
    assert n["final λ [rad]"] >= 2 * math.pi
    assert n["λ reaches 2π at [s]"] == pytest.approx(t[-1], abs=1e-12)


def test_fig12_saa_fulfilment(case, geo, examples):
    res, prm = case.results, case.model.params
    n = examples["fig12"][0]
    e0 = res["pca.add.y"][0] - geo["p"][0]
    assert n["e_p(0) [m]"] == pytest.approx(e0, abs=1e-12)
    assert e0 == pytest.approx([0.05, 0.1, -0.05], abs=5e-4)
    assert n["‖e_p‖ < 1 cm from, < 1 mm from [s]"] == pytest.approx([geo["t1cm"], geo["t1mm"]])
    qd = res["robot.qd"][:, :5]
    after, before = geo["after"], geo["before"]
    assert n["max |q̇_i| after t_1mm [rad/s]"] == pytest.approx(np.abs(qd[after]).max(axis=0))
    assert n["max |q̇_i| before t_1cm [rad/s]"] == pytest.approx(np.abs(qd[before]).max(axis=0))
    # eq (5): q̇_d = J†ṗ_d + B b, and where the commanded speed exceeds q̇_max after the
    # initial phase on the wrist joints 4 and 5, the null-space term dominates
    B, b, jp = res["rrs.nullspace.B"], res["rrs.add.y"], res["rrs.nullspace.jpinv"]
    null = np.einsum("nij,nj->ni", B, b)
    base = np.einsum("nij,nj->ni", jp, res["kin.pd_dot"])
    qdd = res["rrs.resolve.qd_d"]
    assert np.abs(null + base - qdd).max() < 1e-12
    over = (np.abs(qdd) > prm.qdot_max) & after[:, None]
    nb = n["where |q̇_d,i| > q̇_max after t_1mm: max |(B b)_i| [rad/s]"]
    nj = n["where |q̇_d,i| > q̇_max after t_1mm: max |(J†ṗ_d)_i| [rad/s]"]
    for j in range(5):
        if over[:, j].any():
            assert nb[j] == pytest.approx(np.abs(null[over[:, j], j]).max())
            assert nj[j] == pytest.approx(np.abs(base[over[:, j], j]).max())
        else:
            assert nb[j] is None and nj[j] is None
    for j in (3, 4):
        if over[:, j].any():
            assert nb[j] > 3 * nj[j]
    # the SAA does react: u_SA,J = 0 at every tick with a commanded joint speed over the limit
    viol = (np.abs(qdd) > prm.qdot_max).any(axis=1)
    assert n["ticks with u_SA,J = 1 while some |q̇_d,i| > q̇_max"] == int(
        ((res["saa.law_j.u"][:, 0] > 0.5) & viol).sum()) == 0
    ratio = np.linalg.norm(res["kin.pd_dot"][after], axis=1).max() / prm.pdot_max
    assert n["max ‖ṗ_d‖/ṗ_max after t_1mm"] == pytest.approx(ratio)
    assert n["max ‖ṗ‖/ṗ_max before t_1cm, after t_1mm"][1] <= 1.0  # workspace speed holds


# ----------------------------------------------------------------------------- the docs page
def test_md_embeds_each_example_verbatim():
    md = MD.read_text(encoding="utf-8")
    blocks = dict(re.findall(r"<!-- example: (\S+) -->\n```python\n(.*?)```", md, re.S))
    files = sorted(p.name for p in EXAMPLES.glob("fig*.py"))
    assert sorted(blocks) == files and len(files) == 8
    for name in files:
        assert blocks[name] == (EXAMPLES / name).read_text(encoding="utf-8"), name


def test_md_links_every_figure():
    md = MD.read_text(encoding="utf-8")
    for key in KEYS:
        assert f"](figures/{key}.png)" in md, key
    for heading in ("## How to run it", "## Conditions (Section 7.3)", "## Claims of Section 7.4",
                    "## Choices where the paper is ambiguous"):
        assert heading in md


_NUM = re.compile(r"-?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def test_md_tables_match_the_run(case, examples):
    """Every generated table of the page equals what a fresh run measures (numbers to 2%)."""
    md = MD.read_text(encoding="utf-8")
    shown = {m.group(2): m.group(3).strip() for m in T.GENERATED_BLOCK.finditer(md)}
    fresh = T.generated_tables(case, {k: v[0] for k, v in examples.items()})
    assert set(shown) == set(fresh)
    for key, table in fresh.items():
        got, want = shown[key].splitlines(), table.splitlines()
        assert len(got) == len(want), \
            f"{key}: rows changed; run python -m diagrams.cases.section7.doc_tables"
        for g, w in zip(got, want, strict=True):
            assert _NUM.sub("#", g) == _NUM.sub("#", w), f"{key}: {g!r} != {w!r}"
            for a, b in zip(_NUM.findall(g), _NUM.findall(w), strict=True):
                assert math.isclose(float(a), float(b), rel_tol=0.02, abs_tol=1e-6), \
                    f"{key}: stale number in {g!r} (now {w!r})"


def test_markdown_table_format():
    table = T.markdown_table({"a |x| [m]": [1.23456, None], "ok": True, "n": 3})
    assert table.splitlines() == ["| quantity | measured |", "| --- | --- |",
                                  r"| a \|x\| [m] | [1.235, n/a] |", "| ok | yes |",
                                  "| n | 3 |"]
