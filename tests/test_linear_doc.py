"""docs/linear.md: every example runs, in order, and the numbers the page states hold (the
figures' numbers included)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

PAGE = Path(__file__).resolve().parents[1] / "docs" / "linear.md"


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    import os

    code = re.findall(r"```python\n(.*?)```", PAGE.read_text(encoding="utf-8"), flags=re.S)
    assert len(code) >= 6
    ns: dict = {}
    old = os.getcwd()
    os.chdir(tmp_path_factory.mktemp("linear_doc"))
    try:
        for i, block in enumerate(code):
            exec(compile(block, f"{PAGE}[{i}]", "exec"), ns)  # noqa: S102 - the page's code
        ns["_files"] = {p.name: p.stat().st_size for p in Path.cwd().iterdir()}
    finally:
        os.chdir(old)
    return ns


def test_first_examples(page):
    np.testing.assert_allclose(page["pd_poles"], np.sort_complex(np.roots([1, 5, 20])),
                               rtol=1e-12)
    np.testing.assert_allclose(page["sampled_poles"], [0.98755, 0.98755], atol=5e-6)


def test_puma_numbers_of_the_table(page):
    np.testing.assert_allclose(page["servo_poles"], [-100.0] * 6 + [0.0] * 6, atol=1e-9)
    np.testing.assert_allclose(np.sort(page["pd_design"]), [-72.36, -27.64], atol=5e-3)
    assert page["puma_error"] < 1e-9 * 72.4
    m = page["puma_margins"]
    w = np.sqrt((-100.0 ** 2 + np.sqrt(100.0 ** 4 + 4 * 2000.0 ** 2)) / 2)  # w^2(w^2+1e4)=4e6
    assert m["gain_crossover_rad_s"] == pytest.approx(w, rel=1e-9)
    assert m["gain_crossover_rad_s"] == pytest.approx(19.63, abs=5e-3)
    assert m["phase_margin_deg"] == pytest.approx(90 - np.degrees(np.arctan(w / 100)), rel=1e-9)
    assert m["phase_margin_deg"] == pytest.approx(78.9, abs=0.05)
    assert m["gain_margin"] == np.inf


def test_the_bode_figures_plot_the_loop_transfer(page):
    for key in ("curves", "panda_curves"):
        w, mag, phase = page[key][0]
        s = 1j * w
        L = 20.0 * 100.0 / (s * (s + 100.0))
        np.testing.assert_allclose(mag, np.abs(L), rtol=1e-9)
        np.testing.assert_allclose(phase, np.degrees(np.angle(L)), atol=1e-7)
    assert page["_files"]["linear_puma_bode.png"] > 10000
    assert page["_files"]["linear_panda_bode.png"] > 10000


def test_panda_numbers(page):
    assert page["panda_error"] < 1e-9 * 72.4
    assert page["panda_margins"]["phase_margin_deg"] == pytest.approx(78.9, abs=0.05)
    assert page["panda_margins"]["gain_margin"] == np.inf


def test_whole_loop_numbers(page):
    assert page["whole_states"] == 48
    assert page["largest"] == pytest.approx(1.0031, abs=5e-5)
    text = PAGE.read_text(encoding="utf-8")
    assert "|z| = 1.0031 per 5 ms (growth 0.61 s⁻¹)" in text
    assert np.log(page["largest"]) / 0.005 == pytest.approx(0.61, abs=5e-3)


def test_trim_and_units_examples(page):
    np.testing.assert_allclose(page["upright"].states["pend"], [np.pi, 0.0], atol=1e-12)
    np.testing.assert_allclose(page["held"].inputs["pend.u"], [9.81 * 0.5], rtol=1e-12)
    np.testing.assert_allclose(page["upright_poles"], np.sort(np.roots([1, 0.5, -9.81])),
                               rtol=1e-12)
    assert "d/dt of state p[1] stays at 1" in page["no_rest"]
    assert "'enc.angle' [rad] to input 'show.angle' [deg]" in page["refused"]
