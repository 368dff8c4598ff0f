"""A CasADi function of one sample evaluated at every row of a matrix, cheaply.

The analysis of a run evaluates a few functions of q (the tracked point, its Jacobian, the
constraints' σ) at each of its ~20000 base ticks. ``fn.map(N)`` builds a new mapped
function for every run length and converts CasADi matrices to NumPy: on a compiled run that
costs about as much as the simulation. `map_rows` gives the very same numbers with one
mapped function of a fixed chunk of samples per process (evaluated by CasADi's virtual
machine, as ``fn.map`` does, through NumPy buffers).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from blocks.compiled import CompiledFunction

__all__ = ["map_rows", "CHUNK"]

#: Samples per call of the mapped function.
CHUNK = 2048

_mapped: dict[str, tuple[CompiledFunction, list[tuple[int, int]]]] = {}


def _chunk_function(fn: ca.Function) -> tuple[CompiledFunction, list[tuple[int, int]]]:
    """``fn`` with each output flattened (column-major), mapped over `CHUNK` samples; the
    outputs' shapes. Memoised by the function's serialisation."""
    key = fn.serialize()
    if key not in _mapped:
        x = [ca.SX.sym(fn.name_in(i), fn.sparsity_in(i)) for i in range(fn.n_in())]
        outs = [ca.vec(ca.densify(o)) for o in fn.call(x)]
        flat = ca.Function(f"{fn.name()}_rows", x, outs)
        shapes = [(fn.size1_out(i), fn.size2_out(i)) for i in range(fn.n_out())]
        _mapped[key] = (CompiledFunction(flat.map(CHUNK), jit=False), shapes)
    return _mapped[key]


def map_rows(fn: ca.Function, X: np.ndarray) -> list[np.ndarray]:
    """``[np.array(v) for v in fn.map(len(X))(X.T)]`` (the same numbers and shapes) for a
    function ``fn`` of one column input: output ``i`` of shape (r, c) comes as (r, c N), the
    samples side by side.

    Parameters
    ----------
    fn : casadi.Function
        One input (a column of ``X.shape[1]``), any dense outputs.
    X : ndarray (N, n)
        One sample per row.
    """
    X = np.asarray(X, dtype=float)
    n_rows = len(X)
    cf, shapes = _chunk_function(fn)
    flat = [np.empty((r * c, n_rows)) for r, c in shapes]
    block = np.empty((CHUNK, X.shape[1]))
    for a in range(0, n_rows, CHUNK):
        b = min(n_rows, a + CHUNK)
        block[: b - a] = X[a:b]
        block[b - a:] = X[b - 1]  # padding, discarded
        cf.args[0][:] = block.ravel()  # column k of the input is row k of the block
        cf.trigger()
        for out, res in zip(flat, cf.res, strict=True):
            out[:, a:b] = res.reshape(out.shape[0], CHUNK, order="F")[:, : b - a]
    return [o.reshape(c, r, n_rows).transpose(1, 2, 0).reshape(r, n_rows * c)
            for o, (r, c) in zip(flat, shapes, strict=True)]
