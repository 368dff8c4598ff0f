"""The one interface of the simulators: what code that runs "a simulator" may rely on.

`diagrams.Simulator` (interpreted) and `diagrams.compiled.CompiledSimulator` (generated C)
both implement `SimulatorProtocol` (docs/simulator.md, "One protocol for both simulators"):
``plan``, ``run``, ``results``, ``snapshot`` and ``snapshots``. Code that takes either is
typed against it, not ``Any``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np

from .plan import Plan
from .results import Results
from .snapshot import Snapshot

__all__ = ["Probe", "SimulatorProtocol"]

#: ``("block.port", fn)``: a condition (``until``) or a fraction (``progress_of``) of a port.
Probe = tuple[str, Callable[[np.ndarray], Any]]


@runtime_checkable
class SimulatorProtocol(Protocol):
    """A simulator of one diagram.

    Attributes
    ----------
    plan : Plan
        The diagram's compiled schedule (`diagrams.plan.Plan`), the same for both modes.
    results : Results or None
        The results of the last `run` (None before the first).
    snapshots : list of Snapshot
        The snapshots the last run took (``snapshot_at``).
    """

    plan: Plan
    results: Results | None
    snapshots: list[Snapshot]

    def run(self, t_end: float, until: Probe | None = None,
            progress_of: Probe | None = None, *, start: Snapshot | None = None,
            snapshot_at: Sequence[float] = ()) -> Results:
        """Run from t = 0, or from the snapshot ``start`` of this diagram and mode, until
        ``t_end`` or the first tick where ``until`` holds, taking a snapshot at the end of
        the tick of each time in ``snapshot_at``; the logged `Results` (also kept in
        ``results``)."""
        ...

    def snapshot(self) -> Snapshot:
        """The complete state after the last run's last tick (`diagrams.snapshot`)."""
        ...
