"""The Section 7 summary does not depend on round-off: the case study compiled with the C built
a second way (-O1, x87 arithmetic with 80-bit intermediates) and NumPy's OpenBLAS forced to
another kernel (Prescott), and compiled as usual with OPENBLAS_CORETYPE unset, gives the
reference summary to the tolerances of tests/helpers/summary_tolerance.py (docs/choices.md,
"Comparing summaries"). Each run is a fresh process (the kernel is chosen when NumPy loads);
only the first needs a compilation (~15 s on an idle core), the default build is the suite's
own.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
from pathlib import Path

import pytest
from helpers.summary_tolerance import assert_same_summary

from blocks.compiled import c_compiler

ROOT = Path(__file__).resolve().parent.parent
REFERENCE = Path(__file__).parent / "data" / "section7_summary.json"
#: A build whose rounding differs from the default -O2 SSE2 code (the generated C has no
#: contractible a*b+c within one statement, so -ffp-contract alone changes nothing).
SECOND_BUILD = "-O1 -mfpmath=387"

pytestmark = pytest.mark.skipif(platform.machine() not in ("x86_64", "AMD64"),
                                reason="x87 arithmetic and OpenBLAS's x86 kernels")


def _compiler_or_skip() -> None:
    try:
        c_compiler()
    except OSError as exc:
        pytest.skip(f"no C compiler: {exc}")


def _summary_in_child(tmp_path: Path, env_changes: dict[str, str | None]) -> dict:
    env = dict(os.environ)
    for key, value in env_changes.items():
        env.pop(key, None) if value is None else env.__setitem__(key, value)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), env.get("PYTHONPATH")) if p)
    out = tmp_path / "summary.json"
    child = Path(__file__).parent / "helpers" / "section7_summary_run.py"
    done = subprocess.run([sys.executable, str(child), str(out)], env=env, capture_output=True,
                          text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(out.read_text())


def _reference() -> dict:
    want = json.loads(REFERENCE.read_text())
    want.pop("wall_s_simulation")
    assert want.pop("plant") == "native"  # what `smcosim run` adds: the run's options
    return want


@pytest.mark.parametrize("env_changes", [
    pytest.param({"SMCOSIM_CFLAGS": SECOND_BUILD, "OPENBLAS_CORETYPE": "Prescott",
                  "SMCOSIM_JIT": "0"}, id="O1-x87-Prescott"),
    pytest.param({"SMCOSIM_CFLAGS": None, "OPENBLAS_CORETYPE": None}, id="default-unset"),
])
def test_section7_summary_is_the_reference_however_built(tmp_path, env_changes):
    _compiler_or_skip()
    run = _summary_in_child(tmp_path, env_changes)
    assert run["mode"] == "compiled"
    if env_changes.get("OPENBLAS_CORETYPE") and run["openblas_core"] is not None:
        # NumPy's OpenBLAS took the forced kernel (it reports Prescott's by an older name)
        assert run["openblas_core"].lower() in {"prescott", "katmai"}, run["openblas_core"]
    assert_same_summary(run["summary"], _reference())
