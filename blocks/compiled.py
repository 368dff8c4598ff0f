"""Cheap calls of compiled CasADi Functions from a hot loop.

Calling a ``casadi.Function`` with NumPy arguments costs 30-100 µs, almost all of it
argument conversion. `CompiledFunction` binds preallocated NumPy buffers to the function once
(``Function.buffer()``), so a call is: copy the inputs into the bound arrays, trigger
(~0.3 µs), read the bound output arrays. Outputs are densified so that every result is a full
array (matrices are column-major views, as CasADi stores them).
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca
import numpy as np

__all__ = ["CompiledFunction"]


class CompiledFunction:
    """A casadi Function with bound NumPy input and output buffers.

    Parameters
    ----------
    fn : casadi.Function
        The function. Sparse outputs are densified.

    Attributes
    ----------
    args : list of ndarray
        One flat float64 array per input; write into them (``f.args[0][:] = q``) or use
        `__call__`.
    res : list of ndarray
        One array per output, shaped as the output (a column vector becomes 1-D, a matrix
        2-D); overwritten by each call, so copy what you keep.

    Examples
    --------
    >>> x = ca.SX.sym("x", 2)
    >>> f = CompiledFunction(ca.Function("f", [x], [x * 2, ca.jacobian(x * 2, x)]))
    >>> y, jac = f(np.array([1.0, 2.0]))
    >>> y.tolist(), jac.tolist()
    ([2.0, 4.0], [[2.0, 0.0], [0.0, 2.0]])
    """

    def __init__(self, fn: ca.Function) -> None:
        if any(not fn.sparsity_out(i).is_dense() for i in range(fn.n_out())):
            ins = fn.mx_in()
            outs = [ca.densify(o) for o in fn.call(ins)]
            fn = ca.Function(fn.name(), ins, outs, fn.name_in(), fn.name_out())
        self.fn = fn
        self.name = fn.name()
        self._buf, self._trigger = fn.buffer()
        self.args: list[np.ndarray] = []
        for i in range(fn.n_in()):
            a = np.zeros(fn.nnz_in(i))
            self._buf.set_arg(i, memoryview(a))
            self.args.append(a)
        self._flat_res: list[np.ndarray] = []
        self.res: list[np.ndarray] = []
        for i in range(fn.n_out()):
            r = np.zeros(fn.nnz_out(i))
            self._buf.set_res(i, memoryview(r))
            self._flat_res.append(r)
            rows, cols = fn.size1_out(i), fn.size2_out(i)
            self.res.append(r if cols == 1 else r.reshape((rows, cols), order="F"))
        self._single = fn.n_out() == 1

    def __call__(self, *args: Sequence[float] | np.ndarray | float):
        """Evaluate; returns the bound output array(s) (one, or a tuple)."""
        for dst, src in zip(self.args, args, strict=True):
            dst[:] = src
        self._trigger()
        return self.res[0] if self._single else tuple(self.res)

    def trigger(self) -> None:
        """Evaluate with whatever is in `args` now."""
        self._trigger()

    def __repr__(self) -> str:
        return f"<CompiledFunction {self.name} {self.fn.n_in()} in, {self.fn.n_out()} out>"
