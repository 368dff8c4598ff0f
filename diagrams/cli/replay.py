"""``smcosim replay``: its options (no NumPy: the command line builds its parser before the
heavy imports) and the command, which hands over to `diagrams.fig1.replay`."""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["add_replay_parser", "replay_command"]


def add_replay_parser(sub: Any) -> Any:
    """Add ``smcosim replay`` to the command's sub-parsers; returns its parser."""
    rp = sub.add_parser("replay", help="replay a run's results.npz in the browser "
                                       "(one offline HTML page)")
    rp.add_argument("results", help="a results.npz written by smcosim run")
    rp.add_argument("--out", required=True,
                    help="a folder (gets replay.html; made if missing) or FILE.html")
    rp.add_argument("--fps", type=float, default=30.0,
                    help="timeline frames per simulated second (default 30)")
    rp.add_argument("--case", default=None,
                    help="the case that wrote RESULTS, when its metadata does not say")
    rp.add_argument("--debug", action="store_true", help="show tracebacks")
    rp.set_defaults(func=replay_command)
    return rp


def replay_command(args: argparse.Namespace) -> int:
    """``smcosim replay``: the exit status of `diagrams.fig1.replay.replay_command`."""
    from ..fig1.replay import replay_command as replay  # NumPy loads here, guarded

    return replay(args)
