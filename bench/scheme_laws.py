"""What one firing of each scheme law costs, in two checkouts side by side (docs/performance.md).

The blocks of `blocks.scheme.pca`, `rrs` and `saa` (the PCA and RRS switching laws, whose
shared parts are `blocks.scheme.switching`; `NullSpace`, `RedundancyResolution`; the two SAA
laws) are timed on the very calls of an interpreted Section 7 run: a child process per side
(``PYTHONPATH`` the checkout) runs the first ``--segment`` seconds (default: the whole path)
with each of these blocks' ``output``/``update`` recorded (time, state, inputs, as the
simulator hands them), then
replays every recorded call ``--reps`` times and reports CPU microseconds
(``time.process_time``) per firing (output + update) of each block, best of its replays. The
sides alternate, ``--rounds`` children each; the best per block is kept, with the machine
load (``os.getloadavg``) before and after.

    python bench/scheme_laws.py --base /path/to/old/checkout [--rounds 3] [--json]
    python bench/scheme_laws.py --base /path/to/old/checkout --callgrind --segment 3 --reps 2

``--callgrind``: instructions per firing instead (one child per side under valgrind's
callgrind, its counts dumped between the blocks' replays: load-independent).

Without ``--base`` the one side is this file's checkout.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path
from typing import Any

#: The scheme blocks timed, by class name.
CLASSES = ("PCASwitchingLaw", "RRSSwitchingLaw", "NullSpace", "RedundancyResolution",
           "WorkspaceSpeedLaw", "JointSpeedLaw")


def _record(segment: float) -> dict[str, list[tuple[Any, ...]]]:
    """Every output/update call of the scheme blocks in the first ``segment`` seconds of the
    interpreted Section 7 run: ``{block name: [(method, t, x, u), ...]}``."""
    from diagrams import Simulator
    from diagrams.cases.section7 import build_section7

    model = build_section7()
    sim = Simulator(model.diagram, progress=False)
    calls: dict[str, list[tuple[Any, ...]]] = {}

    def wrap(name: str, fn: Any) -> Any:
        log = calls.setdefault(name, [])

        def recorded(t: Any, x: Any, u: Any) -> Any:
            log.append((fn, t, x, u))
            return fn(t, x, u)
        return recorded

    for e in sim.entries:
        if type(e.block).__name__ in CLASSES:
            if e.out is not None:
                e.out = wrap(e.name, e.out)
            if e.upd is not None:
                e.upd = wrap(e.name, e.upd)
    end = model.lam_end
    sim.run(segment, until=("lam.lam", lambda v: v[0] >= end))
    return calls


def child(segment: float, reps: int, marks: bool = False) -> dict[str, Any]:
    """One side: µs of CPU per firing of each recorded block (best of ``reps`` replays).
    ``marks``: call ``os.getppid()`` before each block's replays and after the last, the
    points where ``valgrind --tool=callgrind --dump-before=getppid`` dumps its counts."""
    warnings.simplefilter("ignore")  # the run's BoundWarning is a result, not a bench concern
    calls = _record(segment)
    firings = {}
    out: dict[str, Any] = {}
    for name, log in calls.items():
        fired = sum(1 for c in log if c[0].__name__ == "output") or len(log)
        best = float("inf")
        if marks:
            os.getppid()
        for _ in range(reps):
            c0 = time.process_time()
            for fn, t, x, u in log:
                fn(t, x, u)
            best = min(best, time.process_time() - c0)
        out[name] = best / fired * 1e6
        firings[name] = fired
    if marks:
        os.getppid()
    return {"per_firing_cpu_us": out, "firings": firings, "order": list(calls)}


def _callgrind_side(path: str, segment: float, reps: int, folder: str) -> dict[str, float]:
    """Instructions per firing of each block (callgrind, its counts dumped at the marks of
    `child`: part 1 is the start and the recorded run, part 2 + j block j's replays)."""
    env = dict(os.environ, PYTHONPATH=path)
    out = Path(folder) / "cg.out"
    got = subprocess.run(["valgrind", "--tool=callgrind", "--dump-before=getppid",
                          f"--callgrind-out-file={out}", sys.executable, __file__, "--child",
                          str(segment), str(reps), "marks"],
                         env=env, capture_output=True, text=True, check=True)
    res = json.loads(got.stdout.strip().splitlines()[-1])
    parts = {}
    for f in Path(folder).glob("cg.out*"):
        text = f.read_text(errors="replace")
        part = int(text.split("\npart: ", 1)[1].split()[0])
        parts[part] = int(text.split("\nsummary: ", 1)[1].split()[0])
        f.unlink()
    return {name: parts[2 + j] / (reps * res["firings"][name])
            for j, name in enumerate(res["order"])}


def _side(path: str, segment: float, reps: int) -> dict[str, Any]:
    env = dict(os.environ, PYTHONPATH=path)
    got = subprocess.run([sys.executable, __file__, "--child", str(segment), str(reps)],
                         env=env, capture_output=True, text=True, check=True)
    return json.loads(got.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--base", help="the other checkout (side A); this one is side B")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--segment", type=float, default=60.0,
                    help="seconds of Section 7 recorded (at most: to the path's end)")
    ap.add_argument("--reps", type=int, default=5, help="replays of the recorded calls")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--callgrind", action="store_true",
                    help="instructions per firing under valgrind's callgrind instead "
                         "(load-independent; slow: use a short --segment)")
    ap.add_argument("--child", nargs="+", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        print(json.dumps(child(float(args.child[0]), int(args.child[1]),
                               len(args.child) > 2)))
        return
    if args.callgrind:
        here = str(Path(__file__).resolve().parent.parent)
        sides = {"A": args.base, "B": here} if args.base else {"B": here}
        cg: dict[str, Any] = {"segment_s": args.segment, "reps": args.reps}
        for key, path in sides.items():
            with tempfile.TemporaryDirectory() as folder:
                cg[key] = _callgrind_side(path, args.segment, args.reps, folder)
        if args.base:
            cg["ratio_B_over_A"] = {n: cg["B"][n] / cg["A"][n] for n in cg["B"]}
        print(json.dumps(cg, indent=1))
        return
    here = str(Path(__file__).resolve().parent.parent)
    sides = {"A": args.base, "B": here} if args.base else {"B": here}
    res: dict[str, Any] = {"load_before": os.getloadavg()[0], "segment_s": args.segment,
                           "sides": {k: v for k, v in sides.items()}}
    best: dict[str, dict[str, float]] = {k: {} for k in sides}
    for _ in range(args.rounds):
        for key, path in sides.items():
            got = _side(path, args.segment, args.reps)
            res["firings"] = got["firings"]
            for name, us in got["per_firing_cpu_us"].items():
                best[key][name] = min(best[key].get(name, float("inf")), us)
    res["per_firing_cpu_us"] = best
    if args.base:
        res["ratio_B_over_A"] = {n: best["B"][n] / best["A"][n] for n in best["B"]
                                 if n in best["A"]}
    res["load_after"] = os.getloadavg()[0]
    if args.json:
        print(json.dumps(res, indent=1))
        return
    print(f"load {res['load_before']:.2f} -> {res['load_after']:.2f}; "
          f"Section 7's first {args.segment} s; CPU µs per firing (best of {args.rounds} rounds)")
    for name in best["B"]:
        row = "  ".join(f"{k} {best[k].get(name, float('nan')):8.2f}" for k in sides)
        ratio = f"  B/A {res['ratio_B_over_A'][name]:.3f}" if args.base else ""
        print(f"{name:14s} {res['firings'].get(name, 0):6d} firings  {row}{ratio}")


if __name__ == "__main__":
    main()
