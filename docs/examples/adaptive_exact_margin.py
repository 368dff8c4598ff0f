"""docs/comparison.md, "How large a margin?": the adaptive-exact variant of the Section 7 case
for several margins over the exact bound and release times, next to the fixed gains.

``python docs/examples/adaptive_exact_margin.py [OUT.json [CASE]]`` runs the settings of
`diagrams.fig1.margin.SETTINGS` and the fixed gains (one compile and run each, a few minutes)
and prints the Markdown table the page quotes; with OUT.json it also writes the rows there
(CASE: a registered case with a comparison, default section7; the Panda: ``panda``).
The tests run `main` on the full run for the default setting and check its numbers against the
logged gains and bounds.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from diagrams.fig1.margin import SETTINGS, margin_study, margin_table


def main(settings: Sequence[tuple[float, float, float]] = SETTINGS, t_max: float = 60.0,
         out: str | Path | None = None, case: str = "section7") -> dict[str, Any]:
    """The study's rows (the fixed gains first) of ``case``, written to ``out`` if given, and
    their table."""
    from diagrams.registry import case as registered

    build, analyse = registered(case).load("comparison")()
    rows = margin_study(build, analyse, settings, t_max)
    if out is not None:
        Path(out).write_text(json.dumps(rows, indent=1))
    return {"rows": rows, "table": margin_table(rows)}


if __name__ == "__main__":
    args = sys.argv[1:]
    sys.stdout.write(main(out=args[0] if args else None,
                          case=args[1] if len(args) > 1 else "section7")["table"])
