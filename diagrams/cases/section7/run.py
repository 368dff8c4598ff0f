"""The entry point of ``smcosim run``: run the Section 7 case study and write its outputs.

`run` does the whole study (`run_case_study`, then `diagrams.fig1.case.write_and_report`)
and returns the report line the command prints; `write_outputs` (Figs 5-12 ``figNN.png``,
``results.npz``, ``summary.json`` of a finished `CaseStudy`) is `diagrams.fig1.case`'s.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from diagrams.fig1.case import write_and_report, write_outputs

from .case_study import run_case_study

__all__ = ["run", "write_outputs"]


def run(out: Path, plant: Any = "native", integrator: str = "rk4",
        progress: bool | None = None, mode: str = "auto",
        figures: dict[str, Any] | None = None) -> str:
    """Run the case study (``mode``: `run_case_study`'s), write its outputs into ``out`` and
    return the report for stdout (``figures``: `diagrams.fig1.figures.write_all`'s ``fmt``
    and ``dpi``)."""
    t0 = time.perf_counter()
    case = run_case_study(plant=plant, progress=progress, integrator=integrator, mode=mode)
    return write_and_report(case, out, plant, time.perf_counter() - t0, figures)
