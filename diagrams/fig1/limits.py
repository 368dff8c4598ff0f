"""The limits a Fig. 1 run's signals have, for `Results.plot` and ``smcosim show``.

`signal_limits` is written into the run's ``metadata["limits"]`` by `diagrams.fig1.case`
(``results.npz`` of ``smcosim run``), so that plotting a signal draws its limit.
"""

from __future__ import annotations

from typing import Any

__all__ = ["signal_limits"]


def signal_limits(case: Any) -> dict[str, dict[str, Any]]:
    """``{signal: {"lower": ..., "upper": ...}}`` for the logged signals that have a limit:
    the desired joint speeds ±q̇_max,i (eq 12, one per joint), the constraint functions
    φ_PC,i, φ_RR,i ≤ 0 (eqs 17, 25), the switching amplitudes ||u_SMp||, ||u_SMb|| against
    their lower bounds (eqs 22-23, 30-31; a bound that moves, given by its signal's name).
    Signals the run did not log (a variant without the switching laws) are left out."""
    qmax = [float(v) for v in case.qdot_max]
    want = {
        "rrs.qd_d": {"lower": [-v for v in qmax], "upper": qmax},
        "pca.phi": {"upper": 0.0},
        "rrs.phi": {"upper": 0.0},
        "pca.law.gain": {"lower": "pca.law.bound"},
        "rrs.law.gain": {"lower": "rrs.law.bound"},
    }
    res = case.results
    return {name: spec for name, spec in want.items() if name in res
            and all(v in res for v in spec.values() if isinstance(v, str))}
