"""The browser replay as a user sees it: a real headless Chromium (Debian's ``chromium`` and
``chromium-driver``, which .ci/run installs) opens ``replay.html`` from a local file, with no
network. The page loads with no console error, the robot is drawn (a screenshot of the 3-D
view that is not blank) and is the page's data for the frame shown, moving the timeline with
the keyboard changes the view (two screenshots at different times differ), a click on a time
plot moves the timeline there, and picking a logged signal draws it.

Skipped, saying why, only where Chromium or ChromeDriver is not installed.
"""

from __future__ import annotations

import io
import shutil
import time

import numpy as np
import pytest
from PIL import Image

from diagrams.cases.section7 import build_section7
from diagrams.fig1.case import run_case
from diagrams.fig1.replay import write_replay

CHROMIUM = next((p for p in map(shutil.which, ("chromium", "chromium-browser")) if p), None)
DRIVER = shutil.which("chromedriver")
pytestmark = pytest.mark.skipif(
    CHROMIUM is None or DRIVER is None,
    reason="Chromium or ChromeDriver is not installed (Debian: apt-get install chromium "
           "chromium-driver; .ci/run installs them)")

#: Loading the page (plotly.js parsed, WebGL in software) takes seconds; more when loaded.
READY_S = 240.0


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    case = run_case(build_section7, t_max=0.6, progress=False)
    saved = case.results.save(tmp_path_factory.mktemp("browser") / "results.npz")
    return write_replay(saved, saved.parent, fps=30.0)


@pytest.fixture(scope="module")
def browser():
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    # headless, as root in CI; WebGL (the 3-D view) through the software renderer SwiftShader
    for arg in ("--headless=new", "--no-sandbox", "--window-size=1400,900",
                "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                "--proxy-server=127.0.0.1:9", "--no-first-run", "--disable-dev-shm-usage"):
        opts.add_argument(arg)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(DRIVER), options=opts)
    driver.set_script_timeout(READY_S)
    yield driver
    driver.quit()


def _wait(driver, js: str, what: str, timeout: float = READY_S):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        value = driver.execute_script(js)
        if value:
            return value
        time.sleep(0.25)
    raise AssertionError(f"the page did not {what} within {timeout:.0f} s")


def _settle(driver) -> None:
    """Two animation frames: whatever the last event drew is on screen."""
    driver.execute_async_script("const done = arguments[0]; requestAnimationFrame(() => "
                                "requestAnimationFrame(() => done(1)));")


def _shot(element) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(element.screenshot_as_png)).convert("RGB"),
                      dtype=np.int16)


def _errors(driver) -> list[dict]:
    return [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]


@pytest.fixture(scope="module")
def loaded(page, browser):
    path, data = page
    browser.get(path.resolve().as_uri())
    _wait(browser, "return document.body.dataset.ready === '1'", "become ready")
    _settle(browser)
    return browser, data


def test_the_page_loads_without_console_errors_and_draws_the_robot(loaded):
    from selenium.webdriver.common.by import By

    driver, data = loaded
    assert _errors(driver) == []
    fetched = driver.execute_script("return performance.getEntriesByType('resource')"
                                    ".map(e => e.name).filter(n => !n.startsWith('data:'))")
    assert fetched == [], f"the page fetched {fetched}"
    assert "WebGL" not in driver.find_element(By.ID, "robot").text  # plotly's "no WebGL" note
    img = _shot(driver.find_element(By.ID, "robot"))
    dark = (img.sum(axis=2) < 200).mean()  # the black links, the axes' text
    assert img.shape[0] > 300 and img.shape[1] > 300
    assert dark > 0.002, f"the 3-D view looks blank ({dark:.4%} dark pixels)"
    # the robot's own pixels: what changes when its traces (links, tool, points) are hidden
    show = "Plotly.restyle(document.getElementById('robot'), {visible: %s}, [0, 1, 2, 4, 5])"
    driver.execute_script(show % "false")
    _settle(driver)
    bare = _shot(driver.find_element(By.ID, "robot"))
    driver.execute_script(show % "true")
    robot = (np.abs(img - bare).sum(axis=2) > 60).mean()
    assert robot > 0.002, f"the robot is not drawn ({robot:.4%} of the view is its own)"
    drawn = driver.execute_script(
        "const g = document.getElementById('robot'); return [0, 2].map(i => "
        "[g.data[i].x, g.data[i].y, g.data[i].z]);")
    np.testing.assert_allclose(drawn[0], data["frames"]["links"][0], rtol=0, atol=0)
    np.testing.assert_allclose(np.ravel(drawn[1]), data["frames"]["tool"][0], rtol=0, atol=0)


def test_moving_the_timeline_changes_the_view(loaded):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    driver, data = loaded
    robot = driver.find_element(By.ID, "robot")
    driver.execute_script("window.smcosimReplay.show(0)")
    _settle(driver)
    before = _shot(robot)
    slider = driver.find_element(By.ID, "time")
    slider.send_keys(Keys.END)  # as a user would: the slider's own key
    last = len(data["frames"]["t"]) - 1
    _wait(driver, f"return window.smcosimReplay.frame() === {last}", "move to the end")
    _settle(driver)
    after = _shot(robot)
    changed = (np.abs(after - before).sum(axis=2) > 60).mean()
    assert changed > 0.001, f"the view did not change ({changed:.4%} of its pixels)"
    tool = driver.execute_script("return document.getElementById('robot').data[2].x[0]")
    assert tool == data["frames"]["tool"][last][0]
    assert f"t = {data['frames']['t'][last]:.3f} s" in driver.find_element(By.ID, "clock").text
    slider.send_keys(Keys.HOME)
    _wait(driver, "return window.smcosimReplay.frame() === 0", "move back to the start")
    assert _errors(driver) == []


def test_a_click_on_a_time_plot_moves_the_timeline_there(loaded):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    driver, data = loaded
    driver.execute_script("window.smcosimReplay.show(0)")
    area = driver.find_element(By.CSS_SELECTOR, "#signals .nsewdrag")  # the top plot's area
    w = area.size["width"]
    ActionChains(driver).move_to_element_with_offset(area, int(w * 0.25), 0).click().perform()
    frame = _wait(driver, "return window.smcosimReplay.frame()", "follow the click", 30.0)
    t_end = data["frames"]["t"][-1]
    assert data["frames"]["t"][frame] == pytest.approx(0.75 * t_end, abs=0.05 * t_end)


def test_any_logged_signal_is_one_pick_away(loaded):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select

    driver, data = loaded
    names = [s["signal"] for s in data["signals"]]
    Select(driver.find_element(By.ID, "pick")).select_by_index(names.index("jc.tau"))
    drawn = _wait(driver, "const g = document.getElementById('signals'); const n = "
                  "window.smcosimReplay.fixedTraces; return g.data.length > n && "
                  "g.data[n].name.startsWith('jc.tau') && g.data.slice(n).map(d => d.name);",
                  "draw the picked signal", 30.0)
    assert drawn == [f"jc.tau[{j}]" for j in range(6)]
    assert _errors(driver) == []
