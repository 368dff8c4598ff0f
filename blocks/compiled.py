"""Cheap calls of compiled CasADi Functions from a hot loop.

Calling a ``casadi.Function`` with NumPy arguments spends almost all its time converting the
arguments. `CompiledFunction` binds preallocated NumPy buffers to the function once
(``Function.buffer()``), so a call is: copy the inputs into the bound arrays, trigger, read
the bound output arrays (docs/performance.md, "Costs of the building blocks"). Outputs are
densified so that every result is a full array (matrices are column-major views, as CasADi
stores them).

Large functions (the robot's dynamics: thousands of SX instructions) are also compiled to
machine code: CasADi generates their C, the system C compiler builds a shared library once, and
``casadi.external`` loads it. The library is cached on disk under ``$SMCOSIM_CACHE`` or
``~/.cache/smcosim``, keyed by a hash of the function, the CasADi version, the compiler and its
flags (`jit_key`), and verified against a checksum sidecar before loading (`blocks.cache`).
CasADi's own SX virtual machine interprets instructions one by one; the compiled code is
faster (docs/performance.md gives how much). ``SMCOSIM_CFLAGS``
adds compiler flags after `CFLAGS` (e.g. ``"-O1 -ffp-contract=off"``; part of the key, so
such a build has cache entries of its own: `compiler_flags`). Set ``SMCOSIM_JIT=0``
to stay with the interpreter; if a function does not compile, a `RuntimeWarning` says so and
the interpreter is used for that function (the next one is tried again).
"""

from __future__ import annotations

import os
import shlex
import shutil
import subprocess
import tempfile
import warnings
from collections.abc import Sequence
from pathlib import Path

import casadi as ca
import numpy as np

from .cache import CacheEntryWarning, discard, fetch, key_of, verify
from .csplit import compile_parallel

__all__ = ["CompiledFunction", "c_compiler", "cache_dir", "compile_jobs", "compiler_flags",
           "is_cached", "jit_compile", "jit_key", "serialized"]

#: Functions with at least this many SX instructions are compiled to machine code.
JIT_MIN_INSTRUCTIONS = 300
#: Flags handed to the C compiler (part of every cache key).
CFLAGS = ("-O2", "-fPIC", "-shared")
#: A generated C file is split into one unit per this many bytes (at most one per core).
SPLIT_BYTES = 200_000
_jit_memo: dict[str, ca.Function] = {}
_jit_failed: dict[str, str] = {}  # key -> why this function's compilation failed
_cc_versions: dict[str, str] = {}
_serial_memo: dict[int, tuple[ca.Function, str]] = {}  # id -> (the function, held; its text)


def compiler_flags() -> tuple[str, ...]:
    """`CFLAGS` followed by the words of ``$SMCOSIM_CFLAGS`` (later flags win, e.g. ``-O1``)."""
    return (*CFLAGS, *shlex.split(os.environ.get("SMCOSIM_CFLAGS", "")))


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


def c_compiler() -> tuple[str, str]:
    """The C compiler (``$CC``, else ``cc`` or ``gcc`` on PATH) and its ``--version`` text.

    Raises
    ------
    OSError
        When there is none, or it does not run.
    """
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        raise OSError("no C compiler: set CC or put cc/gcc on PATH")
    if cc not in _cc_versions:
        try:
            done = subprocess.run([cc, "--version"], capture_output=True, timeout=30)
        except (OSError, subprocess.SubprocessError) as exc:
            raise OSError(f"C compiler {cc!r} does not run: {exc}") from exc
        if done.returncode != 0:
            raise OSError(f"C compiler {cc!r}: '--version' exited with {done.returncode}")
        _cc_versions[cc] = done.stdout.decode(errors="replace")
    return cc, _cc_versions[cc]


def compile_jobs() -> int:
    """How many processes one build (or `diagrams.forked.run_forked`) may run:
    ``SMCOSIM_JOBS``, else the cores this process may use.

    Raises
    ------
    ValueError
        For an ``SMCOSIM_JOBS`` that is not a whole number >= 1.
    """
    env = os.environ.get("SMCOSIM_JOBS")
    if env:
        if not env.isdigit() or int(env) < 1:
            raise ValueError(f"SMCOSIM_JOBS must be a whole number of processes >= 1, got "
                             f"{env!r}")
        return int(env)
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:
        return max(1, os.cpu_count() or 1)


def is_cached(fn: ca.Function) -> bool:
    """True when ``fn``'s compiled library is in the cache and verifies (no C to compile);
    False also when there is no C compiler."""
    try:
        cc, cc_version = c_compiler()
    except OSError:
        return False
    key = jit_key(fn, cc, cc_version)
    return key in _jit_memo or verify(cache_dir() / f"smc_{key}.so") is None


def serialized(fn: ca.Function) -> str:
    """``fn.serialize()``, remembered for the last few functions: a fused diagram's chunk is
    serialized for its memo, `is_cached` and `jit_compile` (0.2-0.6 s each on Section 7)."""
    hit = _serial_memo.get(id(fn))
    if hit is not None and hit[0] is fn:
        return hit[1]
    text = fn.serialize()
    if len(_serial_memo) >= 8:
        _serial_memo.clear()
    _serial_memo[id(fn)] = (fn, text)  # holding fn keeps its id from being reused
    return text


def jit_key(fn: ca.Function, cc: str, cc_version: str) -> str:
    """Cache key of ``fn`` compiled by ``cc``: hashes the serialized function, the CasADi
    version, the compiler's path and version text, and the flags (`compiler_flags`)."""
    return key_of(serialized(fn), ca.__version__, cc, cc_version, " ".join(compiler_flags()))


def _build_shared_library(fn: ca.Function, name: str, cc: str, part: Path) -> None:
    """Generate C for ``fn`` (renamed ``name``) and compile it into the file ``part``."""
    with tempfile.TemporaryDirectory() as tmp:
        sym = fn.sx_in() if fn.is_a("SXFunction") else fn.mx_in()  # a renamed copy
        fcopy = ca.Function(name, sym, fn.call(sym), fn.name_in(), fn.name_out())
        cg = ca.CodeGenerator(f"{name}.c", {"with_header": False})
        cg.add(fcopy)
        cg.generate(tmp + os.sep)
        c_file = Path(tmp) / f"{name}.c"
        # a large file (a fused diagram) is compiled as several units at once, one per core
        parts = min(compile_jobs(), 1 + c_file.stat().st_size // SPLIT_BYTES)
        compile_parallel(c_file, part, cc, [f for f in compiler_flags() if f != "-shared"],
                         parts)


def _load(fn: ca.Function, key: str, cc: str, cc_version: str) -> ca.Function:
    """The verified (or freshly built) shared library of ``fn`` loaded with casadi.external."""
    name = f"smc_{key}"
    so = cache_dir() / f"{name}.so"
    meta = {"function": fn.name(), "casadi": ca.__version__, "cc": cc,
            "cc_version": cc_version.splitlines()[0] if cc_version else "",
            "cflags": list(compiler_flags())}
    what = f"compiled function {fn.name()!r}"
    fetch(so, lambda part: _build_shared_library(fn, name, cc, part), meta, what)
    try:
        return ca.external(name, str(so))
    except RuntimeError as exc:  # verified yet unloadable: rebuild once
        warnings.warn(f"{what}: cache entry {so} does not load ({str(exc)[:120]}); removed "
                      f"and rebuilt", CacheEntryWarning, stacklevel=4)
        discard(so)
        fetch(so, lambda part: _build_shared_library(fn, name, cc, part), meta, what)
        return ca.external(name, str(so))


def jit_compile(fn: ca.Function) -> ca.Function:
    """Return ``fn`` compiled to a shared library (cached), or ``fn`` itself if that fails.

    The library is cached on disk (`cache_dir`) under a key over everything it depends on
    (`jit_key`) and verified before it is loaded (`blocks.cache.fetch`): a damaged entry is
    removed and rebuilt with a `blocks.cache.CacheEntryWarning`. A failed compilation warns
    (`RuntimeWarning` naming the function) and returns the interpreted ``fn``; it does not
    stop later functions from being compiled.

    Parameters
    ----------
    fn : casadi.Function
        Any CasADi function.

    Returns
    -------
    casadi.Function
        An external function with the same inputs and outputs, evaluated by machine code.
    """
    if fn.is_a("External"):
        return fn
    try:
        cc, cc_version = c_compiler()
    except OSError as exc:
        _warn_interpreted(fn, exc)
        return fn
    key = jit_key(fn, cc, cc_version)
    if key in _jit_memo:
        return _jit_memo[key]
    if key in _jit_failed:  # this very function failed already: the same warning once
        return fn
    try:
        _jit_memo[key] = ext = _load(fn, key, cc, cc_version)
    except (OSError, subprocess.CalledProcessError, RuntimeError) as exc:
        _jit_failed[key] = str(exc)
        _warn_interpreted(fn, exc)
        return fn
    return ext


def _warn_interpreted(fn: ca.Function, exc: BaseException) -> None:
    detail = (getattr(exc, "stderr", b"") or b"").decode(errors="replace").strip()[:300]
    warnings.warn(
        f"could not compile CasADi function {fn.name()!r} to machine code ({exc}"
        f"{': ' + detail if detail else ''}); using CasADi's interpreter for it",
        RuntimeWarning, stacklevel=4,
    )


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
        self.source = fn  # what a call with CasADi symbols expands (the compiled mode)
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
        """Evaluate; returns the bound output array(s) (one, or a tuple).

        Called with CasADi symbols (SX/MX) it returns the function's expressions instead, so a
        block calling a `CompiledFunction` traces for the compiled mode.
        """
        sym = next((type(a) for a in args if isinstance(a, (ca.SX, ca.MX))), None)
        if sym is not None:
            out = self.source.call([a if isinstance(a, sym) else sym(ca.DM(np.asarray(a, float)))
                                    for a in args])
            return out[0] if self._single else tuple(out)
        for dst, src in zip(self.args, args, strict=True):
            dst[...] = src
        self._trigger()
        return self.res[0] if self._single else tuple(self.res)

    def trigger(self) -> None:
        """Evaluate with whatever is in `args` now."""
        self._trigger()

    def __repr__(self) -> str:
        return f"<CompiledFunction {self.name} {self.fn.n_in()} in, {self.fn.n_out()} out>"
