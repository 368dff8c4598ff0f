"""Shared fixtures (the helpers they are built on, and every helper test modules share, are
in the `helpers` package, tests/helpers/: a test module imports no other test module and no
conftest)."""

from __future__ import annotations

import numpy as np
import pytest
from helpers.reference import exact_reference


@pytest.fixture(scope="session")
def exact10() -> dict[str, np.ndarray]:
    """`exact_reference` over the full 10 s."""
    return exact_reference(10.0)


@pytest.fixture(scope="session")
def section7_runs():
    """``runs(name)``: the Section 7 case run once per session as variant ``name`` of
    `diagrams.fig1.compare` (untimed); "fixed" is the cached case study itself."""
    from diagrams.cases.section7 import comparison
    from diagrams.cases.section7.case_study import run_case_study
    from diagrams.fig1.compare import VariantRun, run_variant

    build, analyse = comparison()
    done: dict = {}

    def runs(name: str) -> VariantRun:
        if name not in done:
            if name == "fixed":
                case = run_case_study()
                done[name] = VariantRun("fixed", case.model, case,
                                        float(case.results.metadata["wall_s"]), {})
            else:
                done[name] = run_variant(name, build, analyse, timed=False)
        return done[name]

    return runs


@pytest.fixture
def no_run(monkeypatch):
    """Make sure a refused ``smcosim run`` never starts the case study."""
    import diagrams.cases.section7.run as section7_run

    def refuse(*a, **k):
        raise AssertionError("the case study was started")
    monkeypatch.setattr(section7_run, "run_case_study", refuse)
