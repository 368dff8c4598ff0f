"""Fusing a diagram's schedule into CasADi Functions: one per tick pattern, one per hyperperiod.

The interpreted simulator's semantics, written once more as CasADi expressions (see
docs/simulator.md and docs/compiled.md): at tick k every continuous block and every discrete
block due at k computes its outputs in the evaluation order, every due discrete block then
advances its state with the inputs it saw, and the continuous states are integrated over the
base tick by classical RK4 with the discrete outputs held (the continuous blocks that feed a
derivative recomputed at each stage). A discrete block that is not due holds its outputs.

Everything the run carries from tick to tick is one vector ``S = [k, X, Xd, V]``: the tick
counter, the continuous states, the discrete states (each block's `symbolic_state`) and the
held outputs of the discrete blocks. A tick pattern is a function ``S -> (S', stop, logs)``;
the hyperperiod function chains the patterns of its ticks.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import casadi as ca
import numpy as np

from blocks.core import Block, NotTraceableError, ParameterError
from blocks.symbolic import (
    check_traceable,
    column,
    traced,
    tunable_value,
)

from ..errors import DiagramError
from ..plan import Plan
from .inputs import TunableParameter, resolve_tunable, stream_layout

__all__ = ["Layout", "TunableParameter", "hyperperiod_function", "resolve_tunable",
           "symbolic_predicate", "tick_function", "tick_pattern"]

#: Up to this many SX instructions in a hyperperiod written out, block calls are expanded to SX.
INLINE_MAX_INSTRUCTIONS = 20000


class Layout:
    """Where each block's state and each held output sits in the fused vector ``S``, and
    each tunable parameter in the parameter vector ``P``.

    Parameters
    ----------
    plan : diagrams.plan.Plan
        The diagram's plan: its entries (evaluation order, input slots, strides), base tick,
        hyperperiod and tick patterns are the schedule compiled here, the interpreted
        simulator's own.
    tick0 : callable, optional
        ``tick0() -> list of every output slot's value at tick 0``, from an interpreted tick 0;
        asked only when a block's initial state derives from its first inputs
        (`blocks.core.Block.symbolic_state_at`).
    tunable : sequence of str
        ``"<block path>.<attribute>"`` names traced as symbols (`resolve_tunable`).

    Attributes
    ----------
    tunable : list of TunableParameter
        The parameter vector's layout; `tunable_values` reads the attributes' values now.
    n_tunable : int
        Size of the parameter vector ``P`` (0 when nothing is tunable).
    streams : dict
        Block index -> ``(offset, m, firings)`` of the blocks with per-firing values
        (`blocks.symbolic.has_stream`) in one hyperperiod's stream vector ``W``: firing ``j``
        of the hyperperiod reads ``W[offset + j m : offset + (j + 1) m]``.
    n_stream : int
        Size of ``W`` per hyperperiod (0 when no block has a stream).
    """

    def __init__(self, plan: Plan, tick0: Callable[[], list[np.ndarray]] | None = None,
                 tunable: Sequence[str] = ()) -> None:
        self.plan = plan
        self.entries = plan.entries
        self.base = plan.base
        self.hyper = int(plan.hyper)
        self.tunable = resolve_tunable(self.entries, tunable)
        self.n_tunable = sum(t.size for t in self.tunable)
        self._blocks = {e.name: e.block for e in self.entries}
        self.fns: dict[int, dict[str, ca.Function]] = {}
        self.params: dict[int, tuple[int, int]] = {}  # block -> its slice of P
        self.cont: dict[int, tuple[int, int]] = {}
        self.disc: dict[int, tuple[int, int]] = {}
        self.held: dict[int, tuple[int, int]] = {}
        self.sizes: dict[int, int] = {}
        self._at = {e.bi: type(e.block).symbolic_state_at is not Block.symbolic_state_at
                    for e in self.entries}
        self.streams = stream_layout(self.entries, self.hyper)
        self.n_stream = sum(m * f for _, m, f in self.streams.values())
        x0s = self.initial_states(tick0)
        for e in self.entries:
            mine = [t for t in self.tunable if t.block == e.name]
            if mine:
                self.params[e.bi] = (mine[0].offset, sum(t.size for t in mine))
            self.fns[e.bi] = _block_functions(e, self._u0.get(e.bi), [t.attr for t in mine],
                                              self.streams.get(e.bi, (0, 0))[1])
            for j, p in enumerate(e.block.outputs):
                self.sizes[e.o0 + j] = int(np.prod(e.block.port_shape(p)))
        n = 1
        for kind, target in ((True, self.cont), (False, self.disc)):
            for e in self.entries:
                x0 = x0s[e.bi]
                if e.block.is_continuous is kind and x0 is not None and x0.size:
                    target[e.bi] = (n, x0.size)
                    n += x0.size
        for e in self.entries:
            if not e.block.is_continuous:
                for j in range(e.no):
                    self.held[e.o0 + j] = (n, self.sizes[e.o0 + j])
                    n += self.sizes[e.o0 + j]
        self.size = n
        self.s0 = self.state_vector(x0s)
        self.stage = plan.stage_entries(set(self.cont))

    def initial_states(self, tick0: Callable[[], list[np.ndarray]] | None
                       ) -> dict[int, np.ndarray | None]:
        """Every block's symbolic initial state from its current parameters (a block whose
        state starts from its tick-0 inputs asks ``tick0``)."""
        vals0 = None
        self._u0: dict[int, list[np.ndarray]] = {}
        x0s = {}
        for e in self.entries:
            if not self._at[e.bi]:
                x0s[e.bi] = e.block.symbolic_state()
                continue
            vals0 = tick0() if vals0 is None and tick0 is not None else vals0
            if vals0 is None:
                raise NotTraceableError(f"block {e.name!r}: its initial state needs the "
                                        "tick-0 inputs")
            self._u0[e.bi] = [np.asarray(vals0[i], float).ravel() for i in e.idx]
            x0s[e.bi] = e.block.symbolic_state_at(self._u0[e.bi])
        return x0s

    def state_vector(self, x0s: dict[int, np.ndarray | None]) -> np.ndarray:
        """``S`` at tick 0 from the blocks' initial states (held outputs zero).

        Raises
        ------
        ParameterError
            When a block's state no longer has the size it was compiled with.
        """
        S = np.zeros(self.size)
        for bi, (a, n) in {**self.cont, **self.disc}.items():
            x0 = np.asarray(x0s[bi], float).ravel()
            if x0.size != n:
                raise ParameterError(f"block {self.entries[bi].name!r}: its initial state has "
                                     f"{x0.size} values, compiled with {n}")
            S[a:a + n] = x0
        return S

    def block(self, name: str) -> Block:
        """The leaf block of that full name."""
        return self._blocks[name]

    def tunable_values(self) -> np.ndarray:
        """The parameter vector ``P`` from the tunable attributes' current values."""
        if not self.tunable:
            return np.zeros(0)
        return np.concatenate([tunable_value(self._blocks[t.block], t.attr, t.shape)
                               for t in self.tunable])

    def inline(self) -> bool:
        """True when the hyperperiod is small enough to be expanded into one SX graph (each
        block function written out at each of its calls); else blocks stay called functions,
        each generated once (the robot's dynamics: thousands of instructions)."""
        per_tick = sum(f.n_instructions() for fs in self.fns.values() for f in fs.values())
        return per_tick * self.hyper * (4 if self.cont else 1) <= INLINE_MAX_INSTRUCTIONS


def _block_functions(e: Any, u0: list[np.ndarray] | None, tunable: list[str], stream: int
                     ) -> dict[str, ca.Function]:
    """The block's symbolic Functions (its ``tunable`` attributes, then its ``stream`` values,
    last inputs), with its feedthrough declarations checked."""
    if e.block.has_events:
        raise NotTraceableError(
            f"block {e.name!r} ({type(e.block).__name__}) has events (zero crossings, time or "
            "step events), which the compiled mode does not locate; run it in Simulator"
        )
    fns = check_traceable(e.block, u0, tunable, stream)
    out = fns.get("output")
    if out is not None and e.block.inputs:
        ins = [f"in_{p.name}" for p in e.block.inputs]
        for p in e.block.outputs:
            if not p.feedthrough and any(out.which_depends(i, [p.name], 1, True)[0]
                                         for i in ins):
                raise DiagramError(
                    f"block {e.name!r}: output {p.name!r} changes with the block's inputs but "
                    "is declared feedthrough=False; declare Output(..., feedthrough=True)"
                )
    return fns


class _Tick:
    """Builds one tick pattern's expressions on an MX vector ``S``."""

    def __init__(self, lay: Layout, S: ca.MX, P: ca.MX, W: ca.MX) -> None:
        self.lay, self.S, self.P, self.W = lay, S, P, W
        self.w_at: dict[int, int] = {}  # streaming block -> its values' offset in W
        base = lay.base
        self.num, self.den = float(base.numerator), float(base.denominator)
        self.vals: dict[int, Any] = {s: S[a:a + n] for s, (a, n) in lay.held.items()}
        self.x = {bi: S[a:a + n] for bi, (a, n) in {**lay.cont, **lay.disc}.items()}

    def _call(self, e: Any, what: str, t: Any, x: Any) -> list[Any]:
        fn = self.lay.fns[e.bi][what]
        # a continuous input not yet computed this tick is read only by state-only outputs,
        # which the feedthrough check proved independent of it: zeros stand in
        ins = [self.vals[i] if i in self.vals else ca.MX.zeros(self.lay.sizes[i])
               for i in e.idx]
        args = [t, ca.MX(0, 1) if x is None else x] + ins
        if e.bi in self.lay.params:
            a, n = self.lay.params[e.bi]
            args.append(self.P[a:a + n])
        if e.bi in self.w_at:
            m = self.lay.streams[e.bi][1]
            args.append(self.W[self.w_at[e.bi]:self.w_at[e.bi] + m])
        return fn.call(args)

    def outputs(self, e: Any, t: Any, x: Any) -> None:
        for j, y in enumerate(self._call(e, "output", t, x)):
            self.vals[e.o0 + j] = y

    def derivatives(self, t: Any, X: dict[int, Any]) -> dict[int, Any]:
        return {bi: self._call(self.lay.entries[bi], "derivative", t, X[bi])[0]
                for bi in self.lay.cont}

    def stage(self, t: Any, X: dict[int, Any]) -> dict[int, Any]:
        for e in self.lay.stage:
            self.outputs(e, t, X.get(e.bi))
        return self.derivatives(t, X)

    def build(self, key: tuple[int, ...], log: list[int], stop: Callable[[Any], Any] | None
              ) -> list[Any]:
        """[S', stop flag, logged values of the due blocks] for the pattern ``key``."""
        lay, S = self.lay, self.S
        k = S[0]
        t = k * self.num / self.den
        due = [e for e in lay.entries if e.block.is_continuous or e.stride in key]
        at = 0
        for e in due:  # the due streaming blocks' values, in evaluation order
            if e.bi in lay.streams:
                self.w_at[e.bi], at = at, at + lay.streams[e.bi][1]
        for e in due:
            if e.no:
                self.outputs(e, t, self.x.get(e.bi))
        new = dict(self.x)
        for e in due:
            if not e.block.is_continuous and e.upd is not None and e.bi in lay.disc:
                new[e.bi] = self._call(e, "update", t, self.x[e.bi])[0]
        logged = [self.vals[s] for s in log if lay.plan.owner[s] in due]
        flag = ca.MX(0.0) if stop is None else stop(self.vals)
        X = {bi: self.x[bi] for bi in lay.cont}
        if X:
            X = self._rk4(t, X)
        parts = [k + 1.0]
        parts += [X[bi] for bi in lay.cont]
        parts += [new[bi] for bi in lay.disc]
        parts += [self.vals[s] for s in lay.held]
        return [ca.densify(v) for v in (ca.vertcat(*parts), flag, *logged)]

    def _rk4(self, t: Any, X: dict[int, Any]) -> dict[int, Any]:
        h = self.num / self.den
        hh = h / 2
        w = (h / 6, h / 3, h / 3, h / 6)
        K0 = self.derivatives(t, X)
        K1 = self.stage(t + 0.5 * h, {b: X[b] + hh * K0[b] for b in X})
        K2 = self.stage(t + 0.5 * h, {b: X[b] + hh * K1[b] for b in X})
        K3 = self.stage(t + h, {b: X[b] + h * K2[b] for b in X})
        return {b: X[b] + (w[0] * K0[b] + w[1] * K1[b] + w[2] * K2[b] + w[3] * K3[b])
                for b in X}


def symbolic_predicate(block_name: str, pred: Callable[[np.ndarray], Any], n: int
                       ) -> ca.Function | None:
    """``pred`` (an ``until`` condition) as a CasADi Function of the port value, or None when
    it does not trace (it is then evaluated in Python on the logged samples)."""
    from blocks.core import Block

    v = ca.SX.sym("v", n)
    holder = Block()
    holder.name = block_name
    try:
        cond = column(traced(holder, "until condition", pred, v), 1, "until condition")
    except NotTraceableError:
        return None
    return ca.Function("until", [v], [ca.if_else(cond, 1.0, 0.0)])


def hyperperiod_function(lay: Layout, log: list[int], stop_slot: int | None,
                         stop_fn: ca.Function | None) -> ca.Function:
    """``(S, P, W) -> (S after one hyperperiod, stop flag per tick, one matrix per logged slot)``.

    ``P`` is the tunable parameter vector (`Layout.tunable`; empty when none), ``W`` the
    hyperperiod's stream values (`Layout.streams`; empty when none).

    Each logged slot's matrix has one column per firing of its block in the hyperperiod.
    """
    stop = None if stop_fn is None else (lambda vals: stop_fn.call([vals[stop_slot]])[0])
    patterns: dict[tuple[int, ...], ca.Function] = {}
    S = ca.MX.sym("S", lay.size)
    P = ca.MX.sym("P", lay.n_tunable)
    W = ca.MX.sym("W", lay.n_stream)
    cur = S
    flags = []
    cols: dict[int, list[Any]] = {s: [] for s in log}
    for k in range(lay.hyper):
        key = tick_pattern(lay, k)
        if key not in patterns:
            patterns[key] = tick_function(lay, k, log, stop, f"tick{len(patterns)}")
        w = [W[a + (k // lay.entries[bi].stride) * m:a + (k // lay.entries[bi].stride + 1) * m]
             for bi, (a, m, _) in lay.streams.items() if lay.entries[bi].stride in key]
        res = patterns[key].call([cur, P, ca.vertcat(*w) if w else ca.MX(0, 1)])
        cur, flags = res[0], flags + [res[1]]
        due_logged = [s for s in log if lay.plan.owner[s].stride in key
                      or lay.plan.owner[s].block.is_continuous]
        for s, v in zip(due_logged, res[2:], strict=True):
            cols[s].append(v)
    outs = [cur, ca.horzcat(*flags)] + [ca.densify(ca.horzcat(*cols[s])) for s in log]
    fn = ca.Function("hyper", [S, P, W], outs)
    return fn.expand() if lay.inline() else fn


def tick_pattern(lay: Layout, k: int) -> tuple[int, ...]:
    """The strides of the blocks due at tick ``k`` (what makes tick patterns differ): the
    plan's (`diagrams.plan.Plan.tick_pattern`)."""
    return lay.plan.tick_pattern(k)


def tick_function(lay: Layout, k: int, log: list[int],
                  stop: Callable[[Any], Any] | None = None, name: str | None = None
                  ) -> ca.Function:
    """``(S, P, W) -> (S', stop flag, logged values of the due blocks)``: the pattern of tick
    ``k`` alone (what `hyperperiod_function` chains; `diagrams.export` calls it tick by tick);
    ``P`` is the tunable parameter vector (`Layout.tunable`), ``W`` the stream values of the
    blocks due at this tick (`Layout.streams`, in evaluation order; empty when none)."""
    key = tick_pattern(lay, k)
    Sp, Pp = ca.MX.sym("S", lay.size), ca.MX.sym("P", lay.n_tunable)
    Wp = ca.MX.sym("W", sum(m for bi, (_, m, _) in lay.streams.items()
                            if lay.entries[bi].stride in key))
    fn = ca.Function(name or f"tick_at_{k}", [Sp, Pp, Wp],
                     _Tick(lay, Sp, Pp, Wp).build(key, log, stop))
    return fn.expand() if lay.inline() else fn
