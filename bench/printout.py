"""How a bench script prints its figures: one JSON object (``--json``), else one line a figure,
the names aligned (floats to six significant digits).

The scripts run as ``python bench/NAME.py``, so this folder is on ``sys.path`` and they
``from printout import print_figures``.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

__all__ = ["print_figures"]


def print_figures(figures: Mapping[str, Any], as_json: bool, indent: int | None = None) -> None:
    """Print ``figures``: as JSON when ``as_json`` (indented by ``indent``), else one
    ``name value`` line each."""
    if as_json:
        print(json.dumps(dict(figures), indent=indent))
        return
    width = max(map(len, figures), default=0)
    for name, value in figures.items():
        shown = f"{value:.6g}" if isinstance(value, float) else value
        print(f"{name:{width}s} {shown}")
