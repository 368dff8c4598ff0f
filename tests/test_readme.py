"""The README's example diagram is the code that runs, and its result is the exact one."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_example_runs_and_matches_the_exact_sampled_system(exact10):
    text = README.read_text()
    section = text.split("## A diagram in ten lines", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    assert len([ln for ln in code.splitlines() if ln.strip()]) <= 14
    ns: dict = {}
    exec(compile(code, str(README), "exec"), ns)  # noqa: S102 - the README's own example
    res = ns["res"]
    assert np.abs(res["plant.y"] - exact10["x"]).max() < 1e-9


def test_readme_quick_start_has_two_one_line_commands():
    text = README.read_text()
    block = re.search(r"## Quick start\n+```\n(.*?)```", text, re.S).group(1)
    lines = [ln for ln in block.splitlines() if ln.strip()]
    assert len(lines) == 2
    assert lines[0].endswith("smcosim run --out out")
    assert lines[1].endswith("python -m pytest -q")
    ci = (README.parent / ".ci" / "run").read_text()
    assert lines[1] in ci  # CI runs exactly the README's test command
