"""docs/comparison.md, "Other margins and releases" (the Panda): the ``adaptive-exact`` variant
for margins 0.2-2 and releases 0.05-0.5 s, each run interpreted until a joint's q̇_d exceeds
50 rad/s (`diagrams.fig1.margin.until_lost`; about 5 s of CPU per setting).

``python docs/examples/adaptive_exact_panda_lost.py [OUT.json]`` prints one row per setting
and writes them to OUT.json (the shipped ones: docs/figures/panda/until_lost.json). The tests
rerun the default setting and check it against the shipped row.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from diagrams.fig1.margin import until_lost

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


if __name__ == "__main__":
    for row in main(out=sys.argv[1] if len(sys.argv) > 1 else None):
        print(row)
