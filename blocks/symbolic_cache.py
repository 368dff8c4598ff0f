"""Symbolic functions kept on disk: built once by tracing Python code, loaded after.

Some CasADi Functions are costly to build and cheap to load: the exact bound's closed forms
and simplex over a symbolic active set (`blocks.constraints.exact.symbolic_exact`) take about
a second of Python operator calls on symbols at every start of a compiled run, to give the same
graph every time. `kept_function` builds such a Function once, keeps it serialized in the
compiled-function cache (`blocks.compiled.cache_dir`, a verified entry: `blocks.cache.fetch`),
and loads it from there after. The key hashes the CasADi version, the source text of every
module named in ``sources`` (the code that builds it, so an edit builds it anew), the
function's name and the parameters' ``repr``. The Function handed out is always the one read
back from the entry, so a run that has just built it and one that loads it see the same
Function (and generate the same C).
"""

from __future__ import annotations

import sys
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path

import casadi as ca

from .cache import fetch, key_of
from .compiled import cache_dir

__all__ = ["kept_function"]

#: The Functions of this process, by key.
_kept: dict[str, ca.Function] = {}


def _source(module: str) -> bytes:
    path = getattr(sys.modules[module], "__file__", None)
    if path is None:
        raise ValueError(f"kept_function: module {module!r} has no source file to key on")
    return Path(path).read_bytes()


def kept_function(name: str, sources: Sequence[str], params: object,
                  build: Callable[[], ca.Function]) -> ca.Function:
    """The Function ``build()`` returns, kept on disk under a key over the CasADi version, the
    source of the (imported) modules ``sources``, ``name`` and ``repr(params)``.

    ``build`` must depend on nothing else (no global state, no file, no environment), since
    the entry is reused whenever those are equal.

    Warns
    -----
    RuntimeWarning
        When the entry cannot be read or written (the Function is then built for this
        process only, and built again by the next).
    """
    key = key_of(ca.__version__, name, repr(params), *(_source(m) for m in sources))
    fn = _kept.get(key)
    if fn is None:
        try:
            path = fetch(cache_dir() / f"sym_{name}_{key}.casadi",
                         lambda part: part.write_text(build().serialize()),
                         {"function": name, "casadi": ca.__version__, "params": repr(params)},
                         f"symbolic function {name!r}")
            text = path.read_text()
        except OSError as exc:  # a full disk, say: build it for this process only
            warnings.warn(f"symbolic function {name!r}: not kept in the cache ({exc}); built "
                          "for this process", RuntimeWarning, stacklevel=2)
            text = build().serialize()
        fn = _kept[key] = ca.Function.deserialize(text)
    return fn
