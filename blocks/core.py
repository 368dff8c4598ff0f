"""The block abstraction: typed ports, parameters, state and timing.

A block is a small class that declares its ports as class attributes and implements up to
three methods, each with one job:

``output(t, x, u)``
    the block's outputs at time ``t`` from its state ``x`` and its inputs ``u`` (a named
    tuple of arrays, `blocks.named`: ``u.q`` or ``u[0]``, in declared order; never mutate
    them). Returns one array when the block has one output, else a tuple in declared
    order. Never change an array after returning it: outputs are held and logged by
    reference.
``update(t, x, u)``
    discrete blocks: the next discrete state (called after every block has produced its
    outputs at the tick, so ``u`` is what the block saw in ``output``). A block whose
    ``update_reads_output`` is True also gets ``y``, this tick's outputs as ``output``
    returned them: ``update(t, x, u, y)`` (a filter whose output is its next state).
``derivative(t, x, u)``
    continuous blocks: ``dx/dt``.

``event_indicators``, ``handle_event``, ``next_event_time``, ``step_completed``
    continuous blocks with events (``n_events`` guards, time or step events): the simulator
    locates each event between ticks and lets ``handle_event`` return the new state
    (docs/simulator.md, "Events"). Any method may raise `StopSimulation` to end the run
    normally.

A block is *discrete* (it has a sample period ``T`` in seconds and fires at t = 0, T, 2T, ...)
or *continuous* (``period=None``: evaluated at every base tick and, when a continuous state
depends on it, at every integration stage). The state lives in the simulation, never in the
block: ``initial_state()`` returns it, and the methods receive it, so a diagram can be reset,
copied and run twice with identical results.

Example
-------
>>> class Gain(Block):
...     '''y = k u'''
...     u = Input("n", doc="input signal")
...     y = Output("n", feedthrough=True, doc="k times u")
...     def __init__(self, k: float, n: int = 1, *, period=None):
...         super().__init__(period=period)
...         self.k = check_number("Gain", "k", k)
...         self.n = check_size("Gain", "n", n)
...     def output(self, t, x, u):
...         return self.k * u[0]
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any, ClassVar

import numpy as np

from . import named
from .checks import (
    ParameterError,
    PeriodError,
    as_period,
    check_array,
    check_broadcast,
    check_callable,
    check_choice,
    check_flag,
    check_nonnegative,
    check_number,
    check_positive,
    check_size,
    check_vector,
    held,
    same_values,
)
from .ports import Input, Inputs, Output, Outputs, Ports

__all__ = [
    "Block", "Input", "Output", "Inputs", "Outputs", "PeriodError", "ParameterError",
    "as_period", "check_number", "check_positive", "check_nonnegative", "check_size",
    "check_flag", "check_choice", "check_callable", "check_array", "check_vector",
    "check_broadcast", "same_values", "held", "StopSimulation", "NotTraceableError",
]


class StopSimulation(Exception):  # noqa: N818 - a request, not an error
    """Raised by a block (from any of its methods) to end the run *normally*.

    The simulator stops, keeps everything logged so far and reports ``reason`` in the
    results' ``stop_reason`` (e.g. an FMU that sets ``terminateSimulation``). A block that
    wants its last outputs logged raises it at its first call after the tick that showed them.
    """

    def __init__(self, reason: str = "") -> None:
        super().__init__(reason)
        self.reason = reason


class NotTraceableError(TypeError):
    """A block with no symbolic (CasADi) form, met by the compiled mode; names the block."""


class Block:
    """Base class of every block; see the module docstring for how to write one.

    Parameters
    ----------
    period : float, str, Fraction or None
        Sample period in seconds for a discrete block; ``None`` for a continuous one.
    """

    _input_decls: tuple[Input | Inputs, ...] = ()
    _output_decls: tuple[Output | Outputs, ...] = ()
    inputs = Ports("_input_decls")
    outputs = Ports("_output_decls")
    #: Number of event indicators (zero-crossing guards) of a continuous block; see `events`.
    n_events: int = 0
    #: Attributes (floats or float arrays) that the symbolic methods read as ``self.<name>``
    #: and that may change between runs without rebuilding: the compiled mode traces the
    #: ones it is asked for as CasADi symbols and reads their current values at each run
    #: (docs/compiled.md, "Tunable parameters"). Structural attributes (sizes, periods,
    #: flags that change the graph) are never tunable.
    tunable: ClassVar[tuple[str, ...]] = ()
    #: The named tuple of the declared inputs (`blocks.named.input_type`; None with a family).
    declared_input_type: ClassVar[type | None] = None
    #: The block's named state class (`blocks.named.State`), None when it declares none.
    state_type: ClassVar[type | None] = None
    #: True (on the class or the instance) when ``update`` takes a fourth argument ``y``:
    #: the outputs ``output`` returned at this tick (one array, or the tuple), which the
    #: simulator passes so that the next state is not computed twice. ``update(t, x, u)``
    #: without ``y`` must give the same state (direct calls, tests).
    update_reads_output: bool = False

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        ins: dict[str, Input | Inputs] = {}
        outs: dict[str, Output | Outputs] = {}
        for klass in reversed(cls.__mro__):
            for key, val in vars(klass).items():
                if isinstance(val, (Input, Inputs)):
                    ins[key] = val
                elif isinstance(val, (Output, Outputs)):
                    outs[key] = val
        for key, val in list(vars(cls).items()):
            if named.is_state_type(val):  # picklable by name: Block.<attribute>
                val.__module__, val.__qualname__ = cls.__module__, f"{cls.__qualname__}.{key}"
                cls.state_type = val
        cls._input_decls = tuple(ins.values())
        cls._output_decls = tuple(outs.values())
        cls.declared_input_type = None if any(isinstance(d, Inputs) for d in ins.values()) else \
            named.make_input_type(cls, tuple(ins))

    def __init__(self, *, period: Any = None) -> None:
        self.period: Fraction | None = None if period is None else as_period(
            period, f"{type(self).__name__} period"
        )
        self.name: str = type(self).__name__

    # -- what a block implements ------------------------------------------------------------
    def initial_state(self) -> Any:
        """The state at t = 0 (discrete or continuous, per the block's timing); None if none."""
        return None

    def output(self, t: float, x: Any, u: list[np.ndarray]) -> Any:
        """Outputs at ``t`` (one array, or a tuple in declared order)."""
        raise NotImplementedError(f"{type(self).__name__} has outputs but no output()")

    def update(self, t: float, x: Any, u: list[np.ndarray]) -> Any:
        """Next discrete state (discrete blocks with state)."""
        return x

    def derivative(self, t: float, x: np.ndarray, u: list[np.ndarray]) -> np.ndarray:
        """Time derivative of the continuous state (continuous blocks with state)."""
        raise NotImplementedError(
            f"{type(self).__name__} has a continuous state but no derivative()"
        )

    # -- the symbolic form (compiled mode, docs/compiled.md) ---------------------------------
    # The same three equations with CasADi arguments: ``t`` a scalar, ``x`` the state from
    # `symbolic_state` as a column (a named state: the same named tuple as the numeric
    # one, its parts of their shapes; None when the block has none), ``u`` the inputs'
    # named tuple (columns; a port of shape (r, c) an r x c matrix). Return CasADi
    # expressions (or numbers) of the declared sizes. Equations written once for both
    # paths: `blocks.xp` (docs/writing_blocks.md, "One source for both paths").
    #: Why the symbolic output can be non-finite (a `LookupTable` query out of range, which the
    #: numeric block refuses); the compiled runner checks such outputs, logged or not.
    symbolic_failure: str | None = None
    #: Outputs whose symbolic form can be non-finite where the numeric form is finite (beyond
    #: closed forms the symbolic form has), by port name: why. The compiled run's
    #: `NonFiniteValueError` then carries the reason (``symbolic_limit``): an interpreted
    #: run gets past that stop.
    symbolic_limits: ClassVar[dict[str, str]] = {}

    def symbolic_state(self) -> np.ndarray | None:
        """The initial state as one flat float vector for the symbolic form (a named state
        part after part, `blocks.named.flatten_state`); None if none."""
        x0 = self.initial_state()
        if self.state_type is not None and isinstance(x0, self.state_type):
            return named.flatten_state(x0)
        return None if x0 is None else np.asarray(x0, dtype=float).ravel()

    def symbolic_state_at(self, u0: list[np.ndarray]) -> np.ndarray | None:
        """The symbolic initial state given the block's inputs at tick 0 (numeric arrays): for
        a state that starts from the first input (an SVD of J(q_0)). Default: `symbolic_state`."""
        return self.symbolic_state()

    def symbolic_output(self, t: Any, x: Any, u: list[Any]) -> Any:
        """`output` as CasADi expressions (one, or a tuple in declared order)."""
        raise NotTraceableError(
            f"block {self.name!r} ({type(self).__name__}) has no symbolic form "
            "(symbolic_output); the compiled mode cannot fuse it"
        )

    def symbolic_update(self, t: Any, x: Any, u: list[Any]) -> Any:
        """`update` as a CasADi expression of the next state (a column)."""
        if not self.has_update:
            return x
        raise NotTraceableError(
            f"block {self.name!r} ({type(self).__name__}) has no symbolic form "
            "(symbolic_update); the compiled mode cannot fuse it"
        )

    def symbolic_derivative(self, t: Any, x: Any, u: list[Any]) -> Any:
        """`derivative` as a CasADi expression of dx/dt (a column)."""
        raise NotTraceableError(
            f"block {self.name!r} ({type(self).__name__}) has no symbolic form "
            "(symbolic_derivative); the compiled mode cannot fuse it"
        )

    def finalize(self, x: Any) -> None:
        """Called once when a run ends, on success or failure: free external resources."""

    def summarize(self, logs: dict[str, tuple[np.ndarray, np.ndarray]]) -> dict[str, Any] | None:
        """After a successful run: a JSON-able summary from the block's own logged outputs.

        ``logs`` maps each logged output port name to ``(t, values)``. The result (if not
        None) is stored in ``Results.summary[block name]``. Warnings may be issued here.
        """
        return None

    # -- events (continuous blocks; the simulator's diagrams.events locates them) -------------
    def event_indicators(self, t: float, x: np.ndarray, u: list[np.ndarray]) -> np.ndarray:
        """The ``n_events`` guard values g(t, x, u). An event occurs where some g_i moves
        between the domains g > 0 and g <= 0; the simulator locates that time and calls
        `handle_event` there."""
        raise NotImplementedError(f"{type(self).__name__} declares n_events but no "
                                  "event_indicators()")

    def handle_event(self, t: float, x: np.ndarray, u: list[np.ndarray],
                     crossed: np.ndarray | None) -> np.ndarray:
        """The continuous state right after an event at ``t`` (reset a state, change mode).

        ``crossed`` holds, per indicator, +1 (entered g > 0), -1 (entered g <= 0) or 0; it is
        None for a time event (`next_event_time`) or a step event (`step_completed`).
        """
        return x

    def next_event_time(self, t: float) -> float | None:
        """The next scheduled (time) event at or after ``t``, or None."""
        return None

    def step_completed(self, t: float, x: np.ndarray, u: list[np.ndarray]) -> bool:
        """Called after every accepted integration step ending at ``t``; True asks for an
        event there (`handle_event` with ``crossed=None``)."""
        return False

    @property
    def has_events(self) -> bool:
        """True for a continuous block with event indicators, time or step events."""
        cls = type(self)
        return self.is_continuous and (
            self.n_events > 0 or cls.next_event_time is not Block.next_event_time
            or cls.step_completed is not Block.step_completed
        )

    # -- what the framework asks ------------------------------------------------------------
    @property
    def is_continuous(self) -> bool:
        """True when the block has no sample period."""
        return self.period is None

    @property
    def has_update(self) -> bool:
        """True when the block overrides `update` (a discrete state to advance)."""
        return type(self).update is not Block.update

    def port_shape(self, port: Input | Output) -> tuple[int, ...]:
        """Resolve a port's declared shape on this instance."""
        spec = port.shape
        if not isinstance(spec, tuple):
            spec = (spec,)
        dims = []
        for s in spec:
            v = getattr(self, s) if isinstance(s, str) else s
            if isinstance(v, tuple):
                dims.extend(int(d) for d in v)
            else:
                dims.append(int(v))
        return tuple(dims)

    def _port(self, kind: str, ports: Any, name: str) -> Any:
        """The declaration named ``name`` among ``ports`` (KeyError naming the choices)."""
        for p in ports:
            if p.name == name:
                return p
        raise KeyError(
            f"block {self.name!r} ({type(self).__name__}) has no {kind} {name!r}; "
            f"{kind}s: {[p.name for p in ports]}"
        )

    def unconnected_input(self, port: str) -> np.ndarray | None:
        """What input ``port`` holds when a diagram leaves it unconnected: None (the
        default) makes it an error (`diagrams.UnconnectedInputError`); an FMU block gives its
        variables' start values, as FMI masters use them (`diagrams.wiring`)."""
        return None

    def input_tuple(self, *values: Any, **by_name: Any) -> tuple[Any, ...]:
        """The inputs as the simulator hands them to ``output``/``update``/``derivative``: the
        block's named tuple (`blocks.named`), for calling those methods directly
        (``pid.output(0.0, x, pid.input_tuple(e=np.ones(1)))``)."""
        return named.input_type(self)(*values, **by_name)

    def input_port(self, name: str) -> Input:
        """The input declaration named ``name`` (KeyError naming the choices otherwise)."""
        return self._port("input", self.inputs, name)

    def output_port(self, name: str) -> Output:
        """The output declaration named ``name`` (KeyError naming the choices otherwise)."""
        return self._port("output", self.outputs, name)

    def parameters(self) -> dict[str, Any]:
        """Public scalar/array parameters, for the results' metadata."""
        out: dict[str, Any] = {}
        for k, v in vars(self).items():
            if k.startswith("_") or k == "name":
                continue
            if isinstance(v, (int, float, str, bool, Fraction)):
                out[k] = str(v) if isinstance(v, Fraction) else v
            elif isinstance(v, np.ndarray) and v.size <= 64:
                out[k] = v.tolist()
        return out

    def __repr__(self) -> str:
        timing = "continuous" if self.period is None else f"T={float(self.period):g}s"
        return f"<{type(self).__name__} {self.name!r} {timing}>"
