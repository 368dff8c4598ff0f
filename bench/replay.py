"""Benchmark of ``smcosim replay``: the Section 7 run written as the browser replay page.

Prints the cost of rebuilding the case from ``results.npz`` (``load_s``), of gathering the
page's data (``data_s``: every frame's forward kinematics in one CasADi map, the panels, every
logged signal's envelope) and per frame (``per_frame_ms``, that time over the frames), of
writing the page (``write_s``: JSON, plotly.js, the file), the whole (``total_s``), the frames,
the signals and the page's size, split into plotly.js and the data, and the machine's load
average (the numbers are noisy on a shared machine). ``--repeat N`` writes it N times and
reports the fastest. ``--browser`` also opens the page in headless Chromium (Debian's
``chromium`` and ``chromium-driver``; WebGL in software, SwiftShader) and reports the time
until the page is drawn (``browser_ready_s``) and per timeline step (``browser_step_ms``,
the mean of 30 steps: the robot's 3-D view redrawn, the cursor moved). With ``--json``: one
JSON object with those keys. Without ``--results`` the Section 7 case study is run first
(not timed).

    python bench/replay.py [--results out/results.npz] [--fps 30] [--repeat 3] [--browser]
                           [--json]
"""

from __future__ import annotations

import json
import os
import tempfile
import time
from pathlib import Path

from animate import replay_arguments, saved_run  # bench/animate.py, beside this script

from diagrams.fig1.animation import load_run
from diagrams.fig1.replay import page_html, plotly_js
from diagrams.fig1.replay_data import replay_data


def bench(results: Path, fps: float, out: Path) -> dict[str, float]:
    """Time one replay page of ``results`` into ``out``."""
    t0 = time.perf_counter()
    case = load_run(results)
    t1 = time.perf_counter()
    data = replay_data(case, fps=fps)
    t2 = time.perf_counter()
    out.write_text(page_html(data), encoding="utf-8")
    t3 = time.perf_counter()
    frames = len(data["frames"]["t"])
    size = out.stat().st_size
    js = len(plotly_js().encode())
    return {"load_s": t1 - t0, "data_s": t2 - t1, "write_s": t3 - t2, "total_s": t3 - t0,
            "frames": frames, "per_frame_ms": 1e3 * (t2 - t1) / frames, "fps": fps,
            "signals": len(data["signals"]), "file_bytes": size, "plotly_js_bytes": js,
            "data_bytes": size - js, "load_avg_1min": os.getloadavg()[0],
            "cpus": os.cpu_count()}


def browser(page: Path) -> dict[str, float]:
    """Open ``page`` in headless Chromium: seconds until drawn, ms per timeline step."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = "/usr/bin/chromium"
    for arg in ("--headless=new", "--no-sandbox", "--window-size=1400,900",
                "--use-angle=swiftshader", "--enable-unsafe-swiftshader"):
        opts.add_argument(arg)
    driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=opts)
    try:
        t0 = time.perf_counter()
        driver.get(page.resolve().as_uri())
        while driver.execute_script("return document.body.dataset.ready") != "1":
            time.sleep(0.05)
        ready = time.perf_counter() - t0
        step = driver.execute_script(
            "const r = window.smcosimReplay, n = r.data.frames.t.length, t = performance.now();"
            "for (let i = 0; i < 30; i++) r.show(Math.floor(i * (n - 1) / 29));"
            "return (performance.now() - t) / 30;")
    finally:
        driver.quit()
    return {"browser_ready_s": ready, "browser_step_ms": step}


def main() -> None:
    ap = replay_arguments(__doc__)
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--browser", action="store_true")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        results = saved_run(args.results, Path(tmp))
        runs = [bench(results, args.fps, Path(tmp) / "replay.html")
                for _ in range(max(1, args.repeat))]
        out = min(runs, key=lambda r: r["total_s"])
        if args.browser:
            out.update(browser(Path(tmp) / "replay.html"))
    if args.json:
        print(json.dumps(out))
        return
    print(f"replay page of {results}: {out['frames']} frames at {out['fps']:g} fps, "
          f"{out['signals']} signals; load {out['load_s']:.2f} s, data {out['data_s']:.2f} s "
          f"({out['per_frame_ms']:.1f} ms/frame), write {out['write_s']:.2f} s, total "
          f"{out['total_s']:.2f} s; {out['file_bytes'] / 1e6:.2f} MB (plotly.js "
          f"{out['plotly_js_bytes'] / 1e6:.2f} MB, data {out['data_bytes'] / 1e6:.2f} MB); "
          f"load average {out['load_avg_1min']:.1f} on {out['cpus']} cores")
    if args.browser:
        print(f"headless Chromium (software WebGL): drawn in {out['browser_ready_s']:.1f} s, "
              f"{out['browser_step_ms']:.0f} ms per timeline step")


if __name__ == "__main__":
    main()
