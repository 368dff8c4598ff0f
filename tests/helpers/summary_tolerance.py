"""How closely two Section 7 summaries (summary.json) must agree: the tolerances the run's
physics supports, not the last bits of one machine's floating point.

Three kinds of numbers (docs/choices.md, "Friction at rest" and "Comparing summaries"):

- **integers** (tick counts: ``steps``, ``ticks_active``, ``count``, ...): equal. Each counts
  ticks on one side of a threshold (φ >= 0, ‖e_p‖ < 1 mm, λ >= 2π, gain < bound, ...);
  the audit of the default run found every such decision at least 2.4e-7 (5e-7 of its
  scale) from its threshold, against a round-off spread of at most 5e-13 between two
  evaluation orders, so a different count is a different run.
- **times on the tick grid** (``t_finish``, ``t_below_*``, interval ends, durations of
  simultaneous activity): equal to `TICK_ATOL` = 1e-9 s, i.e. the same tick (ticks are
  0.5 ms apart), for the same reason.
- **continuous values** (errors, peaks, speeds, violations, margins): to `REL_TOL` = 1e-9
  relative (0.0 only equals 0.0: such zeros are structural, e.g. max(0, σ) of a constraint
  never violated). Measured: the interpreted and the compiled run differ by at most 5.2e-13
  relative, the C built with -O1 -mfpmath=387 (x87, 80-bit intermediates) with OpenBLAS's
  Prescott kernels by 5.2e-11 (round-off carried through the sliding-mode chattering); a
  change of the model moves them by far more (the smooth Coulomb law: τ3's peak by 2e-4).
"""

from __future__ import annotations

import math
from typing import Any

#: Times are on the 0.5 ms tick grid: equal to this many seconds means the same tick.
TICK_ATOL = 1e-9
#: Relative tolerance of continuous values.
REL_TOL = 1e-9
#: Keys whose numbers (and whose lists' numbers) are times on the tick grid.
TIME_KEYS = frozenset({"t_finish", "t_below_1cm", "t_below_1mm", "t_lambda_dot_starts",
                       "t_first", "seconds", "t0", "t1", "active_intervals", "simultaneous",
                       "pairs"})


def number_kind(path: tuple[str | int, ...], value: float) -> str:
    """"int", "time" or "value" for the number at ``path`` (keys and list indices)."""
    if isinstance(value, int):
        return "int"
    keys = [p for p in path if isinstance(p, str)]
    if any(k in TIME_KEYS for k in keys):
        return "time"
    if keys and keys[-1] == "intervals_below" and path[-1] in (0, 1):
        return "time"  # [t0, t1, margin]
    return "value"


def _where(path: tuple[str | int, ...]) -> str:
    return "summary" + "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in path)


def differences(got: Any, want: Any, path: tuple[str | int, ...] = ()) -> list[str]:
    """Every place where ``got`` differs from ``want`` beyond the tolerances, as text."""
    where = _where(path)
    if isinstance(want, dict):
        if not isinstance(got, dict) or set(got) != set(want):
            return [f"{where}: keys {sorted(got) if isinstance(got, dict) else got!r} != "
                    f"{sorted(want)}"]
        return [d for k in want for d in differences(got[k], want[k], (*path, k))]
    if isinstance(want, list):
        if not isinstance(got, list) or len(got) != len(want):
            return [f"{where}: {got!r} != {want!r} (length)"]
        return [d for i, (g, w) in enumerate(zip(got, want, strict=True))
                for d in differences(g, w, (*path, i))]
    if isinstance(want, bool) or want is None or isinstance(want, str):
        return [] if got == want and type(got) is type(want) else [f"{where}: {got!r} != {want!r}"]
    if isinstance(got, bool) or not isinstance(got, (int, float)):
        return [f"{where}: {got!r} is not a number ({want!r})"]
    kind = number_kind(path, want)
    if kind == "int":
        ok = isinstance(got, int) and got == want
    elif kind == "time":
        ok = abs(got - want) <= TICK_ATOL
    else:
        ok = math.isfinite(got) and abs(got - want) <= REL_TOL * abs(want)
    return [] if ok else [f"{where}: {got!r} != {want!r} ({kind})"]


def assert_same_summary(got: dict[str, Any], want: dict[str, Any]) -> None:
    """Raise AssertionError listing every difference beyond the tolerances."""
    diff = differences(got, want)
    assert not diff, f"{len(diff)} difference(s):\n" + "\n".join(diff[:20])
