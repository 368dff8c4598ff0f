"""Helpers for the symbolic (CasADi) form of blocks, and the check that a block traces.

A block gives its equations as CasADi expressions through ``symbolic_output``,
``symbolic_update`` and ``symbolic_derivative`` (see `blocks.core.Block` and
docs/compiled.md). This module holds what those methods share: turning a result into a
column of a declared size (`column`), calling a user's callable with CasADi symbols
(`traced`), and `check_traceable`, which builds a block's symbolic functions once so that a
block writer (or a test) sees at once whether, and where, a block fails to trace.
"""

from __future__ import annotations

import contextlib
import inspect
import warnings
from collections import namedtuple
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import casadi as ca
import numpy as np

from . import named
from .core import Block, NotTraceableError, ParameterError
from .named import shaped_port

__all__ = ["column", "traced", "check_traceable", "SYMBOLIC_TYPES", "tunable_shape",
           "tunable_value", "tunable_symbols", "has_stream", "parameter_tuple", "takes_parameters",
           "only_where"]

#: CasADi symbolic types a symbolic method may receive.
SYMBOLIC_TYPES = (ca.SX, ca.MX)


def column(value: Any, n: int, what: str) -> Any:
    """Return ``value`` (CasADi expression, number, array or list of them) as an (n, 1) column.

    Raises
    ------
    NotTraceableError
        If the value is not a CasADi-expressible value of ``n`` elements; ``what`` (block and
        port) is named.
    """
    if isinstance(value, (list, tuple)):
        value = ca.vertcat(*value) if value else ca.DM.zeros(0, 1)
    elif isinstance(value, np.ndarray):
        if value.dtype == object:
            value = ca.vertcat(*value.ravel().tolist())
        else:
            value = ca.DM(value.reshape(-1))
    elif isinstance(value, (int, float, np.floating, np.integer)):
        value = ca.DM(float(value))
    if not isinstance(value, (ca.SX, ca.MX, ca.DM)):
        raise NotTraceableError(f"{what}: got {type(value).__name__}, not a CasADi expression")
    if value.numel() != n:
        raise NotTraceableError(f"{what}: symbolic value has {value.numel()} elements, "
                                f"the port declares {n}")
    if value.shape != (n, 1):
        value = ca.reshape(value.T if value.shape[0] > 1 and value.shape[1] > 1 else value, n, 1)
    return value


def only_where(cond: Any, fn: ca.Function, args: Sequence[Any], idle: Sequence[float]
               ) -> list[Any]:
    """``fn(*args)`` where ``cond`` (a symbolic 0/1 scalar) holds, else the constants ``idle``.

    With MX arguments the branch not taken is not evaluated: the compiled code calls ``fn``
    only when ``cond`` holds (a CasADi ``Function.conditional``, one C ``if``), so a block
    traced with MX symbols (``symbolic_branches = True``, `check_traceable`) can skip costly
    work at the ticks that do not need it (the u+ bounds of a switching law when no constraint
    is active). With SX arguments both branches are evaluated and selected by ``if_else``.
    ``fn``'s outputs are scalars, one per ``idle`` value. Name ``fn`` ``*_rare`` to have its C
    compiled at ``-O1`` (`blocks.csplit`: half the compile time of long straight-line code),
    and the functions only it calls at ``-O0``.
    """
    if isinstance(cond, ca.MX):
        sym = [ca.SX.sym(f"i{i}", a.sparsity()) for i, a in enumerate(args)]
        rest = ca.Function(f"{fn.name()}_idle", sym, [ca.DM(float(v)) for v in idle])
        return ca.Function.conditional(f"{fn.name()}_where", [rest], fn).call([cond, *args])
    return [ca.if_else(cond, y, float(v)) for y, v in zip(fn.call(list(args)), idle,
                                                           strict=True)]


def traced(block: Block, what: str, fn: Callable[..., Any], *args: Any) -> Any:
    """Call a user's callable ``fn(*args)`` with CasADi symbols, naming ``block`` on failure.

    NumPy functions applied to CasADi symbols (``np.sin``) work; CasADi's notice about that
    legacy behaviour is silenced here only.

    Raises
    ------
    NotTraceableError
        If ``fn`` fails on symbols (a Python ``if`` on a symbol, a NumPy-only call, ...).
    """
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="(?s).*numpy function was called on a casadi",
                                category=FutureWarning)
        try:
            return fn(*args)
        except NotTraceableError:
            raise
        except Exception as exc:  # any failure on symbols means: not traceable
            raise NotTraceableError(
                f"block {block.name!r} ({type(block).__name__}): its {what} does not trace "
                f"with CasADi symbols ({type(exc).__name__}: {exc}); the compiled mode needs "
                "CasADi-expressible code (ca.if_else for branches, ca.sin or np.sin, ...)"
            ) from exc


def _refuse_nan_constants(block: Block, what: str, fn: ca.Function) -> None:
    """A NaN constant in a traced graph means a symbol went through ``float()`` (``math.sin``
    returns NaN for a CasADi symbol): refuse it rather than compile a NaN. An MX function
    (`symbolic_branches`) is checked through its expansion, its called functions with it."""
    if not fn.is_a("SXFunction"):
        fn = fn.expand()
    for i in range(fn.n_instructions()):
        if fn.instruction_id(i) == ca.OP_CONST and np.isnan(fn.instruction_constant(i)):
            raise NotTraceableError(
                f"block {block.name!r} ({type(block).__name__}): its symbolic {what} contains "
                "a NaN constant: a CasADi symbol was converted to a float (math.sin, float(), "
                "...); use NumPy or CasADi functions (np.sin, ca.sin)"
            )


def has_stream(block: Block) -> bool:
    """True when ``block`` draws values once per firing (sensor noise) that the compiled mode
    feeds it: it defines ``symbolic_stream(count) -> ndarray (count, m)``, the values of its
    first ``count`` firings, the very numbers its numeric methods use. The compiled mode
    draws them at the start of each run and, while tracing, sets ``block.stream_value`` to a
    symbol of one firing's ``m`` values, which its symbolic methods read
    (docs/compiled.md, "Streams")."""
    return callable(getattr(block, "symbolic_stream", None))


def tunable_shape(block: Block, attr: str) -> tuple[int, ...]:
    """The shape of the tunable attribute ``attr`` of ``block`` (``()`` for a float).

    Raises
    ------
    ParameterError
        Naming the block and the attribute, when ``attr`` is not in the class's `tunable`
        declaration or its value is not a float or a float array.
    """
    declared = type(block).tunable
    if attr not in declared:
        raise ParameterError(
            f"block {block.name!r} ({type(block).__name__}): attribute {attr!r} is not tunable; "
            f"its class declares tunable = {declared!r}")
    value = getattr(block, attr, None)
    if isinstance(value, (float, int, np.floating, np.integer)) and not isinstance(
            value, (bool, np.bool_)):
        return ()
    if isinstance(value, np.ndarray) and value.dtype.kind in "fi" and value.ndim <= 2:
        return tuple(int(d) for d in value.shape)
    raise ParameterError(
        f"block {block.name!r} ({type(block).__name__}): tunable attribute {attr!r} must be a "
        f"float or a 1-D/2-D float array, got {type(value).__name__}")


def tunable_value(block: Block, attr: str, shape: tuple[int, ...]) -> np.ndarray:
    """The current value of a tunable attribute, flat (row by row), checked finite and of the
    ``shape`` it was traced with (`ParameterError` naming the block and attribute)."""
    value = np.asarray(getattr(block, attr), dtype=float)
    if value.shape != shape:
        raise ParameterError(
            f"block {block.name!r}: tunable attribute {attr!r} was compiled with shape "
            f"{shape}, now has shape {value.shape}; a change of size needs a new "
            "CompiledSimulator")
    if not np.isfinite(value).all():
        raise ParameterError(f"block {block.name!r}: tunable attribute {attr!r} is not "
                             f"finite: {value.tolist()!r}")
    return value.ravel()


@contextlib.contextmanager
def tunable_symbols(block: Block, attrs: Sequence[str], p: Any) -> Iterator[None]:
    """Within the block, ``self.<attr>`` is a slice of the symbol ``p`` (the attributes'
    values flattened row by row, in the order of ``attrs``); the values are restored after."""
    saved = {a: getattr(block, a) for a in attrs}
    at = 0
    try:
        for a in attrs:
            shape = tunable_shape(block, a)
            n = int(np.prod(shape))
            piece = p[at:at + n]
            if len(shape) == 2:
                piece = ca.reshape(piece, shape[1], shape[0]).T
            setattr(block, a, piece)
            at += n
        yield
    finally:
        for a, v in saved.items():
            setattr(block, a, v)


def _port_sizes(block: Block, ports: tuple[Any, ...]) -> list[int]:
    return [int(np.prod(block.port_shape(p))) for p in ports]


def check_traceable(block: Block, u0: list[np.ndarray] | None = None,
                    tunable: Sequence[str] = (), stream: int = 0) -> dict[str, ca.Function]:
    """Build the block's symbolic equations as CasADi Functions of ``(t, x, u1, u2, ...)``.

    ``u0``, the block's inputs at tick 0, is handed to `Block.symbolic_state_at` (a block
    whose initial state derives from them); without it `Block.symbolic_state` gives it.
    ``tunable`` names attributes of the block's `Block.tunable` declaration traced as
    symbols: each Function then takes one more input, ``tunable``, their values flattened
    row by row in that order (`tunable_symbols`). ``stream`` > 0: the block's per-firing
    values (`has_stream`) are one more input, ``stream``, of that size, seen by the
    symbolic methods as ``self.stream_value``.

    Returns
    -------
    dict
        ``"output"`` (if the block has outputs), ``"update"`` (a discrete block with a
        state) and ``"derivative"`` (a continuous block with a state).

    Raises
    ------
    NotTraceableError
        Naming the block and the method that does not trace; a block with events (zero
        crossings, time or step events) is refused as a whole.

    Examples
    --------
    >>> from blocks import Gain
    >>> f = check_traceable(Gain(2.0, n=3))["output"]
    >>> f(0.0, [], [1, 2, 3]).full().ravel().tolist()
    [2.0, 4.0, 6.0]
    """
    if block.has_events:
        raise NotTraceableError(
            f"block {block.name!r} ({type(block).__name__}) has events (zero crossings, time "
            "or step events): its state jumps at times the interpreted simulator locates "
            "between ticks (diagrams.events), which the compiled mode does not; run it in "
            "Simulator"
        )
    x0 = block.symbolic_state() if u0 is None else block.symbolic_state_at(u0)
    sizes = [int(np.prod(tunable_shape(block, a))) for a in tunable]
    S = _symbol_type(block)
    extra = [("tunable", S.sym("p", sum(sizes)))] if tunable else []
    if stream:
        extra.append(("stream", S.sym("w", stream)))
        block.stream_value = extra[-1][1]
    explicit = takes_parameters(block)
    try:
        with tunable_symbols(block, tunable, extra[0][1]) if tunable and not explicit else \
                contextlib.nullcontext():
            return _symbolic_functions(block, x0, extra, tunable if explicit else None)
    finally:
        if stream:
            del block.stream_value


def takes_parameters(block: Block) -> bool:
    """True when the block's symbolic methods take its tunable parameters as the argument
    ``p`` (`parameter_tuple`) rather than reading them off ``self``, where the compiled mode
    then sets them to symbols for the trace (the older way, `tunable_symbols`)."""
    cls = type(block)
    return bool(cls.tunable) and any(
        "p" in inspect.signature(getattr(cls, m)).parameters
        for m in ("symbolic_output", "symbolic_update", "symbolic_derivative")
        if getattr(cls, m) is not getattr(Block, m))


def parameter_tuple(block: Block, traced_attrs: Sequence[str] | None = None,
                    p: Any = None) -> Any:
    """The block's tunable parameters as a named tuple (fields: its `Block.tunable` names):
    the ``traced_attrs`` are slices of the symbol ``p`` (matrices for 2-D attributes, in
    the order of ``traced_attrs``, each flattened row by row), the others their values."""
    names = type(block).tunable
    values = {a: getattr(block, a) for a in names}
    at = 0
    for a in traced_attrs or ():
        shape = tunable_shape(block, a)
        n = int(np.prod(shape))
        values[a] = shaped_port(p[at:at + n], shape)
        at += n
    return parameter_type(type(block))(**values)


def parameter_type(cls: type) -> type:
    """The named-tuple class of a block class's tunable parameters (made once)."""
    own = cls.__dict__.get("_parameter_type")
    if own is None:
        own = namedtuple(f"{cls.__name__}Parameters", cls.tunable)
        cls._parameter_type = own
    return own


def _symbol_type(block: Block) -> type:
    """MX for a block that declares ``symbolic_branches = True``, else SX."""
    return ca.MX if getattr(block, "symbolic_branches", False) else ca.SX


def _symbolic_functions(block: Block, x0: np.ndarray | None, extra: list[tuple[str, Any]],
                        traced_attrs: Sequence[str] | None) -> dict[str, ca.Function]:
    """`check_traceable`'s Functions, the ``extra`` (name, symbol) pairs last inputs; with
    ``traced_attrs`` (not None) the methods get the parameters as ``p`` (`parameter_tuple`);
    MX symbols for a block with ``symbolic_branches`` (its branches may skip work,
    `only_where`)."""
    S = _symbol_type(block)
    t = S.sym("t")
    x = None if x0 is None else S.sym("x", x0.size)
    shapes = [block.port_shape(p) for p in block.inputs]
    us = [S.sym(f"u_{p.name}", int(np.prod(s))) for p, s in zip(block.inputs, shapes,
                                                                  strict=True)]
    args = [t, S(0, 1) if x is None else x, *us] + [sym for _, sym in extra]
    names = ["t", "state", *[f"in_{p.name}" for p in block.inputs]] + [n for n, _ in extra]
    u = named.input_type(block)(*(named.shaped_port(v, s) for v, s in zip(us, shapes,
                                                                        strict=True)))
    parts = _state_shapes(block, x0)
    xs = x if parts is None or x is None else named.unflatten_state(block.state_type, parts, x)
    p = None if traced_attrs is None else parameter_tuple(
        block, traced_attrs, extra[0][1] if traced_attrs else None)

    def call(fn: Any) -> Any:
        if p is not None and "p" in inspect.signature(fn).parameters:
            return fn(t, xs, u, p=p)
        return fn(t, xs, u)

    out: dict[str, ca.Function] = {}
    if block.outputs:
        ys = call(block.symbolic_output)
        ys = (ys,) if len(block.outputs) == 1 else tuple(ys)
        cols = [column(y, n, f"block {block.name!r} output {p.name!r}")
                for y, p, n in zip(ys, block.outputs, _port_sizes(block, block.outputs),
                                   strict=True)]
        out["output"] = ca.Function("output", args, cols, names,
                                    [p.name for p in block.outputs])
        _refuse_nan_constants(block, "output", out["output"])
    if x is not None:
        what = "derivative" if block.is_continuous else "update"
        fn = block.symbolic_derivative if block.is_continuous else block.symbolic_update
        got = call(fn)
        where = f"block {block.name!r} {what}"
        if parts is not None and isinstance(got, tuple):  # a named state, part after part
            got = ca.vertcat(*(column(v, int(np.prod(s)), f"{where} {f!r}")
                               for v, s, f in zip(got, parts, block.state_type._fields,
                                                  strict=True)))
        nxt = column(got, x0.size, where)
        out[what] = ca.Function(what, args, [nxt], names, [what])
        _refuse_nan_constants(block, what, out[what])
    return out


def _state_shapes(block: Block, x0: np.ndarray | None) -> list[tuple[int, ...]] | None:
    """The shapes of the parts of the block's named state (`blocks.named.State`), read off its
    numeric initial state, when that is one and its parts fill the symbolic state ``x0``."""
    if block.state_type is None or x0 is None:
        return None
    num = block.initial_state()
    if not isinstance(num, block.state_type):
        return None
    shapes = [np.shape(v) for v in num]
    return shapes if sum(int(np.prod(s)) for s in shapes) == x0.size else None
