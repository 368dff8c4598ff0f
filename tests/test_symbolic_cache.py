"""Symbolic functions kept on disk (`blocks.symbolic_cache`): built once, loaded after, keyed
on their parameters and source; a damaged entry is rebuilt; the exact bound's kept Function
gives the bits of the expressions written out."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from blocks import symbolic_cache
from blocks.cache import CacheEntryWarning
from blocks.constraints import exact
from blocks.symbolic_cache import kept_function


@pytest.fixture()
def empty_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("SMCOSIM_CACHE", str(tmp_path))
    monkeypatch.setattr(symbolic_cache, "_kept", {})
    return tmp_path


def _square(builds: list[float], a: float):
    def build() -> ca.Function:
        builds.append(a)
        x = ca.SX.sym("x")
        return ca.Function("square", [x], [a * x * x])
    return build


def test_built_once_then_loaded_from_disk(empty_cache):
    builds: list[float] = []
    f = kept_function("square", [__name__], 3.0, _square(builds, 3.0))
    assert float(f(2.0)) == 12.0 and builds == [3.0]
    symbolic_cache._kept.clear()  # a new process: only the disk entry is left
    g = kept_function("square", [__name__], 3.0, _square(builds, 3.0))
    assert float(g(2.0)) == 12.0 and builds == [3.0]
    assert g.serialize() == f.serialize()
    h = kept_function("square", [__name__], 5.0, _square(builds, 5.0))  # other parameters
    assert float(h(2.0)) == 20.0 and builds == [3.0, 5.0]
    assert len(list(empty_cache.glob("sym_square_*.casadi"))) == 2


def test_a_damaged_entry_is_rebuilt_with_a_warning(empty_cache):
    builds: list[float] = []
    kept_function("square", [__name__], 3.0, _square(builds, 3.0))
    entry, = empty_cache.glob("sym_square_*.casadi")
    entry.write_text(entry.read_text()[:10])
    symbolic_cache._kept.clear()
    with pytest.warns(CacheEntryWarning, match="square"):
        f = kept_function("square", [__name__], 3.0, _square(builds, 3.0))
    assert float(f(2.0)) == 12.0 and builds == [3.0, 3.0]


def test_a_cache_that_cannot_be_written_builds_for_this_process(empty_cache, monkeypatch):
    def full(*_a, **_k):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(symbolic_cache, "fetch", full)
    builds: list[float] = []
    with pytest.warns(RuntimeWarning, match="'square'.*No space left"):
        f = kept_function("square", [__name__], 3.0, _square(builds, 3.0))
    assert float(f(2.0)) == 12.0 and builds == [3.0]
    assert not list(empty_cache.glob("sym_*"))


def test_the_kept_exact_bound_gives_the_bits_of_the_written_out_form(empty_cache):
    n, tol = 5, 1e-9
    t, g, a = ca.SX.sym("t", n), ca.SX.sym("g", n, n), ca.SX.sym("a", n)
    called = ca.Function("called", [t, g, a], list(exact.symbolic_exact(t, g, a, tol)))
    written = ca.Function("written", [t, g, a], list(exact._symbolic_exact(t, g, a, tol)))
    rng = np.random.default_rng(7)
    for _ in range(40):
        G = rng.normal(size=(3, n))
        active = (rng.random(n) < 0.6).astype(float)
        terms = rng.normal(size=n)
        args = [terms, G.T @ G, active]
        for want, got in zip(written(*args), called(*args), strict=True):
            assert np.array_equal(np.asarray(want), np.asarray(got))
