"""Cost of exporting the Section 7 controller as an FMU and of running the FMU closed loop.

Times, in one process:

- ``export_cold_s``: `diagrams.export.export_fmu` of the Section 7 controller into an empty
  cache folder (trace, C generation, compilation, zip); ``export_cached_s``: the same export
  again (trace and C generation for the key, then the verified cache entry is copied);
- ``loop_wall_s``, ``loop_per_tick_us``: the whole Section 7 run of the controller FMU and
  the PUMA-560 plant FMU (two co-simulation `FMUBlock`s) in our simulator;
- ``libcosim_wall_s``: the first ``--libcosim-steps`` steps of the same two FMUs in libcosim
  (if libcosimpy is installed).

Run: ``python bench/fmu_export.py [--json] [--libcosim-steps N]``.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
import warnings
from pathlib import Path

from printout import print_figures

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from diagrams import Simulator  # noqa: E402
from diagrams.cases.section7 import Section7Params  # noqa: E402
from diagrams.cases.section7.export import CONTROLLER_STEP, controller, initial_state  # noqa: E402
from diagrams.cases.section7.puma560 import puma560  # noqa: E402
from diagrams.export import export_fmu  # noqa: E402
from diagrams.fig1.loop import controller_loop  # noqa: E402
from fmus import FMUBlock  # noqa: E402
from fmus.plant import cached_plant_fmu, plant_fmu_block  # noqa: E402


def _export(out: Path) -> float:
    d, start, tunable = controller()
    t0 = time.perf_counter()
    export_fmu(d, out, step=CONTROLLER_STEP, input_start=start, tunable=tunable)
    return time.perf_counter() - t0


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--json", action="store_true")
    p.add_argument("--libcosim-steps", type=int, default=1000)
    args = p.parse_args()
    out: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["SMCOSIM_CACHE"] = str(Path(tmp) / "cache")
        path = Path(tmp) / "controller.fmu"
        out["export_cold_s"] = _export(path)
        out["export_cached_s"] = _export(path)
        q0, _ = initial_state()
        loop = controller_loop(FMUBlock(path, period=CONTROLLER_STEP),
                               plant_fmu_block(puma560(), q0=q0, mode="cs",
                                               period=CONTROLLER_STEP), q0)
        lam_end = Section7Params().lam_end
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = Simulator(loop, progress=False).run(
                60.0, until=("controller.lam", lambda v: v[0] >= lam_end))
        out["loop_wall_s"] = res.metadata["wall_s"]
        out["loop_per_tick_us"] = 1e6 * res.metadata["wall_s"] / res.metadata["ticks"]
        out["t_finish"] = res.metadata["t_final"]
        try:
            sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
            from test_fmu_export_section7 import _libcosim_run

            t0 = time.perf_counter()
            _libcosim_run(path, cached_plant_fmu(puma560()), args.libcosim_steps)
            out["libcosim_wall_s"] = time.perf_counter() - t0
            out["libcosim_steps"] = args.libcosim_steps
        except ImportError:
            pass
    print_figures(out, args.json, indent=1)


if __name__ == "__main__":
    main()
