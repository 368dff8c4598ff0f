"""``smcosim draw`` and ``smcosim show``: seeing a diagram and a run from the command line.

``smcosim draw [--case NAME] [--depth N] --out FILE``
    Draws the diagram of a registered case (`diagrams.registry`; default ``section7``) with
    `diagrams.drawing`: ``FILE.svg``, ``.png`` or ``.pdf`` through
    Graphviz's ``dot``; ``FILE.dot`` writes the DOT text (no Graphviz needed).
``smcosim show RESULTS [SIGNAL ...] [--out FILE.png]``
    Lists every signal of a results file (shape, rate, unit, samples), or the named ones;
    ``--out`` plots the named signals, one axis each, with their limits (`Results.plot`).

The case's diagram is built by its registry entry's ``build`` (the registry imports it).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from .exit_status import UsageError

__all__ = ["add_see_parsers"]


def _case_diagram(name: str) -> Any:
    """The `Diagram` the case ``name`` builds (its registry entry's ``build``)."""
    from ..registry import UnknownCaseError, case

    try:
        build = case(name).load("build")
    except UnknownCaseError as exc:
        raise UsageError(f"--case: {exc}") from None
    return build().diagram


def _draw(args: argparse.Namespace) -> int:
    out = Path(args.out)
    fmt = out.suffix.lstrip(".").lower()
    if fmt not in ("dot", "svg", "png", "pdf"):
        raise UsageError(f"--out {args.out!r}: the suffix must be .svg, .png, .pdf or .dot")
    if args.depth is not None and args.depth < 0:
        raise UsageError(f"--depth {args.depth}: must be >= 0")
    if not out.parent.is_dir():
        raise UsageError(f"--out {args.out!r}: no folder {str(out.parent)!r}")
    diagram = _case_diagram(args.case)
    if fmt == "dot":
        out.write_text(diagram.to_dot(depth=args.depth), encoding="utf-8")
    else:
        diagram.draw(out, depth=args.depth, dpi=args.dpi)
    sys.stdout.write(f"wrote {out} (diagram {diagram.name!r}, depth "
                     f"{'all' if args.depth is None else args.depth})\n")
    return 0


def _show(args: argparse.Namespace) -> int:
    from ..results import Results, ResultsFormatError

    try:
        res = Results.load(args.results)
    except (FileNotFoundError, ResultsFormatError) as exc:
        raise UsageError(str(exc)) from None
    try:
        names = [res.leaf(n) and n for n in args.signals] or None
    except KeyError as exc:
        raise UsageError(str(exc.args[0])) from None
    if args.out is not None:
        if not names:
            raise UsageError("--out plots the signals named: give at least one SIGNAL")
        fig = res.plot(*names)
        fig.savefig(args.out, dpi=args.dpi)
    from ..results_view import table_text

    sys.stdout.write(table_text(res, names) + "\n")
    if args.out is not None:
        sys.stdout.write(f"wrote {args.out}\n")
    return 0


def add_see_parsers(sub: Any) -> None:
    """Add ``draw`` and ``show`` to the ``smcosim`` sub-parsers ``sub``."""
    draw = sub.add_parser("draw", help="draw a case's block diagram (SVG, PNG, PDF or DOT)")
    draw.add_argument("--case", default="section7",
                      help="a registered case (smcosim cases) whose diagram to draw "
                           "(default: section7)")
    draw.add_argument("--depth", type=int, default=None,
                      help="levels of sub-diagrams drawn as clusters (default: all; 0: none)")
    draw.add_argument("--out", required=True, help="FILE.svg, FILE.png, FILE.pdf or FILE.dot")
    draw.add_argument("--dpi", type=float, default=None, help="resolution of a PNG")
    draw.add_argument("--debug", action="store_true", help="show tracebacks")
    draw.set_defaults(func=_draw)
    show = sub.add_parser("show", help="list (and plot) the signals of a results file")
    show.add_argument("results", help="a results file (results.npz of smcosim run)")
    show.add_argument("signals", nargs="*", metavar="SIGNAL", help="signals to list and plot")
    show.add_argument("--out", default=None, help="plot the signals into this image file")
    show.add_argument("--dpi", type=float, default=120.0, help="resolution of the plot")
    show.add_argument("--debug", action="store_true", help="show tracebacks")
    show.set_defaults(func=_show)
