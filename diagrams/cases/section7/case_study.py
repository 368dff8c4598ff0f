"""The Section 7 case study: run the Fig. 1 loop, analyse it, and measure every claim of
Section 7.4 (``summary.json``).

``run_case_study()`` builds the diagram with `Section7Params` (Section 7.3), runs it until λ
reaches 2π, and returns a `CaseStudy` (`diagrams.fig1.case`): the generic analysis of the
run plus what only the spray task has (link end-points, tool angle, normalised joints), and
the summary with the claims (`diagrams.fig1.claims`). Nothing here is tuned: where a claim
does not hold, the summary says so with the numbers.
"""

from __future__ import annotations

from typing import Any

from diagrams.fig1 import case as _case
from diagrams.fig1.case import CaseStudy, run_case
from diagrams.fig1.claims import FULFILLED_TOL

from .params import Section7Params, build_section7

__all__ = ["CaseStudy", "run_case_study", "FULFILLED_TOL"]

#: The runs of this process (`diagrams.fig1.case`'s memo, shared by every case).
_memo = _case.RUNS


def _memo_key(params: Section7Params | None, plant: Any, t_max: float,
              integrator: str, mode: str = "auto") -> str | None:
    """The memo key of a Section 7 run (None and `Section7Params()` are the same run)."""
    prm = params if params is not None else Section7Params()
    return _case.memo_key(prm, plant, t_max, f"{integrator} {mode}", build_section7)


def run_case_study(params: Section7Params | None = None, plant: Any = "native",
                   t_max: float = 60.0, progress: bool | None = None,
                   integrator: str = "rk4", cache: bool = True, mode: str = "auto"
                   ) -> CaseStudy:
    """Build and run the Section 7 case study; analyse it and measure the claims.

    `diagrams.fig1.case.run_case` with `build_section7` (see there for the parameters);
    ``params`` defaults to Section 7.3. ``mode="auto"`` runs it compiled whenever a C
    compiler is there (`diagrams.compiled.choose_simulator`).
    """
    prm = params if params is not None else Section7Params()
    return run_case(build_section7, prm, plant=plant, t_max=t_max, progress=progress,
                    integrator=integrator, cache=cache, mode=mode)
