"""`linearize`: the exact linear model of a diagram between chosen signals at an operating
point, as a python-control ``StateSpace`` (docs/linear.md).

Which model you get depends on the part of the diagram between the inputs and the outputs
(`signals.part_between`):

- every block of the part continuous: the continuous model ``dδx/dt = A δx + B δu``,
  ``δy = C δx + D δu``, the Jacobians of the blocks' derivatives and outputs at ``at``;
- a discrete block in the part: the discrete model of what the simulator computes over the
  part's hyperperiod H (the least common multiple of its periods) from ``at.t``: the exact
  Jacobian of that map, RK4 base ticks of the continuous blocks included. Single-rate and
  no continuous state: one period, ``dt`` = that period. Multirate or hybrid: the lifted
  model, whose inputs and outputs are the chosen signals at each base tick j of H where
  their blocks fire (named ``"name@j"``), ``dt`` = H.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence
from fractions import Fraction
from math import gcd, lcm
from typing import Any

import casadi as ca
import control as ct
import numpy as np

from ..diagram import Diagram
from ..flat import LeafPort
from ..schedule import base_tick
from .evaluate import Equations, block_functions
from .signals import (
    LinearizationError,
    OperatingPoint,
    Signal,
    element_names,
    entry_blocks,
    graph,
    part_between,
    reach,
    resolve,
    source_blocks,
)
from .snapshots import open_inputs, operating_point

__all__ = ["linearize", "prepare"]


def prepare(diagram: Diagram, inputs: Sequence[str], outputs: Sequence[str],
            numeric: bool | Collection[str], every: bool = False
            ) -> tuple[Any, list[Signal], list[Signal], set[str], Equations]:
    """Resolve the signals, flatten, choose the part and build the equations of the blocks
    the outputs and the part need (``every``: of all blocks)."""
    if not isinstance(diagram, Diagram):
        raise LinearizationError(f"linearize: expected a Diagram, got {type(diagram).__name__}")
    ins = [resolve(diagram, n, "input") for n in inputs]
    outs = [resolve(diagram, n, "output") for n in outputs]
    if not outs and not every:
        raise LinearizationError(f"linearize({diagram.name!r}): give at least one output")
    flat = diagram.flatten(open_inputs=tuple(lp for s in ins for lp in s.reads))
    for s in outs:
        for lp in s.reads:
            if lp not in flat.drivers and not any(lp in i.reads for i in ins):
                raise LinearizationError(f"linearize({diagram.name!r}): output {s.name!r} "
                                         "reads an input nothing drives")
    part = part_between(flat, ins, outs) if ins else set()
    needed = set(flat.blocks) if every else reach(
        set().union(part, *(source_blocks(flat, s) for s in outs)), graph(flat)[1])
    eqs = Equations(flat, block_functions(flat, needed, numeric))
    return flat, ins, outs, part, eqs


def linearize(diagram: Diagram, at: Any = None, inputs: Sequence[str] = (),
              outputs: Sequence[str] = (), *, numeric: bool | Collection[str] = False,
              dt: Any = None) -> ct.StateSpace:
    """The linear model of ``diagram`` from ``inputs`` to ``outputs`` at ``at``.

    Parameters
    ----------
    diagram : Diagram
    at : OperatingPoint, snapshot or None
        The operating point (`OperatingPoint`), or a snapshot of a run
        (`diagrams.linear.snapshots.operating_point` says which); None: t = 0, initial states.
    inputs, outputs : sequence of str
        Port names (`diagrams.linear.signals`: where a perturbation enters, what is read).
    numeric : bool or collection of str
        Blocks without a symbolic form that may be differentiated by central finite
        differences (True: all); by default such a block is refused by name.
    dt : float, optional
        The base tick of a diagram with continuous states only in a discrete part (as
        ``Simulator(dt=)``).

    Returns
    -------
    control.StateSpace
        Named states (``"block[i]"``), inputs and outputs (``"port[i]"``, ``"@j"`` for the
        lifted copies); ``dt`` 0 (continuous) or the model's period in seconds.

    Raises
    ------
    LinearizationError
        Unknown signals, a block without symbolic form (named), an operating point that does
        not fit (a state of the wrong size, a time between the discrete blocks' firings).
    """
    flat, ins, outs, part, eqs = prepare(diagram, inputs, outputs, numeric)
    op = open_inputs(operating_point(at, flat, eqs, diagram), ins, diagram.name)
    stateful = [b for b in eqs.order if op.states.get(b) is not None]
    xs = [b for b in stateful if b in part]
    discrete = sorted(b for b in part if not flat.blocks[b].is_continuous)
    X = {b: ca.MX.sym(f"x_{i}", op.states[b].size) for i, b in enumerate(xs)}
    Xall = {b: X.get(b, ca.DM(op.states[b])) for b in stateful}
    states = [(element_names(b, op.states[b].size), X[b], op.states[b]) for b in xs]
    if not discrete:
        Us, ys, nxt, period, in_names, out_names = _continuous(eqs, op, ins, outs, Xall)
        nexts = [nxt[b] for b in xs]
    else:
        base = base_tick(flat, dt, diagram.name)
        Us, ys, nxt, period, in_names, out_names, held = _discrete(
            eqs, op, ins, outs, Xall, discrete, base, part)
        nexts = [nxt[b] for b in xs] + [h[3] for h in held]
        states += [h[:3] for h in held]
    xv = ca.vertcat(*[sym for _, sym, _ in states]) if states else ca.MX(0, 1)
    uv = ca.vertcat(*Us) if Us else ca.MX(0, 1)
    f = ca.vertcat(*nexts) if nexts else ca.MX(0, 1)
    y = ca.vertcat(*ys)
    fn = ca.Function("lin", [xv, uv], [ca.jacobian(f, xv), ca.jacobian(f, uv),
                                      ca.jacobian(y, xv), ca.jacobian(y, uv)])
    x0 = np.concatenate([v for _, _, v in states]) if states else np.zeros(0)
    A, B, C, D = (np.array(m.full(), float) for m in fn(x0, np.zeros(uv.numel())))
    for m, what in ((A, "A"), (B, "B"), (C, "C"), (D, "D")):
        if not np.isfinite(m).all():
            raise LinearizationError(f"linearize({diagram.name!r}): the {what} matrix is not "
                                     "finite at this operating point")
    names = [n for labels, _, _ in states for n in labels]
    return ct.ss(A, B, C, D, period, states=names or None, inputs=in_names or None,
                 outputs=out_names, name=diagram.name)


def _values(eqs: Equations, op: OperatingPoint, ins: list[Signal], U: dict[str, Any]
            ) -> tuple[dict[LeafPort, Any], dict[LeafPort, Any]]:
    """``inject`` (output perturbations) and ``feed`` (input-port perturbations and open
    inputs' operating values) from the symbols ``U`` of one tick (``None``: none there)."""
    inject: dict[LeafPort, Any] = {}
    feed: dict[LeafPort, Any] = {}
    for s in ins:
        du = U.get(s.name)
        if s.kind == "output":
            if du is not None:
                inject[s.leaf] = du
            continue
        for lp in s.reads:
            base = ca.DM(op.inputs[s.name]) if lp not in eqs.flat.drivers else None
            v = base if du is None else (du if base is None else base + du)
            if v is not None:
                feed[lp] = v
    return inject, feed


def _read(eqs: Equations, s: Signal, vals: dict[LeafPort, Any], inject: dict, feed: dict
          ) -> Any:
    if s.kind == "output":
        v = vals[s.leaf]
        return v + inject[s.leaf] if s.leaf in inject else v
    return eqs.read(vals, s.reads[0], inject, feed, s.size)


def _continuous(eqs: Equations, op: OperatingPoint, ins: list[Signal], outs: list[Signal],
                X: dict[str, Any]) -> tuple:
    U = {s.name: ca.MX.sym(f"u_{i}", s.size) for i, s in enumerate(ins)}
    inject, feed = _values(eqs, op, ins, U)
    vals = eqs.outputs(op.t, X, set(eqs.order), {}, inject, feed)
    nxt = eqs.derivatives(op.t, X, vals, inject, feed)
    ys = [_read(eqs, s, vals, inject, feed) for s in outs]
    return (list(U.values()), ys, nxt, 0,
            [n for s in ins for n in element_names(s.name, s.size)],
            [n for s in outs for n in element_names(s.name, s.size)])


def _stride(block: Any, base: Fraction) -> int:
    return 1 if block.is_continuous else int(Fraction(block.period) / base)


def _discrete(eqs: Equations, op: OperatingPoint, ins: list[Signal], outs: list[Signal],
              X: dict[str, Any], discrete: list[str], base: Fraction, part: set[str]
              ) -> tuple:
    flat = eqs.flat
    periods = [Fraction(flat.blocks[b].period) for b in discrete]
    hyper = Fraction(lcm(*[p.numerator for p in periods]), gcd(*[p.denominator for p in periods]))
    n_ticks = int(hyper / base)
    k0 = round(op.t / float(base))
    if abs(k0 * float(base) - op.t) > 1e-9 * max(1.0, abs(op.t)):
        raise LinearizationError(f"linearize: t = {op.t!r} s is not on the base tick "
                                 f"{float(base):g} s")
    strides = {b: _stride(flat.blocks[b], base) for b in eqs.order}
    held, held_states = _held_at_start(eqs, op, [b for b in eqs.order if k0 % strides[b]],
                                       part)

    def fires(blocks: set[str], j: int) -> bool:
        return any((k0 + j) % strides[b] == 0 for b in blocks if b in strides)

    in_ticks = {s.name: [j for j in range(n_ticks) if fires(entry_blocks(flat, s), j)] or [0]
                for s in ins}
    out_ticks = {s.name: [j for j in range(n_ticks) if fires(source_blocks(flat, s), j)]
                 for s in outs}
    Us, in_names, ys, cols = [], [], {}, {s.name: [] for s in outs}
    h = float(base)
    for j in range(n_ticks):
        t = float((k0 + j) * base)
        U = {}
        for s in ins:
            if j in in_ticks[s.name]:
                U[s.name] = ca.MX.sym(f"u_{s.name}_{j}", s.size)
                Us.append(U[s.name])
                in_names += _names(s, j, len(in_ticks[s.name]))
        inject, feed = _values(eqs, op, ins, U)
        due = {b for b in eqs.order if (k0 + j) % strides[b] == 0}
        vals = eqs.outputs(t, X, due, held, inject, feed)
        for s in outs:
            if j in out_ticks[s.name]:
                cols[s.name].append(_read(eqs, s, vals, inject, feed))
        new = eqs.updates(t, X, due, vals, inject, feed)
        new.update(eqs.rk4(t, h, X, vals, inject, feed))
        X = {**X, **new}
        held = {lp: v for lp, v in vals.items() if not flat.blocks[lp.block].is_continuous}
    out_names = []
    for s in outs:
        ys[s.name] = cols[s.name]
        for j in out_ticks[s.name]:
            out_names += _names(s, j, len(out_ticks[s.name]))
    for entry in held_states:
        entry.append(held[entry.pop()])  # the value held at the end of the window
    return (Us, [y for s in outs for y in ys[s.name]], X, float(hyper), in_names, out_names,
            held_states)


def _held_at_start(eqs: Equations, op: OperatingPoint, late: list[str], part: set[str]
                   ) -> tuple[dict[LeafPort, Any], list[list[Any]]]:
    """The held outputs of the discrete blocks that do not fire at the window's first tick
    (``late``), from ``op.outputs``: numbers outside the part, states of the model in it
    (``[labels, symbol, value, port]``, the port replaced by its next value later).

    Raises
    ------
    LinearizationError
        A late block's held output that the operating point does not give.
    """
    held: dict[LeafPort, Any] = {}
    states: list[list[Any]] = []
    for b in late:
        block = eqs.flat.blocks[b]
        for p in block.outputs:
            lp = LeafPort(b, p.name)
            if str(lp) not in op.outputs:
                raise LinearizationError(
                    f"linearize: at t = {op.t:g} s block {b!r} (period {float(block.period):g} "
                    f"s) is between firings and its held output {str(lp)!r} is not in the "
                    "operating point (OperatingPoint.outputs, or linearise from a snapshot); "
                    "or choose a time where every discrete block fires")
            value = np.asarray(op.outputs[str(lp)], float).ravel()
            if value.size != eqs.size[lp] or not np.isfinite(value).all():
                raise LinearizationError(f"linearize: the held output {str(lp)!r} must be "
                                         f"{eqs.size[lp]} finite values, got {value.tolist()}")
            if b in part:
                held[lp] = ca.MX.sym(f"h_{len(states)}", value.size)
                states.append([[f"{n}:held" for n in element_names(str(lp), value.size)],
                               held[lp], value, lp])
            else:
                held[lp] = ca.DM(value)
    return held, states


def _names(s: Signal, j: int, copies: int) -> list[str]:
    names = element_names(s.name, s.size)
    return names if copies == 1 else [f"{n}@{j}" for n in names]
