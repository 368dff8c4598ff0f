"""The first ``smcosim run`` on an empty cache, checkouts alternating in one script run.

Each round runs, for every checkout given (``--checkout PATH``, repeatable; default this
one), a fresh ``python -m diagrams.cli run --out DIR --progress`` process from that checkout
with ``SMCOSIM_CACHE`` an empty temporary folder, so every C function is compiled. Printed
per checkout and round: the whole process's wall time, the CPU seconds of the process and
everything it forked (its C compilers and figure processes: ``os.times`` of the children,
which the machine's load inflates less than wall time), and the seconds of the progress line
"compiling the diagram to C ... done in X s" (the fused chunk's compile, ``compile_line_s``;
the blocks' own functions are compiled before it, while the diagram is built). With
``--json``: one JSON object (``runs``: checkout -> list of {wall_s, cpu_s, compile_line_s},
``uptime`` before and after).

    python bench/first_run.py [--checkout PATH ...] [--rounds 1] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_LINE = re.compile(r"compiling the diagram to C .*? done in ([0-9.]+) s")


def uptime() -> str:
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


def first_run(checkout: Path) -> dict:
    """One cold ``smcosim run --progress`` from ``checkout``: wall, CPU, the compile line."""
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "PYTHONPATH": str(checkout), "SMCOSIM_CACHE": f"{tmp}/cache"}
        t0, c0 = time.perf_counter(), os.times()
        done = subprocess.run([sys.executable, "-m", "diagrams.cli", "run", "--out",
                               f"{tmp}/out", "--progress"], cwd=checkout, env=env,
                              capture_output=True, text=True, check=True)
        wall, c1 = time.perf_counter() - t0, os.times()
    line = _LINE.search(done.stdout + done.stderr)
    return {"wall_s": round(wall, 2),
            "cpu_s": round(c1.children_user + c1.children_system - c0.children_user
                           - c0.children_system, 2),
            "compile_line_s": float(line.group(1)) if line else None}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--checkout", action="append", type=Path)
    ap.add_argument("--rounds", type=int, default=1)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    checkouts = [c.resolve() for c in (args.checkout or [ROOT])]
    out: dict = {"uptime": uptime(), "runs": {str(c): [] for c in checkouts}}
    for _ in range(max(1, args.rounds)):
        for c in checkouts:
            out["runs"][str(c)].append(first_run(c))
    out["uptime_after"] = uptime()
    if args.json:
        print(json.dumps(out))
        return
    print(f"load: {out['uptime']}")
    for c, runs in out["runs"].items():
        for r in runs:
            print(f"  {c}: whole process {r['wall_s']:.1f} s, {r['cpu_s']:.1f} CPU-s, "
                  f"compile line {r['compile_line_s']} s")
    print(f"load after: {out['uptime_after']}")


if __name__ == "__main__":
    main()
