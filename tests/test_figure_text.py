"""Figs 5-12 as a reader wants them, checked on the figures' own text and geometry objects
(not pixels): the max_i φ labels, legends outside the data, Fig. 6's joints told apart and
its start spike shown (not silently clipped), each joint's own limit in Fig. 12(c), Fig. 8's
plane labels off the data, and the formats and resolution `write_all` writes."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

import diagrams.fig1.figures as F
from diagrams.fig1.panels import limits_per_component, max_phi_label, numbered


@pytest.fixture(scope="module")
def case():
    from diagrams.cases.section7.case_study import run_case_study

    return run_case_study()


def _drawn(fig):
    FigureCanvasAgg(fig).draw()
    return fig.canvas.get_renderer()


def _inside(inner, outer) -> bool:
    return inner.overlaps(outer) and inner.x0 < outer.x1 and inner.x1 > outer.x0


@pytest.mark.parametrize(("make", "kind"), [(F.fig7, "PC"), (F.fig9, "RR")])
def test_max_phi_label_is_max_with_a_subscript(case, make, kind):
    fig = make(case)
    b = fig.axes[1]
    assert b.get_ylabel().startswith(rf"max$_i\,\phi_{{{kind},i}}$ [")
    assert r"\max" not in b.get_ylabel()  # the operator puts i under "max" in a rotated label
    assert [t.get_text() for t in b.get_legend().get_texts()] == [max_phi_label(kind),
                                                                   "limit 0"]
    assert "≤ 0" in b.get_title(loc="left")


@pytest.mark.parametrize("make", [F.fig7, F.fig9, F.fig12])
def test_legends_sit_outside_the_data(case, make):
    fig = make(case)
    renderer = _drawn(fig)
    for ax in fig.axes:
        legend = ax.get_legend()
        if legend is None:
            continue
        box, area = legend.get_window_extent(renderer), ax.get_window_extent(renderer)
        assert box.x0 >= area.x1 - 1, (ax.get_title(), box, area)


def test_fig6_joints_in_colours_and_the_spike_annotated_with_an_inset(case):
    fig = F.fig6(case)
    a, b = fig.axes[:2]
    tau, t = case.sig("tau"), case.time("tau")
    lines = {ln.get_label(): ln for ln in a.get_lines()}
    colours = {lines[rf"$\tau_{i}$"].get_color() for i in (1, 2, 3)}
    assert len(colours) == 3  # told apart by colour, not only by grey line styles
    assert lines[r"$\tau_1$"].get_linestyle() == "-"
    low, high = a.get_ylim()
    assert tau[:, 0].max() > high and tau[:, 1].min() < low  # the spike is off scale ...
    top, bottom = (c.get_text() for c in a.texts)  # ... and said so, at each edge
    assert top == (f"off scale (inset):\nτ1 = {tau[:, 0].max():.3g} N m at t = "
                   f"{t[tau[:, 0].argmax()]:.3f} s")
    assert bottom.startswith(f"off scale (inset):\nτ2 = {tau[:, 1].min():.3g} N m")
    (inset,) = a.child_axes
    lo, hi = inset.get_ylim()
    assert lo <= tau[:, :3].min() and hi >= tau[:, :3].max()  # the inset is at full scale
    after = t > 0.02 * t[-1]
    assert low <= tau[after, :3].min() and high >= tau[after, :3].max()  # the rest all shown
    assert not b.child_axes  # τ4-τ6 have no spike: nothing clipped there
    renderer = _drawn(fig)
    box = inset.get_tightbbox(renderer)  # with its title and tick labels
    for line in a.get_lines():  # no point after the spike is under the inset
        xy = a.transData.transform(np.column_stack([line.get_xdata(), line.get_ydata()]))
        under = ((xy[:, 0] >= box.x0) & (xy[:, 0] <= box.x1) & (xy[:, 1] >= box.y0)
                 & (xy[:, 1] <= box.y1))
        assert not under[np.asarray(line.get_xdata()) > 0.02 * t[-1]].any(), line.get_label()


def test_fig12_draws_each_joints_own_limit_when_they_differ():
    from matplotlib.figure import Figure

    ax = Figure().subplots()
    limit = np.array([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 1.31])
    t = np.linspace(0.0, 1.0, 11)
    values = np.zeros((11, 7))
    values[3:5, 6] = 1.5  # joint 7 above its own 1.31, under the others' limits
    values[8, 0] = -2.2  # joint 1 below -2.175
    colours = [f"C{j}" for j in range(7)]
    limits_per_component(ax, limit, colours, "same", "±{value:g}: joints {which}", t, values,
                         "{which} over")
    pairs = [ln for ln in ax.get_lines() if len(ln.get_xdata()) == 2]
    assert sorted(round(ln.get_ydata()[0], 3) for ln in pairs) == [
        -2.61, -2.175, -1.31, 1.31, 2.175, 2.61]  # one pair per distinct limit
    labels = {ln.get_label(): ln for ln in ax.get_lines()}
    assert labels["±2.175: joints 1-4"].get_color() == "0.35"  # shared: grey
    assert labels["±2.61: joints 5-6"].get_color() == "0.35"
    assert labels["±1.31: joints 7"].get_color() == "C6"  # one joint's own: its colour
    over7, over1 = labels["7 over"], labels["1 over"]
    assert over7.get_color() == "C6" and over1.get_color() == "C0"
    np.testing.assert_array_equal(np.isfinite(over7.get_ydata()), np.abs(values[:, 6]) > 1.31)
    np.testing.assert_array_equal(np.isfinite(over1.get_ydata()), np.abs(values[:, 0]) > 2.175)
    assert not [k for k in labels if k.endswith("over") and k not in ("7 over", "1 over")]


def test_fig12_one_pair_of_limits_when_the_joints_share_it(case):
    c = F.fig12(case).axes[2]
    qmax = case.qdot_max
    assert np.allclose(qmax, qmax[0])  # the PUMA's five joints: one limit
    dashed = [ln for ln in c.get_lines() if ln.get_linestyle() == "--"
              and len(ln.get_xdata()) == 2 and ln.get_color() == "C3"]
    assert sorted(ln.get_ydata()[0] for ln in dashed) == [-qmax[0], qmax[0]]
    assert not [ln for ln in c.get_lines() if ln.get_label().endswith("above its own limit")]


def test_numbered_joins_runs():
    assert numbered([0, 1, 2, 3]) == "1-4"
    assert numbered([4, 6]) == "5, 7"
    assert numbered([5]) == "6"


def test_fig8_plane_labels_are_off_the_data(case):
    fig = F.fig8(case)
    ax = fig.axes[0]
    renderer = _drawn(fig)
    area = ax.get_window_extent(renderer)
    labels = [t for t in ax.texts if ":" in t.get_text()]
    assert sorted(t.get_text() for t in labels) == ["a: y = 0.07", "b: y = -0.37",
                                                    "c: z = 0.177", "d: z = -0.123"]
    for text in labels:
        box = text.get_window_extent(renderer)
        assert box.y0 >= area.y1 - 0.5 or box.x0 >= area.x1 - 0.5, text.get_text()
    box = ax.get_legend().get_window_extent(renderer)
    assert box.y1 <= area.y0  # below the axes


def test_write_all_formats_and_dpi(case, tmp_path):
    paths = F.write_all(case, tmp_path / "svg", fmt="svg")
    assert sorted(p.name for p in paths.values()) == [f"fig{k:02d}.svg" for k in range(5, 13)]
    assert paths["fig06"].read_text().lstrip().startswith("<?xml")
    pdf = F.write_all(case, tmp_path / "pdf", fmt="pdf")["fig08"]
    assert pdf.read_bytes()[:4] == b"%PDF"
    from matplotlib.image import imread

    small = imread(F.write_all(case, tmp_path / "png", dpi=50)["fig08"])
    assert small.shape[1] == round(7.0 * 50)  # the figure is 7 in wide
    with pytest.raises(ValueError, match="gif"):
        F.write_all(case, tmp_path, fmt="gif")
    with pytest.raises(ValueError, match="dpi"):
        F.write_all(case, tmp_path, dpi=0)


def test_smcosim_run_format_and_dpi_and_the_limits_it_saves(case, tmp_path, capsys):
    import warnings

    from diagrams.cli import main
    from diagrams.results import Results

    assert main(["run", "--out", str(tmp_path / "bad"), "--dpi", "0"]) == 2  # before the run
    assert "dpi" in capsys.readouterr().err and not (tmp_path / "bad").exists()
    out = tmp_path / "svg"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main(["run", "--out", str(out), "--no-progress", "--format", "svg",
                     "--dpi", "60"]) == 0  # reuses the cached run
    assert sorted(p.name for p in out.glob("fig*")) == [f"fig{k:02d}.svg" for k in range(5, 13)]
    res = Results.load(out / "results.npz")
    qmax = list(case.qdot_max)
    assert res.limits["rrs.qd_d"] == {"lower": [-v for v in qmax], "upper": qmax}
    assert res.limits["pca.law.gain"] == {"lower": "pca.law.bound"}
    assert res.limits["pca.phi"] == {"upper": 0.0} and res.units["robot.qd"] == "rad/s"
    ax_qd, ax_gain = res.plot("rrs.qd_d", "pca.law.gain").axes
    labels = [ln.get_label() for ln in ax_qd.get_lines()]
    assert "upper limit" in labels and "lower limit" in labels  # the PUMA's one limit
    bound = {ln.get_label(): ln for ln in ax_gain.get_lines()}["lower limit (pca.law.bound)"]
    np.testing.assert_array_equal(bound.get_ydata(), res["pca.law.bound"][:, 0])
