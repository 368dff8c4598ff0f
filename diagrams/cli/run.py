"""``smcosim run``: its options and the command (a registered case, or a robot of one's own,
run into a folder written all at once; Ctrl-C or a failure keeps the partial results)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from .exit_status import RunFailed, UsageError
from .options import add_mode

__all__ = ["add_run_parser", "case_runner", "run_command"]


def add_run_parser(sub: Any) -> Any:
    """Add ``smcosim run`` to the command's sub-parsers; returns its parser."""
    run = sub.add_parser("run", help="run the Section 7 case study and write Figs 5-12")
    run.add_argument("--out", default="out", help="output folder (default: out)")
    run.add_argument("--plant", choices=("native", "fmu"), default=None,
                     help="robot plant: the native CasADi block or the PUMA-560 FMU")
    run.add_argument("--fmu", default=None, metavar="PATH",
                     help="run this plant FMU (model exchange; input tau, outputs q, qd)")
    run.add_argument("--integrator", choices=("rk4", "solve_ivp"), default="rk4")
    add_mode(run)
    run.add_argument("--case", default=None,
                     help="a registered case (smcosim cases): section7 (default, the PUMA-560), "
                          "panda, or one a package adds")
    run.add_argument("--robot", default=None, metavar="URDF",
                     help="a robot of one's own (with --task; docs/own_robot.md)")
    run.add_argument("--task", default=None, metavar="TOML",
                     help="the task file placing the Section 7 task for --robot")
    run.add_argument("--format", choices=("png", "svg", "pdf"), default="png",
                     help="file format of the figures (default: png)")
    run.add_argument("--dpi", type=float, default=None,
                     help="resolution of the figures (default: 120)")
    bar = run.add_mutually_exclusive_group()
    bar.add_argument("--progress", dest="progress", action="store_const", const=True,
                     default=None, help="progress bar on stderr even when it is not a terminal")
    bar.add_argument("--no-progress", dest="progress", action="store_const", const=False,
                     help="no progress bar")
    run.add_argument("--animate", action="store_true",
                     help="also write run.mp4, the robot's run replayed (smcosim animate)")
    run.add_argument("--replay", action="store_true",
                     help="also write replay.html, the run in the browser (smcosim replay)")
    run.add_argument("--debug", action="store_true", help="show tracebacks")
    run.set_defaults(func=run_command)
    return run


def run_command(args: argparse.Namespace) -> int:
    """``smcosim run``: the exit status (0, or 130 when interrupted during the run)."""
    from .. import errors
    from ..outfolder import StagedFolder

    run = _robot_runner(args) if args.robot or args.task else case_runner(args.case or "section7")

    plant = _plant(args)
    figures = _figure_options(run, args)
    stage = StagedFolder(args.out)  # refuses a bad --out before any time is spent
    interrupted = (KeyboardInterrupt, *[e for e in (getattr(errors, "SimulationInterrupted",
                                                            None),) if e is not None])
    try:
        report = run(stage.path, plant=plant, integrator=args.integrator,
                     progress=args.progress, **_mode_option(run, args.mode), **figures)
    except BaseException as exc:
        stage.discard()
        if isinstance(exc, interrupted):
            sys.stderr.write(f"smcosim run: interrupted; {args.out} left as it was; "
                             f"{_save_partial(exc, stage.out)}\n")
            return 130
        if isinstance(exc, errors.SimulationError):
            raise RunFailed(f"{exc} ({_save_partial(exc, stage.out)})") from exc
        raise
    out = stage.commit()
    sys.stdout.write(report.replace(str(stage.path), str(out)))
    _say_mode("run", out / "summary.json", args.mode)
    if args.animate:  # after the commit: a failed replay keeps the run's results
        from ..fig1.animate_cli import animate_into

        sys.stdout.write(f"wrote {animate_into(out, args.progress)}\n")
    if args.replay:
        from ..fig1.replay import replay_into

        sys.stdout.write(f"wrote {replay_into(out)}\n")
    return 0


def case_runner(name: str) -> Any:
    """``run(out, plant=, integrator=, progress=) -> report`` of the case ``--case`` names
    (`diagrams.registry`)."""
    from ..registry import UnknownCaseError, case

    try:
        return case(name).load("run")
    except UnknownCaseError as exc:
        raise UsageError(f"--case: {exc}") from None


def _robot_runner(args: argparse.Namespace) -> Any:
    """``run(out, ...)`` of ``--robot URDF --task TOML`` (`diagrams.cases.robot`)."""
    if not (args.robot and args.task) or args.case is not None:
        raise UsageError("--robot URDF and --task TOML go together, without --case")
    for opt, path in (("--robot", args.robot), ("--task", args.task)):
        if not Path(path).is_file():
            raise UsageError(f"{opt} {path!r}: no such file")
    from functools import partial

    from ..cases.robot import run_and_write_robot

    return partial(run_and_write_robot, args.robot, args.task)


def _plant(args: argparse.Namespace) -> Any:
    """The plant the options ask for: "native", "fmu", or the Path of a given FMU."""
    if args.fmu is None:
        return args.plant
    if args.plant == "native" and args.plant_given:
        raise UsageError("--fmu PATH runs that FMU as the plant; it cannot go with "
                         "--plant native")
    fmu = Path(args.fmu)
    if not fmu.is_file():
        raise UsageError(f"--fmu {args.fmu!r}: no such file")
    return fmu


def _save_partial(exc: BaseException, out: Path) -> str:
    """Save the results an exception carries into ``OUT.partial``; say where (or why not)."""
    from ..outfolder import partial_folder

    results = getattr(exc, "results", None)
    if results is None:
        return "no partial results"
    folder = partial_folder(out)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        results.save(folder / "results.npz")
    except OSError as err:
        return f"partial results not saved ({err})"
    return f"partial results in {folder / 'results.npz'}"


def _mode_option(run: Any, mode: str) -> dict[str, str]:
    """``{"mode": mode}`` for a case's ``run`` that takes it; a case whose ``run`` has no
    ``mode`` parameter runs as it is (only the default ``--mode auto`` is accepted for it)."""
    if _takes(run, "mode"):
        return {"mode": mode}
    if mode != "auto":
        raise UsageError(f"--mode {mode}: this case's run() takes no mode")
    return {}


def _figure_options(run: Any, args: argparse.Namespace) -> dict[str, Any]:
    """``{"figures": {"fmt": ..., "dpi": ...}}`` for the runner when ``--format`` or
    ``--dpi`` is given (checked before the run), else ``{}``; a case whose ``run`` takes no
    ``figures`` is refused with them."""
    if args.format == "png" and args.dpi is None:
        return {}
    if not _takes(run, "figures"):
        raise UsageError("--format/--dpi: this case's run() takes no figures option")
    from ..fig1.figures import DPI, check_figure_options

    dpi = DPI if args.dpi is None else args.dpi
    try:
        check_figure_options(args.format, dpi)
    except ValueError as exc:
        raise UsageError(f"--dpi/--format: {exc}") from None
    return {"figures": {"fmt": args.format, "dpi": dpi}}


def _takes(run: Any, name: str) -> bool:
    """Whether ``run`` accepts the keyword ``name`` (or any keyword)."""
    import inspect

    params = inspect.signature(run).parameters.values()
    return any(p.name == name or p.kind is p.VAR_KEYWORD for p in params)


def _say_mode(cmd: str, summary: Path, asked: str) -> None:
    """One stderr line: which simulator ran (``summary.json``'s ``mode``)."""
    import json

    try:
        used = json.loads(summary.read_text()).get("mode", "?")
    except (OSError, ValueError):
        return
    sys.stderr.write(f"smcosim {cmd}: ran {used} (--mode {asked})\n")
