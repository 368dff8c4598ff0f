"""Hybrid continuous blocks whose state jumps at zero crossings (see `diagrams.events`).

- `BouncingBall`: a ball falling under gravity onto the ground, v+ = -e v- at each impact.
- `HysteresisRelay`: a relay with hysteresis, switched exactly when its input crosses the
  on / off thresholds (not at the next tick).

Both declare ``n_events`` guards and implement ``event_indicators`` / ``handle_event``; the
simulator locates each crossing between ticks and lets the block reset its state there.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..core import Block, Input, Output, ParameterError, check_nonnegative, check_positive

__all__ = ["BouncingBall", "HysteresisRelay"]


class BouncingBall(Block):
    """A ball in free fall, ḣ = v, v̇ = -g, bouncing on the ground h = 0 with v+ = -e v-.

    The guard is the height h; at an impact (h reaches 0 falling) the speed is reversed and
    scaled by the restitution ``e``, and h is set to 0. When the speed after an impact is
    below ``v_min`` the ball comes to rest (h = v = 0 from then on): this ends the
    accumulation of ever shorter bounces (a Zeno model).

    Parameters
    ----------
    h0, v0 : float
        Initial height (m, >= 0) and speed (m/s, up positive).
    e : float
        Coefficient of restitution, 0 <= e <= 1.
    g : float
        Gravity, m/s² (> 0).
    v_min : float
        Rest speed, m/s (>= 0).

    Notes
    -----
    The impact times are t_1 = (v0 + sqrt(v0² + 2 g h0)) / g and t_{k+1} = t_k + 2 e^k v_1 / g
    with v_1 = sqrt(v0² + 2 g h0) the first impact speed; RK4 integrates free fall exactly,
    so the located times match these to the simulator's ``event_tol``.
    """

    h = Output(1, doc="height above the ground", unit="m")
    v = Output(1, doc="vertical speed (up positive)", unit="m/s")
    n_events = 1

    def __init__(self, h0: float = 1.0, v0: float = 0.0, e: float = 0.7, g: float = 9.81,
                 v_min: float = 1e-3) -> None:
        super().__init__(period=None)
        self.h0 = check_nonnegative("BouncingBall", "h0", h0)
        self.v0 = float(v0)
        if not np.isfinite(self.v0):
            raise ParameterError(f"BouncingBall: parameter 'v0' must be finite, got {v0!r}")
        self.e = check_nonnegative("BouncingBall", "e", e)
        if self.e > 1:
            raise ParameterError(f"BouncingBall: parameter 'e' must be <= 1, got {e!r}")
        self.g = check_positive("BouncingBall", "g", g)
        self.v_min = check_nonnegative("BouncingBall", "v_min", v_min)

    def initial_state(self) -> np.ndarray:
        """[h, v, flying (1) or at rest (0)]."""
        return np.array([self.h0, self.v0, 1.0])

    def output(self, t: float, x: np.ndarray, u: Any) -> tuple:
        return x[0:1].copy(), x[1:2].copy()

    def derivative(self, t: float, x: np.ndarray, u: Any) -> np.ndarray:
        return np.array([x[1], -self.g * x[2], 0.0]) * x[2]

    def event_indicators(self, t: float, x: np.ndarray, u: Any) -> np.ndarray:
        return np.array([x[0] if x[2] else 1.0])

    def handle_event(self, t: float, x: np.ndarray, u: Any,
                     crossed: np.ndarray | None) -> np.ndarray:
        """An impact: reverse and damp the speed (only when falling onto the ground)."""
        if crossed is None or crossed[0] >= 0 or x[1] >= 0:
            return x  # the ball leaving the ground: nothing to do
        v = -self.e * x[1]
        if v < self.v_min:
            return np.array([0.0, 0.0, 0.0])
        return np.array([0.0, v, 1.0])


class HysteresisRelay(Block):
    """A relay with hysteresis: switches on when u rises above ``u_on``, off when u falls to
    ``u_off`` or below (u_off < u_on); y = ``y_on`` or ``y_off``.

    The switching is an event located between ticks, so a continuous plant driven by the
    relay sees the switch at the crossing time, not at the next tick. The output depends on
    the mode only (no feedthrough), so the relay closes loops (a thermostat).

    Parameters
    ----------
    u_on, u_off : float
        Thresholds, u_off < u_on.
    y_on, y_off : float
        Output levels.
    on : bool
        Initial mode.
    """

    u = Input(1, doc="switched signal")
    y = Output(1, doc="y_on or y_off")
    n_events = 1

    def __init__(self, u_on: float = 1.0, u_off: float = 0.0, y_on: float = 1.0,
                 y_off: float = 0.0, on: bool = False) -> None:
        super().__init__(period=None)
        vals = {"u_on": u_on, "u_off": u_off, "y_on": y_on, "y_off": y_off}
        for k, v in vals.items():
            if isinstance(v, bool) or not np.isfinite(float(v)):
                raise ParameterError(f"HysteresisRelay: parameter {k!r} must be a finite "
                                     f"number, got {v!r}")
        self.u_on, self.u_off = float(u_on), float(u_off)
        if not self.u_off < self.u_on:
            raise ParameterError(f"HysteresisRelay: needs u_off < u_on, got u_off={u_off!r}, "
                                 f"u_on={u_on!r}")
        self.y_on, self.y_off = float(y_on), float(y_off)
        if not isinstance(on, (bool, np.bool_)):
            raise ParameterError(f"HysteresisRelay: parameter 'on' must be a bool, got {on!r}")
        self.on = bool(on)

    def initial_state(self) -> np.ndarray:
        """[mode]: 1 on, 0 off (constant between events)."""
        return np.array([1.0 if self.on else 0.0])

    def output(self, t: float, x: np.ndarray, u: Any) -> np.ndarray:
        return np.array([self.y_on if x[0] else self.y_off])

    def derivative(self, t: float, x: np.ndarray, u: Any) -> np.ndarray:
        return np.zeros(1)

    def event_indicators(self, t: float, x: np.ndarray, u: Any) -> np.ndarray:
        """On: u - u_off (off when it reaches <= 0); off: u - u_on (on when it gets > 0)."""
        return np.array([u.u[0] - (self.u_off if x[0] else self.u_on)])

    def handle_event(self, t: float, x: np.ndarray, u: Any,
                     crossed: np.ndarray | None) -> np.ndarray:
        if crossed is None:
            return x
        if x[0] and crossed[0] < 0:
            return np.zeros(1)
        if not x[0] and crossed[0] > 0:
            return np.ones(1)
        return x

    def parameters(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in ("u_on", "u_off", "y_on", "y_off", "on")}
