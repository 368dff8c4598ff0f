"""``smcosim animate``: its options (no NumPy: the command line builds its parser before the
heavy imports) and the command, which hands over to `diagrams.fig1.animate_cli`."""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["add_animate_parser", "animate_command"]


def add_animate_parser(sub: Any) -> Any:
    """Add ``smcosim animate`` to the command's sub-parsers; returns its parser."""
    an = sub.add_parser("animate", help="replay a run's results.npz as an MP4 or GIF")
    an.add_argument("results", help="a results.npz written by smcosim run")
    an.add_argument("--out", required=True, help="FILE.mp4 or FILE.gif")
    an.add_argument("--fps", type=float, default=30.0, help="frames per second (default 30)")
    an.add_argument("--speed", type=float, default=1.0,
                    help="simulated seconds per second of video (default 1)")
    an.add_argument("--case", default=None,
                    help="the case that wrote RESULTS, when its metadata does not say")
    an.add_argument("--no-progress", dest="progress", action="store_const", const=False,
                    default=None, help="no progress bar")
    an.add_argument("--debug", action="store_true", help="show tracebacks")
    an.set_defaults(func=animate_command)
    return an


def animate_command(args: argparse.Namespace) -> int:
    """``smcosim animate``: the exit status of `diagrams.fig1.animate_cli.animate_command`."""
    from ..fig1.animate_cli import animate_command as replay  # NumPy loads here, guarded

    return replay(args)
