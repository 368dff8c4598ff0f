"""docs/comparison.md, "How high may the gain follow its bound?": the adaptive variant of the
Section 7 case for several ceilings, next to the fixed gains.

``python docs/examples/adaptive_ceiling.py`` runs the six ceilings of
`diagrams.fig1.ceiling.CEILINGS` and the fixed gains (seven runs, about a minute) and prints
the Markdown table the page quotes. The tests run `main` on a shorter horizon with two
ceilings and check its numbers against the bound monitor and the case analysis.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from typing import Any

from diagrams.cases.section7 import comparison
from diagrams.fig1.ceiling import CEILINGS, ceiling_study, ceiling_table


def main(ceilings: Sequence[float | None] = CEILINGS, t_max: float = 60.0) -> dict[str, Any]:
    """The study's rows (the fixed gains first) and their table."""
    build, analyse = comparison()
    rows = ceiling_study(build, analyse, ceilings, t_max)
    return {"rows": rows, "table": ceiling_table(rows)}


if __name__ == "__main__":
    sys.stdout.write(main()["table"])
