"""A/B benchmark of the interpreted Section 7 run: two checkouts, alternating, in one script run.

Each checkout runs in its own long-lived child process (`bench/ab_child.py` with
``PYTHONPATH`` set to that checkout), which builds the diagram once; the runs then alternate
between the two children, A B B A A B ..., so that a change of the machine's load hits both
sides alike. Prints, per side, the whole-run wall time and the child's CPU time (median and
best of ``--rounds``) and µs per tick, the ratios B/A, the machine load (``os.getloadavg``)
before and after, and with ``--blocks N`` the µs per firing of each block, the best of N
instrumented runs per side, alternating too (both timed with this checkout's
`diagrams.profile.time_blocks`, whose own cost per call is included: docs/performance.md).
On a shared machine the best runs and the CPU times are the steadier figures; steadier
still, with ``--segment T --reps N``, the best of N alternating runs of the first T seconds
of the case each (short runs are more often left alone by the other processes).

To compare with an older commit, make a worktree of it first::

    git worktree add --detach /tmp/old 1fb4c89
    python bench/ab_case_study.py --a /tmp/old [--b .] [--rounds 5] [--blocks 3]
        [--segment 2 --reps 20] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
CHILD = HERE / "ab_child.py"
PROFILE = HERE.parent / "diagrams" / "profile.py"


class Side:
    """One checkout's child process."""

    def __init__(self, label: str, checkout: Path) -> None:
        self.label, self.checkout = label, checkout
        self.commit = subprocess.run(["git", "-C", str(checkout), "rev-parse", "--short",
                                      "HEAD"], capture_output=True, text=True).stdout.strip()
        env = dict(os.environ, PYTHONPATH=str(checkout))
        self.proc = subprocess.Popen([sys.executable, str(CHILD)], cwd=checkout, env=env,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        self.walls: list[float] = []
        self.cpus: list[float] = []
        self.ticks = 0
        self.lam = float("nan")
        self.blocks: dict[str, float] = {}
        self.segments: list[float] = []
        self.segment_cpus: list[float] = []
        self.segment_ticks = 0
        self._expect("ready")

    def _expect(self, word: str) -> None:
        line = self.proc.stdout.readline().strip()
        if line != word:
            raise RuntimeError(f"{self.label} ({self.checkout}): child said {line!r}")

    def ask(self, command: str) -> dict:
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError(f"{self.label} ({self.checkout}): child ended on {command!r}")
        return json.loads(line)

    def run(self) -> None:
        out = self.ask("run")
        self.walls.append(out["wall_s"])
        self.cpus.append(out["cpu_s"])
        self.ticks, self.lam = out["ticks"], out["lam"]

    def run_segment(self, seconds: float) -> None:
        out = self.ask(f"run {seconds!r}")
        self.segments.append(out["wall_s"])
        self.segment_cpus.append(out["cpu_s"])
        self.segment_ticks = out["ticks"]

    def time_blocks(self) -> None:
        """One instrumented run; keep each block's best µs per firing so far."""
        for name, us in self.ask(f"blocks {PROFILE}")["per_block_us"].items():
            self.blocks[name] = min(us, self.blocks.get(name, us))

    def close(self) -> None:
        self.proc.stdin.write("quit\n")
        self.proc.stdin.close()
        self.proc.wait()

    def figures(self) -> dict:
        med, cpu = statistics.median(self.walls), statistics.median(self.cpus)
        return {"checkout": str(self.checkout), "commit": self.commit, "ticks": self.ticks,
                "lam_end": self.lam, "wall_s": med, "wall_best_s": min(self.walls),
                "walls_s": self.walls, "cpu_s": cpu, "cpu_best_s": min(self.cpus),
                "cpus_s": self.cpus, "per_tick_us": med / self.ticks * 1e6,
                "per_tick_best_us": min(self.walls) / self.ticks * 1e6,
                "cpu_per_tick_us": cpu / self.ticks * 1e6, "per_block_us": self.blocks,
                "segment_ticks": self.segment_ticks, "segments_s": self.segments,
                "segment_per_tick_best_us": (min(self.segments) / self.segment_ticks * 1e6
                                             if self.segments else None),
                "segment_cpu_per_tick_best_us": (min(self.segment_cpus) / self.segment_ticks
                                                 * 1e6 if self.segments else None)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--a", type=Path, required=True, help="checkout A (e.g. the old commit)")
    ap.add_argument("--b", type=Path, default=HERE.parent, help="checkout B (default: this one)")
    ap.add_argument("--rounds", type=int, default=5, help="timed runs per side")
    ap.add_argument("--blocks", type=int, default=0, metavar="N",
                    help="also N instrumented runs per side (alternating)")
    ap.add_argument("--segment", type=float, default=0.0, metavar="T",
                    help="also time runs of the first T seconds (s of simulated time)")
    ap.add_argument("--reps", type=int, default=20, help="segment runs per side")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    load0 = os.getloadavg()
    a, b = Side("A", args.a.resolve()), Side("B", args.b.resolve())
    try:
        for r in range(args.rounds):
            for side in ((a, b) if r % 2 == 0 else (b, a)):
                side.run()
        for r in range(args.reps if args.segment > 0 else 0):
            for side in ((a, b) if r % 2 == 0 else (b, a)):
                side.run_segment(args.segment)
        for r in range(args.blocks):
            for side in ((a, b) if r % 2 == 0 else (b, a)):
                side.time_blocks()
    finally:
        a.close()
        b.close()
    fa, fb = a.figures(), b.figures()
    out = {"A": fa, "B": fb, "ratio_b_over_a": fb["wall_s"] / fa["wall_s"],
           "ratio_best_b_over_a": fb["wall_best_s"] / fa["wall_best_s"],
           "ratio_cpu_b_over_a": fb["cpu_s"] / fa["cpu_s"],
           "ratio_cpu_best_b_over_a": fb["cpu_best_s"] / fa["cpu_best_s"],
           "ratio_segment_best_b_over_a": (min(fb["segments_s"]) / min(fa["segments_s"])
                                           if args.segment > 0 else None),
           "ratio_segment_cpu_best_b_over_a": (
               fb["segment_cpu_per_tick_best_us"] / fa["segment_cpu_per_tick_best_us"]
               if args.segment > 0 else None),
           "loadavg_before": load0, "loadavg_after": os.getloadavg()}
    if args.json:
        print(json.dumps(out))
        return
    for label, f in (("A", fa), ("B", fb)):
        print(f"{label} {f['commit']} ({f['checkout']}): {f['ticks']} ticks, wall "
              f"{f['wall_s']:.3f} s median of {len(f['walls_s'])} (best {f['wall_best_s']:.3f}"
              f" s), {f['per_tick_us']:.1f} µs per tick (best {f['per_tick_best_us']:.1f}); "
              f"CPU {f['cpu_s']:.3f} s (best {f['cpu_best_s']:.3f} s); "
              f"runs {', '.join(f'{w:.2f}' for w in f['walls_s'])}")
    print(f"B/A wall: {out['ratio_b_over_a']:.3f} (median), {out['ratio_best_b_over_a']:.3f} "
          f"(best); CPU: {out['ratio_cpu_b_over_a']:.3f} (median), "
          f"{out['ratio_cpu_best_b_over_a']:.3f} (best)")
    if args.segment > 0:
        print(f"first {args.segment:g} s ({fa['segment_ticks']} ticks), best of {args.reps}: "
              f"A {fa['segment_per_tick_best_us']:.1f} µs per tick, B "
              f"{fb['segment_per_tick_best_us']:.1f} µs per tick, B/A "
              f"{out['ratio_segment_best_b_over_a']:.3f}; CPU A "
              f"{fa['segment_cpu_per_tick_best_us']:.1f}, B "
              f"{fb['segment_cpu_per_tick_best_us']:.1f} µs per tick, B/A "
              f"{out['ratio_segment_cpu_best_b_over_a']:.3f}")
    print("load average (1, 5, 15 min): before "
          + ", ".join(f"{x:.2f}" for x in load0) + "; after "
          + ", ".join(f"{x:.2f}" for x in out["loadavg_after"]))
    if args.blocks:
        print(f"per block, µs per firing (best of {args.blocks} instrumented runs): "
              f"{'A':>9s} {'B':>9s}  B/A")
        for name in sorted(set(fa["per_block_us"]) | set(fb["per_block_us"]),
                           key=lambda n: -fb["per_block_us"].get(n, fa["per_block_us"][n])):
            va, vb = fa["per_block_us"].get(name), fb["per_block_us"].get(name)
            ratio = f"{vb / va:5.2f}" if va and vb else "    -"
            sa = f"{va:9.2f}" if va is not None else "        -"
            sb = f"{vb:9.2f}" if vb is not None else "        -"
            print(f"  {name:34s} {sa} {sb}  {ratio}")


if __name__ == "__main__":
    main()
