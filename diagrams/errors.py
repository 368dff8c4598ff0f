"""Exceptions of diagram validation and simulation, one type per fault."""

from __future__ import annotations

from typing import Any

from blocks.core import PeriodError

__all__ = [
    "DiagramError",
    "UnknownPortError",
    "ShapeMismatchError",
    "UnconnectedInputError",
    "UnconnectedInputWarning",
    "MultipleDriversError",
    "AlgebraicLoopError",
    "PeriodError",
    "SimulationError",
    "NonFiniteValueError",
    "OutputShapeError",
    "SimulationInterrupted",
    "BaseTickWarning",
    "LogSizeError",
]


class DiagramError(ValueError):
    """Base class: the diagram is not well formed; raised before any time is spent."""


class UnknownPortError(DiagramError, KeyError):
    """A port or block name that the diagram does not have."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


class ShapeMismatchError(DiagramError):
    """A connection between ports of different shapes (both ports named)."""


class UnconnectedInputWarning(UserWarning):
    """Inputs left unconnected that hold their start values (FMU inputs: every FMI master
    uses an unconnected input's start value); ``Diagram.strict_wiring`` refuses them."""


class UnconnectedInputError(DiagramError):
    """An input port that nothing drives."""


class MultipleDriversError(DiagramError):
    """An input port driven by more than one output."""


class AlgebraicLoopError(DiagramError):
    """A cycle of direct-feedthrough ports; the message gives the whole port path.

    Attributes
    ----------
    loop : tuple of (str, str)
        The loop's connections in dataflow order, ``("block.port" output, "block.port"
        input)`` with leaf names; ``Diagram.draw(path, highlight=err)`` draws them in red.
    blocks : dict
        The loop's blocks by full name.
    diagram : str
        Name of the diagram.
    """

    def __init__(self, message: str, loop: tuple[tuple[str, str], ...] = (),
                 blocks: dict[str, Any] | None = None, diagram: str = "") -> None:
        super().__init__(message)
        self.loop = tuple(loop)
        self.blocks = dict(blocks or {})
        self.diagram = diagram

    @property
    def dot(self) -> str:
        """The loop alone as Graphviz DOT text (`diagrams.drawing.loop_dot`)."""
        from .drawing import loop_dot

        return loop_dot(self)


class LogSizeError(DiagramError, MemoryError):
    """The logs of a run would not fit in memory; the message names the biggest signals."""


class BaseTickWarning(UserWarning):
    """The base tick is far below the smallest period (or the hyperperiod is huge): the run
    will be slow; the message names the periods that cause it."""


class SimulationError(RuntimeError):
    """A failure during a run. The results logged up to the failing tick are attached.

    Attributes
    ----------
    block : str or None
        Name of the block that failed (or whose output was not finite); for a failing ``until``
        predicate ``"until <block.port>"``; None for an interrupt.
    time : float
        Simulated time of the failure, s.
    inputs : dict
        The block's inputs at the failure, by port name.
    results : diagrams.results.Results
        Everything logged before the failure; it can be saved with ``results.save``.
    """

    def __init__(
        self, message: str, block: str | None, time: float, inputs: dict[str, Any] | None = None,
        results: Any = None,
    ) -> None:
        super().__init__(message)
        self.block = block
        self.time = time
        self.inputs = {} if inputs is None else inputs
        self.results = results


class NonFiniteValueError(SimulationError):
    """A NaN or infinity appeared in a logged output or a continuous state.

    Attributes
    ----------
    port : str or None
        The output that was not finite, ``"block.port"`` (None: a state, or not known).
    symbolic_limit : str or None
        Compiled mode: why this output can be non-finite in the block's symbolic form where
        its numeric form is finite (the block's `blocks.core.Block.symbolic_limits`), so the
        interpreted simulator gets past this stop; None otherwise.
    """

    port: str | None = None
    symbolic_limit: str | None = None


class OutputShapeError(SimulationError):
    """A block returned an output that is not a numeric NumPy array of the declared shape
    (checked at the first tick and whenever a batch of logged samples is moved)."""


class SimulationInterrupted(SimulationError):
    """The run was interrupted (Ctrl-C, i.e. `KeyboardInterrupt`). Every block was finalized;
    ``results`` holds every tick completed before the interrupt; ``block`` is None."""
