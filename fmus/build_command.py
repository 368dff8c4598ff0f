"""``smcosim build-fmu --out PATH``: the command line of `fmus.build.build_chain_fmu`."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from blocks.robot import SerialChain

from .build import build_chain_fmu
from .errors import FMUBuildError

__all__ = ["main_build_fmu"]


def _floats(text: str) -> list[float]:
    return [float(v) for v in text.replace(",", " ").split()]


def main_build_fmu(argv: Sequence[str] | None, chain: SerialChain) -> int:
    """Command line ``smcosim build-fmu --out PATH``: build the plant FMU of ``chain``.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments after the command name; ``sys.argv[1:]`` when None.
    chain : blocks.robot.SerialChain
        The robot (``smcosim build-fmu`` passes the Section 7 PUMA-560).

    Returns
    -------
    int
        Exit status (0 on success, 1 when the build failed).
    """
    p = argparse.ArgumentParser(
        prog="smcosim build-fmu",
        description=f"Build the {chain.name} plant FMU (FMI 2.0 model exchange + "
                    "co-simulation) from the project's CasADi model with the system C compiler.",
    )
    p.add_argument("--out", required=True, help="the .fmu file to write")
    p.add_argument("--model-identifier", default=f"smcosim_{chain.name}")
    p.add_argument("--substeps", type=int, default=1,
                   help="default RK4 sub-steps per co-simulation step (FMU parameter)")
    p.add_argument("--q0", type=_floats, default=None, help="default q0, e.g. '0,1.57,-1.57'")
    p.add_argument("--qd0", type=_floats, default=None, help="default qd0")
    p.add_argument("--no-friction", action="store_true",
                   help="leave out viscous and Coulomb joint friction")
    p.add_argument("--no-motor-inertia", action="store_true",
                   help="leave out the motors' reflected inertia")
    p.add_argument("--coulomb-smoothing", type=float, default=None, metavar="EPS",
                   help="smooth the Coulomb friction as tanh(qd/EPS) with this EPS (rad/s) "
                        "instead of the chain's own (0.01)")
    p.add_argument("--cc", default=None, help="C compiler (default $CC, gcc, cc)")
    p.add_argument("--keep-build-dir", default=None,
                   help="copy the generated C sources and the shared library there")
    args = p.parse_args(argv)
    try:
        out = build_chain_fmu(
            args.out, chain, model_identifier=args.model_identifier, q0=args.q0, qd0=args.qd0,
            substeps=args.substeps, friction=False if args.no_friction else None,
            motor_inertia=False if args.no_motor_inertia else None,
            coulomb_smoothing=args.coulomb_smoothing, cc=args.cc,
            keep_build_dir=args.keep_build_dir,
        )
    except (FMUBuildError, ValueError) as exc:
        sys.stderr.write(f"smcosim build-fmu: {exc}\n")
        return 1
    sys.stdout.write(f"wrote {out}\n")
    return 0
