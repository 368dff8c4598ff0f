"""A flattened diagram (`Diagram.flatten`): `LeafPort`, a port of a leaf block, and
`FlatDiagram`, the leaf blocks, one driver per input, the evaluation order and the exposed
names of the sub-diagrams."""

from __future__ import annotations

from dataclasses import dataclass, field

from blocks.core import Block

__all__ = ["FlatDiagram", "LeafPort"]


@dataclass(frozen=True)
class LeafPort:
    """A port of a leaf block in a flattened diagram."""

    block: str
    port: str

    def __str__(self) -> str:
        return f"{self.block}.{self.port}"


@dataclass
class FlatDiagram:
    """A validated, flattened diagram: leaf blocks by full name, and one driver per input.

    Attributes
    ----------
    blocks : dict[str, Block]
        Leaf blocks by full dotted name.
    drivers : dict[LeafPort, LeafPort]
        For every leaf input, the leaf output that drives it.
    order : list[str]
        Evaluation order inside a tick: blocks whose outputs are all state-only first, then
        feedthrough blocks in dataflow order (ties broken by name, never by insertion).
    aliases : dict[str, LeafPort]
        Every exposed output of a sub-diagram by its full name (``"pca.p_star"``) -> the leaf
        output it is (``pca.add.y``); nested exposures each have their own entry.
    exposed_inputs : dict[LeafPort, list[str]]
        Leaf input -> the full names of the exposed sub-diagram inputs it is reached through
        (``ctrl.err.u1`` -> ``["ctrl.r"]``), outermost first.
    """

    blocks: dict[str, Block]
    drivers: dict[LeafPort, LeafPort]
    order: list[str]
    aliases: dict[str, LeafPort] = field(default_factory=dict)
    exposed_inputs: dict[LeafPort, list[str]] = field(default_factory=dict)

    def output_name(self, leaf: LeafPort | str) -> str:
        """``"pca.add.y"``, or ``"pca.p_star (= pca.add.y)"`` when it is exposed."""
        leaf = str(leaf)
        names = [a for a, lp in self.aliases.items() if str(lp) == leaf]
        return f"{min(names, key=len)} (= {leaf})" if names else leaf

    def output_units(self) -> dict[str, str]:
        """``"block.port"`` -> unit of every leaf output that declares one."""
        return {f"{b}.{p.name}": p.unit for b, blk in self.blocks.items() for p in blk.outputs
                if p.unit}

    def input_name(self, leaf: LeafPort) -> str:
        """``"ctrl.err.u1"``, or ``"ctrl.r (-> ctrl.err.u1)"`` when reached through an
        exposed input."""
        names = self.exposed_inputs.get(leaf)
        return f"{names[0]} (-> {leaf})" if names else str(leaf)
