"""Builds of the Section 7 chunk compared in one run: compiler CPU per unit, CPU and
instructions per tick.

Traces the Section 7 chunk function once (`bench/compile.py`'s ``chunk_of``, 4 096 ticks per
call), generates its C, and builds it in each variant, the units of a variant compiled at
once as `blocks.csplit.compile_parallel` does (``compile_wall_s``; ``unit_cpu_s``: each
compiler process's own CPU seconds, from ``os.wait4``, which the machine's load inflates less
than wall time). Then ``--rounds`` rounds, alternating the variants, each timing ``--chunks``
consecutive chunk calls from the run's initial state (``cpu_per_tick_us``: process CPU time,
median and best; no Python between the ticks of a call), and checks that every variant gives
every output bit for bit as the first (``same_as_first``). With ``--callgrind``, each
variant's library is also run under ``valgrind --tool=callgrind`` for the same ``--chunks``
calls (the default 5: the whole Section 7 run, 19 724 ticks, and a few more), counting only
inside the chunk (``instructions_per_tick``, which does not depend on the load).

Variants (``--variants``, comma-separated; default all):
    ``before``: the build before issue 19's third pass: the mapaccum loop at the caller's
    flags (its functions renamed so that `blocks.csplit` does not see `LOOP_MARK`), the rare
    functions' helpers at ``-O1`` with them;
    ``loop_O1``: the loop at ``-O1`` (`LOOP_MARK`), the helpers still at ``-O1``;
    ``default``: `blocks.csplit.units` as a run builds it (the helpers at `HELPER_FLAGS`);
    ``default_Og``: the same, the ``-O1`` units at ``-Og``.

    python bench/chunk_builds.py [--rounds 5] [--chunks 5] [--callgrind] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from compile import Bound, chunk_of, generate, uptime  # noqa: E402

from blocks.compiled import c_compiler  # noqa: E402
from blocks.csplit import HELPER_FLAGS, LOOP_MARK, RARE_FLAGS, units  # noqa: E402

BASE_FLAGS = ("-O2", "-fPIC")
_NO_LOOP = "_chunkstep"  # LOOP_MARK renamed: the loop's functions compile as before
VARIANTS = {  # name -> (text transform, the flags used for those units() gives)
    "before": (lambda t: t.replace(LOOP_MARK, _NO_LOOP), {HELPER_FLAGS: RARE_FLAGS}),
    "loop_O1": (lambda t: t, {HELPER_FLAGS: RARE_FLAGS}),
    "default": (lambda t: t, {}),
    "default_Og": (lambda t: t, {RARE_FLAGS: ("-Og",)}),
}


def build(text: str, flag_map: dict, folder: Path, cc: str) -> dict:
    """Compile ``text``'s units at once into ``folder/chunk.so``: wall and per-unit CPU."""
    folder.mkdir()
    pieces = units(text, 2)
    procs, objs = {}, []
    t0 = time.perf_counter()
    for k, (src, extra) in enumerate(pieces):
        part = folder / f"part{k}.c"
        part.write_text(src)
        objs.append(str(part.with_suffix(".o")))
        extra = flag_map.get(extra, extra)
        p = subprocess.Popen([cc, *BASE_FLAGS, *extra, "-c", str(part), "-o", objs[-1]])
        procs[p.pid] = (k, " ".join(extra), src.count("\n"))
    cpu = {}
    while procs:
        pid, status, usage = os.wait4(-1, 0)
        if pid in procs:
            k, extra, lines = procs.pop(pid)
            if status:
                raise RuntimeError(f"unit {k} did not compile")
            cpu[k] = {"flags": extra, "lines": lines,
                      "cpu_s": round(usage.ru_utime + usage.ru_stime, 2)}
    subprocess.run([cc, "-shared", *objs, "-o", str(folder / "chunk.so"), "-lm"], check=True)
    return {"compile_wall_s": round(time.perf_counter() - t0, 2),
            "unit_cpu_s": [cpu[k] for k in sorted(cpu)],
            "cpu_s": round(sum(u["cpu_s"] for u in cpu.values()), 2)}


def run_chunks(lib: Bound, s0: np.ndarray, chunks: int) -> float:
    """Process CPU seconds of ``chunks`` consecutive calls, the state carried."""
    n = lib.fn.size1_out(0)
    lib.args[0][:] = s0
    t0 = time.process_time()
    for _ in range(chunks):
        lib.trigger()
        lib.args[0][:] = lib.res[0][-n:]
    return time.process_time() - t0


def instructions(so: Path, s0_file: Path, chunks: int) -> int:
    """Instructions executed inside the chunk for ``chunks`` calls (callgrind, toggled on
    it)."""
    done = subprocess.run(
        ["valgrind", "--tool=callgrind", "--toggle-collect=chunk", "--callgrind-out-file=/dev/null",
         sys.executable, __file__, "--child", str(so), str(s0_file), str(chunks)],
        capture_output=True, text=True, check=True)
    line = next(ln for ln in done.stderr.splitlines() if "refs:" in ln)
    return int(line.split("refs:")[1].replace(",", ""))


def child(so: str, s0_file: str, chunks: str) -> None:
    lib = Bound("chunk", Path(so))
    run_chunks(lib, np.load(s0_file), int(chunks))


def measure(names: list[str], rounds: int, chunks: int, callgrind: bool) -> dict:
    warnings.simplefilter("ignore")
    cc, _ = c_compiler()
    out: dict = {"uptime": uptime(), "variants": {}}
    fn, s0 = chunk_of(4096)
    with tempfile.TemporaryDirectory() as tmp:
        text = generate(fn, "chunk", Path(tmp)).read_text()
        s0_file = Path(tmp) / "s0.npy"
        np.save(s0_file, s0)
        libs = {}
        for name in names:
            transform, flag_map = VARIANTS[name]
            out["variants"][name] = build(transform(text), flag_map, Path(tmp) / name, cc)
            libs[name] = Bound("chunk", Path(tmp) / name / "chunk.so")
        ticks = chunks * int(fn.size2_out(1))
        times: dict[str, list[float]] = {k: [] for k in libs}
        for _ in range(rounds):
            for k, lib in libs.items():
                times[k].append(run_chunks(lib, s0, chunks) / ticks * 1e6)
        first = libs[names[0]]
        for k, lib in libs.items():
            v = out["variants"][k]
            v["cpu_per_tick_us"] = round(statistics.median(times[k]), 3)
            v["cpu_per_tick_best_us"] = round(min(times[k]), 3)
            v["same_as_first"] = all(np.array_equal(a, b) for a, b in zip(first.res, lib.res,
                                                                          strict=True))
            if callgrind:
                n = instructions(Path(tmp) / k / "chunk.so", s0_file, chunks)
                v["instructions_per_tick"] = round(n / ticks)
    out["ticks_timed"] = ticks
    out["uptime_after"] = uptime()
    return out


def main() -> None:
    if len(sys.argv) == 5 and sys.argv[1] == "--child":
        child(*sys.argv[2:])
        return
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--chunks", type=int, default=5)
    ap.add_argument("--variants", default=",".join(VARIANTS))
    ap.add_argument("--callgrind", action="store_true")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    names = [v for v in args.variants.split(",") if v]
    unknown = [v for v in names if v not in VARIANTS]
    if unknown or not names:
        ap.error(f"unknown variant(s) {unknown}; choose from {', '.join(VARIANTS)}")
    m = measure(names, max(1, args.rounds), max(1, args.chunks), args.callgrind)
    if args.json:
        print(json.dumps(m))
        return
    print(f"load: {m['uptime']}")
    for k, v in m["variants"].items():
        per_unit = ", ".join(f"{u['cpu_s']} ({u['flags'] or '-O2'})" for u in v["unit_cpu_s"])
        print(f"  {k:11s} compile {v['compile_wall_s']:6.2f} s wall, {v['cpu_s']:6.2f} CPU-s "
              f"[{per_unit}]; {v['cpu_per_tick_us']:.3f} CPU-µs/tick (best "
              f"{v['cpu_per_tick_best_us']:.3f})"
              + (f", {v['instructions_per_tick']} instructions/tick"
                 if "instructions_per_tick" in v else "")
              + ("" if v["same_as_first"] else "  OUTPUTS DIFFER"))
    print(f"load after: {m['uptime_after']}")


if __name__ == "__main__":
    main()
