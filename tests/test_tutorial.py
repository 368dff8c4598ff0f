"""docs/tutorial.md: its example runs, and every number it quotes is checked against an
independent computation (scipy.signal.dlsim, control.sample_system, the exact ZOH
discretisation of the motor, the sensor's sampling)."""

from __future__ import annotations

import re
from pathlib import Path

import control
import matplotlib.pyplot as plt
import numpy as np
import pytest
import scipy.linalg
import scipy.signal
from helpers.seeing import drawn_from

PAGE = Path(__file__).resolve().parents[1] / "docs" / "tutorial.md"


@pytest.fixture(scope="module")
def tutorial(tmp_path_factory):
    code = re.findall(r"```python\n(.*?)```", PAGE.read_text(), flags=re.S)
    assert len(code) == 1
    out = tmp_path_factory.mktemp("tutorial")
    ns: dict = {}
    cwd = Path.cwd()
    try:
        import os

        os.chdir(out)
        exec(compile(code[0], str(PAGE), "exec"), ns)  # noqa: S102 - the page's own example
    finally:
        os.chdir(cwd)
        plt.close("all")
    assert (out / "tutorial_servo.png").stat().st_size > 10_000
    ns["drawn"] = out / "tutorial_diagram.svg"
    return ns


def test_the_page_shows_the_drawing_of_its_diagram(tutorial):
    """docs/figures/tutorial_diagram.svg is the drawing of the diagram the page builds now
    (each SVG says the SHA-256 of the DOT text it was drawn from)."""
    digest = drawn_from(tutorial["d"].to_dot())
    assert drawn_from(tutorial["drawn"]) == digest
    assert drawn_from(PAGE.parent / "figures" / "tutorial_diagram.svg") == digest, (
        "docs/figures/tutorial_diagram.svg is stale: copy the tutorial's new drawing there")


def _quoted(label: str) -> list[float]:
    row = next(ln for ln in PAGE.read_text().splitlines() if ln.startswith(f"| {label}"))
    return [float(v) for v in re.findall(r"-?\d+\.\d+", row.split("|")[2])]


def test_the_quoted_numbers_are_the_run(tutorial):
    n = tutorial["numbers"]
    peak, at = _quoted("peak angle")
    assert round(n["peak_rad"], 3) == peak and round(n["peak_time_s"], 3) == at
    assert round(n["error_at_1.5s_rad"], 3) == _quoted("error at t = 1.5 s")[0]
    assert round(n["final_error_rad"], 3) == _quoted("error at the end")[0]
    assert round(n["max_voltage_V"], 2) == _quoted("largest voltage")[0]
    assert f"{100 * (n['peak_rad'] - 1.0):.1f} %" in PAGE.read_text()


def test_rates_and_the_supervisor(tutorial):
    res = tutorial["res"]
    for name, dt in (("ctrl.pid.u", 0.001), ("sensor.y", 0.002), ("filt.y", 0.002),
                     ("ramp.y", 0.01)):
        assert np.allclose(np.diff(res.time(name)), dt)
    r, tr = res["ramp.y"][:, 0], res.time("ramp.y")
    assert np.abs(np.diff(r)).max() == pytest.approx(2.0 * 0.01)  # 2 rad/s
    assert r[np.searchsorted(tr, 0.5)] == pytest.approx(1.0) and r[-1] == pytest.approx(0.5)


def test_sensor_holds_the_motor_angle(tutorial):
    res = tutorial["res"]
    t, angle = res.time("motor.y"), res["motor.y"][:, 0]
    ts, ys = res.time("sensor.y"), res["sensor.y"][:, 0]
    assert np.array_equal(ys, angle[np.searchsorted(t, ts)])


def test_filter_is_the_sampled_python_control_filter(tutorial):
    res = tutorial["res"]
    sysd = control.sample_system(control.ss(control.tf([1.0], [0.003, 1.0])), 0.002)
    want = scipy.signal.dlsim((sysd.A, sysd.B, sysd.C, sysd.D, 0.002), res["sensor.y"])[1]
    assert np.abs(res["filt.y"] - want).max() < 1e-12


def test_pid_is_its_transfer_function_on_the_logged_error(tutorial):
    res = tutorial["res"]
    assert not res["ctrl.pid.saturated"].any()
    e, T = res["ctrl.err.y"][:, 0], 0.001
    kp, ki, kd = 10.0, 15.0, 0.4
    Tf = kd / (kp * 20.0)
    want = (kp * e + scipy.signal.dlsim(([ki * T], [1.0, -1.0], T), e)[1][:, 0]
            + scipy.signal.dlsim(([kd, -kd], [Tf + T, -Tf], T), e)[1][:, 0])
    assert np.abs(res["ctrl.pid.u"][:, 0] - want).max() < 1e-9


def test_motor_is_the_exact_discretisation_under_the_logged_voltage(tutorial):
    res = tutorial["res"]
    tau, K, T = 0.05, 2.0, 0.001
    A = np.array([[0.0, 1.0], [0.0, -1.0 / tau]])
    B = np.array([[0.0], [K / tau]])
    M = scipy.linalg.expm(np.block([[A, B], [np.zeros((1, 3))]]) * T)
    Ad, Bd = M[:2, :2], M[:2, 2:]
    x, u, out = np.zeros(2), res["ctrl.pid.u"][:, 0], []
    for v in u:
        out.append(x[0])
        x = Ad @ x + Bd[:, 0] * v
    assert np.abs(res["motor.y"][:, 0] - out).max() < 1e-9
