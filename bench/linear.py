"""Timings of the linear analysis (docs/linear.md) and of the unit check on connect.

    PYTHONPATH=. python bench/linear.py [--json] [--repeat N] [--skip-section7]

Prints, per case, the whole-call time of `diagrams.linearize` (best of ``--repeat``), and
the import time of `diagrams.units` (its module alone, the package already imported, and
one comparison) against pint's (``import pint`` plus a registry), each in a fresh
interpreter; pint is not a dependency: put it on PYTHONPATH to measure it.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import time
from typing import Any

import numpy as np
from printout import print_figures

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

_UNITS = ("import time, importlib.util as u, diagrams.errors; t = time.perf_counter(); "
          "s = u.spec_from_file_location('diagrams.units_alone', {path!r}); "
          "m = u.module_from_spec(s); s.loader.exec_module(m); m.same_unit('N m', 'J'); "
          "print(time.perf_counter() - t)")
_PINT = ("import time; t = time.perf_counter(); import pint; pint.UnitRegistry(); "
         "print(time.perf_counter() - t)")


def _fresh(code: str) -> float | None:
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={**os.environ, "PYTHONPATH": os.pathsep.join(
                             [ROOT, os.environ.get("PYTHONPATH", "")])}, check=False)
    return float(out.stdout.strip()) if out.returncode == 0 else None


def _best(fn, repeat: int) -> float:
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return float(best)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--skip-section7", action="store_true")
    args = ap.parse_args()
    sys.path.insert(0, ROOT)
    from diagrams.cases.section7.params import Section7Params, section7_models
    from diagrams.fig1.builder import build_fig1_servoed_robot
    from diagrams.linear import OperatingPoint, linearize, run_to

    # the README's PD loop, continuous and sampled: the first two examples of docs/linear.md
    code = re.findall(r"```python\n(.*?)```", open(os.path.join(ROOT, "docs", "linear.md"),
                                                 encoding="utf-8").read(), flags=re.S)
    ns: dict = {}
    exec(code[0] + code[1], ns)  # noqa: S102 - the page's own examples
    loops = {False: ns["d"], True: ns["sampled"]}

    def pd(sampled: bool) -> Any:
        return loops[sampled]

    p = Section7Params()
    chain = section7_models(p)[0].chain
    q = np.linspace(0.1, 0.6, 6)
    servo = build_fig1_servoed_robot(p, chain, q)
    at = OperatingPoint(states={"robot": np.r_[q, np.zeros(6)]})
    rows = {
        "pd_loop_continuous_s": _best(lambda: linearize(pd(False), None, ["ref.y"],
                                                        ["plant.y"]), args.repeat),
        "pd_loop_lifted_10_ticks_s": _best(lambda: linearize(pd(True), None, ["ref.y"],
                                                             ["plant.y"]), args.repeat),
        "puma560_servo_12_states_s": _best(lambda: linearize(servo, at, ["qd_cmd"], ["q"]),
                                           args.repeat),
    }
    if not args.skip_section7:
        from diagrams.cases.section7.params import build_section7

        diagram, ins, outs = build_section7().diagram, ["jc.qd_d"], ["robot.q"]
        t0 = time.perf_counter()
        op = run_to(diagram, 4.0)
        rows["section7_run_to_4s_s"] = time.perf_counter() - t0
        rows["section7_lifted_48_states_s"] = _best(lambda: linearize(diagram, op, ins, outs),
                                                    1)
    rows["units_import_s"] = _fresh(_UNITS.format(path=os.path.join(ROOT, "diagrams",
                                                                      "units.py")))
    rows["pint_import_and_registry_s"] = _fresh(_PINT)  # None: pint not importable
    rows["load"] = os.getloadavg()[0]
    print_figures(rows, args.json)


if __name__ == "__main__":
    main()
