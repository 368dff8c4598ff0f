"""Composing blocks: Diagram (wiring and validation), the multirate Simulator, Results;
`from_ssp` reads an SSP package into a Diagram of FMU blocks (`diagrams.ssp`); the linear
analysis (`linearize`, `trim`: `diagrams.linear`).

Every public name is imported on first use (PEP 562), so importing the command line
`diagrams.cli` costs no NumPy: the ``smcosim`` command catches a Ctrl-C during its start-up
imports.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # what the names are, for type checkers, readers and the architecture test
    from .diagram import Diagram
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
    from .flat import FlatDiagram, LeafPort
    from .linear import linearize, trim
    from .plan import Plan
    from .protocol import SimulatorProtocol
    from .results import Results, ResultsFormatError
    from .simulator import Simulator
    from .ssp import from_ssp

# public name -> the submodule that defines it
_HOME = {
    "Diagram": "diagram",
    **dict.fromkeys(("FlatDiagram", "LeafPort"), "flat"),
    **dict.fromkeys((
        "AlgebraicLoopError", "BaseTickWarning", "DiagramError", "LogSizeError",
        "MultipleDriversError", "NonFiniteValueError", "OutputShapeError", "PeriodError",
        "ShapeMismatchError", "SimulationError", "SimulationInterrupted",
        "UnconnectedInputError", "UnconnectedInputWarning", "UnknownPortError"), "errors"),
    **dict.fromkeys(("linearize", "trim"), "linear"),
    "Plan": "plan",
    "SimulatorProtocol": "protocol",
    **dict.fromkeys(("Results", "ResultsFormatError"), "results"),
    "Simulator": "simulator",
    "from_ssp": "ssp",
}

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


def __getattr__(name: str) -> object:
    """A public name (imported from its submodule on first use), or a submodule."""
    home = _HOME.get(name)
    if home is not None:
        value = getattr(import_module(f".{home}", __name__), name)
    else:
        try:
            value = import_module(f".{name}", __name__)
        except ModuleNotFoundError as err:
            if err.name != f"{__name__}.{name}":
                raise
            raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_HOME))
