"""The first compile of the Section 7 diagram: C compiler flags, one unit or one per core,
chunk size, and what each costs per tick.

Traces the Section 7 chunk function once (`diagrams.compiled.CompiledSimulator.prepare`'s
function, ``chunk_ticks`` ticks per call), generates its C, then compiles it with each
optimisation level (``-O1``, ``-O2``, ``-O3``) as one translation unit and split into
``--parts`` units compiled at once (`blocks.csplit`), each into a fresh folder (no cache), and
times one call of each library per round, rounds alternating (``per_tick_us``: the chunk
alone, no Python between ticks, from the same initial state). Also times the code
generation and the C compile of the chunk for other ``chunk_ticks``. With ``--json``: one
JSON object (``variants``: name -> compile_s, per_tick_us, per_tick_best_us; ``codegen_s``,
``c_lines``, ``chunks``: chunk_ticks -> compile_s, ``uptime``).

``--units``: instead, the compiler CPU seconds (``os.times`` of the compiler, so less
sensitive to the machine's load than wall time) of each unit of the default build
(`blocks.csplit.units`: the ``*_rare`` functions in units of their own at ``-O1``...) and of
the same file split without that unit, all at ``-O2``, ``--rounds`` times alternating
(``units_cpu_s``: "rare_apart" / "lines_only" -> one list of per-unit seconds per round).

    python bench/compile.py [--rounds 5] [--parts 2] [--json] [--units]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import tempfile
import time
import warnings
from pathlib import Path

import casadi as ca
import numpy as np

from blocks.compiled import c_compiler
from blocks.csplit import compile_parallel, units
from diagrams.cases.section7 import build_section7
from diagrams.compiled import CompiledSimulator
from diagrams.compiled import runner as compiled_runner


def chunk_of(chunk_ticks: int) -> tuple[ca.Function, np.ndarray]:
    """The Section 7 chunk function (as the run builds it, not compiled) and S at tick 0."""
    model = build_section7()
    sim = CompiledSimulator(model.diagram, progress=False, chunk_ticks=chunk_ticks)
    captured: dict[str, ca.Function] = {}

    class _Capture(Exception):
        pass

    def capture(fn: ca.Function, jit: bool = True) -> None:
        captured["fn"] = fn
        raise _Capture

    real = compiled_runner.CompiledFunction
    compiled_runner.CompiledFunction = capture
    try:
        end = model.lam_end
        sim.prepare(("lam.lam", lambda v: v[0] >= end))
    except _Capture:
        pass
    finally:
        compiled_runner.CompiledFunction = real
    return captured["fn"], sim.start_vectors()[0]


def generate(fn: ca.Function, name: str, folder: Path) -> Path:
    sym = fn.mx_in()
    copy = ca.Function(name, sym, fn.call(sym), fn.name_in(), fn.name_out())
    cg = ca.CodeGenerator(f"{name}.c", {"with_header": False})
    cg.add(copy)
    cg.generate(str(folder) + os.sep)
    return folder / f"{name}.c"


class Bound:
    """A loaded library with bound buffers (one call = one chunk)."""

    def __init__(self, name: str, so: Path) -> None:
        self.fn = ca.external(name, str(so))
        self.buf, self.trigger = self.fn.buffer()
        self.args = [np.zeros(self.fn.nnz_in(i)) for i in range(self.fn.n_in())]
        self.res = [np.zeros(self.fn.nnz_out(i)) for i in range(self.fn.n_out())]
        for i, a in enumerate(self.args):
            self.buf.set_arg(i, memoryview(a))
        for i, r in enumerate(self.res):
            self.buf.set_res(i, memoryview(r))

    def timed(self, s0: np.ndarray) -> float:
        self.args[0][:] = s0
        t0 = time.perf_counter()
        self.trigger()
        return time.perf_counter() - t0


def uptime() -> str:
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


def measure(rounds: int, parts: int) -> dict:
    warnings.simplefilter("ignore")
    cc, _ = c_compiler()
    out: dict = {"uptime": uptime(), "parts": parts, "variants": {}, "chunks": {}}
    fn, s0 = chunk_of(4096)
    ticks = int(fn.size2_out(1))
    with tempfile.TemporaryDirectory() as tmp:
        libs = {}
        t0 = time.perf_counter()
        c0 = generate(fn, "chunk_gen", Path(tmp))
        out["codegen_s"] = time.perf_counter() - t0
        out["c_lines"] = c0.read_text().count("\n")
        for opt in ("-O1", "-O2", "-O3"):
            for n in (1, parts):
                name = f"chunk_{opt[1:]}_p{n}"
                folder = Path(tmp) / name
                folder.mkdir()
                c_file = generate(fn, name, folder)
                t0 = time.perf_counter()
                compile_parallel(c_file, folder / f"{name}.so", cc, [opt, "-fPIC"], n)
                out["variants"][name] = {"compile_s": time.perf_counter() - t0}
                libs[name] = Bound(name, folder / f"{name}.so")
        times: dict[str, list[float]] = {k: [] for k in libs}
        for _ in range(rounds):
            for k, lib in libs.items():
                times[k].append(lib.timed(s0) / ticks * 1e6)
        for k, ts in times.items():
            out["variants"][k]["per_tick_us"] = statistics.median(ts)
            out["variants"][k]["per_tick_best_us"] = min(ts)
        same = [np.array_equal(libs["chunk_O2_p1"].res[0], lib.res[0]) for lib in libs.values()]
        out["same_state_as_O2"] = same
        for chunk_ticks in (1024, 16384):
            f, _ = chunk_of(chunk_ticks)
            name = f"chunk_ticks{chunk_ticks}"
            folder = Path(tmp) / name
            folder.mkdir()
            t0 = time.perf_counter()
            c_file = generate(f, name, folder)
            compile_parallel(c_file, folder / f"{name}.so", cc, ["-O2", "-fPIC"], parts)
            out["chunks"][chunk_ticks] = {"codegen_compile_s": time.perf_counter() - t0}
    out["uptime_after"] = uptime()
    return out


def measure_units(rounds: int, parts: int) -> dict:
    """Compiler CPU seconds per unit, the default split against the split by lines only."""
    warnings.simplefilter("ignore")
    cc, _ = c_compiler()
    out: dict = {"uptime": uptime(), "parts": parts,
                 "units_cpu_s": {"rare_apart": [], "lines_only": []}}
    fn, _ = chunk_of(4096)
    with tempfile.TemporaryDirectory() as tmp:
        text = generate(fn, "chunk_units", Path(tmp)).read_text()
        splits = {"rare_apart": units(text, parts),
                  "lines_only": units(text, parts, rare_apart=False)}
        for _ in range(rounds):
            for name, pieces in splits.items():
                cpu = []
                for k, (src, extra) in enumerate(pieces or []):
                    part = Path(tmp) / f"{name}{k}.c"
                    part.write_text(src)
                    t0 = os.times()
                    subprocess.run([cc, "-O2", "-fPIC", *extra, "-c",
                                    str(part), "-o", str(part.with_suffix(".o"))], check=True)
                    t1 = os.times()
                    cpu.append(round(t1.children_user + t1.children_system
                                     - t0.children_user - t0.children_system, 2))
                out["units_cpu_s"][name].append(cpu)
    out["uptime_after"] = uptime()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--parts", type=int, default=2)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--units", action="store_true", help="compiler CPU per unit (see above)")
    args = ap.parse_args()
    if args.units:
        m = measure_units(max(1, args.rounds), max(2, args.parts))
        print(json.dumps(m) if args.json else "\n".join(
            [f"load: {m['uptime']}"] + [f"  {k}: {v}" for k, v in m["units_cpu_s"].items()]
            + [f"load after: {m['uptime_after']}"]))
        return
    m = measure(max(1, args.rounds), max(2, args.parts))
    if args.json:
        print(json.dumps(m))
        return
    print(f"load: {m['uptime']}")
    print(f"C of the Section 7 chunk: {m['c_lines']} lines, generated in {m['codegen_s']:.2f} s")
    for k, v in m["variants"].items():
        print(f"  {k:14s} compile {v['compile_s']:6.2f} s   {v['per_tick_us']:6.2f} µs/tick "
              f"(best {v['per_tick_best_us']:.2f})")
    print(f"  every variant's final state equal to -O2's: {all(m['same_state_as_O2'])}")
    for k, v in m["chunks"].items():
        print(f"  chunk_ticks={k}: generate + compile (-O2, {m['parts']} units) "
              f"{v['codegen_compile_s']:.2f} s")
    print(f"load after: {m['uptime_after']}")


if __name__ == "__main__":
    main()
