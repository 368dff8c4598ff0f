"""``smcosim sweep``: its options and the command (a parameter sweep or Monte-Carlo study on
Dask, `diagrams.sweep`)."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from .options import MODES

__all__ = ["add_sweep_parser", "sweep_command"]


def add_sweep_parser(sub: Any) -> Any:
    """Add ``smcosim sweep`` to the command's sub-parsers; returns its parser."""
    sw = sub.add_parser("sweep", help="run a parameter sweep / Monte-Carlo study on Dask")
    sw.add_argument("spec", help="the sweep spec (TOML)")
    sw.add_argument("--out", required=True, help="output folder (rerun into it to resume)")
    sw.add_argument("--scheduler", default=None,
                    help="address of a Dask scheduler (default: $SMCOSIM_SCHEDULER, else a "
                         "LocalCluster)")
    sw.add_argument("--workers", type=int, default=None,
                    help="LocalCluster processes (default: one per core; 0: run serially)")
    sw.add_argument("--point", type=int, action="append", default=None,
                    help="run only this point index (repeatable), e.g. to rerun one seed")
    sw.add_argument("--keep-results", action="store_true", help="save each point's results")
    sw.add_argument("--mode", choices=MODES, default=None,
                    help="pass mode= to the target (the Section 7 studies: auto by default)")
    sw.add_argument("--retry-failed", action="store_true", help="rerun failed points")
    sw.add_argument("--no-progress", dest="progress", action="store_false",
                    help="no progress bar")
    sw.set_defaults(func=sweep_command)
    return sw


def sweep_command(args: argparse.Namespace) -> int:
    """``smcosim sweep``: 0, 1 when some point failed, 2 for a bad spec, 130 when
    interrupted."""
    from ..errors import SimulationInterrupted
    from ..sweep import SpecError, SweepSpec, run_sweep

    try:
        spec = SweepSpec.from_toml(args.spec)
        if args.keep_results:
            spec.keep_results = True
        if args.mode is not None:  # the target's own `mode` parameter (docs/sweeps.md)
            spec.fixed["mode"] = args.mode
        rep = run_sweep(spec, args.out, scheduler=args.scheduler, workers=args.workers,
                        progress=None if args.progress else False,
                        retry_failed=args.retry_failed, only=args.point)
    except SpecError as exc:
        sys.stderr.write(f"smcosim sweep: {exc}\n")
        return 2
    except (KeyboardInterrupt, SimulationInterrupted):
        sys.stderr.write(f"smcosim sweep: interrupted; the points finished so far are in "
                         f"{args.out} (rerun the same command to resume)\n")
        return 130
    sys.stdout.write(f"sweep {spec.name}: {rep.points} points, {rep.ran} run ({rep.failed} "
                     f"failed), {rep.skipped} already done; {rep.wall_s:.1f} s on "
                     f"{rep.where}\nwrote {rep.table}\n")
    return 1 if rep.failed else 0
