"""What named inputs and the one-source equations cost per firing (docs/performance.md).

Times, per call (best of ``--repeat`` rounds of ``--number`` calls, in µs):

- the inputs a tick hands a block: the plain tuple it was (``(vals[1], vals[3], ...)``)
  against the block's named tuple built as the compiled tick builds it
  (``tuple.__new__(In, (...))``), for 1, 3 and 6 inputs, and reading an input by position
  against by name;
- one firing of `Gain` and of `PID` (``output`` + ``update``) written once against
  `blocks.xp` (the library's code), against the NumPy-only methods they had beside their
  symbolic twins (the PID's state then a (3, n) array), against the numeric path
  *generated from* the symbolic one (the block's CasADi Function called with NumPy arrays).

    python bench/single_source.py [--number 20000] [--repeat 5] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import timeit
from collections import namedtuple
from typing import Any

import numpy as np

from blocks import PID, Gain
from blocks.symbolic import check_traceable


def _interleaved(cands: dict[str, Any], number: int, repeat: int) -> dict[str, float]:
    """µs per call of each candidate (a callable, or a statement and its globals), best of
    ``repeat`` rounds, the candidates alternating within each round (a change of the
    machine's load hits them alike)."""
    timers = {k: timeit.Timer(c[0], globals=c[1]) if isinstance(c, tuple) else timeit.Timer(c)
              for k, c in cands.items()}
    best = dict.fromkeys(cands, float("inf"))
    for _ in range(repeat):
        for k, tm in timers.items():
            best[k] = min(best[k], tm.timeit(number) / number * 1e6)
    return best


def input_tuples(number: int, repeat: int) -> dict[str, float]:
    """µs per building the inputs of a firing, plain against named, and per read."""
    vals = [np.zeros(3) for _ in range(12)]
    cands: dict[str, Any] = {}
    for n in (1, 3, 6):
        In = namedtuple("In", [f"u{i}" for i in range(n)])  # noqa: N806 - a class
        idx = ", ".join(f"vals[{2 * i}]" for i in range(n))
        env = {"vals": vals, "In": In, "new": tuple.__new__}
        cands[f"plain_tuple_{n}_us"] = (f"({idx},)", env)
        cands[f"named_tuple_{n}_us"] = (f"new(In, ({idx},))", env)
    env = {"u": namedtuple("In3", "p q r")(*vals[:3])}
    cands["read_by_position_us"] = ("u[1]", env)
    cands["read_by_name_us"] = ("u.q", env)
    return _interleaved(cands, number, repeat)


class _TwinGain(Gain):
    """Gain with the NumPy-only ``output`` it had beside its symbolic twin."""

    def output(self, t: float, x: None, u: Any) -> np.ndarray:  # type: ignore[override]
        return self.k @ u[0] if self._mat else self.k * u[0]


class _TwinPID(PID):
    """PID with the NumPy-only methods it had beside its symbolic twins: its state the (3, n)
    array of rows i, e_{k-1}, d_{k-1}; the law in `_law`, called by output and update."""

    def initial_state(self) -> np.ndarray:
        return np.vstack([self.x0, np.zeros(self.n), np.zeros(self.n)])

    def _law(self, x: np.ndarray, e: np.ndarray) -> tuple[np.ndarray, ...]:
        d = self._dpole * x[2] + self.kd / (self.Tf + self.T) * (e - x[1])
        v = self.kp * e + x[0] + d
        return d, v, np.minimum(np.maximum(v, self.u_min), self.u_max)

    def output(self, t: float, x: Any, u: Any) -> Any:  # type: ignore[override]
        _, v, y = self._law(x, u[0])
        return y, (y != v).astype(float)

    def update(self, t: float, x: Any, u: Any) -> Any:  # type: ignore[override]
        e = u[0]
        d, v, y = self._law(x, e)
        rate = self.ki * e
        pushing = np.logical_and(np.not_equal(y, v), np.sign(rate) == np.sign(v - y))
        rate = np.where(pushing, 0.0, rate)
        return np.vstack([x[0] + self.T * rate, e, d])


def firings(number: int, repeat: int) -> dict[str, float]:
    """µs per firing of Gain and PID: one source, NumPy-only twin, generated from CasADi."""
    g, twin = Gain(2.5, n=3), _TwinGain(2.5, n=3)
    u = g.input_tuple(np.array([1.0, -2.0, 4.0]))
    f = check_traceable(g)["output"]
    gains = {"kp": 2.0, "ki": 1.0, "kd": 0.1, "n": 3, "period": 0.001, "Tf": 0.01,
             "u_min": -1.0, "u_max": 1.0}
    pid, twin_pid = PID(**gains), _TwinPID(**gains)
    x, e = pid.initial_state(), np.array([0.3, -0.2, 0.9])
    ue = pid.input_tuple(e)
    flat = twin_pid.initial_state()
    fns = check_traceable(pid)
    xs = pid.symbolic_state()

    def one_source() -> None:
        pid.output(0.0, x, ue)
        pid.update(0.0, x, ue)

    def numpy_twin() -> None:
        twin_pid.output(0.0, flat, ue)
        twin_pid.update(0.0, flat, ue)

    def from_casadi() -> None:
        fns["output"](0.0, xs, e)
        fns["update"](0.0, xs, e)

    return _interleaved({
        "gain_one_source_us": lambda: g.output(0.0, None, u),
        "gain_numpy_twin_us": lambda: twin.output(0.0, None, u),
        "gain_from_casadi_us": lambda: f(0.0, np.zeros(0), u[0]),
        "pid_one_source_us": one_source,
        "pid_numpy_twin_us": numpy_twin,
        "pid_from_casadi_us": from_casadi,
    }, number, repeat)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--number", type=int, default=20000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    res = {"load_before": os.getloadavg()[0]}
    res.update(input_tuples(args.number, args.repeat))
    res.update(firings(args.number, args.repeat))
    res["load_after"] = os.getloadavg()[0]
    if args.json:
        print(json.dumps(res, indent=1))
        return
    for key, val in res.items():
        print(f"{key:28s} {val:9.3f}")


if __name__ == "__main__":
    main()
