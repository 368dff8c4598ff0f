"""``smcosim compare`` and ``smcosim bound-audit``: their options and the commands (the
variants of a case side by side, `diagrams.fig1.compare`; the u+ bounds audited against the
loop, `diagrams.fig1.audit`). Both take a case whose registry entry has ``comparison() ->
(build, analyse)``."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from .exit_status import RunFailed, UsageError
from .options import add_mode

__all__ = ["add_audit_parser", "add_compare_parser", "audit_command", "compare_command"]


def add_compare_parser(sub: Any) -> Any:
    """Add ``smcosim compare`` to the command's sub-parsers; returns its parser."""
    cmp = sub.add_parser("compare", help="fixed gains, adaptive gains and a QP on one case")
    cmp.add_argument("--out", default="out", help="output folder (default: out)")
    cmp.add_argument("--case", default="section7",
                     help="a registered case (smcosim cases; default: section7)")
    cmp.add_argument("--variants", default="fixed,adaptive,adaptive-exact,qp",
                     help="comma-separated subset of fixed,adaptive,adaptive-exact,qp")
    cmp.add_argument("--t-max", type=float, default=60.0, help="give up after this, s")
    add_mode(cmp)
    cmp.add_argument("--debug", action="store_true", help="show tracebacks")
    cmp.set_defaults(func=compare_command)
    return cmp


def add_audit_parser(sub: Any) -> Any:
    """Add ``smcosim bound-audit`` to the command's sub-parsers; returns its parser."""
    aud = sub.add_parser("bound-audit", help="the u+ bounds against the loop's least amplitude")
    aud.add_argument("--out", default="out", help="output folder (default: out)")
    aud.add_argument("--case", default="section7",
                     help="a registered case (smcosim cases; default: section7)")
    aud.add_argument("--ticks", type=int, default=30, help="audited ticks per law (default 30)")
    aud.add_argument("--horizon", type=float, default=0.03, help="rerun horizon, s (0.03)")
    aud.add_argument("--debug", action="store_true", help="show tracebacks")
    aud.set_defaults(func=audit_command)
    return aud


def _comparison(name: str) -> tuple[Any, Any]:
    """``(build, analyse)`` of a registered case; a `UsageError` naming what is missing."""
    from ..registry import UnknownCaseError, case

    try:
        entry = case(name).load("comparison")
    except UnknownCaseError as exc:
        raise UsageError(f"--case: {exc} (comparison() must return (build, analyse))") \
            from None
    return entry()


def compare_command(args: argparse.Namespace) -> int:
    """``smcosim compare``: runs the variants, writes ``comparison.*``; exit status 0."""
    from .. import errors
    from ..fig1.compare import VARIANTS, run_variants
    from ..fig1.compare_report import write_comparison
    from ..outfolder import StagedFolder

    names = tuple(v for v in args.variants.split(",") if v)
    bad = [v for v in names if v not in VARIANTS]
    if bad or not names:
        raise UsageError(f"--variants: unknown variant(s) {bad}; variants: {list(VARIANTS)}")
    build, analyse = _comparison(args.case)
    stage = StagedFolder(args.out)
    try:
        runs = run_variants(build, analyse, names, t_max=args.t_max, mode=args.mode)
        write_comparison(runs, stage.path, args.case)
    except BaseException as exc:
        stage.discard()
        if isinstance(exc, errors.SimulationError):
            raise RunFailed(str(exc)) from exc
        raise
    out = stage.commit()
    for n, r in runs.items():
        s = r.analysis.summary
        held = sum(bool(c["holds"]) for c in s["claims"])
        how = r.analysis.results.metadata.get("mode", "interpreted")
        sys.stdout.write(f"{n:9s} finished={s['finished']} t={s['t_finish']:.4f} s, "
                         f"{held}/{len(s['claims'])} claims hold, wall {r.wall_s:.1f} s "
                         f"({how}{', timed' if r.block_us else ''})\n")
    sys.stdout.write(f"wrote comparison.json, comparison.md and comparison.png to {out}\n")
    return 0


def audit_command(args: argparse.Namespace) -> int:
    """``smcosim bound-audit``: writes ``bound_audit.*``; exit status 0."""
    from ..fig1.audit import audit, write_audit
    from ..outfolder import StagedFolder

    if args.ticks < 1:
        raise UsageError(f"--ticks: must be >= 1, got {args.ticks}")
    if not 0 < args.horizon <= 1.0:
        raise UsageError(f"--horizon: must be in (0, 1] s, got {args.horizon}")
    build, _ = _comparison(args.case)
    stage = StagedFolder(args.out)
    try:
        data = write_audit(audit(build(), args.ticks, args.horizon), stage.path, args.case,
                           args.horizon)
    except BaseException:
        stage.discard()
        raise
    out = stage.commit()
    for law, entry in data["ratios"].items():
        for key, r in entry.items():
            text = "no row" if r is None else f"median {r['median']:.3g}, worst {r['worst']:.3g}"
            sys.stdout.write(f"{law} {key} / empirical: {text}\n")
    sys.stdout.write(f"wrote bound_audit.json and bound_audit.png to {out}\n")
    return 0
