"""Benchmark of ``smcosim animate``: the Section 7 run replayed as an MP4.

Prints the cost of rebuilding the case from ``results.npz`` and precomputing every frame's
forward kinematics (``setup_s``), the rendering and encoding of all frames (``render_s``) and
per frame (``per_frame_ms``), the frames and the file's size, and the machine's load average
(the numbers are noisy on a shared machine). With ``--json``: one JSON object with those keys.
Without ``--results`` the Section 7 case study is run first (not timed).

    python bench/animate.py [--results out/results.npz] [--fps 30] [--speed 1] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

from diagrams.fig1.animation import Animation, load_run


def bench(results: Path, fps: float, speed: float, out: Path) -> dict[str, float]:
    """Time one replay of ``results`` into ``out``."""
    t0 = time.perf_counter()
    anim = Animation(load_run(results), fps=fps, speed=speed)
    t1 = time.perf_counter()
    anim.save(out, progress=False)
    t2 = time.perf_counter()
    return {"setup_s": t1 - t0, "render_s": t2 - t1, "frames": anim.frames,
            "per_frame_ms": 1e3 * (t2 - t1) / anim.frames, "fps": fps,
            "file_bytes": out.stat().st_size, "load_avg_1min": os.getloadavg()[0],
            "cpus": os.cpu_count()}


def replay_arguments(doc: str) -> argparse.ArgumentParser:
    """The options of the two replay benches (this one and bench/replay.py): ``--results``,
    ``--fps`` and ``--json``, described by the first line of ``doc``."""
    ap = argparse.ArgumentParser(description=doc.split("\n")[0])
    ap.add_argument("--results", type=Path, default=None)
    ap.add_argument("--fps", type=float, default=30.0)
    ap.add_argument("--json", action="store_true")
    return ap


def saved_run(results: Path | None, folder: Path) -> Path:
    """``results``, or (None) the Section 7 case study run now (not timed) and saved in
    ``folder``."""
    if results is not None:
        return results
    from diagrams.cases.section7.case_study import run_case_study

    return run_case_study(progress=False).results.save(folder / "results.npz")


def main() -> None:
    ap = replay_arguments(__doc__)
    ap.add_argument("--speed", type=float, default=1.0)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        results = saved_run(args.results, Path(tmp))
        out = bench(results, args.fps, args.speed, Path(tmp) / "run.mp4")
    if args.json:
        print(json.dumps(out))
        return
    print(f"replay of {results}: {out['frames']} frames at {out['fps']:g} fps; setup "
          f"{out['setup_s']:.2f} s, render {out['render_s']:.1f} s "
          f"({out['per_frame_ms']:.0f} ms/frame), {out['file_bytes'] / 1e6:.2f} MB; load "
          f"average {out['load_avg_1min']:.1f} on {out['cpus']} cores")


if __name__ == "__main__":
    main()
