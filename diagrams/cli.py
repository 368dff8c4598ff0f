"""The ``smcosim`` command: run the Section 7 case study, build the PUMA-560 FMU.

``smcosim run --out DIR [--case NAME] [--plant native|fmu] [--fmu PATH]
[--mode auto|compiled|interpreted] [--debug]``
    Runs a case (`diagrams.registry`; default ``section7``: the Fig. 1 loop in the Section
    7.3 conditions; ``--case panda``: the same study on the Franka Panda, docs/panda.md)
    with a progress bar and writes
    Figs 5-12 (``figNN.png``), the results (``results.npz``) and ``summary.json`` into DIR,
    all at once (`diagrams.outfolder`). ``--fmu PATH`` runs a given plant FMU (model
    exchange, parameters ``q0[i]``) instead of the native model or the project's own FMU.
    An interrupted (Ctrl-C) or failed run writes nothing into DIR; what it computed goes to
    ``DIR.partial/results.npz``. ``--mode auto`` (the default) runs the diagram compiled
    (`diagrams.compiled`) when it traces and a C compiler is there, else interpreted, and
    says which on stderr and in ``summary.json`` (``mode``); ``compare`` takes it too.
``smcosim run --robot ROBOT.urdf --task TASK.toml --out DIR``
    The same study on a robot of one's own, placed by a task file (docs/own_robot.md): the
    same figures, ``summary.json`` (with a ``robot`` entry: how every value was chosen) and
    claims, through the same code.
``smcosim build-fmu --out PATH``
    Builds the PUMA-560 plant FMU from the project's CasADi model; a PATH that is a folder
    gets ``PATH/smcosim_puma560.fmu``.

``smcosim export-fmu --out PATH [--diagram MODULE:ATTR] [--step S]``
    Exports a diagram with exposed inputs and outputs as an FMI 2.0 co-simulation FMU
    (`diagrams.export`); by default the Section 7 controller (everything of Fig. 1 but the
    robot) with the communication step T_s; ``--case NAME``: that case's exported diagram.

``smcosim export-ssp --out PATH [--case section7]``
    Writes an SSP 1.0 package of the case's loop of FMUs (`diagrams.ssp.cli`).

``smcosim linearize --at T --out DIR [--case section7|panda] [--inputs ...] [--outputs ...]``
    Linearises the case's diagram at time T of its run (`diagrams.linear.command`) and
    writes the state-space matrices (npz and tables), the poles and a Bode figure.

``smcosim compare --out DIR [--case section7] [--variants fixed,adaptive,adaptive-exact,qp]``
    Runs the case four ways (the paper's fixed switching gains, adaptive gains following eq
    (22)/(30) or the exact bound, a QP in place of the PCA and RRS; `diagrams.fig1.compare`)
    and writes ``comparison.json``, ``comparison.md`` and ``comparison.png`` into DIR. A case
    takes part when its registry entry has ``comparison() -> (build, analyse)``.

``smcosim bound-audit --out DIR [--case section7|panda] [--ticks N] [--horizon S]``
    Audits the u+ bounds against the loop (`diagrams.fig1.audit`): at N ticks per switching
    law where a bound is near or above the gain (and N/3 control ticks), the empirical least
    amplitude from a snapshot of the run; writes ``bound_audit.json`` and ``bound_audit.png``.

``smcosim animate RESULTS --out FILE.mp4|FILE.gif [--speed S] [--fps F]``
    The robot's run replayed (`diagrams.fig1.animate_cli`); ``smcosim run --animate`` also
    writes ``run.mp4`` into the run's folder.

``smcosim cases``
    Lists the registered cases (built-in, and those packages add through the entry-point
    group ``smcosim.cases``, docs/own_robot.md) and the commands each takes.

Every error is one line on stderr and a non-zero exit (2: bad input, refused before the
run; 1: the run failed; 130: interrupted); ``--debug`` shows the traceback instead.

``smcosim sweep SPEC --out DIR [--scheduler ADDRESS] [--workers N] [--point I]``
    Runs a parameter sweep or Monte-Carlo study (a TOML spec, docs/sweeps.md) on Dask and
    writes ``DIR/table.parquet``; rerunning into ``DIR`` skips the points already done.
    Exit 1 when some point failed (each is a row with its error and traceback).
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path
from typing import Any

from .animate_args import add_animate_parser

__all__ = ["main"]


def _save_partial(exc: BaseException, out: Path) -> str:
    """Save the results an exception carries into ``OUT.partial``; say where (or why not)."""
    from .outfolder import partial_folder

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


def _plant(args: argparse.Namespace) -> Any:
    """The plant the options ask for: "native", "fmu", or the Path of a given FMU."""
    if args.fmu is None:
        return args.plant
    if args.plant == "native" and args.plant_given:
        raise _UsageError("--fmu PATH runs that FMU as the plant; it cannot go with "
                          "--plant native")
    fmu = Path(args.fmu)
    if not fmu.is_file():
        raise _UsageError(f"--fmu {args.fmu!r}: no such file")
    return fmu


def _runner(name: str) -> Any:
    """``run(out, plant=, integrator=, progress=) -> report`` of the case ``--case`` names
    (`diagrams.registry`)."""
    from .registry import UnknownCaseError, case

    try:
        return case(name).load("run")
    except UnknownCaseError as exc:
        raise _UsageError(f"--case: {exc}") from None


def _robot_runner(args: argparse.Namespace) -> Any:
    """``run(out, ...)`` of ``--robot URDF --task TOML`` (`diagrams.cases.robot`)."""
    if not (args.robot and args.task) or args.case is not None:
        raise _UsageError("--robot URDF and --task TOML go together, without --case")
    for opt, path in (("--robot", args.robot), ("--task", args.task)):
        if not Path(path).is_file():
            raise _UsageError(f"{opt} {path!r}: no such file")
    from functools import partial

    from .cases.robot import run_and_write_robot

    return partial(run_and_write_robot, args.robot, args.task)


class _UsageError(ValueError):
    """A bad combination of options."""


def _run(args: argparse.Namespace) -> int:
    from . import errors
    from .outfolder import StagedFolder

    run = _robot_runner(args) if args.robot or args.task else _runner(args.case or "section7")

    plant = _plant(args)
    stage = StagedFolder(args.out)  # refuses a bad --out before any time is spent
    interrupted = (KeyboardInterrupt, *[e for e in (getattr(errors, "SimulationInterrupted",
                                                            None),) if e is not None])
    try:
        report = run(stage.path, plant=plant, integrator=args.integrator,
                     progress=args.progress, **_mode_option(run, args.mode))
    except BaseException as exc:
        stage.discard()
        if isinstance(exc, interrupted):
            sys.stderr.write(f"smcosim run: interrupted; {args.out} left as it was; "
                             f"{_save_partial(exc, stage.out)}\n")
            return 130
        if isinstance(exc, errors.SimulationError):
            raise _RunFailed(f"{exc} ({_save_partial(exc, stage.out)})") from exc
        raise
    out = stage.commit()
    sys.stdout.write(report.replace(str(stage.path), str(out)))
    _say_mode("run", out / "summary.json", args.mode)
    if args.animate:  # after the commit: a failed replay keeps the run's results
        from .fig1.animate_cli import animate_into

        sys.stdout.write(f"wrote {animate_into(out, args.progress)}\n")
    return 0


def _mode_option(run: Any, mode: str) -> dict[str, str]:
    """``{"mode": mode}`` for a case's ``run`` that takes it; a case whose ``run`` has no
    ``mode`` parameter runs as it is (only the default ``--mode auto`` is accepted for it)."""
    import inspect

    params = inspect.signature(run).parameters.values()
    if any(p.name == "mode" or p.kind is p.VAR_KEYWORD for p in params):
        return {"mode": mode}
    if mode != "auto":
        raise _UsageError(f"--mode {mode}: this case's run() takes no mode")
    return {}


def _say_mode(cmd: str, summary: Path, asked: str) -> None:
    """One stderr line: which simulator ran (``summary.json``'s ``mode``)."""
    import json

    try:
        used = json.loads(summary.read_text()).get("mode", "?")
    except (OSError, ValueError):
        return
    sys.stderr.write(f"smcosim {cmd}: ran {used} (--mode {asked})\n")


def _sweep(args: argparse.Namespace) -> int:
    from .errors import SimulationInterrupted
    from .sweep import SpecError, SweepSpec, run_sweep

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


def _add_sweep_parser(sub: Any) -> None:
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
    sw.add_argument("--mode", choices=("auto", "compiled", "interpreted"), default=None,
                    help="pass mode= to the target (the Section 7 studies: auto by default)")
    sw.add_argument("--retry-failed", action="store_true", help="rerun failed points")
    sw.add_argument("--no-progress", dest="progress", action="store_false",
                    help="no progress bar")
    sw.set_defaults(func=_sweep)


class _RunFailed(RuntimeError):
    """The run started and failed; the message says what and where its results went."""


def _compare_case(name: str) -> tuple[Any, Any]:
    """``(build, analyse)`` of a registered case; a `_UsageError` naming what is missing."""
    from .registry import UnknownCaseError, case

    try:
        entry = case(name).load("comparison")
    except UnknownCaseError as exc:
        raise _UsageError(f"--case: {exc} (comparison() must return (build, analyse))") \
            from None
    return entry()


def _cases(args: argparse.Namespace) -> int:
    from .registry import describe

    for name, summary, origin, cmds in describe():
        sys.stdout.write(f"{name:12s} {summary}\n{'':12s} ({origin}; {', '.join(cmds)})\n")
    return 0


def _compare(args: argparse.Namespace) -> int:
    from . import errors
    from .fig1.compare import VARIANTS, run_variants
    from .fig1.compare_report import write_comparison
    from .outfolder import StagedFolder

    names = tuple(v for v in args.variants.split(",") if v)
    bad = [v for v in names if v not in VARIANTS]
    if bad or not names:
        raise _UsageError(f"--variants: unknown variant(s) {bad}; variants: {list(VARIANTS)}")
    build, analyse = _compare_case(args.case)
    stage = StagedFolder(args.out)
    try:
        runs = run_variants(build, analyse, names, t_max=args.t_max, mode=args.mode)
        write_comparison(runs, stage.path, args.case)
    except BaseException as exc:
        stage.discard()
        if isinstance(exc, errors.SimulationError):
            raise _RunFailed(str(exc)) from exc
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


def _add_mode(cmd: Any) -> None:
    cmd.add_argument("--mode", choices=("auto", "compiled", "interpreted"), default="auto",
                     help="auto (default): compiled C when the diagram traces and a C "
                          "compiler is there, else interpreted; or force one")


def _bound_audit(args: argparse.Namespace) -> int:
    from .fig1.audit import audit, write_audit
    from .outfolder import StagedFolder

    if args.ticks < 1:
        raise _UsageError(f"--ticks: must be >= 1, got {args.ticks}")
    if not 0 < args.horizon <= 1.0:
        raise _UsageError(f"--horizon: must be in (0, 1] s, got {args.horizon}")
    build, _ = _compare_case(args.case)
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


def _animate(args: argparse.Namespace) -> int:
    from .fig1.animate_cli import animate_command  # NumPy loads here, inside the guard

    return animate_command(args)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="smcosim", description=__doc__.split("\n")[0])
    parser.add_argument("--debug", action="store_true", help="show tracebacks")
    sub = parser.add_subparsers(dest="cmd", required=True)
    run = sub.add_parser("run", help="run the Section 7 case study and write Figs 5-12")
    run.add_argument("--out", default="out", help="output folder (default: out)")
    run.add_argument("--plant", choices=("native", "fmu"), default=None,
                     help="robot plant: the native CasADi block or the PUMA-560 FMU")
    run.add_argument("--fmu", default=None, metavar="PATH",
                     help="run this plant FMU (model exchange; input tau, outputs q, qd)")
    run.add_argument("--integrator", choices=("rk4", "solve_ivp"), default="rk4")
    _add_mode(run)
    run.add_argument("--case", default=None,
                     help="a registered case (smcosim cases): section7 (default, the PUMA-560), "
                          "panda, or one a package adds")
    run.add_argument("--robot", default=None, metavar="URDF",
                     help="a robot of one's own (with --task; docs/own_robot.md)")
    run.add_argument("--task", default=None, metavar="TOML",
                     help="the task file placing the Section 7 task for --robot")
    bar = run.add_mutually_exclusive_group()
    bar.add_argument("--progress", dest="progress", action="store_const", const=True,
                     default=None, help="progress bar on stderr even when it is not a terminal")
    bar.add_argument("--no-progress", dest="progress", action="store_const", const=False,
                     help="no progress bar")
    run.add_argument("--animate", action="store_true",
                     help="also write run.mp4, the robot's run replayed (smcosim animate)")
    run.add_argument("--debug", action="store_true", help="show tracebacks")
    run.set_defaults(func=_run)
    cmp = sub.add_parser("compare", help="fixed gains, adaptive gains and a QP on one case")
    cmp.add_argument("--out", default="out", help="output folder (default: out)")
    cmp.add_argument("--case", default="section7",
                     help="a registered case (smcosim cases; default: section7)")
    cmp.add_argument("--variants", default="fixed,adaptive,adaptive-exact,qp",
                     help="comma-separated subset of fixed,adaptive,adaptive-exact,qp")
    cmp.add_argument("--t-max", type=float, default=60.0, help="give up after this, s")
    _add_mode(cmp)
    cmp.add_argument("--debug", action="store_true", help="show tracebacks")
    cmp.set_defaults(func=_compare)
    aud = sub.add_parser("bound-audit", help="the u+ bounds against the loop's least amplitude")
    aud.add_argument("--out", default="out", help="output folder (default: out)")
    aud.add_argument("--case", default="section7",
                     help="a registered case (smcosim cases; default: section7)")
    aud.add_argument("--ticks", type=int, default=30, help="audited ticks per law (default 30)")
    aud.add_argument("--horizon", type=float, default=0.03, help="rerun horizon, s (0.03)")
    aud.add_argument("--debug", action="store_true", help="show tracebacks")
    aud.set_defaults(func=_bound_audit)
    _add_sweep_parser(sub)
    add_animate_parser(sub).set_defaults(func=_animate)
    sub.add_parser("cases", help="list the registered cases").set_defaults(func=_cases)
    from .cli_see import add_parsers

    add_parsers(sub, _UsageError)
    sub.add_parser("build-fmu", add_help=False,
                   help="build the PUMA-560 plant FMU (--out PATH; --help for options)")
    sub.add_parser("export-fmu", add_help=False,
                   help="export a diagram (default: the Section 7 controller) as an FMU "
                        "(--out PATH; --help for options)")
    sub.add_parser("export-ssp", add_help=False,
                   help="write an SSP package of a case's loop of FMUs (--out PATH; --help)")
    sub.add_parser("linearize", add_help=False, help="linearise a case at a time of its run "
                   "(--at T --out DIR; --help for options)")
    return parser


def _build_fmu(argv: list[str]) -> int:
    from fmus.build import main_build_fmu

    from .cases.section7.puma560 import puma560

    return int(main_build_fmu(argv, puma560()) or 0)


def _export_fmu(argv: list[str]) -> int:
    from diagrams.export import main_export_fmu

    from .registry import UnknownCaseError, case

    name = "section7"
    if "--case" in argv:  # the case whose diagram is the default (before the exporter's parser)
        at = argv.index("--case")
        if at + 1 >= len(argv):
            raise _UsageError("--case needs a case name (smcosim cases)")
        name, argv = argv[at + 1], argv[:at] + argv[at + 2:]
    try:
        default = case(name).export
        if default is None:
            case(name).load("export")
    except UnknownCaseError as exc:
        raise _UsageError(f"--case: {exc}") from None
    return int(main_export_fmu(argv, default) or 0)


def _export_ssp(argv: list[str]) -> int:
    from diagrams.ssp.cli import main_export_ssp

    return int(main_export_ssp(argv) or 0)


def _linearize(argv: list[str]) -> int:
    from diagrams.linear.command import main_linearize

    # a case's Fig. 1 diagram, by default from the joint servos' command to the joints
    return main_linearize(argv, inputs=["jc.qd_d"], outputs=["robot.q"])


#: Commands whose options their own parser reads (everything after the command's name).
_PASSTHROUGH = {"build-fmu": _build_fmu, "export-fmu": _export_fmu, "export-ssp": _export_ssp,
                "linearize": _linearize}


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``smcosim`` console script; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    head = [a for a in argv[:2] if a != "--debug"][:1]
    if head and head[0] in _PASSTHROUGH:
        rest = argv[argv.index(head[0]) + 1:]
        return _guarded(lambda: _PASSTHROUGH[head[0]]([a for a in rest if a != "--debug"]),
                        head[0], debug)
    args = _parser().parse_args(argv)
    args.plant_given = getattr(args, "plant", None) is not None  # run's options only
    args.plant = getattr(args, "plant", None) or "native"
    return _guarded(lambda: args.func(args), args.cmd, args.debug or debug)


def _guarded(call: Any, cmd: str, debug: bool) -> int:
    """Run ``call``; every exception becomes one line on stderr (``--debug``: re-raised), every
    warning one line ``smcosim CMD: Category: message`` (no echoed source line).

    Exit status 2 for input refused before the run (bad options, parameters, files), 1 for a
    run that failed.
    """
    def show(message: Any, category: type, filename: str, lineno: int, file: Any = None,
             line: Any = None) -> None:
        sys.stderr.write(f"smcosim {cmd}: {category.__name__}: {message}\n")

    try:
        with warnings.catch_warnings():
            if not debug:
                warnings.showwarning = show
            return call()
    except KeyboardInterrupt:  # the run itself answers its own (partial results, exit 130)
        if debug:
            raise
        sys.stderr.write(f"smcosim {cmd}: interrupted while starting; nothing was written\n")
        return 130
    except Exception as exc:
        if debug:
            raise
        if isinstance(exc, _UsageError):
            sys.stderr.write(f"smcosim {cmd}: {exc}\n")
            return 2
        cause = exc.__cause__ if isinstance(exc, _RunFailed) else exc
        sys.stderr.write(f"smcosim {cmd}: {type(cause).__name__}: {exc} "
                         "(--debug shows the traceback)\n")
        return 1 if isinstance(exc, _RunFailed) or not isinstance(exc, (ValueError, OSError,
                                                                        TypeError)) else 2


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
