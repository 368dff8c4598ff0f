"""docs/cosim.md: its examples run (the Section 7 loop as an SSP package, run by our simulator,
libcosim from the .ssp and from the FMUs, and a minimal FMPy master) and agree to 1e-9."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

DOC = Path(__file__).resolve().parents[1] / "docs" / "cosim.md"


def test_the_four_masters_of_the_page_run_the_same_loop(capsys):
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(), re.S)
    assert len(blocks) == 6
    ns: dict = {"__name__": "docs_cosim"}
    for block in blocks:
        exec(compile(block, str(DOC), "exec"), ns)  # noqa: S102 - the page's code
    q = np.array(ns["q_ours"])
    assert q.shape == (ns["STEPS"], 6)
    for name in ("q_ssp", "q_fmus", "q_fmpy"):
        assert np.abs(np.array(ns[name]) - q).max() < 1e-9, name
    assert capsys.readouterr().out.count("max |q - q_ours|") == 3
