"""Compiling one CasADi-generated C file as several translation units, in parallel.

A fused diagram's C (`diagrams.compiled`) is one file of tens of thousands of lines: the
block functions (``static int casadi_fN(...)``), then the functions that chain them and the
exported API. The C compiler uses one core per file, so `split_c` cuts it into ``parts``
files of about equal size: each repeats the file's head (macros, sparsity patterns, the small
helpers, made ``static``) and declares every ``casadi_fN``; the block functions are spread
over the files, made non-static with hidden visibility (resolved inside the shared library,
never exported). `compile_parallel` compiles the parts at once and links them. The code of
every function is unchanged, so the library computes the same numbers as the one-file build.

Functions whose CasADi name ends in ``_rare`` (the branches of `blocks.symbolic.only_where`,
taken at few ticks: a switching law's u+ bounds, tens of thousands of lines of straight-line
code) go to units of their own, compiled with `RARE_FLAGS` (``-O1``) after the caller's
flags: it takes about half the time of ``-O2`` on that code (measured, docs/performance.md),
and no optimisation level changes a result (no ``-ffast-math``; the round-off tests build at
other levels). So do the functions whose name contains ``_chunkloop`` (`LOOP_MARK`: the
tower of unrolled loops CasADi's ``mapaccum`` builds around a fused diagram's hyperperiod,
thousands of lines that only move data between the steps and the result arrays, which gcc
takes three times as long to compile at ``-O2`` for no measured gain; the functions they
call are not moved). The functions that only the ``*_rare`` ones call (their helpers: the
pieces of the exact bound's simplex, run at a fraction of the rare ticks) go to units
compiled with `HELPER_FLAGS` (``-O0``: a third of the ``-O1`` time, and no measured cost
per tick on Section 7). The other units keep the caller's flags.

A file whose layout is not the one expected (anything but functions, comments and blank
lines between the head and the API) is not split: `split_c` returns None and the caller
compiles it whole.
"""

from __future__ import annotations

import re
import subprocess
from collections.abc import Sequence
from pathlib import Path

__all__ = ["HELPER_FLAGS", "LOOP_MARK", "RARE_FLAGS", "RARE_SUFFIX", "compile_parallel",
           "split_c", "units"]

#: CasADi functions named ``*_rare`` are compiled in a unit of their own with `RARE_FLAGS`.
RARE_SUFFIX = "_rare"
#: So are those whose name contains this (data movement only; the module docstring).
LOOP_MARK = "_chunkloop"
RARE_FLAGS = ("-O1",)
#: Flags of the units of the functions called only from ``*_rare`` ones.
HELPER_FLAGS = ("-O0",)

_FUNC = re.compile(r"^static int (casadi_f\d+)\((.*)\) \{$")
_HELPER = re.compile(r"^(casadi_real|casadi_int|void|int) casadi_\w+\(")
_HIDDEN = '__attribute__((visibility("hidden"))) int'
_NAME = re.compile(r"^/\* (\w+):\(")
_CALL = re.compile(r"\b(casadi_f\d+)\(")


def split_c(text: str, parts: int) -> list[str] | None:
    """``text`` (one CasADi-generated C file) as ``parts`` C files, or None (see module)."""
    out = units(text, parts, rare_apart=False)
    return None if out is None else [src for src, _ in out]


def units(text: str, parts: int, rare_apart: bool = True
          ) -> list[tuple[str, tuple[str, ...]]] | None:
    """``text`` as C files: ``(source, flags)`` pairs, ``flags`` the compiler flags added
    after the caller's (with ``rare_apart``, module docstring): `RARE_FLAGS` for the units of
    the ``*_rare`` and `LOOP_MARK` functions, `HELPER_FLAGS` for those of the rare ones'
    helpers (up to ``parts`` units each: the bulk of a fused diagram's code), ``()`` for the
    others, spread over ``parts - 1`` units (``parts`` without such functions); None when
    the file does not split (or would be one unit)."""
    lines = text.split("\n")
    first = next((i for i, ln in enumerate(lines) if _FUNC.match(ln)), None)
    if first is None or (parts < 2 and not rare_apart):
        return None
    while first > 0 and lines[first - 1].startswith("/*"):
        first -= 1  # the function's comment goes with it
    head = [("static " + ln) if _HELPER.match(ln) else ln for ln in lines[:first]]
    funcs: list[tuple[str, list[str]]] = []  # (name, lines)
    rare_names: set[str] = set()
    loop_names: set[str] = set()
    protos: list[str] = []
    i, pending = first, []
    while i < len(lines):
        ln = lines[i]
        m = _FUNC.match(ln)
        if m:
            end = lines.index("}", i)
            body = [f"{_HIDDEN} {m.group(1)}({m.group(2)}) {{", *lines[i + 1:end + 1]]
            name = _NAME.match(pending[-1]) if pending else None
            if rare_apart and name and name.group(1).endswith(RARE_SUFFIX):
                rare_names.add(m.group(1))
            elif rare_apart and name and LOOP_MARK in name.group(1):
                loop_names.add(m.group(1))
            funcs.append((m.group(1), pending + body))
            protos.append(f"{_HIDDEN} {m.group(1)}({m.group(2)});")
            i, pending = end + 1, []
        elif ln.startswith("/*") and ln.endswith("*/") or not ln.strip():
            pending.append(ln)
            i += 1
        elif ln.startswith("CASADI_SYMBOL_EXPORT"):
            break
        else:
            return None  # something this splitter does not know: compile the file whole
    tail = pending + lines[i:]
    helper_names = _only_called_from(funcs, rare_names, tail) - rare_names
    rare_names |= loop_names
    rare = [(f, body) for f, body in funcs if f in rare_names]
    helpers = [(f, body) for f, body in funcs if f in helper_names]
    funcs = [(f, body) for f, body in funcs if f not in rare_names | helper_names]
    n_rare, n_helpers = (min(len(fs), max(1, parts)) for fs in (rare, helpers))
    parts = max(1, parts - 1) if rare and parts > 1 else parts
    if len(funcs) < parts or (parts < 2 and not rare):
        return None
    bins = _spread(funcs, parts) + _spread(rare, n_rare) + _spread(helpers, n_helpers)
    flags = [()] * parts + [RARE_FLAGS] * n_rare + [HELPER_FLAGS] * n_helpers
    decl = ["", *protos, ""]
    out = ["\n".join(head + decl + bins[0] + tail)]
    out += ["\n".join(_without_exports(head) + decl + b) for b in bins[1:]]
    if "#ifdef __cplusplus" in text:  # the head opens extern "C" {: close it in the others
        for k in range(1, len(out)):
            out[k] += "\n#ifdef __cplusplus\n} /* extern \"C\" */\n#endif\n"
    return list(zip(out, flags, strict=True))


def _spread(funcs: list[tuple[str, list[str]]], n: int) -> list[list[str]]:
    """The functions' lines in ``n`` bins of about equal size (largest first, to the
    lightest)."""
    bins: list[list[str]] = [[] for _ in range(n)]
    sizes = [0] * n
    for _, body in sorted(funcs, key=lambda f: -len(f[1])):
        k = sizes.index(min(sizes))
        bins[k] += body
        sizes[k] += len(body)
    return bins


def _only_called_from(funcs: list[tuple[str, list[str]]], rare: set[str], tail: list[str]
                      ) -> set[str]:
    """``rare`` with every function called only from rare functions (their helpers: the
    pieces of an LP solved only at some ticks), the calls read off the generated C."""
    if not rare:
        return rare
    called_by: dict[str, set[str]] = {f: set() for f, _ in funcs}
    for f, body in [*funcs, ("<api>", tail)]:
        for g in set(_CALL.findall("\n".join(body))) - {f}:
            if g in called_by:
                called_by[g].add(f)
    rare = set(rare)
    grew = True
    while grew:
        new = {g for g, by in called_by.items() if g not in rare and by and by <= rare}
        rare |= new
        grew = bool(new)
    return rare


def _without_exports(head: list[str]) -> list[str]:
    """The head without its exported definitions (they stay in the first unit only)."""
    out, skipping = [], False
    for ln in head:
        if skipping:
            skipping = ln != "}"
        elif ln.startswith("CASADI_SYMBOL_EXPORT"):
            skipping = not ln.endswith("}")
        else:
            out.append(ln)
    return out


def compile_parallel(c_file: Path, out: Path, cc: str, flags: Sequence[str], parts: int
                     ) -> None:
    """Compile ``c_file`` into the shared library ``out``, split into ``parts`` units compiled
    at once (`split_c`), or whole when it does not split.

    Raises
    ------
    subprocess.CalledProcessError
        When the compiler or the linker fails (its stderr attached).
    """
    pieces = units(c_file.read_text(), parts)
    if pieces is None:
        subprocess.run([cc, *flags, "-shared", str(c_file), "-o", str(out), "-lm"], check=True,
                       capture_output=True)
        return
    objs, procs = [], []
    failed = None
    for k, (src, extra) in enumerate(pieces):
        part = c_file.with_name(f"{c_file.stem}_part{k}.c")
        part.write_text(src)
        obj = part.with_suffix(".o")
        objs.append(str(obj))
        procs.append(subprocess.Popen([cc, *flags, *extra, "-c",
                                       str(part), "-o", str(obj)],
                                      stdout=subprocess.PIPE, stderr=subprocess.PIPE))
        if parts < 2 or k == len(pieces) - 1:  # one process at a time when asked for one
            for p in procs:
                _, err = p.communicate()
                if p.returncode and failed is None:
                    failed = subprocess.CalledProcessError(p.returncode, p.args, stderr=err)
            procs = []
    if failed is not None:
        raise failed
    subprocess.run([cc, *flags, "-shared", *objs, "-o", str(out), "-lm"], check=True,
                   capture_output=True)
