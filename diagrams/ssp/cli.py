"""``smcosim export-ssp``: an SSP 1.0 package of a case's loop, or of FMUs given by hand
(docs/fmu.md, "SSP packages").

``smcosim export-ssp --case section7 --out loop.ssp`` exports the case's loop (the
registered case's ``ssp_loop()``, `diagrams.registry.Case.ssp`: the algorithm and the
servoed robot as FMUs, built in the export cache) and packs them with `export_ssp`; every
tunable parameter of a component goes into its ``.ssv`` with its value. ``--fmu NAME=PATH``
(repeatable) with ``--connect SRC=DST`` (repeatable, e.g. ``robot.q=controller.q``) and
``--step`` packs FMUs made elsewhere instead.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..export import export_fmu
from .package import _model_description, export_ssp
from .ssd import SSPError

__all__ = ["case_fmus", "main_export_ssp"]


def _tunable_values(fmu: Path) -> dict[str, float]:
    md = _model_description(fmu)
    return {v.name: float(v.start) for v in md.modelVariables
            if v.causality == "parameter" and v.variability == "tunable" and v.type == "Real"}


def case_fmus(case: str, folder: Path) -> dict[str, Any]:
    """The loop of the registered case's ``ssp_loop()`` (`diagrams.registry.Case.ssp`) with its
    components exported
    into ``folder`` (``<name>.fmu``): ``name``, ``step``, ``components`` (name -> path),
    ``connections`` and ``parameters`` (name -> tunable parameter values)."""
    from .. import registry

    loop = registry.case(case).load("ssp")()
    paths = {name: export_fmu(d, folder / f"{name}.fmu", step=loop["step"], **opts)
             for name, (d, opts) in loop["components"].items()}
    return {"name": f"{case}_{loop['name']}", "step": float(loop["step"]), "components": paths,
            "connections": list(loop["connections"]),
            "parameters": {n: _tunable_values(p) for n, p in paths.items()}}


def _pairs(values: Sequence[str], what: str) -> list[tuple[str, str]]:
    out = []
    for v in values:
        a, sep, b = v.partition("=")
        if not sep or not a or not b:
            raise SSPError(f"{what} {v!r}: expected A=B")
        out.append((a, b))
    return out


def main_export_ssp(argv: Sequence[str] | None) -> int:
    """Command line ``smcosim export-ssp --out PATH [--case CASE | --fmu NAME=PATH ...]``.

    Returns
    -------
    int
        0: written.
    """
    p = argparse.ArgumentParser(
        prog="smcosim export-ssp",
        description="Write an SSP 1.0 package (.ssp): FMUs, SystemStructure.ssd with the "
                    "connections, parameter values (.ssv), the fixed-step master's step.")
    p.add_argument("--out", required=True, help="the .ssp file to write")
    p.add_argument("--case", default=None,
                   help="pack this case's loop (default section7 unless --fmu is given)")
    p.add_argument("--fmu", action="append", default=[], metavar="NAME=PATH",
                   help="a component made elsewhere (repeatable)")
    p.add_argument("--connect", action="append", default=[], metavar="SRC=DST",
                   help="with --fmu: connect output SRC (NAME.PORT) to input DST (repeatable)")
    p.add_argument("--step", type=float, default=None, help="with --fmu: the step, s")
    p.add_argument("--stop-time", type=float, default=None, help="the experiment's stop time")
    args = p.parse_args(argv)
    if args.fmu and args.case:
        raise SSPError("export-ssp: give --case or --fmu, not both")
    with tempfile.TemporaryDirectory(prefix="smcosim_ssp_") as tmp:
        if args.fmu:
            if args.step is None:
                raise SSPError("export-ssp: --fmu needs --step")
            loop = {"name": Path(args.out).stem, "step": args.step,
                    "components": dict(_pairs(args.fmu, "--fmu")),
                    "connections": _pairs(args.connect, "--connect"), "parameters": {}}
        else:
            loop = case_fmus(args.case or "section7", Path(tmp))
        out = export_ssp(args.out, loop["components"], loop["connections"], step=loop["step"],
                         parameters=loop["parameters"], stop_time=args.stop_time,
                         name=loop["name"])
    sys.stdout.write(f"wrote {out}\n")
    return 0
