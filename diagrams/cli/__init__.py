"""The ``smcosim`` command: run the Section 7 case study, build the PUMA-560 FMU.

``smcosim run --out DIR [--case NAME] [--plant native|fmu] [--fmu PATH]
[--mode auto|compiled|interpreted] [--debug]``
    Runs a case (`diagrams.registry`; default ``section7``: the Fig. 1 loop in the Section
    7.3 conditions; ``--case panda``: the same study on the Franka Panda, docs/panda.md)
    with a progress bar and writes
    Figs 5-12 (``figNN.png``; ``--format svg|pdf``, ``--dpi N``), the results
    (``results.npz``) and ``summary.json`` into DIR,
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

``smcosim replay RESULTS --out DIR|FILE.html [--fps F]``
    The run in the browser: one self-contained page (`diagrams.fig1.replay`);
    ``smcosim run --replay`` also writes ``replay.html`` into the run's folder.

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

from .animate import add_animate_parser
from .compare import add_audit_parser, add_compare_parser
from .exit_status import guarded
from .passthrough import PASSTHROUGH, add_passthrough_parsers
from .replay import add_replay_parser
from .run import add_run_parser
from .see import add_see_parsers
from .sweep import add_sweep_parser

__all__ = ["build_parser", "main"]


def _cases(args: argparse.Namespace) -> int:
    from ..registry import describe

    for name, summary, origin, cmds in describe():
        sys.stdout.write(f"{name:12s} {summary}\n{'':12s} ({origin}; {', '.join(cmds)})\n")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The ``smcosim`` parser: every sub-command's options (each command's module adds its
    own); the pass-through commands appear only in the help."""
    parser = argparse.ArgumentParser(prog="smcosim", description=__doc__.split("\n")[0])
    parser.add_argument("--debug", action="store_true", help="show tracebacks")
    sub = parser.add_subparsers(dest="cmd", required=True)
    add_run_parser(sub)
    add_compare_parser(sub)
    add_audit_parser(sub)
    add_sweep_parser(sub)
    add_animate_parser(sub)
    add_replay_parser(sub)
    sub.add_parser("cases", help="list the registered cases").set_defaults(func=_cases)
    add_see_parsers(sub)
    add_passthrough_parsers(sub)
    return parser


def _unblock_ctrl_c() -> None:
    """Let Ctrl-C reach the command: a process inherits the signal mask of the thread that
    started it, and a SIGINT blocked there would stay pending for the whole run (the run
    would go on to its end as if Ctrl-C had never been pressed). A SIGINT ignored on purpose
    (``nohup``, a shell's background job: Python then installs no handler) stays ignored."""
    import signal

    if hasattr(signal, "pthread_sigmask") and \
            signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``smcosim`` console script; returns the exit status."""
    _unblock_ctrl_c()
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    head = [a for a in argv[:2] if a != "--debug"][:1]
    if head and head[0] in PASSTHROUGH:
        rest = argv[argv.index(head[0]) + 1:]
        return guarded(lambda: PASSTHROUGH[head[0]]([a for a in rest if a != "--debug"]),
                       head[0], debug)
    args = build_parser().parse_args(argv)
    args.plant_given = getattr(args, "plant", None) is not None  # run's options only
    args.plant = getattr(args, "plant", None) or "native"
    return guarded(lambda: args.func(args), args.cmd, args.debug or debug)
