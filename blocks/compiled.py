"""Cheap calls of compiled CasADi Functions from a hot loop.

Calling a ``casadi.Function`` with NumPy arguments costs 30-100 µs, almost all of it
argument conversion. `CompiledFunction` binds preallocated NumPy buffers to the function once
(``Function.buffer()``), so a call is: copy the inputs into the bound arrays, trigger
(~0.3 µs), read the bound output arrays. Outputs are densified so that every result is a full
array (matrices are column-major views, as CasADi stores them).

Large functions (the robot's dynamics: thousands of SX instructions) are also compiled to
machine code: CasADi generates their C, the system C compiler builds a shared library once
(cached on disk under ``$SMCOSIM_CACHE`` or ``~/.cache/smcosim``, keyed by a hash of the
function), and ``casadi.external`` loads it. CasADi's own SX virtual machine interprets
instructions one by one; the compiled code is about ten times faster (forward dynamics of the
PUMA-560: 6.3 µs -> 0.6 µs). Set ``SMCOSIM_JIT=0`` to stay with the interpreter; if no C
compiler works, a `RuntimeWarning` says so and the interpreter is used.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import warnings
from collections.abc import Sequence
from pathlib import Path

import casadi as ca
import numpy as np

__all__ = ["CompiledFunction", "cache_dir", "jit_compile"]

#: Functions with at least this many SX instructions are compiled to machine code.
JIT_MIN_INSTRUCTIONS = 300
_jit_memo: dict[str, ca.Function] = {}
_jit_broken: list[str] = []


def cache_dir() -> Path:
    """``$SMCOSIM_CACHE`` or ``~/.cache/smcosim``; a per-user temp folder if not writable."""
    d = Path(os.environ.get("SMCOSIM_CACHE", Path.home() / ".cache" / "smcosim"))
    try:
        d.mkdir(parents=True, exist_ok=True)
        problem = None if os.access(d, os.W_OK) else "not writable"
    except OSError as exc:
        problem = str(exc)
    if problem is None:
        return d
    fallback = Path(tempfile.gettempdir()) / f"smcosim-{os.getuid()}"
    warnings.warn(f"cache folder {d}: {problem}; compiled functions go to {fallback}",
                  RuntimeWarning, stacklevel=3)
    fallback.mkdir(parents=True, exist_ok=True)
    return fallback


def jit_compile(fn: ca.Function) -> ca.Function:
    """Return ``fn`` compiled to a shared library (cached), or ``fn`` itself if that fails.

    Parameters
    ----------
    fn : casadi.Function
        Any CasADi function.

    Returns
    -------
    casadi.Function
        An external function with the same inputs and outputs, evaluated by machine code.
    """
    if _jit_broken or fn.is_a("External"):
        return fn
    key = hashlib.sha256(fn.serialize().encode()).hexdigest()[:20]
    if key in _jit_memo:
        return _jit_memo[key]
    name = f"smc_{key}"
    so = cache_dir() / f"{name}.so"
    if not so.exists():
        cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
        try:
            if cc is None:
                raise OSError("no C compiler on PATH")
            with tempfile.TemporaryDirectory() as tmp:
                fcopy = ca.Function(name, fn.sx_in(), fn.call(fn.sx_in()), fn.name_in(),
                                    fn.name_out()) if fn.is_a("SXFunction") else fn
                cg = ca.CodeGenerator(f"{name}.c", {"with_header": False})
                cg.add(fcopy)
                cg.generate(tmp + os.sep)
                out = Path(tmp) / f"{name}.so"
                subprocess.run([cc, "-O2", "-fPIC", "-shared", str(Path(tmp) / f"{name}.c"),
                                "-o", str(out), "-lm"], check=True, capture_output=True)
                part = so.with_suffix(f".{os.getpid()}.part")
                shutil.copyfile(out, part)
                os.replace(part, so)
        except (OSError, subprocess.CalledProcessError, RuntimeError) as exc:
            detail = getattr(exc, "stderr", b"") or b""
            warnings.warn(
                f"could not compile CasADi function {fn.name()!r} to machine code ({exc}; "
                f"{detail.decode(errors='replace')[:200]}); using CasADi's interpreter",
                RuntimeWarning, stacklevel=3,
            )
            _jit_broken.append(str(exc))
            return fn
    ext = ca.external(name, str(so))
    _jit_memo[key] = ext
    return ext


class CompiledFunction:
    """A casadi Function with bound NumPy input and output buffers.

    Parameters
    ----------
    fn : casadi.Function
        The function. Sparse outputs are densified.
    jit : bool, optional
        Compile to machine code (`jit_compile`); by default when the function has at least
        `JIT_MIN_INSTRUCTIONS` instructions and ``SMCOSIM_JIT`` is not ``0``.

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

    def __init__(self, fn: ca.Function, jit: bool | None = None) -> None:
        if any(not fn.sparsity_out(i).is_dense() for i in range(fn.n_out())) or any(
            not fn.sparsity_in(i).is_dense() for i in range(fn.n_in())
        ):
            ins = [ca.SX.sym(fn.name_in(i), fn.size1_in(i), fn.size2_in(i))
                   for i in range(fn.n_in())]
            outs = [ca.densify(o) for o in fn.call(ins)]
            fn = ca.Function(fn.name(), ins, outs, fn.name_in(), fn.name_out())
        if jit is None:
            jit = (os.environ.get("SMCOSIM_JIT", "1") != "0" and fn.is_a("SXFunction")
                   and fn.n_instructions() >= JIT_MIN_INSTRUCTIONS)
        if jit:
            fn = jit_compile(fn)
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
            dst[...] = src
        self._trigger()
        return self.res[0] if self._single else tuple(self.res)

    def trigger(self) -> None:
        """Evaluate with whatever is in `args` now."""
        self._trigger()

    def __repr__(self) -> str:
        return f"<CompiledFunction {self.name} {self.fn.n_in()} in, {self.fn.n_out()} out>"
