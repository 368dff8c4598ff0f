"""The flattened diagram's equations as CasADi MX expressions: every block's symbolic form
(`blocks.symbolic.check_traceable`) called in the evaluation order, with the interpreted
simulator's semantics (docs/simulator.md): at a tick the continuous blocks and the due
discrete blocks compute their outputs, the due discrete blocks advance their states, and the
continuous states are integrated over the base tick by classical RK4 with the discrete
outputs held. A block without a symbolic form is refused by name, or wrapped as a CasADi
callback differentiated by central finite differences when the caller allows it.
"""

from __future__ import annotations

from collections.abc import Collection
from typing import Any

import casadi as ca
import numpy as np

from blocks.core import Block, NotTraceableError
from blocks.symbolic import check_traceable

from ..flat import FlatDiagram, LeafPort
from .signals import LinearizationError

__all__ = ["Equations", "block_functions"]

#: Relative step of the finite differences of a block differentiated numerically.
FD_STEP = 1e-6


class _NumericBlock(ca.Callback):
    """One numeric method of a block (output, update or derivative) as a CasADi function of
    ``(t, x, u1, u2, ...)``, its derivatives by central finite differences."""

    def __init__(self, block: Block, what: str, sizes_in: list[int], sizes_out: list[int],
                 state_shape: tuple[int, ...] | None) -> None:
        ca.Callback.__init__(self)
        self.block, self.what = block, what
        self.sizes_in, self.sizes_out, self.state_shape = sizes_in, sizes_out, state_shape
        self.shapes = [block.port_shape(p) for p in block.inputs]
        self.construct(f"{block.name}_{what}".replace(".", "_"),
                       {"enable_fd": True, "fd_method": "central",
                        "fd_options": {"h": FD_STEP}})

    def get_n_in(self) -> int:
        return len(self.sizes_in)

    def get_n_out(self) -> int:
        return len(self.sizes_out)

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.sizes_in[i], 1)

    def get_sparsity_out(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.sizes_out[i], 1)

    def eval(self, args: list[Any]) -> list[Any]:
        t = float(args[0])
        x = None if self.state_shape is None else np.asarray(args[1]).reshape(self.state_shape)
        u = [np.asarray(a, float).reshape(s) for a, s in zip(args[2:], self.shapes, strict=True)]
        res = getattr(self.block, self.what)(t, x, u)
        if self.what == "output" and len(self.sizes_out) == 1:
            res = (res,)
        return [np.asarray(r, float).reshape(-1, 1) for r in res]


def _numeric_functions(block: Block) -> dict[str, ca.Function]:
    x0 = block.initial_state()
    if x0 is not None and not (isinstance(x0, np.ndarray) and x0.dtype.kind == "f"):
        raise LinearizationError(
            f"block {block.name!r} ({type(block).__name__}): its state is not one float "
            "array, so it cannot be differentiated numerically either")
    shape = None if x0 is None else x0.shape
    ins = [1, 0 if x0 is None else x0.size] + [int(np.prod(block.port_shape(p)))
                                              for p in block.inputs]
    out: dict[str, ca.Function] = {}
    if block.outputs:
        out["output"] = _NumericBlock(block, "output", ins, [
            int(np.prod(block.port_shape(p))) for p in block.outputs], shape)
    if x0 is not None:
        what = "derivative" if block.is_continuous else "update"
        out[what] = _NumericBlock(block, what, ins, [x0.size], shape)
    return out


def block_functions(flat: FlatDiagram, names: Collection[str],
                    numeric: bool | Collection[str]) -> dict[str, dict[str, ca.Function]]:
    """The symbolic Functions of the blocks ``names``; a block without a symbolic form gets
    numeric ones when ``numeric`` is True or names it.

    Raises
    ------
    LinearizationError
        Naming a block with events or without a symbolic form (and how to allow numeric
        differentiation).
    """
    fns = {}
    for name in names:
        block = flat.blocks[name]
        if block.has_events:
            raise LinearizationError(
                f"block {name!r} ({type(block).__name__}) has events (zero crossings, time or "
                "step events): its state jumps, so it has no linearisation across them")
        try:
            u0 = None
            if type(block).symbolic_state_at is not Block.symbolic_state_at:
                u0 = [np.zeros(block.port_shape(p)).ravel() for p in block.inputs]
            fns[name] = check_traceable(block, u0)
        except NotTraceableError as exc:
            if numeric is True or (not isinstance(numeric, bool) and name in numeric):
                fns[name] = _numeric_functions(block)
                continue
            raise LinearizationError(
                f"block {name!r} ({type(block).__name__}) has no symbolic form, so no exact "
                f"Jacobian ({exc}); pass numeric=[{name!r}] (or numeric=True) to "
                "differentiate it by finite differences") from exc
    return fns


class Equations:
    """The needed blocks of ``flat`` as MX expressions (module docstring).

    Parameters
    ----------
    flat : FlatDiagram
    fns : dict
        `block_functions` of the blocks to evaluate (in ``flat.order``).
    """

    def __init__(self, flat: FlatDiagram, fns: dict[str, dict[str, ca.Function]]) -> None:
        self.flat, self.fns = flat, fns
        self.order = [b for b in flat.order if b in fns]
        self.size = {LeafPort(b, p.name): int(np.prod(flat.blocks[b].port_shape(p)))
                     for b in self.order for p in flat.blocks[b].outputs}

    def read(self, vals: dict[LeafPort, Any], lp: LeafPort, inject: dict[LeafPort, Any],
             feed: dict[LeafPort, Any], n: int) -> Any:
        """What input ``lp`` reads: its driver's value (plus a perturbation injected there)
        plus a perturbation fed at the port; zeros for a driver not yet computed this tick
        (read only by state-only outputs)."""
        src = self.flat.drivers.get(lp)
        v = ca.MX.zeros(n) if src is None or src not in vals else vals[src]
        if src is not None and src in inject:
            v = v + inject[src]
        return v + feed[lp] if lp in feed else v

    def inputs_of(self, b: str, vals: dict[LeafPort, Any], inject: dict[LeafPort, Any],
                  feed: dict[LeafPort, Any]) -> list[Any]:
        blk = self.flat.blocks[b]
        return [self.read(vals, LeafPort(b, p.name), inject, feed,
                          int(np.prod(blk.port_shape(p)))) for p in blk.inputs]

    def _call(self, b: str, what: str, t: Any, X: dict[str, Any], ins: list[Any]) -> list[Any]:
        x = X.get(b)
        return self.fns[b][what].call([t, ca.MX(0, 1) if x is None else x, *ins])

    def outputs(self, t: Any, X: dict[str, Any], due: Collection[str],
                held: dict[LeafPort, Any], inject: dict[LeafPort, Any],
                feed: dict[LeafPort, Any]) -> dict[LeafPort, Any]:
        """Every output's value at a tick: computed by the continuous and ``due`` blocks,
        ``held`` for the others."""
        vals: dict[LeafPort, Any] = {}
        for b in self.order:
            blk = self.flat.blocks[b]
            if not blk.outputs:
                continue
            if blk.is_continuous or b in due:
                ys = self._call(b, "output", t, X, self.inputs_of(b, vals, inject, feed))
                for p, y in zip(blk.outputs, ys, strict=True):
                    vals[LeafPort(b, p.name)] = y
            else:
                for p in blk.outputs:
                    vals[LeafPort(b, p.name)] = held[LeafPort(b, p.name)]
        return vals

    def derivatives(self, t: Any, X: dict[str, Any], vals: dict[LeafPort, Any],
                    inject: dict[LeafPort, Any], feed: dict[LeafPort, Any]) -> dict[str, Any]:
        """dx/dt of every continuous state in ``X``."""
        return {b: self._call(b, "derivative", t, X, self.inputs_of(b, vals, inject, feed))[0]
                for b in X if self.flat.blocks[b].is_continuous}

    def updates(self, t: Any, X: dict[str, Any], due: Collection[str],
                vals: dict[LeafPort, Any], inject: dict[LeafPort, Any],
                feed: dict[LeafPort, Any]) -> dict[str, Any]:
        """The next state of every due discrete block with a state."""
        return {b: self._call(b, "update", t, X, self.inputs_of(b, vals, inject, feed))[0]
                for b in X if b in due and not self.flat.blocks[b].is_continuous}

    def rk4(self, t: Any, h: float, X: dict[str, Any], vals: dict[LeafPort, Any],
            inject: dict[LeafPort, Any], feed: dict[LeafPort, Any]) -> dict[str, Any]:
        """The continuous states after one base tick ``h`` (the simulator's RK4: discrete
        outputs held, the continuous blocks recomputed at each stage)."""
        cont = [b for b in X if self.flat.blocks[b].is_continuous]
        if not cont:
            return {}
        held = {lp: v for lp, v in vals.items() if not self.flat.blocks[lp.block].is_continuous}

        def stage(ts: Any, Xs: dict[str, Any]) -> dict[str, Any]:
            full = {**X, **Xs}
            v = self.outputs(ts, full, (), held, inject, feed)
            return self.derivatives(ts, {b: full[b] for b in cont}, v, inject, feed)

        k0 = self.derivatives(t, {b: X[b] for b in cont}, vals, inject, feed)
        k1 = stage(t + h / 2, {b: X[b] + h / 2 * k0[b] for b in cont})
        k2 = stage(t + h / 2, {b: X[b] + h / 2 * k1[b] for b in cont})
        k3 = stage(t + h, {b: X[b] + h * k2[b] for b in cont})
        return {b: X[b] + h / 6 * (k0[b] + 2 * k1[b] + 2 * k2[b] + k3[b]) for b in cont}
