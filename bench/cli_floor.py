"""What a warm ``smcosim run`` cannot go below on this machine: the floor under
``bench/cli_run.py``'s whole-process figures.

Measured in CPU seconds (``os.times`` of fresh child processes, or ``time.process_time``
inside one), which a loaded machine inflates less than wall time:

- ``start_s``: ``python -c pass`` (the interpreter and its site, the venv's ``.pth`` hooks);
- ``imports_s``: importing the command and the Section 7 case (``diagrams.cli``,
  ``diagrams.cases.section7.run``), and ``matplotlib_s``: the figures' matplotlib;
- per mode (``auto`` and ``interpreted``), one fresh process doing what ``smcosim run`` does,
  phase by phase: ``build_s`` (the diagram, with scipy's import for the filters), ``choose_s``
  (tracing and loading the compiled chunk), ``simulation_s``, ``analysis_s`` (the summary),
  ``figures_s`` (each figure drawn and saved in turn, ``figure_s`` per figure, first
  drawn first) and ``results_s`` (``results.npz``).

From those, ``two_core_s``: the least whole-process time of each mode on two idle cores, the
serial part (start, imports, build, choose, simulation, analysis) plus half the figures and
the results (the work `diagrams.forked.run_forked` spreads), and ``ratio_ceiling``: the
interpreted / auto ratio those give. ``--json``: one JSON object. ``--base PATH``: the same
measured on another checkout (e.g. main) in the same rounds, alternating (``base`` in the
JSON).

    python bench/cli_floor.py [--runs 3] [--json] [--base PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]


def _env(root: Path) -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(root)}


def child_cpu(args: list[str], root: Path = ROOT) -> float:
    """CPU seconds of one fresh ``python ARGS`` process (the checkout ``root``)."""
    c0 = os.times()
    subprocess.run([sys.executable, *args], cwd=root, env=_env(root), check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    c1 = os.times()
    return c1.children_user + c1.children_system - c0.children_user - c0.children_system


def phases(mode: str) -> dict:
    """The phases of one run in this process (CPU seconds), as ``smcosim run`` does them."""
    import warnings

    warnings.simplefilter("ignore")
    clock = time.process_time
    out: dict = {}
    t = clock()
    from diagrams.cases.section7.params import Section7Params, build_section7
    from diagrams.compiled.choose import choose_simulator, run_chosen
    from diagrams.fig1.case import CaseStudy
    out["imports_s"], t = clock() - t, clock()
    model = build_section7(Section7Params(), plant="native")
    out["build_s"], t = clock() - t, clock()
    lam_end = model.lam_end
    until = ("lam.lam", lambda v: v[0] >= lam_end)
    progress_of = ("lam.lam", lambda v: v[0] / lam_end)
    chosen = choose_simulator(model.diagram, mode, "rk4", False, until, progress_of)
    out["choose_s"], t = clock() - t, clock()
    res = run_chosen(chosen, model.diagram, 60.0, until, progress_of, "rk4", False)
    out["simulation_s"], t = clock() - t, clock()
    case = CaseStudy(model, res)
    case.summary  # noqa: B018
    case.signals  # noqa: B018
    out["analysis_s"], t = clock() - t, clock()
    from diagrams.fig1.figures import DPI, FIGURES
    try:
        from diagrams.fig1.saving import save_figure
    except ImportError:  # a --base checkout from before it
        def save_figure(fig: Any, path: Path, dpi: float) -> None:
            fig.savefig(path, dpi=dpi)
    out["matplotlib_s"] = clock() - t
    out["figure_s"] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for key, draw in FIGURES.items():
            t = clock()
            save_figure(draw(case), Path(tmp) / f"{key}.png", DPI)
            out["figure_s"][key] = clock() - t
        t = clock()
        res.save(Path(tmp) / "results.npz")
        out["results_s"] = clock() - t
    out["figures_s"] = sum(out["figure_s"].values())
    out["mode"] = chosen.mode
    return out


class _Rounds:
    """The raw figures of one checkout over the rounds."""

    def __init__(self, root: Path) -> None:
        self.root = root
        self.start: list[float] = []
        self.imports: list[float] = []
        self.mpl: list[float] = []
        self.got: dict[str, list[dict]] = {"auto": [], "interpreted": []}

    def one_round(self) -> None:
        self.start.append(child_cpu(["-c", "pass"], self.root))
        self.imports.append(child_cpu(["-c", "import diagrams.cli, diagrams.cases.section7.run"],
                                      self.root))
        self.mpl.append(child_cpu(["-c", "import numpy, matplotlib.figure, "
                                   "matplotlib.backends.backend_agg"], self.root)
                        - self.start[-1])
        for mode in self.got:
            text = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--phases",
                                   mode], cwd=self.root, env=_env(self.root), check=True,
                                  capture_output=True, text=True).stdout
            self.got[mode].append(json.loads(text.splitlines()[-1]))


def measure(runs: int, base: Path | None = None) -> dict:
    up = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    this = _Rounds(ROOT)
    other = None if base is None else _Rounds(base.resolve())
    for _ in range(runs):
        for r in (this, other):
            if r is not None:
                r.one_round()
    out = _summarise(this)
    out["uptime"], out["runs"] = up, runs
    if other is not None:
        out["base"] = _summarise(other)
        out["base"]["path"] = str(base)
    out["uptime_after"] = subprocess.run(["uptime"], capture_output=True,
                                         text=True).stdout.strip()
    return out


def _summarise(r: _Rounds) -> dict:
    start, imports, mpl, got = r.start, r.imports, r.mpl, r.got
    out: dict = {}
    out["start_s"] = statistics.median(start)
    out["imports_s"] = statistics.median(imports) - out["start_s"]
    out["matplotlib_s"] = statistics.median(mpl)
    for mode, rows in got.items():
        m = {k: statistics.median(r[k] for r in rows) for k in rows[0]
             if isinstance(rows[0][k], float)}
        m["figure_s"] = {k: statistics.median(r["figure_s"][k] for r in rows)
                         for k in rows[0]["figure_s"]}
        m["mode"] = rows[0]["mode"]
        serial = (out["start_s"] + out["imports_s"] + m["build_s"] + m["choose_s"]
                  + m["simulation_s"] + m["analysis_s"] + m["matplotlib_s"])
        m["serial_s"] = serial
        m["two_core_s"] = serial + (m["figures_s"] + m["results_s"]) / 2
        out[mode] = m
    out["ratio_ceiling"] = out["interpreted"]["two_core_s"] / out["auto"]["two_core_s"]
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--base", type=Path, default=None,
                    help="another checkout measured in the same rounds (e.g. main)")
    ap.add_argument("--phases", choices=("auto", "interpreted"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.phases:
        print(json.dumps(phases(args.phases)))
        return
    m = measure(max(1, args.runs), args.base)
    if args.json:
        print(json.dumps(m))
        return
    print(f"load before: {m['uptime']}")
    _report(m)
    if "base" in m:
        print(f"base {m['base']['path']}, the same rounds:")
        _report(m["base"])
    print(f"load after: {m['uptime_after']}")


def _report(m: dict) -> None:
    print(f"CPU seconds, median: python start-up {m['start_s']:.2f}, imports of "
          f"the command {m['imports_s']:.2f}, matplotlib {m['matplotlib_s']:.2f}")
    for mode in ("auto", "interpreted"):
        p = m[mode]
        figs = ", ".join(f"{k} {v:.2f}" for k, v in p["figure_s"].items())
        print(f"--mode {mode} (ran {p['mode']}): build {p['build_s']:.2f}, choose "
              f"{p['choose_s']:.2f}, simulation {p['simulation_s']:.2f}, analysis "
              f"{p['analysis_s']:.2f}, figures {p['figures_s']:.2f} ({figs}), results.npz "
              f"{p['results_s']:.2f}; serial {p['serial_s']:.2f}, on two idle cores at least "
              f"{p['two_core_s']:.2f} s")
    print(f"interpreted / auto on two idle cores at most {m['ratio_ceiling']:.2f}x")


if __name__ == "__main__":
    main()
