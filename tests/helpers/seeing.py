"""Helpers of the seeing tests: which DOT text an SVG of `diagrams.drawing` was drawn from, and
the bad results files a replay must refuse."""

from __future__ import annotations

import hashlib
import re
from pathlib import Path

import numpy as np


def drawn_from(source: str | Path) -> str:
    """SHA-256 of a DOT text (a str), or the one an SVG file (a Path) says it was drawn from."""
    if isinstance(source, Path):
        found = re.search(r"<!-- smcosim drawing; DOT sha256 ([0-9a-f]{64}) -->",
                          source.read_text(encoding="utf-8"))
        assert found, f"{source}: not an SVG written by Diagram.draw"
        return found.group(1)
    return hashlib.sha256(source.encode()).hexdigest()


def bad_results_files(saved: Path, folder: Path) -> list[tuple[Path, str]]:
    """``(file, what the refusal says)``: not a zip, ``saved`` cut short, another diagram's run."""
    from diagrams.results import Results

    junk = folder / "junk.npz"
    junk.write_bytes(b"not a zip")
    cut = folder / "cut.npz"
    cut.write_bytes(saved.read_bytes()[:5000])
    foreign = Results({"x.y": np.zeros((3, 1))}, {"x.y": 1}, base=1, metadata={"ticks": 3})
    other = foreign.save(folder / "other.npz")
    return [(junk, "not a results file"), (cut, "cut.npz"),
            (other, "not a run of the Fig. 1 scheme")]
