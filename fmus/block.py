"""`FMUBlock`: an FMU (FMI 2.0 or 3.0) as a block of the diagram.

The block replaces any block of the diagram by an FMU with the same ports, e.g. the native
robot plant (the "robot" box of Fig. 1: joint torques τ in, joint positions and speeds q, q̇
out) by an FMU exported from Modelica, Simulink or any FMI tool, or by the project's own
PUMA-560 FMU (`fmus.build`).

``FMUBlock(path, ..., mode=...)`` makes one of two blocks (both `FMUBlockBase`):

Co-simulation (``mode="cs"``, ``period`` required): `fmus.cosim.FMUCoSimulationBlock`
    A discrete block. At each firing t = kT: ``output`` returns the FMU outputs at t (no
    direct feedthrough: they were computed by the previous step), then ``update`` sets the
    inputs and calls ``doStep(t, T)`` once; the inputs are held over the step (zero-order
    hold), and the FMU integrates (and handles its own events) internally.
Model exchange (``mode="me"``): `fmus.modelex.FMUModelExchangeBlock`
    A continuous block whose state is the FMU's continuous-state vector, integrated by the
    simulator, with the FMU's state, time and step events handled by the simulator's event
    machinery (`diagrams.events`).

Ports are float arrays whatever the variables' types (`fmus.ports`). The FMU is
instantiated and initialised in ``initial_state()`` (so resetting a diagram re-initialises
it), and terminated and freed in ``finalize()``, which the simulator calls when a run ends,
successfully or not; the temporary extraction folder is removed then. The block is also a
context manager (``with FMUBlock(...) as b:``) and has `close`.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .block_base import FMUBlockBase
from .cosim import FMUCoSimulationBlock
from .errors import FMUInterfaceError
from .modelex import FMUModelExchangeBlock

__all__ = ["FMUBlock"]


def FMUBlock(path: str | Path, inputs: Any = None, outputs: Any = None,  # noqa: N802
             mode: str = "cs", period: Any = None, parameters: Mapping[str, Any] | None = None,
             start: Mapping[str, Any] | None = None, **options: Any) -> FMUBlockBase:
    """An FMU (FMI 2.0 / 3.0) as a block; see the module docstring.

    Parameters
    ----------
    path : str or Path
        The ``.fmu`` file (or an extracted FMU folder, used in place).
    inputs, outputs : None, str, list or dict
        Ports. ``None``: every FMU input (resp. output) of a numeric type, grouped by array
        base name (``tau[1]..tau[6]`` -> port ``tau`` of shape 6). A dict maps port names to
        specs; a list gives specs whose port names are derived (``"tau[{i}]"`` -> ``tau``). A
        spec is a variable name, an array base name, a ``{i}`` pattern, a glob, a regex
        (``"re:..."`` or compiled) or a list of names (see `fmus.variables`).
    mode : {"cs", "me"}
        Co-simulation (discrete, one ``doStep`` per firing) or model exchange (continuous).
    period : float, str or Fraction
        Co-simulation only (required): the communication step T in seconds.
    parameters : dict, optional
        Variable name / base name / pattern -> value (scalar, broadcast, or one value per
        matched scalar); each must be a parameter (FMI 3 structural parameters included: they
        size the arrays that refer to them). Set before initialisation.
    start : dict, optional
        Start values of variables that have a settable start.
    **options
        ``feedthrough`` (model exchange: bool or dict per output port), ``validate``
        (schema-check ``modelDescription.xml``, True), ``debug_logging`` (False),
        ``start_time`` (0).

    Returns
    -------
    FMUCoSimulationBlock or FMUModelExchangeBlock

    Raises
    ------
    FMUError
        Its subclasses, at construction, for every problem found in the file or the arguments
        (see `fmus.errors`).
    """
    kinds = {"cs": FMUCoSimulationBlock, "me": FMUModelExchangeBlock}
    key = str(mode).lower()
    if key not in kinds:
        raise FMUInterfaceError(f"FMUBlock({str(path)!r}): mode must be 'cs' (co-simulation) "
                                f"or 'me' (model exchange), got {mode!r}")
    return kinds[key](path, inputs, outputs, period=period, parameters=parameters,
                      start=start, **options)
