"""The ``smcosim`` commands whose options their own parser reads (everything after the
command's name): ``build-fmu``, ``export-fmu``, ``export-ssp`` and ``linearize``; the main
parser lists them only for ``smcosim --help``."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from .exit_status import UsageError

__all__ = ["PASSTHROUGH", "add_passthrough_parsers"]


def add_passthrough_parsers(sub: Any) -> None:
    """List the pass-through commands among the command's sub-parsers (their help only)."""
    sub.add_parser("build-fmu", add_help=False,
                   help="build the PUMA-560 plant FMU (--out PATH; --help for options)")
    sub.add_parser("export-fmu", add_help=False,
                   help="export a diagram (default: the Section 7 controller) as an FMU "
                        "(--out PATH; --help for options)")
    sub.add_parser("export-ssp", add_help=False,
                   help="write an SSP package of a case's loop of FMUs (--out PATH; --help)")
    sub.add_parser("linearize", add_help=False, help="linearise a case at a time of its run "
                   "(--at T --out DIR; --help for options)")


def _build_fmu(argv: list[str]) -> int:
    from fmus.build_command import main_build_fmu

    from ..cases.section7.puma560 import puma560

    return int(main_build_fmu(argv, puma560()) or 0)


def _export_fmu(argv: list[str]) -> int:
    from diagrams.export import main_export_fmu

    from ..registry import UnknownCaseError, case

    name = "section7"
    if "--case" in argv:  # the case whose diagram is the default (before the exporter's parser)
        at = argv.index("--case")
        if at + 1 >= len(argv):
            raise UsageError("--case needs a case name (smcosim cases)")
        name, argv = argv[at + 1], argv[:at] + argv[at + 2:]
    try:
        default = case(name).export
        if default is None:
            case(name).load("export")
    except UnknownCaseError as exc:
        raise UsageError(f"--case: {exc}") from None
    return int(main_export_fmu(argv, default) or 0)


def _export_ssp(argv: list[str]) -> int:
    from diagrams.ssp.cli import main_export_ssp

    return int(main_export_ssp(argv) or 0)


def _linearize(argv: list[str]) -> int:
    from diagrams.linear.command import main_linearize

    # a case's Fig. 1 diagram, by default from the joint servos' command to the joints
    return main_linearize(argv, inputs=["jc.qd_d"], outputs=["robot.q"])


#: Command name -> ``command(argv) -> exit status`` (argv: everything after the name).
PASSTHROUGH: dict[str, Callable[[list[str]], int]] = {
    "build-fmu": _build_fmu, "export-fmu": _export_fmu, "export-ssp": _export_ssp,
    "linearize": _linearize}
