"""Browsing results (diagrams.results_view, diagrams.results_plot, ``smcosim show``): the
signal table (repr, HTML), `Results.to_dataframe` (one row per sample of a rate group, units
in attrs), `Results.plot` (one axis per signal, limits per component or from a signal)."""

from __future__ import annotations

import numpy as np
import pytest

from blocks import Gain, Sum, ZeroOrderHold
from blocks.core import Block, Input, Output
from diagrams import Diagram, Simulator
from diagrams.cli import main
from diagrams.results import Results


class Cart(Block):
    """A unit mass pushed by a force: x' = v, v' = f (units on the ports)."""

    f = Input(1, unit="N")
    x = Output(2, unit="m", doc="position of two carts")
    v = Output(2, unit="m/s")

    def initial_state(self):
        return np.array([0.0, 1.0, 0.0, 0.0])

    def output(self, t, x, u):
        return [x[:2].copy(), x[2:].copy()]

    def derivative(self, t, x, u):
        return np.concatenate([x[2:], [u[0][0], -u[0][0]]])


@pytest.fixture(scope="module")
def res() -> Results:
    inner = Diagram("ctrl")
    inner.add(err=Sum("+-", n=2, period=0.01), k=Gain([[-1.0, 0.0]], period=0.01))
    inner.connect("err.y", "k.u")
    inner.expose_input("x", "err.u1")
    inner.expose_input("r", "err.u2")
    inner.expose_output("f", "k.y")
    d = Diagram("carts")
    d.add(cart=Cart(), hold=ZeroOrderHold(n=2, period=0.02), zero=Gain(0.0, n=2), ctrl=inner)
    d.connect("cart.x", "hold.u", "zero.u")
    d.connect("hold.y", "ctrl.x")
    d.connect("zero.y", "ctrl.r")
    d.connect("ctrl.f", "cart.f")
    return Simulator(d).run(1.0)


def test_repr_lists_every_signal_with_shape_rate_unit_and_samples(res):
    text = repr(res)
    lines = text.splitlines()
    assert lines[0].startswith("Results of 'carts': 6 signals, t = 0 .. 1 s")
    rows = {ln.split()[0]: ln for ln in lines[2:]}
    assert set(rows) == set(res.names)
    assert rows["cart.x"].split()[1:] == ["2", "10", "ms", "m", "101", "0", "..", "1", "s"]
    assert "ctrl.f" in rows["ctrl.k.y"]  # the exposed name beside its leaf
    assert rows["hold.y"].split()[2:4] == ["20", "ms"] and rows["hold.y"].split()[-5] == "51"
    html = res._repr_html_()
    assert html.count("<tr>") == 1 + len(res.names) and "<td>m/s</td>" in html


def test_to_dataframe_one_row_per_sample_units_in_attrs(res):
    df = res.to_dataframe(["cart.x", "cart.v", "ctrl.f"])
    assert list(df.columns) == ["cart.x[0]", "cart.x[1]", "cart.v[0]", "cart.v[1]", "ctrl.f"]
    assert np.array_equal(df.index.to_numpy(), res.time("cart.x")) and df.index.name == "t"
    assert np.array_equal(df["cart.v[1]"].to_numpy(), res["cart.v"][:, 1])
    assert df.attrs["units"] == {"cart.x[0]": "m", "cart.x[1]": "m", "cart.v[0]": "m/s",
                                 "cart.v[1]": "m/s", "ctrl.f": ""}
    assert df.attrs["signal"]["cart.x[1]"] == "cart.x"
    with pytest.raises(ValueError, match=r"cart.x every 10 ms, hold.y every 20 ms"):
        res.to_dataframe(["cart.x", "hold.y"])
    with pytest.raises(ValueError, match="2 rates"):
        res.to_dataframe()
    with pytest.raises(KeyError, match="nope"):
        res.to_dataframe(["nope"])


def test_plot_one_axis_per_signal_with_limits(res):
    fig = res.plot("cart.x", "cart.v", "hold.y",
                   limits={"cart.x": {"upper": [0.5, 2.0]}, "cart.v": {"lower": -1.0},
                           "hold.y": {"upper": "cart.x"}})
    ax_x, ax_v, ax_h = fig.axes
    assert ax_x.get_ylabel() == "cart.x [m]" and ax_v.get_ylabel() == "cart.v [m/s]"
    lines = {ln.get_label(): ln for ln in ax_x.get_lines()}
    # one limit per component, in its component's colour
    assert lines["upper limit [1]"].get_ydata()[0] == 2.0
    assert lines["upper limit [0]"].get_color() == lines["cart.x[0]"].get_color()
    assert [ln.get_label() for ln in ax_v.get_lines()][-1] == "lower limit"
    moving = {ln.get_label(): ln for ln in ax_h.get_lines()}["upper limit [0] (cart.x)"]
    assert np.array_equal(moving.get_ydata(), res["cart.x"][:, 0])  # a signal as the bound
    with pytest.raises(ValueError, match="one finite number or 2"):
        res.plot("cart.x", limits={"cart.x": {"upper": [1.0, 2.0, 3.0]}})
    with pytest.raises(ValueError, match="name at least one"):
        res.plot()


def test_limits_from_the_metadata_survive_save_and_load(res, tmp_path):
    res.metadata["limits"] = {"cart.v": {"lower": [-1.0, -2.0], "upper": [1.0, 2.0]}}
    try:
        back = Results.load(res.save(tmp_path / "r.npz"))
    finally:
        del res.metadata["limits"]
    assert back.units["cart.v"] == "m/s"
    labels = [ln.get_label() for ln in back.plot("cart.v").axes[0].get_lines()]
    assert labels.count("lower limit [1]") == 1 and labels.count("upper limit [0]") == 1


def test_smcosim_show_lists_and_plots(res, tmp_path, capsys):
    path = res.save(tmp_path / "r.npz")
    assert main(["show", str(path)]) == 0
    assert capsys.readouterr().out.splitlines()[0].startswith("Results of 'carts'")
    out = tmp_path / "p.png"
    assert main(["show", str(path), "cart.x", "ctrl.f", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "cart.x" in text and "hold.y" not in text and out.read_bytes()[:4] == b"\x89PNG"
    assert main(["show", str(path), "nope"]) == 2
    assert "no logged signal 'nope'" in capsys.readouterr().err
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    assert main(["show", str(tmp_path / "bad.npz")]) == 2
    assert "unreadable" in capsys.readouterr().err
