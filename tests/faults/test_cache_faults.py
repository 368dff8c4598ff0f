"""Faults of the compiled-function cache (issue 8): damaged entries, compilers that fail, an
unwritable cache folder, concurrent writers. Every case checks the warning or exception type and
that its message names the file or the function."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import warnings
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from helpers.casadi_functions import X, big_function

from blocks import cache, compiled
from diagrams.results import Results

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def fresh(tmp_path, monkeypatch):
    """An empty cache folder and empty in-process memos."""
    folder = tmp_path / "cache"
    monkeypatch.setenv("SMCOSIM_CACHE", str(folder))
    monkeypatch.setattr(compiled, "_jit_memo", {})
    monkeypatch.setattr(compiled, "_jit_failed", {})
    return folder


def entry_of(fn: ca.Function) -> Path:
    """Build ``fn``'s cache entry without loading it (so damaging it cannot hit a mapping)."""
    cc, ver = compiled.c_compiler()
    key = compiled.jit_key(fn, cc, ver)
    so = compiled.cache_dir() / f"smc_{key}.so"
    cache.fetch(so, lambda part: compiled._build_shared_library(fn, f"smc_{key}", cc, part))
    assert cache.verify(so) is None
    return so


def damage(so: Path, how: str) -> None:
    data = so.read_bytes()
    if how == "truncated":
        so.write_bytes(data[: len(data) // 3])
    elif how == "empty":
        so.write_bytes(b"")
    elif how == "random":
        so.write_bytes(np.random.default_rng(0).bytes(len(data)))
    elif how == "no-sidecar":
        Path(str(so) + cache.SIDECAR_SUFFIX).unlink()
    elif how == "bad-sidecar":
        Path(str(so) + cache.SIDECAR_SUFFIX).write_text("{not json")
    elif how == "entry-gone":
        so.unlink()
    else:
        raise ValueError(how)


def evaluates_right(fn: ca.Function, got: ca.Function) -> bool:
    return got.is_a("External") and np.allclose(np.asarray(got(X)), np.asarray(fn(X)))


@pytest.mark.parametrize("how, says", [
    ("truncated", "truncated"), ("empty", "size 0 bytes"), ("random", "checksum mismatch"),
    ("no-sidecar", "no checksum file"), ("bad-sidecar", "unreadable checksum file"),
    ("entry-gone", "entry missing"),
])
def test_damaged_entry_is_detected_removed_and_rebuilt(fresh, how, says):
    fn = big_function(f"fn_{how.replace('-', '_')}")
    so = entry_of(fn)
    damage(so, how)
    with pytest.warns(cache.CacheEntryWarning) as rec:
        got = compiled.jit_compile(fn)
    msg = str(rec[0].message)
    assert str(so) in msg and repr(fn.name()) in msg and says in msg, msg
    assert evaluates_right(fn, got)
    assert cache.verify(so) is None  # rebuilt and vouched for again


def test_entry_that_verifies_but_does_not_load_is_rebuilt(fresh):
    fn = big_function("fn_unloadable")
    so = entry_of(fn)
    junk = so.with_name(".junk.so")
    junk.write_bytes(b"\x7fELF" + b"\0" * 200)  # not a library, with a checksum that matches
    cache.publish(junk, so)
    with pytest.warns(cache.CacheEntryWarning, match="does not load") as rec:
        got = compiled.jit_compile(fn)
    assert str(so) in str(rec[0].message) and "'fn_unloadable'" in str(rec[0].message)
    assert evaluates_right(fn, got)


def test_failed_compilation_warns_and_does_not_switch_compilation_off(fresh, tmp_path,
                                                                     monkeypatch):
    bad = tmp_path / "badcc"
    bad.write_text("#!/bin/sh\n[ \"$1\" = --version ] && { echo badcc 1.0; exit 0; }\n"
                   "echo 'fatal: refusing' >&2; exit 1\n")
    bad.chmod(0o755)
    monkeypatch.setenv("CC", str(bad))
    fn1 = big_function("first_fn")
    with pytest.warns(RuntimeWarning, match="could not compile") as rec:
        got = compiled.jit_compile(fn1)
    msg = str(rec[0].message)
    assert "'first_fn'" in msg and "refusing" in msg, msg
    assert got is fn1 and not list(fresh.glob("*.so"))  # nothing half-built left behind
    monkeypatch.delenv("CC")
    fn2 = big_function("second_fn")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert evaluates_right(fn2, compiled.jit_compile(fn2))
        assert evaluates_right(fn1, compiled.jit_compile(fn1))  # the first one too, now


def test_missing_compiler_is_named(fresh, monkeypatch):
    monkeypatch.setenv("CC", "/nonexistent/cc")
    fn = big_function("needs_cc")
    with pytest.warns(RuntimeWarning, match="could not compile") as rec:
        assert compiled.jit_compile(fn) is fn
    assert "/nonexistent/cc" in str(rec[0].message) and "'needs_cc'" in str(rec[0].message)


def test_unwritable_cache_folder_falls_back_with_a_warning(tmp_path, monkeypatch):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    monkeypatch.setenv("SMCOSIM_CACHE", str(blocker / "cache"))  # cannot be created
    monkeypatch.setattr("tempfile.tempdir", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    monkeypatch.setattr(compiled, "_jit_memo", {})
    fn = big_function("falls_back")
    with pytest.warns(RuntimeWarning, match="compiled functions go to") as rec:
        got = compiled.jit_compile(fn)
    assert str(blocker / "cache") in str(rec[0].message)
    assert evaluates_right(fn, got) and list((tmp_path / "tmp").glob("smcosim-*/smc_*.so"))


def test_key_covers_function_casadi_compiler_and_flags(fresh, monkeypatch):
    fn = big_function("keyed")
    base = compiled.jit_key(fn, "/usr/bin/cc", "cc 1")
    assert compiled.jit_key(big_function("keyed2"), "/usr/bin/cc", "cc 1") != base
    assert compiled.jit_key(fn, "/usr/bin/clang", "cc 1") != base
    assert compiled.jit_key(fn, "/usr/bin/cc", "cc 2") != base
    monkeypatch.setattr(compiled, "CFLAGS", ("-O3", "-fPIC", "-shared"))
    assert compiled.jit_key(fn, "/usr/bin/cc", "cc 1") != base
    monkeypatch.setattr(compiled, "CFLAGS", ("-O2", "-fPIC", "-shared"))
    monkeypatch.setattr(ca, "__version__", "0.0.0")
    assert compiled.jit_key(fn, "/usr/bin/cc", "cc 1") != base


def test_builder_that_raises_publishes_nothing(tmp_path):
    path = tmp_path / "thing.bin"

    def build(part: Path) -> None:
        part.write_bytes(b"half")
        raise OSError("disk full while writing thing")

    with pytest.raises(OSError, match="disk full while writing thing"):
        cache.fetch(path, build)
    assert sorted(p.name for p in tmp_path.iterdir() if p.suffix != ".lock") == []


def test_builder_that_writes_nothing_is_refused(tmp_path):
    path = tmp_path / "thing.bin"
    with pytest.raises(OSError, match="thing.bin: the builder wrote an empty file"):
        cache.fetch(path, lambda part: part.write_bytes(b""))
    assert not path.exists()


SCRIPT = """
import warnings, numpy as np, casadi as ca, sys
sys.path.insert(0, {root!r})
sys.path.insert(0, {helpers!r})
from helpers.casadi_functions import big_function, X
from blocks.compiled import CompiledFunction
fn = big_function({name!r})
f = CompiledFunction(fn)
assert f.fn.is_a("External"), f.fn
print(np.abs(np.asarray(f(X)) - np.asarray(fn(X)).ravel()).max())
"""


@pytest.mark.parametrize("how", ["truncated", "empty", "random"])
def test_damaged_shared_library_does_not_crash_a_new_process(fresh, how):
    """Before issue 8 these gave 'Bus error' (exit 135) or CasADi's handle!=nullptr abort."""
    name = f"proc_{how}"
    so = entry_of(big_function(name))
    damage(so, how)
    code = SCRIPT.format(root=str(ROOT), helpers=str(ROOT / "tests"), name=name)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=dict(os.environ, SMCOSIM_CACHE=str(fresh)), timeout=120)
    assert done.returncode == 0, done.stderr
    assert "CacheEntryWarning" in done.stderr and so.name in done.stderr, done.stderr
    assert float(done.stdout) < 1e-12
    assert cache.verify(so) is None


def test_two_concurrent_cli_runs_on_one_fresh_cache_agree(tmp_path):
    """Two ``smcosim run`` processes race to fill one empty cache; both succeed, same results.
    Then every cached library is truncated, and a third run repairs them and agrees too."""
    env = dict(os.environ, SMCOSIM_CACHE=str(tmp_path / "cache"))
    procs = [subprocess.Popen([sys.executable, "-m", "diagrams.cli", "run", "--out",
                               str(tmp_path / f"out{k}"), "--no-progress"], cwd=ROOT, env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for k in range(2)]
    outs = [p.communicate(timeout=600) for p in procs]
    for p, (_, err) in zip(procs, outs, strict=True):
        assert p.returncode == 0, err
        assert "CacheEntryWarning" not in err and "could not compile" not in err, err
    sums = [json.loads((tmp_path / f"out{k}" / "summary.json").read_text()) for k in range(2)]
    for s in sums:
        s.pop("wall_s_simulation")
    assert sums[0] == sums[1]
    a, b = (Results.load(tmp_path / f"out{k}" / "results.npz") for k in range(2))
    for name in ("robot.q", "robot.qd", "jc.tau"):
        np.testing.assert_array_equal(a[name], b[name])
    entries = list((tmp_path / "cache").glob("smc_*.so"))
    assert entries and all(cache.verify(so) is None for so in entries)
    # the reproduction: truncate every cached library, run again
    for so in entries:
        damage(so, "truncated")
    again = subprocess.run([sys.executable, "-m", "diagrams.cli", "run", "--out",
                            str(tmp_path / "out2"), "--no-progress"], cwd=ROOT, env=env,
                           capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr  # was: Bus error, exit 135
    assert again.stderr.count("CacheEntryWarning") >= 1
    assert all(so.name in again.stderr for so in entries), again.stderr
    s = json.loads((tmp_path / "out2" / "summary.json").read_text())
    s.pop("wall_s_simulation")
    assert s == sums[0]
