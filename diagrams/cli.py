"""The ``smcosim`` command: run the Section 7 case study, build the PUMA-560 FMU.

``smcosim run --out DIR``
    Runs the case study (Fig. 1 loop, Section 7.3 conditions) with a progress bar and writes
    Figs 5-12 (``figNN.png``), the results (``results.npz``) and ``summary.json``.
``smcosim build-fmu --out FILE``
    Builds the PUMA-560 plant FMU from the project's CasADi model.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

__all__ = ["main"]


def _run(args: argparse.Namespace) -> int:
    from .case_study import jsonable, run_case_study
    from .figures import write_all

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    case = run_case_study(plant=args.plant, progress=None if args.progress else False,
                          integrator=args.integrator)
    wall = time.perf_counter() - t0
    paths = write_all(case, out)
    case.results.save(out / "results.npz")
    summary = dict(case.summary)
    summary["wall_s_simulation"] = case.results.metadata["wall_s"]
    summary["plant"] = args.plant
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=jsonable))
    held = sum(c["holds"] for c in summary["claims"])
    sys.stdout.write(
        f"case study: lambda reached 2*pi at t = {summary['t_finish']:.4f} s "
        f"({summary['steps']} ticks, {case.results.metadata['wall_s']:.2f} s simulation, "
        f"{wall:.2f} s with post-processing)\n"
        f"claims of Section 7.4: {held} of {len(summary['claims'])} hold (see summary.json)\n"
        f"wrote {len(paths)} figures, results.npz and summary.json to {out}\n"
    )
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``smcosim`` console script."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["build-fmu"]:  # its options are fmus.build's own: hand them over whole
        from fmus.build import main_build_fmu

        return int(main_build_fmu(argv[1:]) or 0)
    parser = argparse.ArgumentParser(prog="smcosim", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="cmd", required=True)
    run = sub.add_parser("run", help="run the Section 7 case study and write Figs 5-12")
    run.add_argument("--out", default="out", help="output folder (default: out)")
    run.add_argument("--plant", choices=("native", "fmu"), default="native",
                     help="robot plant: the native CasADi block or the PUMA-560 FMU")
    run.add_argument("--integrator", choices=("rk4", "solve_ivp"), default="rk4")
    run.add_argument("--no-progress", dest="progress", action="store_false",
                     help="no progress bar")
    run.set_defaults(func=_run)
    sub.add_parser("build-fmu", add_help=False,
                   help="build the PUMA-560 plant FMU (--out FILE; --help for options)")
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
