"""docs/seeing.md: its code runs and does what the page says, and the drawings in docs/ are
the drawings of the diagrams the code builds now (docs/figures/seeing_loop.svg, and the
Section 7 pictures of docs/case_study.md written by docs/examples/diagram_section7.py)."""

from __future__ import annotations

import os
import re
import runpy
import shutil
from pathlib import Path

import numpy as np
import pytest
from helpers.seeing import drawn_from

DOCS = Path(__file__).resolve().parents[1] / "docs"
PAGE = DOCS / "seeing.md"

pytestmark = pytest.mark.skipif(shutil.which("dot") is None,
                                reason="Graphviz's dot is not installed (.ci/run installs it)")


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    code = re.findall(r"```python\n(.*?)```", PAGE.read_text(encoding="utf-8"), flags=re.S)
    assert len(code) == 5
    out = tmp_path_factory.mktemp("seeing")
    ns: dict = {}
    cwd = Path.cwd()
    os.chdir(out)
    try:
        import matplotlib

        matplotlib.use("Agg")
        exec(compile("\n".join(code), str(PAGE), "exec"), ns)  # noqa: S102 - the page's code
    finally:
        os.chdir(cwd)
    ns["out"] = out
    return ns


def test_the_loop_is_the_one_the_page_prints(page):
    assert page["err"].loop == (("e.y", "k.u"), ("k.y", "e.u2"))
    assert "(('e.y', 'k.u'), ('k.y', 'e.u2'))" in PAGE.read_text(encoding="utf-8")


def test_the_loop_picture_is_current(page):
    digest = drawn_from(page["feedback"](delayed=False).to_dot(highlight=page["err"]))
    assert drawn_from(page["out"] / "loop.svg") == digest
    assert drawn_from(DOCS / "figures" / "seeing_loop.svg") == digest, (
        "docs/figures/seeing_loop.svg is stale: copy loop.svg from the page's code there")


def test_browsing_the_delayed_loop(page):
    res, df = page["res"], page["df"]
    e = res["e.y"][:, 0]
    # e_k = 1 - 0.5 e_{k-1} (the delay holds 0 at first): 1, 0.5, 0.75, ... -> 2/3
    want = np.empty(21)
    want[0] = 1.0
    for k in range(1, 21):
        want[k] = 1.0 - 0.5 * want[k - 1]
    np.testing.assert_allclose(e, want, rtol=0, atol=1e-15)
    assert list(df.columns) == ["e.y", "k.y"] and len(df) == 21
    np.testing.assert_allclose(df["k.y"].to_numpy(), 0.5 * want, atol=1e-15)
    ax_e, ax_k = page["fig"].axes
    labels = [ln.get_label() for ln in ax_k.get_lines()]
    assert labels == ["k.y", "upper limit (e.y)"]
    np.testing.assert_array_equal(ax_k.get_lines()[1].get_ydata(), e)
    assert (page["out"] / "browse.png").stat().st_size > 10_000


def test_the_browser_replay_example(page):
    """"The run in the browser": the page it writes holds the frames it prints (the numbers
    behind them are tests/test_replay.py's, the browser's tests/test_replay_browser.py's)."""
    from diagrams.fig1.replay import read_page_data

    written = page["out"] / page["page"]
    assert page["page"] == Path("short") / "replay.html" and written.is_file()
    assert len(page["frames"]["t"]) == int(np.floor(0.6 * 30 + 1e-9)) + 1 == 19
    assert read_page_data(written)["frames"] == page["frames"] == page["data"]["frames"]
    text = PAGE.read_text(encoding="utf-8")
    assert "# short/replay.html 19 frames" in text
    assert "<!-- Issue 21, part 3" not in text


def test_section7_pictures_are_current(tmp_path):
    """docs/examples/diagram_section7.py, run now, writes the DOT texts kept in docs/figures,
    and the SVGs there were drawn from them."""
    example = runpy.run_path(str(DOCS / "examples" / "diagram_section7.py"))
    written = example["main"](tmp_path)
    assert sorted(written) == ["section7_diagram", "section7_diagram_full"]
    for name, (dot, svg) in written.items():
        kept = DOCS / "figures" / f"{name}.dot"
        assert kept.read_text(encoding="utf-8") == dot.read_text(encoding="utf-8"), (
            f"{kept} is stale: python docs/examples/diagram_section7.py")
        assert drawn_from(DOCS / "figures" / f"{name}.svg") == drawn_from(
            dot.read_text(encoding="utf-8")) == drawn_from(svg)
    md = (DOCS / "case_study.md").read_text(encoding="utf-8")
    assert "](figures/section7_diagram.svg)" in md
    assert "](figures/section7_diagram_full.svg)" in md
