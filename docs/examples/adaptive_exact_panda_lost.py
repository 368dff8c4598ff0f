"""docs/comparison.md, "Other margins and releases" (the Panda): the ``adaptive-exact`` variant
for margins 0.2-2 and releases 0.05-0.5 s, each run interpreted until a joint's q̇_d exceeds
50 rad/s (`diagrams.fig1.margin.until_lost`; about 5 s of CPU per setting).

``python docs/examples/adaptive_exact_panda_lost.py [OUT.json]`` prints one row per setting
and writes them to OUT.json (the shipped ones: docs/figures/panda/until_lost.json). The tests
rerun the default setting and check it against the shipped row.

``python docs/examples/adaptive_exact_panda_lost.py --reach [OUT.json]`` runs instead the
fixed gains and `REACH_SETTINGS` with `AdaptiveGain.reach` = `REACH` (a bound above 10 times the
fixed amplitude is not followed), to the end (`with_reach`; the shipped rows:
docs/figures/panda/reach.json), and prints the table the page quotes.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from diagrams.fig1.margin import goals, margin_table, row_of, until_lost

#: (margin, release s, floor) of the runs: margins 0.2, 0.5, 1, 2 by releases 0.05, 0.2, 0.5.
SETTINGS = tuple((m, r, 0.01) for r in (0.05, 0.2, 0.5) for m in (0.2, 0.5, 1.0, 2.0))


def main(settings: Sequence[tuple[float, float, float]] = SETTINGS,
         out: str | Path | None = None) -> list[dict[str, Any]]:
    """The rows of `until_lost` on the Panda for ``settings``, written to ``out`` if given."""
    from diagrams.cases.panda import comparison

    build, _ = comparison()
    rows = [until_lost(s, build) for s in settings]
    if out is not None:
        Path(out).write_text(json.dumps(rows, indent=1))
    return rows


#: (margin, release s, floor) of the runs with a reach: the default first.
REACH_SETTINGS = ((1.0, 0.2, 0.01), (0.5, 0.2, 0.01), (0.2, 0.05, 0.01), (1.0, 0.05, 0.01),
                  (2.0, 0.2, 0.01))
#: The reach of those runs, as a multiple of the fixed amplitudes.
REACH = 10.0


def with_reach(settings: Sequence[tuple[float, float, float]] = REACH_SETTINGS,
               reach: float = REACH, out: str | Path | None = None) -> dict[str, Any]:
    """The fixed gains' row, then the ``adaptive-exact`` row of each setting with ``reach``
    (each with its goals), all to the end and interpreted; written to ``out`` if given, and
    their table (`diagrams.fig1.margin.margin_table`)."""
    import warnings

    from diagrams.cases.panda import comparison
    from diagrams.fig1.compare import run_variant

    build, analyse = comparison()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the runs' bound warnings: the rows count the ticks
        fixed = row_of(run_variant("fixed", build, analyse, timed=False, mode="interpreted"))
        rows = [fixed]
        for m, r, f in settings:
            row = row_of(run_variant("adaptive-exact", build, analyse, timed=False,
                                     mode="interpreted", margin=m, release=r, floor=f,
                                     reach=reach), (m, r, f))
            rows.append({**row, "reach": reach, "goals": goals(row, fixed)})
    if out is not None:
        Path(out).write_text(json.dumps(rows, indent=1))
    return {"rows": rows, "table": margin_table(rows)}


if __name__ == "__main__":
    args = sys.argv[1:]
    if args[:1] == ["--reach"]:
        sys.stdout.write(with_reach(out=args[1] if len(args) > 1 else None)["table"])
    else:
        for row in main(out=args[0] if args else None):
            print(row)
