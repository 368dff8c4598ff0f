"""The `Context`: one run's mutable state, laid out by a `~diagrams.plan.Plan`.

Everything a run changes lives here and nowhere else: the value of every output slot
(``vals``: the held outputs), every block's state (``states``; the continuous ones are views
of the one vector ``X``), the continuous step and the event stepper with their own state, the
logs, a block's stop request and the tick counter ``k`` (the next tick to run). A snapshot
(`diagrams.snapshot`) is a saved `Context`: `Context.snapshot` takes one between two ticks,
`Context.restore` puts one back.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from blocks.core import StopSimulation
from blocks.named import as_named_state

from .errors import NonFiniteValueError
from .integration import ContinuousStep
from .plan import Plan
from .snapshot import Snapshot, SnapshotError, encode

if TYPE_CHECKING:
    from .logs import Log

__all__ = ["Context"]


class Context:
    """The state of one run of ``plan`` at tick ``k``, every state at its initial value.

    Parameters
    ----------
    plan : Plan
        What the state is laid out by.
    integrator : {"rk4", "solve_ivp"}
        The continuous step (`diagrams.integration.ContinuousStep`).
    options : dict
        ``method``, ``rtol``, ``atol`` for ``solve_ivp``.

    Attributes
    ----------
    k : int
        The next tick to run (the ticks completed).
    t : float
        The time of the last tick started, s.
    vals : list of ndarray
        Each output slot's value (held outputs of the blocks not due).
    states : list
        Each block's state, by block index (continuous ones: views of ``X``).
    X : ndarray
        Every continuous state, concatenated.
    cslices : dict[int, slice]
        Block index -> its slice of ``X``.
    derivs : list of Entry
        The blocks with a continuous state.
    continuous : ContinuousStep
    events : diagrams.events.EventStepper or None
        The event-aware integration, when a continuous block has events.
    stop_request : StopSimulation or None
        A block's request to stop after the current tick.
    log : Log or None
        The logs of the run (set by the simulator).
    """

    def __init__(self, plan: Plan, integrator: str = "rk4",
                 options: dict[str, Any] | None = None) -> None:
        self.plan = plan
        self.k = 0
        self.t = 0.0
        self.states: list[Any] = []
        self.cslices: dict[int, slice] = {}
        xs = []
        n = 0
        for e in plan.entries:
            x0 = e.block.initial_state()
            if e.block.is_continuous and x0 is not None:
                x0 = np.asarray(x0, dtype=float).ravel()
                self.cslices[e.bi] = slice(n, n + x0.size)
                n += x0.size
                xs.append(x0)
            self.states.append(x0)
        self.X = np.concatenate(xs) if xs else np.zeros(0)
        for bi, sl in self.cslices.items():
            self.states[bi] = self.X[sl]
        self.vals: list[Any] = [np.zeros(s) for s in plan.shapes]
        self.derivs = [e for e in plan.entries if e.bi in self.cslices]
        self.cstate_names = {e.name for e in self.derivs}
        self.continuous = ContinuousStep(
            self.vals, self.states, self.cslices, self.derivs,
            plan.stage_entries(set(self.cslices)), float(plan.base), integrator,
            dict(options or {}))
        self.stop_request: StopSimulation | None = None
        #: True once a run ended between two ticks (at t_end or ``until``): a snapshot then
        #: holds a whole tick
        self.between_ticks = False
        self.log: Log | None = None
        #: the event-aware integration (`diagrams.events.EventStepper`), set by the simulator
        #: when a continuous block has events
        self.events: Any = None

    def evaluate(self, t: float, X: np.ndarray, out: np.ndarray) -> None:
        """Continuous outputs and state derivatives at (t, X), discrete outputs held."""
        self.continuous.evaluate(t, X, out)

    def advance(self, X: np.ndarray, t: float) -> None:
        """Take the new continuous state as a *new* array: a state (or an output that is a view
        of it) handed to a block or logged earlier is never changed afterwards."""
        self.X = X
        states = self.states
        for bi, sl in self.cslices.items():
            states[bi] = X[sl]
        if not math.isfinite(X.dot(X)):
            self.nonfinite(t)

    def nonfinite(self, t: float) -> None:
        """Raise for a NaN/inf continuous state (a finite but huge X only overflows X.X); a
        logged non-finite input is the real culprit, so the logs are checked first."""
        X = self.X
        bad = [e.name for e in self.derivs if not np.isfinite(X[self.cslices[e.bi]]).all()]
        if bad:
            raise NonFiniteValueError(
                f"non-finite continuous state of block(s) {bad} after t={t:.6g} s",
                bad[0], t + float(self.plan.base), {}, None,
            )

    # -- snapshots --------------------------------------------------------------------------
    def snapshot(self) -> Snapshot:
        """The complete state between tick ``k - 1`` and tick ``k`` (`diagrams.snapshot`).

        Raises
        ------
        SnapshotError
            Naming the block whose state (or ``snapshot_state()``) cannot be saved.
        """
        plan, arrays = self.plan, {}
        states = [None if bi in self.cslices else
                  encode(x, arrays, f"block {plan.entries[bi].label()}: its state")
                  for bi, x in enumerate(self.states)]
        hidden = {}
        for e in plan.entries:
            hook = getattr(e.block, "snapshot_state", None)
            if hook is None:
                continue
            try:
                saved = hook()
            except Exception as exc:
                raise SnapshotError(f"block {e.label()}: its state cannot be saved in a "
                                    f"snapshot: {type(exc).__name__}: {exc}") from exc
            hidden[e.name] = encode(saved, arrays, f"block {e.label()}: snapshot_state()")
        ev = self.events
        events = None if ev is None else {"dict": {
            "g_prev": encode(ev.g_prev, arrays, "the event guards"),
            "t_done": encode({str(j): t for j, t in ev.t_done.items()}, arrays, "time events")}}
        tree = {"dict": {
            "t": encode(self.t, arrays, "the time"),
            "vals": {"list": [encode(v, arrays, f"output {plan.slot_names[i]!r}")
                              for i, v in enumerate(self.vals)]},
            "states": {"list": states},
            "X": encode(self.X, arrays, "the continuous state"),
            "blocks": {"dict": hidden},
            "events": events,
        }}
        return Snapshot({"diagram": plan.name, "fingerprint": plan.fingerprint,
                         "mode": "interpreted", "tick": self.k,
                         "base": [plan.base.numerator, plan.base.denominator],
                         "state": tree}, arrays)

    def restore(self, snap: Snapshot) -> None:
        """Put the state of ``snap`` back into this fresh context (every block's
        ``initial_state`` was called: an FMU is instantiated before its state is set).

        Raises
        ------
        SnapshotError
            A snapshot of another diagram or mode, or one a block refuses.
        """
        plan = self.plan
        snap.check_for(plan.fingerprint, plan.name, "interpreted")
        tree = snap.state()
        for i, v in enumerate(tree["vals"]):
            v.setflags(write=False)
            self.vals[i] = v
        for bi, x in enumerate(tree["states"]):
            if bi not in self.cslices:
                self.states[bi] = as_named_state(plan.entries[bi].block, x)
        self.X = tree["X"]
        for bi, sl in self.cslices.items():
            self.states[bi] = self.X[sl]
        if (tree["events"] is None) != (self.events is None):
            raise SnapshotError(f"snapshot of {plan.name!r}: its event state does not match "
                                "the diagram's event blocks")
        if self.events is not None:
            self.events.g_prev = tree["events"]["g_prev"]
            self.events.t_done = {int(j): t for j, t in tree["events"]["t_done"].items()}
        blocks = {e.name: e for e in plan.entries}
        for name, saved in tree["blocks"].items():
            e = blocks[name]
            try:
                e.block.restore_snapshot_state(saved)
            except Exception as exc:
                raise SnapshotError(f"block {e.label()}: its saved state could not be "
                                    f"restored: {type(exc).__name__}: {exc}") from exc
        self.k, self.t = snap.tick, tree["t"]
