"""One side of `bench/ab_case_study.py`: the interpreted Section 7 run of one checkout.

Run as a script with ``PYTHONPATH`` pointing at the checkout to measure (this file itself may
come from another checkout: it imports only ``diagrams`` and ``blocks`` from that path). It
builds the Section 7 diagram once, prints ``ready``, then answers one command per line of
stdin with one JSON line:

- ``run [T]``: one timed run (to the end of the path, or of the first ``T`` seconds),
  ``{"wall_s": ..., "cpu_s": ..., "ticks": ..., "lam": ...}`` (``cpu_s`` the process's CPU
  time, ``lam`` the path parameter at the end, a check that both sides ran the same case);
- ``blocks PROFILE_PY``: one instrumented run, µs per firing of each block, timed by the
  ``time_blocks`` of the file ``PROFILE_PY`` (the same timer for both sides);
- ``quit``.
"""

from __future__ import annotations

import importlib.util
import json
import sys
import time
import warnings


def build():
    """(diagram, until) of Section 7, whatever the checkout calls its builder."""
    try:
        from diagrams.cases.section7 import build_section7 as builder
    except ImportError:  # before the case registry (e.g. 1fb4c89)
        from diagrams.fig1 import build_fig1 as builder
    model = builder()
    end = model.lam_end
    return model.diagram, ("lam.lam", lambda v: v[0] >= end)


def time_blocks_from(path: str):
    """``time_blocks`` of the given ``diagrams/profile.py`` file (loaded by path)."""
    spec = importlib.util.spec_from_file_location("ab_profile", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.time_blocks


def main() -> None:
    warnings.simplefilter("ignore")  # the run's BoundWarning is a result, not a bench concern
    from diagrams import Simulator

    diagram, until = build()
    print("ready", flush=True)
    for line in sys.stdin:
        cmd, *arg = line.split()
        if cmd == "quit":
            break
        sim = Simulator(diagram, progress=False)
        costs = time_blocks_from(arg[0])(sim) if cmd == "blocks" else None
        c0, t0 = time.process_time(), time.perf_counter()
        res = sim.run(float(arg[0]) if cmd == "run" and arg else 60.0, until=until)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        lam = res["lam.lam"][-1]
        out = {"wall_s": wall, "cpu_s": cpu, "ticks": res.metadata["ticks"], "lam": float(lam[0])}
        if costs is not None:
            out["per_block_us"] = costs()
        print(json.dumps(out), flush=True)


if __name__ == "__main__":
    main()
