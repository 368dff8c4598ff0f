"""Helpers of the drawing tests: which DOT text an SVG of `diagrams.drawing` was drawn from."""

from __future__ import annotations

import hashlib
import re
from pathlib import Path


def drawn_from(source: str | Path) -> str:
    """SHA-256 of a DOT text (a str), or the one an SVG file (a Path) says it was drawn from."""
    if isinstance(source, Path):
        found = re.search(r"<!-- smcosim drawing; DOT sha256 ([0-9a-f]{64}) -->",
                          source.read_text(encoding="utf-8"))
        assert found, f"{source}: not an SVG written by Diagram.draw"
        return found.group(1)
    return hashlib.sha256(source.encode()).hexdigest()
