"""What a compiled run takes besides its state: the tunable parameters and the streams.

`resolve_tunable` checks ``"<block path>.<attribute>"`` names against the blocks'
`blocks.core.Block.tunable` declarations before anything is traced and lays their values
out in the parameter vector ``P``; `stream_layout` places the per-firing values of the
blocks that draw them (`blocks.symbolic.has_stream`) in one hyperperiod's stream vector
``W`` (docs/compiled.md, "Tunable parameters" and "Streams").
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from blocks.core import NotTraceableError, ParameterError
from blocks.symbolic import has_stream, tunable_shape

__all__ = ["TunableParameter", "resolve_tunable", "stream_layout"]


@dataclass(frozen=True)
class TunableParameter:
    """One tunable attribute traced as a symbol: ``values[offset:offset + size]`` of the
    compiled function's parameter input is ``block.attr`` flattened row by row.

    Attributes
    ----------
    name : str
        ``"<block path>.<attribute>"``, e.g. ``"pca.law.amplitude"``.
    block, attr : str
        The block's path in the flattened diagram and the attribute's name.
    shape : tuple of int
        The attribute's shape (``()`` for a float).
    offset, size : int
        Where it sits in the parameter vector, and how many numbers it holds.
    """

    name: str
    block: str
    attr: str
    shape: tuple[int, ...]
    offset: int
    size: int


def resolve_tunable(entries: list[Any], names: Sequence[str]) -> list[TunableParameter]:
    """The tunable parameters named ``"<block path>.<attribute>"``, checked before tracing.

    Raises
    ------
    ParameterError
        For a name that is not a string, a duplicate, an unknown block (the blocks are
        listed) or an attribute its block's class does not declare `Block.tunable`.
    """
    if isinstance(names, str):
        raise ParameterError(f"tunable must be a list of 'block.attribute' names, got the "
                             f"string {names!r}")
    by_name = {e.name: e for e in entries}
    out: list[TunableParameter] = []
    at = 0
    for name in names:
        if not isinstance(name, str) or "." not in name:
            raise ParameterError(f"tunable {name!r}: expected 'block path.attribute'")
        if any(t.name == name for t in out):
            raise ParameterError(f"tunable {name!r} is named twice")
        block, attr = name.rsplit(".", 1)
        if block not in by_name:
            raise ParameterError(f"tunable {name!r}: no block {block!r} in the diagram; "
                                 f"blocks: {sorted(by_name)}")
        shape = tunable_shape(by_name[block].block, attr)
        size = int(np.prod(shape))
        out.append(TunableParameter(name, block, attr, shape, at, size))
        at += size
    return out


def stream_layout(entries: list[Any], hyper: int) -> dict[int, tuple[int, int, int]]:
    """`diagrams.compiled.fuse.Layout.streams`: where each streaming block's values of one
    hyperperiod sit (offset, values per firing, firings per hyperperiod)."""
    out: dict[int, tuple[int, int, int]] = {}
    at = 0
    for e in entries:
        if not has_stream(e.block):
            continue
        if e.block.is_continuous:
            raise NotTraceableError(f"block {e.name!r} ({type(e.block).__name__}): a stream "
                                    "(symbolic_stream) needs a discrete block")
        m = int(np.asarray(e.block.symbolic_stream(1)).shape[1])
        firings = hyper // e.stride
        out[e.bi] = (at, m, firings)
        at += m * firings
    return out
