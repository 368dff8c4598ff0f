"""The Section 7 diagram (the paper's Fig. 1) drawn from the code that runs it.

Writes OUT_DIR/section7_diagram.svg (the Fig. 1 level: the SAA, PCA and RRS sub-diagrams as
one box each) and OUT_DIR/section7_diagram_full.svg (every block of Figs 1-4), each beside the
DOT text it was drawn from (``.dot``); default OUT_DIR: docs/figures/. Needs Graphviz's dot::

    python docs/examples/diagram_section7.py [OUT_DIR]
"""

import sys
from pathlib import Path

from diagrams.cases.section7 import build_section7


def main(out_dir=None) -> dict:
    """Draw both pictures into ``out_dir``; return {name: (dot path, svg path)}."""
    out = Path(out_dir or Path(__file__).resolve().parent.parent / "figures")
    out.mkdir(parents=True, exist_ok=True)
    diagram = build_section7().diagram
    written = {}
    for name, depth in (("section7_diagram", 0), ("section7_diagram_full", None)):
        dot = out / f"{name}.dot"
        dot.write_text(diagram.to_dot(depth=depth), encoding="utf-8")
        written[name] = (dot, diagram.draw(out / f"{name}.svg", depth=depth))
    return written


if __name__ == "__main__":
    for name, paths in main(*sys.argv[1:2]).items():
        print(name, *paths)
