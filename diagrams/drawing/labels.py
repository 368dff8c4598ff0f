"""Node labels of a drawing: ports with shapes and units, rate groups and their colours."""

from __future__ import annotations

import html
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

CONTINUOUS, EVENTS = "#cfe2f3", "#f4cccc"
DISCRETE = ("#d9ead3", "#fff2cc", "#fce5cd", "#ead1dc", "#d0e0e3", "#e6e6e6", "#d9d2e9")
SUBDIAGRAM = "#f3f3f3"
HOT = "#cc0000"
FMU_KIND = {"cs": "co-simulation", "me": "model exchange"}

def esc(text: Any) -> str:
    return html.escape(str(text), quote=True)


def shape_text(shape: tuple[int, ...]) -> str:
    return "×".join(str(d) for d in shape) or "scalar"


def period_text(period: Fraction) -> str:
    p = Fraction(period)
    return f"T = {float(p * 1000):g} ms" if p < 1 else f"T = {float(p):g} s"


def rate(blk: Any) -> tuple[int, Fraction]:
    """Sort key of a block's rate group: continuous, continuous with events, discrete T."""
    if blk.period is not None:
        return (2, Fraction(blk.period))
    return (1, Fraction(0)) if blk.has_events else (0, Fraction(0))


def rate_name(key: tuple[int, Fraction]) -> str:
    return ("continuous", "continuous, with events", "discrete, " + period_text(key[1]))[key[0]]


def fmu_text(blk: Any) -> str:
    """``"FMU · FMI 2.0 co-simulation"`` for an FMU block, else ``""`` (duck-typed: the
    drawing knows no FMU class)."""
    version = getattr(blk, "fmi_version", None)
    if version is None:
        return ""
    return f"FMU · FMI {version} {FMU_KIND.get(getattr(blk, 'mode', ''), '')}".rstrip()


@dataclass
class Port:
    name: str
    shape: tuple[int, ...]
    unit: str
    feedthrough: bool = False

    def text(self, side: str) -> str:
        unit = f" {self.unit}" if self.unit else ""
        mark = "→ " if side == "o" and self.feedthrough else ""
        return f"{mark}{self.name} [{shape_text(self.shape)}]{unit}"


def leaf_ports(blk: Any) -> tuple[list[Port], list[Port]]:
    ins = [Port(p.name, blk.port_shape(p), p.unit) for p in blk.inputs]
    outs = [Port(p.name, blk.port_shape(p), p.unit, bool(p.feedthrough)) for p in blk.outputs]
    return ins, outs


def table(title: str, lines: list[str], ins: list[Port], outs: list[Port], fill: str,
           hot: bool, fmu: bool) -> str:
    """An HTML-like node label: the title rows, then inputs (left) and outputs (right)."""
    border = "3" if fmu or hot else "1"
    color = HOT if hot else "black"
    head = f"<B>{esc(title)}</B>" + "".join(
        f'<BR/><FONT POINT-SIZE="9">{esc(t)}</FONT>' for t in lines)
    rows = [f'<TR><TD COLSPAN="2">{head}</TD></TR>']
    for k in range(max(len(ins), len(outs))):
        cells = []
        for side, ports, align in (("i", ins, "LEFT"), ("o", outs, "RIGHT")):
            if k < len(ports):
                p = ports[k]
                cells.append(f'<TD PORT="{side}_{esc(p.name)}" ALIGN="{align}">'
                             f'{esc(p.text(side))}</TD>')
            else:
                cells.append("<TD></TD>")
        rows.append("<TR>" + "".join(cells) + "</TR>")
    return (f'<<TABLE BORDER="{border}" CELLBORDER="0" CELLSPACING="0" CELLPADDING="2" '
            f'BGCOLOR="{fill}" COLOR="{color}">' + "".join(rows) + "</TABLE>>")


def quote(name: str) -> str:
    return '"' + name.replace("\\", "\\\\").replace('"', '\\"') + '"'




def header(title: str) -> list[str]:
    return [f"digraph {quote(title)} {{", "  rankdir=LR; newrank=true;",
            f"  label={quote(title)}; labelloc=t; fontname=Helvetica;",
            "  node [shape=plain, fontname=Helvetica, fontsize=11];",
            "  edge [fontname=Helvetica, arrowsize=0.7];"]


def colours(blocks: Any) -> dict[tuple[int, Fraction], str]:
    """Rate group -> fill colour; discrete periods in increasing order."""
    groups = sorted({rate(b) for b in blocks})
    periods = [g for g in groups if g[0] == 2]
    out = {(0, Fraction(0)): CONTINUOUS, (1, Fraction(0)): EVENTS}
    out.update({g: DISCRETE[k % len(DISCRETE)] for k, g in enumerate(periods)})
    return out
