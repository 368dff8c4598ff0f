"""Events of continuous blocks: zero crossings, time events and step events between ticks.

A continuous block takes part when its `~blocks.core.Block.has_events` is true (it declares
``n_events`` guard functions `event_indicators`, schedules time events with
`next_event_time`, or asks for step events from `step_completed`). The simulator then
integrates each base tick [t_k, t_k+1] with `EventStepper.integrate` instead of one plain
step:

1. *Tick events.* At t_k, after the output phase, the guards are evaluated with the inputs
   the block now sees; a guard that changed domain since the end of the previous step (a
   discrete input jumped) is an event at t_k. A time event due at t_k is handled too.
2. *Segments.* From the segment start t0 the state is integrated to t1 = the next time event
   or t_k+1 (one RK4 step of size t1 - t0, or ``solve_ivp`` over it) and the guards are
   evaluated at t1. A guard g_i that moved between the domains g > 0 and g <= 0 marks a zero
   crossing in (t0, t1].
3. *Location.* The crossing is located by regula falsi with the Illinois modification on
   the guards, each trial re-integrating from t0 (so the state at the event is one step of
   the integrator from t0, the integrator's own dense output); the earliest crossing of any
   guard wins. The bracket [a, b] is narrowed to ``tol`` seconds (``Simulator.event_tol``,
   1e-12 s by default) and the event is placed at b, the first time found in the new domain.
4. *Handling.* Every block with an event at that time gets ``handle_event(t, x, u,
   crossed)`` and returns its new state; ``step_completed`` is asked at the end of each
   accepted segment. Integration resumes from the event time; the tick grid is not moved:
   the step still ends at t_k+1, where the next output phase runs.

A crossing that goes and comes back within one segment (an even number of sign changes) is
not seen: the base tick is the detection resolution. A `~blocks.core.StopSimulation` raised
by a block while its event is handled ends the run normally: at the end of a tick, after
that tick's outputs are logged; inside a tick, at once (the stop time is in the reason).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from blocks.core import StopSimulation

from .context import Context
from .errors import SimulationError
from .integration import BlockFailure
from .plan import Plan
from .schedule import continuous_feeders

if TYPE_CHECKING:  # pragma: no cover
    from .schedule import Entry as _Entry

__all__ = ["EventStepper", "EVENT_TOL", "MAX_EVENTS_PER_TICK"]

#: Default width (s) of the time bracket a zero crossing is located to.
EVENT_TOL = 1e-12
#: More events than this inside one base tick is taken for chattering (a Zeno model).
MAX_EVENTS_PER_TICK = 1000


class EventStepper:
    """The event-aware integration of one base tick (see the module docstring).

    Parameters
    ----------
    plan : Plan
        The diagram's plan.
    ctx : Context
        The run's state (states exist): the stepper reads and advances it.
    tol : float
        Width of the located bracket, s.
    """

    def __init__(self, plan: Plan, ctx: Context, tol: float = EVENT_TOL) -> None:
        self.plan, self.ctx = plan, ctx
        self.tol = float(tol)
        self.blocks: list[_Entry] = [e for e in plan.continuous if e.block.has_events]
        for e in self.blocks:
            if e.bi not in ctx.cslices:
                raise SimulationError(
                    f"block {e.name!r} declares events but has no continuous state: an event "
                    "changes a block through its state (initial_state() must return one)",
                    e.name, 0.0, {}, None)
        self.slices = [ctx.cslices[e.bi] for e in self.blocks]
        self.n_ind = [int(e.block.n_events) for e in self.blocks]
        self.outs = self._feeding_outputs()
        self.g_prev: list[np.ndarray] | None = None
        self.t_done: dict[int, float] = {}  # block index -> time of its last time event
        self.log: list[dict[str, Any]] = []

    def _feeding_outputs(self) -> list[tuple[_Entry, slice | None]]:
        """Continuous blocks whose outputs an event block reads (directly or through other
        continuous blocks), in evaluation order: recomputed wherever the guards are."""
        needed = continuous_feeders(self.blocks, self.plan.owner)
        return [(e, self.ctx.cslices.get(e.bi)) for e in self.plan.continuous
                if e.bi in needed and e.out is not None]

    # -- evaluations ---------------------------------------------------------------------------
    @staticmethod
    def _call(e: _Entry, method: str, fn: Any, *args: Any) -> Any:
        """``fn(*args)``, a failure reported as the block's (`BlockFailure`)."""
        try:
            return fn(*args)
        except (StopSimulation, BlockFailure):
            raise
        except Exception as exc:
            raise BlockFailure(e, method, exc) from exc

    def _outputs(self, t: float, X: np.ndarray) -> None:
        vals, states = self.ctx.vals, self.ctx.states
        for e, s in self.outs:
            y = self._call(e, "output", e.out, t, states[e.bi] if s is None else X[s],
                           e.get(vals))
            if e.no == 1:
                vals[e.o0] = y
            else:
                vals[e.o0:e.o0 + e.no] = y

    def _guards(self, t: float, X: np.ndarray) -> list[np.ndarray]:
        """Every event block's guard values at (t, X), inputs recomputed."""
        self._outputs(t, X)
        vals = self.ctx.vals
        out = []
        for e, s, n in zip(self.blocks, self.slices, self.n_ind, strict=True):
            if not n:
                out.append(np.zeros(0))
                continue
            g = np.asarray(self._call(e, "event_indicators", e.block.event_indicators, t,
                                      X[s], e.get(vals)), dtype=float)
            if g.shape != (n,):
                raise BlockFailure(e, "event_indicators", ValueError(
                    f"returned shape {g.shape}, the block declares n_events = {n}"))
            if not np.isfinite(g).all():
                raise BlockFailure(e, "event_indicators", ValueError(
                    f"non-finite event indicator(s) {g} at t={t:.9g} s"))
            out.append(g)
        return out

    @staticmethod
    def _crossed(g0: list[np.ndarray], g1: list[np.ndarray]) -> list[np.ndarray]:
        return [(b > 0).astype(int) - (a > 0).astype(int) for a, b in zip(g0, g1, strict=True)]

    def _segment(self, t0: float, X0: np.ndarray, dt: float) -> np.ndarray:
        """The state at t0 + dt: one RK4 step of size dt from (t0, X0), or solve_ivp."""
        step = self.ctx.continuous
        if dt <= 0:
            return X0

        def f(tt: float, xx: np.ndarray) -> np.ndarray:
            d = np.empty_like(xx)
            step.evaluate(tt, xx, d)
            return d

        if step.integrator == "rk4":
            k1 = f(t0, X0)
            k2 = f(t0 + 0.5 * dt, X0 + 0.5 * dt * k1)
            k3 = f(t0 + 0.5 * dt, X0 + 0.5 * dt * k2)
            k4 = f(t0 + dt, X0 + dt * k3)
            return X0 + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        from scipy.integrate import solve_ivp

        sol = solve_ivp(f, (t0, t0 + dt), X0.copy(), **step.options)
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed: {sol.message}")
        return sol.y[:, -1].copy()

    # -- one base tick -------------------------------------------------------------------------
    def integrate(self, t: float, h: float) -> None:
        """Integrate [t, t + h] handling every event inside; leaves the state at t + h."""
        t_end = t + h
        X = self.ctx.X
        g = self._guards(t, X)
        if self.g_prev is not None:  # a discrete input moved a guard at the tick
            X, g = self._handle(t, X, g, self._crossed(self.g_prev, g), "input", t_end)
        times = self._time_events(t)
        X, g = self._handle(t, X, g, None, "time", t_end,
                            due={j for j, te in times.items() if abs(te - t) <= self.tol})
        t0, n = t, 0
        while t0 < t_end:
            times = {j: te for j, te in self._time_events(t0).items() if te > t0 + self.tol}
            te = min(times.values(), default=None)
            t1 = t_end if te is None or te >= t_end - self.tol else te
            X1 = self._segment(t0, X, t1 - t0)
            g1 = self._guards(t1, X1)
            crossed = self._crossed(g, g1)
            if any(c.any() for c in crossed):
                t1, X1, g1, crossed = self._locate(t0, X, g, t1, X1, crossed)
            due = {j for j, tj in times.items() if abs(tj - t1) <= self.tol}
            X, g = self._handle(t1, X1, g1, crossed, "state", t_end, due, step_end=True)
            t0 = t1
            n += 1
            if n > MAX_EVENTS_PER_TICK:
                raise SimulationError(
                    f"more than {MAX_EVENTS_PER_TICK} events between t={t:.9g} s and "
                    f"t={t_end:.9g} s (chattering: a Zeno model, or a guard that a reset does "
                    "not move out of its new domain)", self.blocks[0].name, t, {}, None)
        self.g_prev = g
        self.ctx.advance(X, t)

    def _time_events(self, t: float) -> dict[int, float]:
        """Block index -> its next time event as seen at ``t``."""
        out = {}
        for j, e in enumerate(self.blocks):
            te = self._call(e, "next_event_time", e.block.next_event_time, t)
            if te is not None and math.isfinite(te) and \
                    abs(te - self.t_done.get(j, -math.inf)) > self.tol:
                out[j] = float(te)
        return out

    def _locate(self, t0: float, X0: np.ndarray, g0: list[np.ndarray], t1: float,
                X1: np.ndarray, crossed: list[np.ndarray]) -> tuple:
        """The earliest zero crossing in (t0, t1]: (time, state, guards, crossed) there."""
        g0f = np.concatenate(g0)
        a, fa = t0, g0f.copy()
        b, Xb = t1, X1
        gb = self._guards(t1, X1)
        fb = np.concatenate(gb)
        wa = wb = 1.0  # Illinois weights
        side = 0
        width = b - a
        for it in range(300):
            if b - a <= self.tol:
                break
            ch = np.flatnonzero((fb > 0) != (g0f > 0))
            est = [a + (b - a) * (wa * fa[i]) / (wa * fa[i] - wb * fb[i]) for i in ch
                   if wa * fa[i] != wb * fb[i]]
            m = min(est) if est else math.nan
            if it % 4 == 3:  # safeguard: bisect unless the bracket halved since last time
                if b - a > 0.5 * width:
                    m = math.nan
                width = b - a
            if not math.isfinite(m):
                m = 0.5 * (a + b)
            m = min(max(m, a + 0.25 * self.tol), b - 0.25 * self.tol)
            Xm = self._segment(t0, X0, m - t0)
            gm = self._guards(m, Xm)
            fm = np.concatenate(gm)
            if ((fm > 0) != (g0f > 0)).any():
                b, Xb, gb, fb = m, Xm, gm, fm
                wa, wb = (wa * 0.5 if side == 1 else wa), 1.0
                side = 1
            else:
                a, fa = m, fm
                wb, wa = (wb * 0.5 if side == -1 else wb), 1.0
                side = -1
        return b, Xb, gb, self._crossed(g0, gb)

    def _handle(self, t: float, X: np.ndarray, g: list[np.ndarray],
                crossed: list[np.ndarray] | None, kind: str, t_end: float,
                due: set[int] | frozenset = frozenset(),
                step_end: bool = False) -> tuple[np.ndarray, list[np.ndarray]]:
        """Let every block with an event at ``t`` reset its state; the new (X, guards)."""
        vals = self.ctx.vals
        hit = []
        for j, e in enumerate(self.blocks):
            c = None if crossed is None else crossed[j]
            has_cross = c is not None and c.any()
            timed = j in due
            stepped = step_end and bool(self._call(e, "step_completed", e.block.step_completed,
                                                   t, X[self.slices[j]], e.get(vals)))
            if has_cross or timed or stepped:
                why = "state" if has_cross and kind == "state" else (
                    "input" if has_cross else ("time" if timed else "step"))
                hit.append((j, e, c if has_cross else None, why))
        if not hit:
            return X, g
        X = X.copy()
        for j, e, c, why in hit:
            s = self.slices[j]
            if why == "time" or j in due:
                self.t_done[j] = t
            try:
                xn = self._call(e, "handle_event", e.block.handle_event, t, X[s].copy(),
                                e.get(vals), c)
            except StopSimulation as stop:
                stop.block, stop.time = e.name, t
                self.log.append(self._entry(t, e.name, why, c) | {"stop": stop.reason})
                if abs(t - t_end) <= self.tol:  # at the tick: log its outputs, then stop
                    self.ctx.stop_request = stop
                    return X, g
                raise
            xn = np.asarray(xn, dtype=float).reshape(-1)
            if xn.shape != (s.stop - s.start,) or not np.isfinite(xn).all():
                raise BlockFailure(e, "handle_event", ValueError(
                    f"returned {xn!r}; it must return the block's state "
                    f"({s.stop - s.start} finite values)"))
            X[s] = xn
            self.log.append(self._entry(t, e.name, why, c))
        return X, self._guards(t, X)

    @staticmethod
    def _entry(t: float, name: str, kind: str, c: np.ndarray | None) -> dict[str, Any]:
        out: dict[str, Any] = {"t": float(t), "block": name, "kind": kind}
        if c is not None:
            out["indicators"] = [int(i) for i in np.flatnonzero(c)]
            out["directions"] = [int(c[i]) for i in np.flatnonzero(c)]
        return out
