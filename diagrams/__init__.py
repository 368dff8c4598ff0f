"""Composing blocks: Diagram (wiring and validation), the multirate Simulator, Results."""

from .diagram import Diagram, FlatDiagram, LeafPort
from .errors import (
    AlgebraicLoopError,
    DiagramError,
    MultipleDriversError,
    NonFiniteValueError,
    PeriodError,
    ShapeMismatchError,
    SimulationError,
    UnconnectedInputError,
    UnknownPortError,
)
from .results import Results
from .simulator import Simulator

__all__ = [
    "AlgebraicLoopError",
    "Diagram",
    "DiagramError",
    "FlatDiagram",
    "LeafPort",
    "MultipleDriversError",
    "NonFiniteValueError",
    "PeriodError",
    "Results",
    "ShapeMismatchError",
    "SimulationError",
    "Simulator",
    "UnconnectedInputError",
    "UnknownPortError",
]
