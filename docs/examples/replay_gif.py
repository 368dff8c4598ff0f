"""The GIF at the top of the README: the Section 7 run replayed, small.

Runs the Section 7 case study, saves its ``results.npz`` and replays it the way ``smcosim
animate`` does, at twice the simulated speed, 5 frames per second and 480 x 360 pixels,
into OUT_DIR/replay.gif (default: docs/figures/)::

    python docs/examples/replay_gif.py [OUT_DIR]
"""

import sys
import tempfile
from pathlib import Path

from diagrams.cases.section7.case_study import run_case_study
from diagrams.fig1.animation import Animation, load_run

SPEED, FPS = 2.0, 5.0


def write_gif(out_dir: Path) -> Path:
    """Replay the Section 7 run into ``out_dir/replay.gif``; returns its path."""
    case = run_case_study(progress=False)
    with tempfile.TemporaryDirectory() as tmp:
        results = case.results.save(Path(tmp) / "results.npz")
        anim = Animation(load_run(results), fps=FPS, speed=SPEED, size=(4.8, 3.6), dpi=100)
    return anim.save(Path(out_dir) / "replay.gif", progress=False)


if __name__ == "__main__":
    target = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parents[1] / "figures"
    print(f"wrote {write_gif(target)}")
