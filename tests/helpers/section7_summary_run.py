"""Run the Section 7 case study compiled and write its summary (and OpenBLAS's kernel) as
JSON: the child process of tests/test_roundoff.py, which sets the environment
(``SMCOSIM_CFLAGS``, ``OPENBLAS_CORETYPE``, ``SMCOSIM_JIT``) before NumPy is imported.

Usage: ``python tests/helpers/section7_summary_run.py OUT.json``
"""

from __future__ import annotations

import ctypes
import json
import sys
import warnings
from pathlib import Path


def openblas_core() -> str | None:
    """The kernel OpenBLAS chose (``OPENBLAS_CORETYPE`` or the CPU's), None if not found."""
    import numpy  # noqa: F401  (loads NumPy's OpenBLAS)

    with open("/proc/self/maps") as maps:
        libs = sorted({line.split()[-1] for line in maps if "openblas" in line.lower()})
    for lib in libs:
        handle = ctypes.CDLL(lib)
        for name in ("scipy_openblas_get_corename64_", "openblas_get_corename64_",
                     "scipy_openblas_get_corename", "openblas_get_corename"):
            fn = getattr(handle, name, None)
            if fn is not None:
                fn.restype = ctypes.c_char_p
                return fn().decode()
    return None


def main(out: str) -> None:
    from diagrams.cases.section7.case_study import run_case_study

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the RRS u+ BoundWarning is part of the summary
        case = run_case_study(progress=False, mode="compiled", cache=False)
    summary = dict(case.summary)
    summary.pop("wall_s_simulation", None)
    Path(out).write_text(json.dumps({"summary": summary, "openblas_core": openblas_core(),
                                     "mode": case.results.metadata["mode"]}))


if __name__ == "__main__":
    main(sys.argv[1])
