"""``smcosim animate``: the robot's run replayed as an MP4 or GIF (`diagrams.fig1.animation`).

``smcosim animate RESULTS --out FILE.mp4|FILE.gif [--speed 1.0] [--fps 30] [--case NAME]``
    Replays the run saved in ``RESULTS`` (a ``results.npz`` of ``smcosim run``); ``--case``
    names the case for a file whose metadata does not (written before replays existed).
``smcosim run --animate``
    Also writes ``run.mp4`` into the run's output folder (`animate_into`).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

__all__ = ["animate_command", "animate_into", "write_animation"]


def write_animation(results: str | Path, out: str | Path, *, fps: float = 30.0,
                    speed: float = 1.0, build: Any = None,
                    progress: bool | None = None) -> tuple[Path, int]:
    """Replay ``results`` into ``out``; returns ``(out, frames)``.

    The options are checked before the results are read (a `ValueError` naming the option).
    """
    from .animation import Animation, load_run

    out = Path(out)
    if out.suffix.lower() not in (".mp4", ".gif"):
        raise ValueError(f"--out {str(out)!r}: the replay is written as .mp4 or .gif")
    for name, v in (("--fps", fps), ("--speed", speed)):
        if not v > 0:
            raise ValueError(f"{name} must be > 0, got {v!r}")
    if not out.absolute().parent.is_dir():
        raise ValueError(f"--out {str(out)!r}: no folder {str(out.absolute().parent)!r}")
    anim = Animation(load_run(results, build=build), fps=fps, speed=speed)
    return anim.save(out, progress=progress), anim.frames


def animate_into(folder: Path, progress: bool | None = None) -> Path:
    """``smcosim run --animate``: ``folder/run.mp4`` from ``folder/results.npz``."""
    return write_animation(folder / "results.npz", folder / "run.mp4", progress=progress)[0]


def animate_command(args: argparse.Namespace) -> int:
    """``smcosim animate`` with the options of `diagrams.cli.animate`."""
    build = None
    if args.case is not None:
        from diagrams.registry import case

        build = case(args.case).load("build")
    path, frames = write_animation(args.results, args.out, fps=args.fps, speed=args.speed,
                                   build=build, progress=args.progress)
    sys.stdout.write(f"wrote {path} ({frames} frames at {args.fps:g} fps)\n")
    return 0
