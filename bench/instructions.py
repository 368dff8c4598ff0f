"""Instructions per tick of the interpreted Section 7 run (valgrind ``callgrind``), by function.

Load-independent, beside the CPU times of `bench/ab_case_study.py`. The child (this script
with ``--child``, ``PYTHONPATH`` set to the checkout measured, so an older commit can be
measured too) builds the case and runs it four times, each run called through
``operator.call``, and callgrind dumps its counts after each of those calls
(``--dump-after=_operator_call``): dumps 1-3 are the start-up and two warm runs of the
first ``--short`` seconds, dump 4 one run of ``--seconds``; the instructions per tick are
(dump 4 - dump 3) / (ticks 4 - ticks 3), every per-run cost (reset, tick 0, the summaries)
cancelling out. OpenBLAS runs on one thread (its idle workers' spinning would be counted).
Prints the total and the functions with the largest share (``--top``), ``--json`` one object.

    python bench/instructions.py [--checkout DIR] [--seconds 1.05] [--short 0.05] [--top 25]
                                 [--json]

It takes a few minutes (the case runs ~50x slower under valgrind).
"""

from __future__ import annotations

import argparse
import json
import operator
import os
import re
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

HERE = Path(__file__).resolve().parent


def child(short: float, seconds: float) -> None:
    """The measured process: four runs, each through ``operator.call``; prints the ticks."""
    warnings.simplefilter("ignore")  # the run's BoundWarning is a result, not a bench concern
    sys.path.insert(0, str(HERE))
    from ab_child import build

    from diagrams import Simulator

    diagram, until = build()
    sim = Simulator(diagram, progress=False)
    ticks = [operator.call(sim.run, t, until).metadata["ticks"]
             for t in (short, short, short, seconds)]
    print(json.dumps(ticks))


def _functions(path: Path) -> tuple[int, dict[str, int]]:
    """(total, instructions by function) of one callgrind dump."""
    total = 0
    for line in path.read_text(errors="replace").splitlines():
        if line.startswith("summary:"):
            total = int(line.split()[1])
            break
    out = subprocess.run(["callgrind_annotate", "--inclusive=no", "--threshold=100", str(path)],
                         capture_output=True, text=True, check=True).stdout
    by: dict[str, int] = {}
    for line in out.splitlines():
        m = re.match(r"\s*([\d,]+) \([^)]*\)\s+(.*)$", line)
        if not m or "PROGRAM TOTALS" in line:
            continue
        n = int(m.group(1).replace(",", ""))
        if n == total:  # the frames below main, whole-dump totals
            continue
        name = re.sub(r"^.*/(?=[^/]+:)", "", m.group(2))  # file:function [library]
        name = re.sub(r"\[.*/([^/\]]+)\]$", r"[\1]", name)
        by[name] = by.get(name, 0) + n
    return total, by


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--checkout", type=Path, default=HERE.parent, help="the checkout measured")
    ap.add_argument("--seconds", type=float, default=1.05, help="the long run, s of the case")
    ap.add_argument("--short", type=float, default=0.05, help="the short runs, s of the case")
    ap.add_argument("--top", type=int, default=25, help="functions listed")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        child(args.short, args.seconds)
        return
    checkout = args.checkout.resolve()
    commit = subprocess.run(["git", "-C", str(checkout), "rev-parse", "--short", "HEAD"],
                            capture_output=True, text=True).stdout.strip()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "cg.out"
        env = dict(os.environ, PYTHONPATH=str(checkout), OPENBLAS_NUM_THREADS="1")
        run = subprocess.run(
            ["valgrind", "--tool=callgrind", "--dump-after=_operator_call",
             f"--callgrind-out-file={out}", sys.executable, __file__, "--child",
             "--short", repr(args.short), "--seconds", repr(args.seconds)],
            cwd=checkout, env=env, capture_output=True, text=True)
        if run.returncode != 0:
            raise SystemExit(f"the child failed:\n{run.stderr[-2000:]}")
        ticks = json.loads(run.stdout.strip().splitlines()[-1])
        (t3, f3), (t4, f4) = _functions(Path(f"{out}.3")), _functions(Path(f"{out}.4"))
    n = ticks[3] - ticks[2]
    per = {k: (f4.get(k, 0) - f3.get(k, 0)) / n for k in set(f3) | set(f4)}
    top = dict(sorted(per.items(), key=lambda kv: -kv[1])[:args.top])
    result = {"checkout": str(checkout), "commit": commit, "ticks": n,
              "instructions_per_tick": (t4 - t3) / n, "by_function": top,
              "loadavg": os.getloadavg()}
    if args.json:
        print(json.dumps(result))
        return
    print(f"{commit} ({checkout}): {result['instructions_per_tick']:,.0f} instructions per "
          f"tick ({n} ticks: run of {args.seconds:g} s minus run of {args.short:g} s)")
    for name, v in top.items():
        print(f"  {v:10,.0f}  {name}")


if __name__ == "__main__":
    main()
