"""The reference loop of bench/core.py in Drake, built only from Drake's C++ systems.

Run by ``bench/core.py --drake-python PATH`` with an interpreter that has pydrake (Drake is
not a project dependency); prints one JSON object: ``wall_s`` (median of ``--runs``
``AdvanceTo(10)`` calls, logging x, the sensor samples and u), ``cpu_s`` (their median
process CPU time), ``ticks`` and the logged x.

The loop: a continuous double integrator x'' = u (`LinearSystem`), a 5 ms `ZeroOrderHold`
sensor of (x, xdot), the PD law u = -20 (x_s - r) - 5 xdot_s as a `MatrixGain` on
[x_s; r] held by a 0.5 ms `ZeroOrderHold` (the discrete controller), r = sin t (`Sine`).
Drake has no classical RK4: its third-order Runge-Kutta with a fixed 0.5 ms step is used, the
closest fixed-step scheme (three derivative evaluations per step against our four).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    LinearSystem,
    LogVectorOutput,
    MatrixGain,
    Multiplexer,
    Sine,
    ZeroOrderHold,
)

T_END, H, TS = 10.0, 0.0005, 0.005


def build():
    b = DiagramBuilder()
    plant = b.AddSystem(LinearSystem(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]),
                                     np.eye(2), np.zeros((2, 1))))
    sensor = b.AddSystem(ZeroOrderHold(TS, 2))
    ref = b.AddSystem(Sine(np.ones(1), np.ones(1), np.zeros(1)))
    mux = b.AddSystem(Multiplexer([2, 1]))
    gain = b.AddSystem(MatrixGain(np.array([[-20.0, -5.0, 20.0]])))
    hold = b.AddSystem(ZeroOrderHold(H, 1))
    b.Connect(plant.get_output_port(), sensor.get_input_port())
    b.Connect(sensor.get_output_port(), mux.get_input_port(0))
    b.Connect(ref.get_output_port(0), mux.get_input_port(1))
    b.Connect(mux.get_output_port(0), gain.get_input_port())
    b.Connect(gain.get_output_port(), hold.get_input_port())
    b.Connect(hold.get_output_port(), plant.get_input_port())
    logs = [LogVectorOutput(p, b, H) for p in (plant.get_output_port(),
                                               sensor.get_output_port(),
                                               hold.get_output_port())]
    return b.Build(), logs


def timed_run(diagram, logs) -> tuple[float, np.ndarray]:
    sim = Simulator(diagram)
    integ = ResetIntegratorFromFlags(sim, "runge_kutta3", H)
    integ.set_fixed_step_mode(True)
    sim.Initialize()
    t0, c0 = time.perf_counter(), time.process_time()
    sim.AdvanceTo(T_END)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    x = logs[0].FindLog(sim.get_context()).data()
    return wall, cpu, x


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=7)
    args = ap.parse_args()
    diagram, logs = build()
    timed_run(diagram, logs)  # warm-up
    walls, cpus, x = [], [], None
    for _ in range(max(1, args.runs)):
        w, c, x = timed_run(diagram, logs)
        walls.append(w)
        cpus.append(c)
    print(json.dumps({"wall_s": statistics.median(walls), "wall_best_s": min(walls),
                      "cpu_s": statistics.median(cpus), "ticks": int(x.shape[1]),
                      "x": x[0].tolist()}))


if __name__ == "__main__":
    main()
