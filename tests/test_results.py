"""Results: time vectors per rate, logging subsets, stop conditions, save/load, metadata."""

from __future__ import annotations

import json
from fractions import Fraction

import matplotlib
import numpy as np
import pytest
from helpers.reference import build_reference, exact_reference

from diagrams import DiagramError, Results, Simulator

matplotlib.use("Agg")


@pytest.fixture(scope="module")
def res2() -> Results:
    return Simulator(build_reference()).run(2.0)


def test_time_vectors_per_rate(res2):
    assert res2.stride("plant.y") == 1 and res2.stride("sensor.y") == 10
    assert res2.stride("ctrl.u") == 1 and res2.stride("ref.y") == 1
    t_fast, t_slow = res2.time("plant.y"), res2.time("sensor.y")
    assert np.array_equal(t_fast, np.arange(4001) / 2000)
    assert np.array_equal(t_slow, np.arange(401) * 10 / 2000)
    assert len(res2["sensor.y"]) == len(t_slow) and t_slow[-1] == 2.0
    assert np.array_equal(res2["ref.y"][:, 0], np.sin(t_fast))
    assert res2.base == Fraction(1, 2000)


def test_at_returns_held_value(res2):
    xs = res2["sensor.y"]
    assert np.array_equal(res2.at("sensor.y", 0.0149), xs[2])
    assert np.array_equal(res2.at("sensor.y", 0.015), xs[3])
    with pytest.raises(ValueError, match="no sample"):
        res2.at("sensor.y", -1.0)
    with pytest.raises(KeyError, match="no logged signal 'nope'"):
        res2["nope"]


def test_metadata_describes_the_run(res2):
    m = res2.metadata
    assert m["diagram"] == "reference" and m["base_tick"] == "1/2000"
    assert m["ticks"] == 4001 and m["t_final"] == 2.0 and m["stop_reason"] == "t_end"
    assert m["integrator"] == "rk4" and m["integrator_step"] == 0.0005
    assert m["blocks"]["sensor"] == {"type": "ZeroOrderHold", "period": "1/200",
                                     "parameters": {"period": "1/200", "n": 2}}
    assert m["blocks"]["plant"]["period"] is None
    assert m["blocks"]["plant"]["parameters"]["A"] == [[0.0, 1.0], [0.0, 0.0]]
    assert m["wall_s"] > 0 and "numpy" in m["versions"]
    json.dumps(m)  # JSON-able as it stands


def test_logging_subsets():
    full = Simulator(build_reference()).run(1.0)
    sub = Simulator(build_reference(), log=["plant.y", "sensor.y"]).run(1.0)
    assert sub.names == ["plant.y", "sensor.y"]
    assert "ctrl.u" not in sub and "plant.y" in sub
    for name in sub.names:  # logging does not change the numbers
        assert np.array_equal(sub[name], full[name])
    none = Simulator(build_reference(), log=None).run(1.0)
    assert none.names == [] and none.metadata["ticks"] == 2001
    with pytest.raises(DiagramError, match=r"unknown output\(s\): \['plant.q'\]"):
        Simulator(build_reference(), log=["plant.q"])


def test_until_stops_at_the_right_tick():
    exact = exact_reference(2.0)["x"][:, 0]
    k_stop = int(np.argmax(exact > 0.5))  # first tick where x > 0.5
    assert 0 < k_stop < 4000 and exact[k_stop - 1] < 0.5 - 1e-6 < 0.5 + 1e-6 < exact[k_stop]
    res = Simulator(build_reference()).run(10.0, until=("plant.y", lambda y: y[0] > 0.5))
    assert res.metadata["stop_reason"] == "until plant.y"
    assert res.metadata["ticks"] == k_stop + 1
    assert res.metadata["t_final"] == k_stop / 2000
    assert len(res["plant.y"]) == k_stop + 1 and res["plant.y"][-1, 0] > 0.5
    assert np.all(res["plant.y"][:-1, 0] <= 0.5)
    assert len(res["sensor.y"]) == k_stop // 10 + 1
    # a stop condition on a slow signal is tested at every tick on its held value
    res2 = Simulator(build_reference()).run(10.0, until=("sensor.y", lambda y: y[0] > 0.5))
    k2 = res2.metadata["ticks"] - 1
    assert k2 % 10 == 0 and k2 >= k_stop and len(res2["sensor.y"]) == k2 // 10 + 1
    with pytest.raises(DiagramError, match="until: no output 'plant.q'"):
        Simulator(build_reference()).run(1.0, until=("plant.q", lambda y: True))


def test_save_load_round_trip(tmp_path, res2):
    res2.summary["note"] = {"gain_margin": np.float64(0.25), "ok": np.bool_(True)}
    try:
        path = res2.save(tmp_path / "run")
    finally:
        res2.summary.clear()
    assert path.name == "run.npz" and path.exists()
    back = Results.load(path)
    assert back.names == res2.names and back.base == res2.base
    for name in res2.names:
        assert np.array_equal(back[name], res2[name])
        assert back[name].dtype == res2[name].dtype
        assert np.array_equal(back.time(name), res2.time(name))
        assert back.stride(name) == res2.stride(name)
    assert back.metadata == json.loads(json.dumps(res2.metadata))
    assert back.summary == {"note": {"gain_margin": 0.25, "ok": True}}


def test_plot_draws_each_component(res2):
    fig = res2.plot("plant.y", "ctrl.u")  # one axis per signal
    top, bottom = fig.axes
    assert [ln.get_label() for ln in top.get_lines()] == ["plant.y[0]", "plant.y[1]"]
    assert np.array_equal(top.get_lines()[1].get_ydata(), res2["plant.y"][:, 1])
    assert np.array_equal(bottom.get_lines()[0].get_xdata(), res2.time("ctrl.u"))
    import matplotlib.pyplot as plt

    _, ax = plt.subplots()
    assert res2.plot("plant.y", "ctrl.u", ax=ax) is ax  # all on one given axis
    assert [ln.get_label() for ln in ax.get_lines()] == ["plant.y[0]", "plant.y[1]", "ctrl.u"]
    plt.close(ax.figure)
