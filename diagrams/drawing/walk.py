"""The walk of a `Diagram` as built: node statements nested in clusters, and the edges."""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from blocks.core import Block

from .labels import (
    HOT,
    SUBDIAGRAM,
    Port,
    colours,
    esc,
    fmu_text,
    header,
    leaf_ports,
    quote,
    rate,
    rate_name,
    table,
)

#: A `diagrams.Diagram` (not imported: the diagram module imports this package).
DiagramLike = Any

@dataclass
class _Drawing:
    """What the walk collects: node statements (nested in clusters), edges, rate groups."""

    colours: dict[tuple[int, Fraction], str]
    hot_leaves: set[str]
    hot_edges: set[tuple[str, str]]
    lines: list[str] = field(default_factory=list)
    edges: dict[tuple[str, str, str, str], set[tuple[str, str]]] = field(default_factory=dict)
    groups: set[tuple[int, Fraction]] = field(default_factory=set)
    fmu: bool = False

    def edge(self, src: tuple[str, str], dst: tuple[str, str], leaf: tuple[str, str]) -> None:
        self.edges.setdefault((*src, *dst), set()).add(leaf)


def _port_of(d: DiagramLike, path: str, kind: str) -> Port:
    """Name, shape and unit of an exposed port ``path`` (an inner "block.port") of ``d``."""
    shape = d.shape_of(path, kind)
    leaf = d.resolve_output(path, "") if kind == "output" else d.resolve_input(path, "")[0]
    blk = d.leaves("")[leaf.block]
    spec = blk.output_port(leaf.port) if kind == "output" else blk.input_port(leaf.port)
    return Port(path, shape, spec.unit, bool(getattr(spec, "feedthrough", False)))


def _exposed(d: DiagramLike) -> tuple[list[Port], list[Port]]:
    ins = [Port(n, p.shape, p.unit) for n, t in d.input_exports.items()
           for p in (_port_of(d, t[0], "input"),)]
    outs = [Port(n, p.shape, p.unit, p.feedthrough) for n, s in d.output_exports.items()
            for p in (_port_of(d, s, "output"),)]
    return ins, outs


def _vout(d: DiagramLike, path: str, prefix: str, depth: int | None) -> tuple[tuple[str, str], str]:
    """The drawn endpoint of output ``path`` (node id, port) and the leaf output it is."""
    name, port = d.split_path(path)
    blk = d.blocks[name]
    leaf = str(d.resolve_output(path, prefix))
    if _expanded(blk, depth):
        inner = blk.output_exports.get(port, port)
        return _vout(blk, inner, prefix + name + ".", _less(depth))[0], leaf
    return (prefix + name, port), leaf


def _vin(d: DiagramLike, path: str, prefix: str, depth: int | None
         ) -> list[tuple[tuple[str, str], str]]:
    """The drawn endpoints of input ``path``, each with the leaf input it reaches."""
    name, port = d.split_path(path)
    blk = d.blocks[name]
    if _expanded(blk, depth):
        return [hit for t in blk.input_exports.get(port, [port])
                for hit in _vin(blk, t, prefix + name + ".", _less(depth))]
    return [((prefix + name, port), str(lp)) for lp in d.resolve_input(path, prefix)]


def _expanded(blk: Any, depth: int | None) -> bool:
    return not isinstance(blk, Block) and (depth is None or depth > 0)


def _less(depth: int | None) -> int | None:
    return None if depth is None else depth - 1


def _walk(d: DiagramLike, prefix: str, depth: int | None, out: _Drawing, indent: str) -> None:
    for key, blk in d.blocks.items():
        full = prefix + key
        if _expanded(blk, depth):
            ins, outs = _exposed(blk)
            label = f"<B>{esc(key)}</B> (sub-diagram {esc(blk.name)})"
            for word, ports in (("in", ins), ("out", outs)):
                for k in range(0, len(ports), 3):
                    chunk = ", ".join(p.text(word[0]) for p in ports[k:k + 3])
                    label += f'<BR/><FONT POINT-SIZE="9">{word}: {esc(chunk)}</FONT>'
            out.lines += [f"{indent}subgraph {quote('cluster_' + full)} {{",
                          f"{indent}  label=<{label}>;",
                          f'{indent}  style="rounded,dashed"; color="gray40";']
            _walk(blk, full + ".", _less(depth), out, indent + "  ")
            out.lines.append(f"{indent}}}")
            continue
        if not isinstance(blk, Block):
            ins, outs = _exposed(blk)
            leaves = blk.leaves(full + ".")
            hot = any(b in out.hot_leaves for b in leaves)
            lines = [f"sub-diagram {blk.name} ({len(leaves)} blocks, collapsed)"]
            fill, fmu = SUBDIAGRAM, ""
        else:
            ins, outs = leaf_ports(blk)
            group = rate(blk)
            out.groups.add(group)
            fmu = fmu_text(blk)
            out.fmu = out.fmu or bool(fmu)
            lines = [x for x in (type(blk).__name__, fmu, rate_name(group)) if x]
            fill, hot = out.colours[group], full in out.hot_leaves
        label = table(key, lines, ins, outs, fill, hot, bool(fmu))
        out.lines.append(f'{indent}{quote(full)} [class="block", label={label}];')
    for src, dst in d.connections:
        vs, ls = _vout(d, src, prefix, depth)
        for vd, ld in _vin(d, dst, prefix, depth):
            out.edge(vs, vd, (ls, ld))


def _loop_edges(highlight: Any) -> set[tuple[str, str]]:
    if highlight is None:
        return set()
    loop = getattr(highlight, "loop", highlight)
    edges = {(str(s), str(t)) for s, t in loop}
    if not edges:
        raise ValueError(f"highlight={highlight!r}: no loop to draw (an AlgebraicLoopError, "
                         "or pairs of 'block.port' names)")
    return edges


def dot_lines(diagram: DiagramLike, depth: int | None, highlight: Any, legend: bool) -> list[str]:
    """The statements of `diagrams.drawing.to_dot` (all but the closing brace)."""
    hot_edges = _loop_edges(highlight)
    hot_leaves = {p.rpartition(".")[0] for e in hot_edges for p in e}
    out = _Drawing(colours(diagram.leaves("").values()), hot_leaves, hot_edges)
    body: list[str] = []
    out.lines = body
    _walk(diagram, "", depth, out, "  ")
    lines = header(f"diagram {diagram.name}") + body
    for kind, ports in (("input", diagram.input_exports), ("output", diagram.output_exports)):
        for name, inner in ports.items():
            node = f"{kind}:{name}"
            lines.append(f'  {quote(node)} [class="exposed", shape=cds, style=filled, '
                         f'fillcolor=white, label={quote(f"{kind} {name}")}];')
            if kind == "input":
                for t in inner:
                    for (vn, vp), _ in _vin(diagram, t, "", depth):
                        lines.append(f'  {quote(node)} -> {quote(vn)}:{quote("i_" + vp)}:w '
                                     '[class="exposure", style=dashed];')
            else:
                (vn, vp), _ = _vout(diagram, inner, "", depth)
                lines.append(f'  {quote(vn)}:{quote("o_" + vp)}:e -> {quote(node)} '
                             '[class="exposure", style=dashed];')
    for (sn, sp, dn, dp), leaves in out.edges.items():
        hot = f' color="{HOT}", penwidth=2.5' if leaves & hot_edges else ""
        lines.append(f'  {quote(sn)}:{quote("o_" + sp)}:e -> {quote(dn)}:{quote("i_" + dp)}:w '
                     f'[class="connection"{"," if hot else ""}{hot}];')
    return lines + (_legend(out) if legend else [])


def _legend(out: _Drawing) -> list[str]:
    items = [(rate_name(g), out.colours[g], "1") for g in sorted(out.groups)]
    items.append(("→ y: output with direct feedthrough", "white", "1"))
    if out.fmu:
        items.append(("thick border: FMU block", "white", "3"))
    if out.hot_leaves:
        items.append(("red: algebraic loop", "white", "1"))
    lines = ['  subgraph "cluster_legend" {', '    label="legend"; style=dotted;']
    for k, (text, fill, border) in enumerate(items):
        lab = (f'<<TABLE BORDER="{border}" CELLBORDER="0" BGCOLOR="{fill}"><TR><TD>'
               f'{esc(text)}</TD></TR></TABLE>>')
        lines.append(f'    "legend:{k}" [class="legend", label={lab}];')
    lines += [f'    "legend:{k}" -> "legend:{k + 1}" [style=invis];'
              for k in range(len(items) - 1)]
    return lines + ["  }"]
