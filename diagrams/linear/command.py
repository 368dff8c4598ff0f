"""``smcosim linearize --case NAME --at T --inputs ... --outputs ... --out DIR``: linearise a
case's diagram at time T of its run and write, all at once (`diagrams.outfolder`):

- ``statespace.npz``: A, B, C, D, dt and the state, input and output names;
- ``statespace.md``: the same as readable tables, with the poles;
- ``poles.csv``: the poles (real, imaginary, modulus);
- ``bode.png``: the Bode plot of the first input to the first output (``--bode IN OUT``
  chooses another channel).

The case is one of the registry's (`diagrams.registry`: ``smcosim cases`` lists them) with a
``build``: its diagram is ``build().diagram``. The signals and the blocks' symbolic forms are
checked before the run (`snapshots.run_to`) that gives the operating point.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import control as ct
import numpy as np

from ..outfolder import StagedFolder
from .frequency import bode_figure
from .linearize import linearize, prepare
from .signals import LinearizationError
from .snapshots import run_to

__all__ = ["main_linearize", "write_model"]


def _table(matrix: np.ndarray, rows: Sequence[str], cols: Sequence[str]) -> list[str]:
    if matrix.size == 0:
        return ["(empty)", ""]
    head = "| | " + " | ".join(cols) + " |"
    lines = [head, "|" + "---|" * (len(cols) + 1)]
    for name, row in zip(rows, matrix, strict=True):
        lines.append(f"| {name} | " + " | ".join(f"{v:.6g}" for v in row) + " |")
    return lines + [""]


def write_model(sys: ct.StateSpace, folder: Path, bode: tuple[str | None, str | None],
                title: str) -> dict[str, Any]:
    """Write the files of the module docstring into ``folder``; return the poles and the
    Bode curve written."""
    x, u, y = list(sys.state_labels), list(sys.input_labels), list(sys.output_labels)
    poles = np.sort_complex(np.asarray(sys.poles(), complex)) if x else np.zeros(0, complex)
    np.savez(folder / "statespace.npz", A=sys.A, B=sys.B, C=sys.C, D=sys.D, dt=float(sys.dt),
             states=np.array(x), inputs=np.array(u), outputs=np.array(y), poles=poles)
    kind = "continuous" if sys.dt == 0 else f"discrete, dt = {float(sys.dt):g} s"
    lines = [f"# {title}", "", f"{len(x)} states, {len(u)} inputs, {len(y)} outputs; {kind}.",
             ""]
    for name, m, r, c in (("A", sys.A, x, x), ("B", sys.B, x, u), ("C", sys.C, y, x),
                          ("D", sys.D, y, u)):
        lines += [f"## {name}", ""] + _table(np.asarray(m), r, c)
    lines += ["## Poles", "", "| real | imaginary | modulus |", "|---|---|---|"]
    lines += [f"| {p.real:.9g} | {p.imag:.9g} | {abs(p):.9g} |" for p in poles]
    (folder / "statespace.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    with open(folder / "poles.csv", "w", encoding="utf-8") as f:
        f.write("real,imag,modulus\n")
        f.writelines(f"{float(p.real)!r},{float(p.imag)!r},{float(abs(p))!r}\n" for p in poles)
    curve = bode_figure(sys, folder / "bode.png", [bode], title=title)[0]
    return {"poles": poles, "bode": curve}


def main_linearize(argv: Sequence[str] | None, inputs: Sequence[str],
                   outputs: Sequence[str]) -> int:
    """Command line ``smcosim linearize`` (module docstring), ``inputs`` and ``outputs`` the
    default signals; returns the exit status (0)."""
    from ..registry import UnknownCaseError, case

    p = argparse.ArgumentParser(prog="smcosim linearize",
                                description="Linearise a case's diagram at a time of its run.")
    p.add_argument("--case", default="section7", help="a registered case (smcosim cases)")
    p.add_argument("--at", type=float, required=True, help="time of the run (s)")
    p.add_argument("--inputs", nargs="+", default=None, metavar="PORT")
    p.add_argument("--outputs", nargs="+", default=None, metavar="PORT")
    p.add_argument("--bode", nargs=2, default=None, metavar=("INPUT", "OUTPUT"),
                   help="the channel of the Bode plot (default: first input, first output)")
    p.add_argument("--numeric", action="store_true",
                   help="differentiate blocks without a symbolic form by finite differences")
    p.add_argument("--out", required=True, help="the folder to write")
    args = p.parse_args(list(argv or []))
    if not np.isfinite(args.at) or args.at < 0:
        raise LinearizationError(f"--at {args.at!r}: give a time >= 0 s")
    try:
        build = case(args.case).load("build")
    except UnknownCaseError as exc:
        raise LinearizationError(f"--case: {exc}") from None
    staged = StagedFolder(args.out)
    try:
        diagram = build().diagram
        ins, outs = args.inputs or list(inputs), args.outputs or list(outputs)
        prepare(diagram, ins, outs, args.numeric)  # bad signals refused before the run
        sys = linearize(diagram, run_to(diagram, args.at), ins, outs, numeric=args.numeric)
        write_model(sys, staged.path, tuple(args.bode or (None, None)),
                    f"{args.case} linearised at t = {args.at:g} s")
    except BaseException:
        staged.discard()
        raise
    staged.commit()
    return 0
