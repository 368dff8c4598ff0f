"""The `Context`: one run's mutable state, laid out by a `~diagrams.plan.Plan`.

Everything a run changes lives here and nowhere else: the value of every output slot
(``vals``: the held outputs), every block's state (``states``; the continuous ones are views
of the one vector ``X``), the continuous step and the event stepper with their own state, the
logs, a block's stop request and the tick counter ``k`` (the next tick to run). A snapshot
(`diagrams.snapshot`) is a saved `Context`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from blocks.core import StopSimulation

from .errors import NonFiniteValueError
from .integration import ContinuousStep
from .plan import Plan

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
