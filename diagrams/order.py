"""The evaluation order inside a tick of a flattened diagram, and the algebraic-loop check."""

from __future__ import annotations

from typing import Any

from blocks.core import Block

from .errors import AlgebraicLoopError

__all__ = ["evaluation_order"]


def _is_feedthrough(blk: Block) -> bool:
    return any(p.feedthrough for p in blk.outputs)


def evaluation_order(
    name: str, blocks: dict[str, Block], drivers: dict[Any, Any], names: Any
) -> list[str]:
    """Blocks with state-only outputs first (by name), then a topological order of the
    feedthrough blocks over the "reads a feedthrough block" relation (ties by name).

    ``drivers`` maps each leaf input to the leaf output that drives it (`diagrams.diagram.
    LeafPort`s, which this module does not import: the diagram imports it), ``names`` is the
    `FlatDiagram` whose ``output_name``/``input_name`` the loop's message uses."""
    ft = {b for b, blk in blocks.items() if _is_feedthrough(blk)}
    deps: dict[str, dict[str, tuple[Any, Any]]] = {b: {} for b in ft}
    for dst, src in drivers.items():
        if dst.block in ft and src.block in ft:
            deps[dst.block].setdefault(src.block, (src, dst))
    order = sorted(b for b in blocks if b not in ft)
    state: dict[str, int] = {}  # 1 = on the DFS stack, 2 = done
    stack_path: list[str] = []

    def visit(b: str) -> None:
        state[b] = 1
        stack_path.append(b)
        for d in sorted(deps[b]):
            if state.get(d) == 1:
                cyc = stack_path[stack_path.index(d):] + [d]
                hops, loop = [], []
                for reader, src_blk in zip(cyc[:-1], cyc[1:], strict=True):
                    s, dd = deps[reader][src_blk]
                    hops.insert(0, f"{names.output_name(s)} -> {names.input_name(dd)}")
                    loop.insert(0, (str(s), str(dd)))
                raise AlgebraicLoopError(
                    f"{name}: algebraic loop through direct-feedthrough ports: "
                    + ", ".join(hops)
                    + ". Break it with a block whose output depends only on its state "
                    "(unit delay, integrator, plant).",
                    loop=tuple(loop), blocks={k: blocks[k] for k in sorted(set(cyc))},
                    diagram=name)
            if state.get(d) is None:
                visit(d)
        stack_path.pop()
        state[b] = 2
        order.append(b)

    for b in sorted(ft):
        if state.get(b) is None:
            visit(b)
    return order

