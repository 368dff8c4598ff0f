"""Composing blocks: Diagram (wiring and validation), the multirate Simulator, Results."""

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
    "UnknownPortError",
]
