"""A model-exchange FMU as a continuous block with events (``FMUBlock(..., mode="me")``).

The block's state is the FMU's continuous-state vector, integrated by the simulator:
``derivative(t, x, u)`` sets time, states and the continuous inputs and returns the FMU's
state derivatives; ``output(t, x, u)`` returns the outputs (each output's feedthrough is read
from ``ModelStructure/Outputs``; outputs that are states are read from x).

Events, through the simulator's event machinery (`diagrams.events`):

- state events: the FMU's event indicators are the block's guards (`event_indicators`);
- time events: ``nextEventTime`` from the last event iteration (`next_event_time`);
- step events: ``completedIntegratorStep`` after every accepted step, when the FMU needs it
  (`step_completed`);
- at each event (`handle_event`): ``enterEventMode``, the discrete inputs set, the event
  iteration until no new discrete states are needed, ``enterContinuousTimeMode``; the new
  continuous states are read when the FMU says they changed;
- discrete inputs (variability ``discrete``, e.g. every Integer and Boolean input) may only be
  set in event mode: when their value changes, at the sample instant where the driving block
  fired (the first evaluation at that tick: the outputs when one is fed through from the
  inputs, else the step's first derivative), the block runs an event iteration to set them,
  so a direct-feedthrough output shows the new value at that tick;
- ``terminateSimulation`` ends the run normally (`blocks.core.StopSimulation`) with the last
  outputs kept: the outputs are read at the termination and returned from then on.
"""

from __future__ import annotations

from collections.abc import Mapping
from ctypes import POINTER, c_double
from typing import Any

import numpy as np

from blocks.core import StopSimulation

from .block_base import FMUBlockBase
from .errors import FMUInterfaceError, FMUUnsupportedError, FMUValueError
from .me_instance import EventInfo, FMUModelInstance
from .ports import REAL_TYPES
from .variables import variable_size

__all__ = ["FMUModelExchangeBlock"]

_CONTINUOUS_TYPES = ("Real", "Float64", "Float32")


def _is_continuous_input(v: Any) -> bool:
    return v.type in _CONTINUOUS_TYPES and v.variability == "continuous"


class FMUModelExchangeBlock(FMUBlockBase):
    """A model-exchange FMU as a continuous block with events; see the module docstring.

    Attributes
    ----------
    n_events : int
        The FMU's number of event indicators.
    nx : int
        The number of continuous states.
    """

    mode = "me"

    def _check_timing(self, where: str, period: Any) -> None:
        if period is not None:
            raise FMUInterfaceError(
                f"FMUBlock({where!r}): model exchange is continuous (the simulator integrates "
                "the FMU's derivatives); drop period=, or use mode='cs'"
            )

    def _mode_setup(self, where: str, feedthrough: Any) -> None:
        md = self._md
        self.n_events = max(int(md.numberOfEventIndicators or 0), len(md.eventIndicators or []))
        self._needs_step = bool(md.modelExchange.needsCompletedIntegratorStep)
        self._state_index: dict[int, tuple[int, int]] = {}
        k = 0
        for d in md.derivatives:
            sv = d.variable.derivative
            if sv is None:
                raise FMUUnsupportedError(f"{where}: derivative {d.variable.name!r} names no "
                                          "state")
            s = variable_size(sv, where, self._sizes)
            self._state_index[sv.valueReference] = (k, s)
            k += s
        self.nx = k
        self._xbuf, self._dx, self._zbuf = (np.zeros(max(1, n)) for n in (k, k, self.n_events))
        ptr = POINTER(c_double)
        self._xptr, self._dxptr, self._zptr = (b.ctypes.data_as(ptr)
                                               for b in (self._xbuf, self._dx, self._zbuf))
        self._in_cont = self._io(self._in_bind, where, keep=_is_continuous_input)
        self._in_disc = self._io(self._in_bind, where,
                                 keep=lambda v: not _is_continuous_input(v))
        self._setup_outputs(where, feedthrough)
        self._next_te: float | None = None
        self._final: Any = None
        self._last_disc: np.ndarray | None = None
        self._out_t: float | None = None  # the time of the last output evaluation
        self._pending_stop: str | None = None

    def _setup_outputs(self, where: str, feedthrough: Any) -> None:
        out_deps = {u.variable.valueReference: u.dependencies for u in self._md.outputs
                    if u.variable is not None}
        self._ft: list[bool] = []
        self._port_kind: list[tuple[str, Any]] = []  # ("x", index array) or ("fmu", slice)
        fmu_binds, k = [], 0
        for b in self._out_bind:
            if all(v.valueReference in self._state_index and v.type in REAL_TYPES
                   for v in b.variables):
                idx = np.concatenate([np.arange(a, a + n) for a, n in
                                      (self._state_index[v.valueReference]
                                       for v in b.variables)]).astype(int)
                self._port_kind.append(("x", idx))
                self._ft.append(False)
                continue
            ft = False
            for v in b.variables:
                if v.valueReference in self._state_index:
                    continue
                dep = out_deps.get(v.valueReference)
                if dep is None or any(getattr(dv, "causality", None) == "input" for dv in dep):
                    ft = True  # no dependency information (or a local): conservative
            fmu_binds.append(b)
            self._port_kind.append(("fmu", slice(k, k + b.size)))
            k += b.size
            self._ft.append(ft)
        if feedthrough is not None:
            names = [b.name for b in self._out_bind]
            if isinstance(feedthrough, Mapping):
                for key, val in feedthrough.items():
                    if key not in names:
                        raise FMUValueError(f"{where}: feedthrough given for {key!r}, which is "
                                            f"not an output port; output ports: {names}")
                    self._ft[names.index(key)] = bool(val)
            else:
                self._ft = [bool(feedthrough)] * len(names)
        self._out_io = self._io(fmu_binds, where)
        self._out_sets_inputs = self._n_in > 0 and any(
            f and kind == "fmu" for f, (kind, _) in zip(self._ft, self._port_kind, strict=True))

    def _feedthrough_flags(self) -> list[bool]:
        return list(self._ft)

    def _input_target(self) -> Any:
        return self._in_cont if self._in_disc.empty else self._in_io

    @property
    def has_events(self) -> bool:
        """Events to handle: indicators, step events, a time event, or discrete inputs."""
        return bool(self.n_events or self._needs_step or self._next_te is not None
                    or not self._in_disc.empty)

    # -- lifecycle ----------------------------------------------------------------------------
    _run_attributes = ("_next_te", "_final", "_last_disc", "_pending_stop")

    def _new_instance(self, label: str) -> FMUModelInstance:
        return FMUModelInstance(self._md, self._dir, label, self._debug)

    def _initial_state(self, inst: FMUModelInstance) -> np.ndarray:  # type: ignore[override]
        info = inst.initialize(self.start_time)
        self._next_te = info.next_time
        self._final: Any = None
        self._last_disc: np.ndarray | None = None
        self._out_t: float | None = None  # the time of the last output evaluation
        self._pending_stop: str | None = None
        return inst.get_states(self.nx)

    # -- evaluations --------------------------------------------------------------------------
    def _prepare(self, t: float, x: np.ndarray, u: Any, inputs: bool = True,
                 sync: bool = True) -> FMUModelInstance:
        """Set time, states and (continuous) inputs; an event iteration for changed
        discrete inputs."""
        inst = self._need()
        inst.set_time(t)
        if self.nx:
            self._xbuf[:self.nx] = x
            inst.set_states(self._xptr, self.nx, t)
        if inputs and self._n_in:
            buf = self._gather(u)
            if not self._in_cont.empty:
                self._in_cont.write(inst, buf, t, self._inputs_now)
            if sync and not self._in_disc.empty and (
                    self._last_disc is None
                    or not np.array_equal(buf[self._in_disc.positions], self._last_disc)):
                info = self._event(inst, t, buf)
                if info.states_changed:
                    raise FMUUnsupportedError(
                        f"{self.name} ({self._label}): a change of a discrete input at "
                        f"t = {t:.9g} s re-initialised continuous states; not supported")
        return inst  # type: ignore[return-value]

    def _event(self, inst: FMUModelInstance, t: float, buf: np.ndarray | None) -> EventInfo:
        """Event mode, discrete inputs set, event iteration, back to continuous time."""
        inst.enter_event_mode(t)
        if buf is not None and not self._in_disc.empty:
            self._in_disc.write(inst, buf, t, self._inputs_now)
            self._last_disc = buf[self._in_disc.positions].copy()
        info = inst.event_iteration(t)
        if info.terminate:
            self._stop_now(inst, t, "the FMU set terminateSimulation")
        inst.enter_continuous_time_mode(t)
        self._next_te = info.next_time
        return info

    def _stop_now(self, inst: FMUModelInstance, t: float, reason: str) -> None:
        """Keep the outputs at the termination, then end the run normally."""
        x = inst.get_states(self.nx) if self.nx else np.zeros(0)
        self._final = self._outputs(inst, t, x)
        raise StopSimulation(reason)

    def derivative(self, t: float, x: np.ndarray, u: list[np.ndarray]) -> np.ndarray:
        """The FMU's state derivatives at (t, x) with inputs u."""
        inst = self._prepare(t, x, u)
        if not self.nx:
            return np.zeros(0)
        inst.get_derivatives(self._dxptr, self.nx, t, self._inputs_now)
        return self._dx[:self.nx].copy()

    def output(self, t: float, x: np.ndarray, u: list[np.ndarray]) -> Any:
        """The FMU outputs at (t, x); inputs are set only when an output is feedthrough (then
        a changed discrete input is set by an event iteration first, so that an output fed
        through from it shows the new value at the tick where it changed)."""
        if self._final is not None:  # terminated: the outputs at the termination
            return self._final
        # only the first evaluation at a time syncs the discrete inputs: a second one there
        # (the simulator's tick-0 probe of the state-only outputs, with shifted inputs) must
        # not run an event iteration
        first, self._out_t = t != self._out_t, t
        inst = self._prepare(t, x, u, inputs=self._out_sets_inputs, sync=first) \
            if not self._out_io.empty else None
        return self._outputs(inst, t, x)

    def _outputs(self, inst: FMUModelInstance | None, t: float, x: np.ndarray) -> Any:
        vals = self._out_io.read(inst, t, self._inputs_now) if inst is not None and \
            not self._out_io.empty else None
        xs = np.asarray(x, dtype=float)
        return self._pack([xs[w] if kind == "x" else vals[w].copy()
                           for kind, w in self._port_kind])

    # -- events (called by diagrams.events) ---------------------------------------------------
    def event_indicators(self, t: float, x: np.ndarray, u: list[np.ndarray]) -> np.ndarray:
        """The FMU's event indicators at (t, x) with inputs u."""
        inst = self._prepare(t, x, u)
        inst.get_event_indicators(self._zptr, self.n_events, t)
        return self._zbuf[:self.n_events].copy()

    def next_event_time(self, t: float) -> float | None:
        """The FMU's next time event (``nextEventTime`` of the last event iteration)."""
        return self._next_te

    def step_completed(self, t: float, x: np.ndarray, u: list[np.ndarray]) -> bool:
        """``completedIntegratorStep`` (when the FMU needs it): True to enter event mode."""
        if not self._needs_step:
            return False
        inst = self._prepare(t, x, u)
        enter, terminate = inst.completed_integrator_step(t)
        if terminate:
            self._pending_stop = "the FMU set terminateSimulation in completedIntegratorStep"
        return bool(enter or terminate)

    def handle_event(self, t: float, x: np.ndarray, u: list[np.ndarray],
                     crossed: np.ndarray | None) -> np.ndarray:
        """One event of the FMU at t: the event iteration; the new continuous states."""
        inst = self._prepare(t, x, u, sync=False)
        if self._pending_stop is not None:
            self._stop_now(inst, t, self._pending_stop)
        info = self._event(inst, t, self._gather(u) if self._n_in else None)
        return inst.get_states(self.nx) if info.states_changed else np.asarray(x, float)
