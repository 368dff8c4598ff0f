"""A co-simulation FMU as a discrete block (made by ``FMUBlock(..., mode="cs")``).

At each firing t = kT, ``output`` returns the FMU outputs at t (held in the block's state:
they come from the previous ``doStep``), then ``update`` sets the inputs (every numeric type,
`fmus.ports`) and calls ``doStep(t, T)``; the FMU handles its own events inside the step.
With ``feedthrough=True``, for an FMU whose outputs depend on its inputs at the same
communication point (e.g. `diagrams.export.export_fmu(..., feedthrough=True)`), ``output``
sets this point's inputs and then reads the outputs, which are then feedthrough ports.

Early termination: when ``doStep`` reports ``terminateSimulation`` (FMI 3 flag, FMI 2
``fmi2Discard`` with ``fmi2Terminated``), the run ends normally (`blocks.core.StopSimulation`)
with the last valid sample kept: if the FMU's last successful time is the end of the step,
the outputs there are logged at the next tick and the run stops after it; if it stopped
inside the step, the run stops at once, its last sample the one at t.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from blocks.core import PeriodError, StopSimulation

from .block_base import FMUBlockBase
from .errors import FMUInterfaceError
from .instance import FMUInstance

__all__ = ["FMUCoSimulationBlock"]


class FMUCoSimulationBlock(FMUBlockBase):
    """A co-simulation FMU as a discrete block; see the module docstring.

    Attributes
    ----------
    can_handle_variable_communication_step_size, can_get_and_set_fmu_state : bool
        Read from the model description (reported in the results' metadata). The block
        always steps by its fixed period and never rolls the FMU back.
    """

    mode = "cs"

    def _check_timing(self, where: str, period: Any) -> None:
        if period is None:
            raise PeriodError(
                f"FMUBlock({where!r}): co-simulation needs a period (the communication step "
                "in seconds, one doStep per firing)"
            )

    def _mode_setup(self, where: str, feedthrough: Any) -> None:
        if feedthrough not in (None, False, True):
            raise FMUInterfaceError(
                f"{where}: co-simulation feedthrough= is True or False (every output port or "
                f"none: the simulator orders blocks, not ports), got {feedthrough!r}")
        self._through = bool(feedthrough)
        cs = self._md.coSimulation
        self.can_handle_variable_communication_step_size = bool(
            getattr(cs, "canHandleVariableCommunicationStepSize", False))
        self._h = float(self.period)
        self._out_io = self._io(self._out_bind, where)
        self._out_slices = [slice(a, a + b.size) for a, b in
                            zip(np.cumsum([0] + [b.size for b in self._out_bind]),
                                self._out_bind, strict=False)]
        self._n_out = self._out_io.n
        self._stop: str | None = None

    _run_attributes = ("_stop",)

    def _new_instance(self, label: str) -> FMUInstance:
        return FMUInstance(self._md, self._dir, "cs", label, self._debug)

    def _initial_state(self, inst: FMUInstance) -> np.ndarray:
        self._stop = None
        inst.initialize(self.start_time)
        if self._n_out == 0:
            return np.zeros(0)
        return self._out_io.read(inst, self.start_time)

    def _feedthrough_flags(self) -> list[bool]:
        return [self._through] * len(self._out_bind)

    def output(self, t: float, x: np.ndarray, u: list[np.ndarray]) -> Any:
        """The FMU outputs at the current communication point: held in the state x, or, with
        ``feedthrough=True``, read after setting this point's inputs."""
        if self._through:
            inst = self._need()
            if self._n_in:
                self._in_io.write(inst, self._gather(u), t, self._inputs_now)
            xs = self._out_io.read(inst, t, self._inputs_now)
        else:
            xs = np.asarray(x, dtype=float)
        return self._pack([xs[sl].copy() for sl in self._out_slices])

    def update(self, t: float, x: np.ndarray, u: list[np.ndarray]) -> np.ndarray:
        """Set the inputs, ``doStep(t, period)``; return the outputs at ``t + period``."""
        if self._stop is not None:  # the FMU ended the simulation at t; its outputs are logged
            raise StopSimulation(self._stop)
        inst = self._need()
        h = self._h
        if abs(t - inst.time) > 1e-6 * h + 1e-12 * abs(t):
            raise inst.error(
                "doStep", t,
                f"co-simulation block fired at t = {t:.9g} s but the FMU is at "
                f"t = {inst.time:.9g} s (one doStep of {h:g} s per firing; an FMU cannot go "
                "back in time: reset the diagram to start again)",
            )
        if self._n_in:
            self._in_io.write(inst, self._gather(u), t, self._inputs_now)
        last = inst.do_step(t, h, self._inputs_now)
        if last is not None:
            reason = f"the FMU set terminateSimulation (last successful time {last:.9g} s)"
            if abs(last - (t + h)) > 1e-9 * max(1.0, abs(t)):
                raise StopSimulation(reason)
            self._stop = reason
        if self._n_out == 0:
            return np.zeros(0)
        return self._out_io.read(inst, t + h, self._inputs_now)
