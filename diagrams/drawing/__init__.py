"""Block diagrams drawn from the code: DOT text (always), SVG, PNG or PDF through Graphviz.

`to_dot` walks a `Diagram` as it was built (not the simulator's plan): every leaf block is a
node listing its input ports (left) and output ports (right) with their shapes and units, its
class and its period; nodes are coloured by rate group (continuous, continuous with events,
one colour per discrete period); a direct-feedthrough output is marked ``→``; an FMU block
says so, with its FMI version and kind. Sub-diagrams are clusters (their exposed ports in the
cluster's label) down to ``depth`` levels; deeper ones are one node whose ports are the exposed
ones. Each connection of the flattened diagram is one edge (at full depth). `draw` runs
Graphviz's ``dot`` on the text; without ``dot`` only `draw` fails, with `GraphvizNotFoundError`.

The text is deterministic (the diagram's own insertion order, no ids, no timestamps), so a
drawing in the docs can be checked against the code that it shows (docs/seeing.md).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .graphviz import FORMATS, GraphvizNotFoundError, render
from .labels import HOT, colours, fmu_text, header, leaf_ports, quote, rate, rate_name, table
from .walk import DiagramLike, dot_lines

__all__ = ["FORMATS", "DrawingMethods", "GraphvizNotFoundError", "draw", "loop_dot", "render",
           "to_dot"]


def to_dot(diagram: DiagramLike, depth: int | None = None, highlight: Any = None,
           legend: bool = True) -> str:
    """The diagram as Graphviz DOT text.

    Parameters
    ----------
    diagram : Diagram
        Any diagram, valid or not (an algebraic loop can be drawn; nothing is flattened).
    depth : int, optional
        Levels of sub-diagrams drawn as clusters; deeper ones are one node each (their
        exposed ports as its ports). None: every level; 0: every sub-diagram collapsed.
    highlight : AlgebraicLoopError or iterable of (src, dst), optional
        Draw these leaf connections (``"block.port"`` names) and their blocks in red: the
        loop an `AlgebraicLoopError` carries (``err.loop``).
    legend : bool
        Add a legend cluster (rate-group colours, the feedthrough mark, FMU blocks).

    Returns
    -------
    str
        DOT source (deterministic: the same diagram gives the same text).
    """
    if depth is not None and (isinstance(depth, bool) or not isinstance(depth, int)
                              or depth < 0):
        raise ValueError(f"depth must be None or an int >= 0, got {depth!r}")
    return "\n".join(dot_lines(diagram, depth, highlight, legend) + ["}"]) + "\n"


def loop_dot(err: Any) -> str:
    """DOT of an algebraic loop alone (``err.dot``): its blocks and connections, in red.

    ``err`` has ``blocks`` (full name -> block) and ``loop`` (pairs of ``"block.port"``
    names, source output then destination input), as `AlgebraicLoopError` does.
    """
    fills = colours(err.blocks.values())
    lines = header(f"algebraic loop in {getattr(err, 'diagram', '') or 'diagram'}")
    for name, blk in err.blocks.items():
        ins, outs = leaf_ports(blk)
        text = [x for x in (type(blk).__name__, fmu_text(blk), rate_name(rate(blk))) if x]
        label = table(name, text, ins, outs, fills[rate(blk)], True, bool(fmu_text(blk)))
        lines.append(f'  {quote(name)} [class="block", label={label}];')
    for s, t in err.loop:
        (sn, _, sp), (tn, _, tp) = s.rpartition("."), t.rpartition(".")
        lines.append(f'  {quote(sn)}:{quote("o_" + sp)}:e -> {quote(tn)}:{quote("i_" + tp)}:w '
                     f'[class="connection", color="{HOT}", penwidth=2.5];')
    return "\n".join(lines + ["}"]) + "\n"



def draw(diagram: DiagramLike, path: str | Path, *, depth: int | None = None,
         highlight: Any = None, fmt: str | None = None, dpi: float | None = None) -> Path:
    """Write the drawing of `to_dot` to ``path`` (SVG, PNG or PDF, by ``fmt`` or the suffix).

    Raises
    ------
    GraphvizNotFoundError
        Graphviz's ``dot`` is not installed (the message says how to install it).
    ValueError
        An unknown format.
    """
    path = Path(path)
    fmt = fmt or path.suffix.lstrip(".").lower()
    if fmt not in FORMATS:
        raise ValueError(f"draw({str(path)!r}): format {fmt!r}: choose one of {FORMATS} "
                         "(the file's suffix or fmt=)")
    data = render(to_dot(diagram, depth=depth, highlight=highlight), fmt, dpi)
    path.write_bytes(data)
    return path


class DrawingMethods:
    """The drawing methods of `Diagram` (thin: each calls this module)."""

    def to_dot(self, depth: int | None = None, highlight: Any = None) -> str:
        """The diagram as Graphviz DOT text (`diagrams.drawing.to_dot`; no Graphviz needed)."""
        return to_dot(self, depth=depth, highlight=highlight)  # type: ignore[arg-type]

    def draw(self, path: str | Path, *, depth: int | None = None, highlight: Any = None,
             fmt: str | None = None, dpi: float | None = None) -> Path:
        """Draw the diagram into ``path`` (SVG, PNG or PDF) with Graphviz's ``dot``;
        ``highlight=err`` draws an `AlgebraicLoopError`'s loop in red (`diagrams.drawing.draw`)."""
        return draw(self, path, depth=depth, highlight=highlight,  # type: ignore[arg-type]
                    fmt=fmt, dpi=dpi)

    def _repr_mimebundle_(self, include: Any = None, exclude: Any = None) -> dict[str, str]:
        """Jupyter's rich display: the SVG drawing; the DOT text when Graphviz is missing."""
        text = self.to_dot()
        try:
            return {"image/svg+xml": render(text, "svg").decode(), "text/plain": repr(self)}
        except GraphvizNotFoundError as exc:
            return {"text/plain": f"{self!r}\n({exc})\n{text}"}
