"""docs/constraints.md: its example is the file that runs, and its numbers hold."""

from __future__ import annotations

import re
import runpy
from pathlib import Path

import numpy as np
import pytest

DOCS = Path(__file__).resolve().parents[1] / "docs"


def test_md_embeds_the_example_verbatim():
    md = (DOCS / "constraints.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", md, re.S)
    assert (DOCS / "examples" / "own_constraint.py").read_text() in blocks


def test_md_snippet_runs():
    md = (DOCS / "constraints.md").read_text()
    ns: dict = {}
    exec(re.findall(r"```python\n(.*?)```", md, re.S)[0], ns)  # noqa: S102 - the doc's code
    np.testing.assert_allclose(ns["sigma"], [0.0075, -0.0075], atol=1e-12)
    assert ns["active"].tolist() == [True, False]
    np.testing.assert_allclose(ns["cs"].hessians([0.5, 0.0, 0.15]),
                               [-2 * np.eye(3), np.diag([-2.0, -2.0, 0.0])])


def test_bolt_example_keeps_p_star_off_the_bolt():
    example = runpy.run_path(str(DOCS / "examples" / "own_constraint.py"))
    out = example["main"]()
    radius = example["RADIUS"]
    assert out["hessian_is_minus_2I"] == 0.0
    assert out["ticks_bolt_active"] > 50
    assert out["closest_original_path_to_centre"] < 0.2 * radius  # the path hits the bolt
    assert out["closest_p_star_to_centre"] >= radius - 1e-3  # p*_ref goes round it (1 mm band)
    assert 0 < out["smallest_u_pc_amplitude_20pct"] == pytest.approx(0.142, abs=0.02)
