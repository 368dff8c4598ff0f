"""Composing blocks: Diagram (wiring and validation), the multirate Simulator, Results;
`from_ssp` reads an SSP package into a Diagram of FMU blocks (`diagrams.ssp`); the linear
analysis (`linearize`, `trim`: `diagrams.linear`)."""

from os import PathLike
from typing import Any

from .diagram import Diagram, FlatDiagram, LeafPort
from .errors import (
    AlgebraicLoopError,
    BaseTickWarning,
    DiagramError,
    LogSizeError,
    MultipleDriversError,
    NonFiniteValueError,
    OutputShapeError,
    PeriodError,
    ShapeMismatchError,
    SimulationError,
    SimulationInterrupted,
    UnconnectedInputError,
    UnconnectedInputWarning,
    UnknownPortError,
)
from .plan import Plan
from .protocol import SimulatorProtocol
from .results import Results, ResultsFormatError
from .simulator import Simulator

__all__ = [
    "AlgebraicLoopError",
    "BaseTickWarning",
    "Diagram",
    "DiagramError",
    "FlatDiagram",
    "LeafPort",
    "LogSizeError",
    "MultipleDriversError",
    "NonFiniteValueError",
    "OutputShapeError",
    "PeriodError",
    "Plan",
    "Results",
    "ResultsFormatError",
    "ShapeMismatchError",
    "SimulationError",
    "SimulationInterrupted",
    "Simulator",
    "SimulatorProtocol",
    "UnconnectedInputError",
    "UnconnectedInputWarning",
    "UnknownPortError",
    "from_ssp",
    "linearize",
    "trim",
]


def from_ssp(path: str | PathLike, **options: Any) -> Diagram:
    """The system of an SSP package as a Diagram of `fmus.FMUBlock`s:
    `diagrams.ssp.from_ssp` (imported on first use: it needs the FMU support)."""
    from .ssp import from_ssp as read

    return read(path, **options)


def __getattr__(name: str) -> object:
    """``diagrams.linearize`` and ``diagrams.trim`` (docs/linear.md), imported on first use
    (python-control and the solvers are not needed to build and run a diagram)."""
    if name in ("linearize", "trim"):
        from . import linear

        return getattr(linear, name)
    raise AttributeError(f"module 'diagrams' has no attribute {name!r}")
