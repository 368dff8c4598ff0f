"""What the spray-task figures and the normalised joints read of a case: `SprayLayout`.

Figs 5, 8 and 10 draw the canvas planes a-d (eqs 32-35), the side planes e, f and the tool
angle limit (eqs 36-37, 39), and q_norm (eq 38) needs the joint mid positions and ranges. These
are not fields of the generic `SchemeParams`: a spray case has them. `SprayLayout.of(params)`
reads them from any parameter object that has them (`diagrams.cases.section7.Section7Params`,
the Panda's, `SprayParams` for a robot of one's own) and refuses, naming every missing field,
before anything runs (`diagrams.fig1.case.run_case` asks first).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from blocks import ParameterError

from .params import SchemeParams, check_number, check_values

__all__ = ["SprayFields", "SprayLayout", "SprayParams", "check_spray_task"]

#: What a task must have for the spray figures (`blocks.robot.SprayTask` has them).
TASK_ATTRIBUTES = ("endpoints", "beta", "q", "chain")


@dataclass(kw_only=True)
class SprayFields:
    """The geometry the spray-task figures draw (units: m, rad).

    Attributes
    ----------
    y_a, y_b, z_c, z_d : the canvas planes of eqs (32)-(35) (y_a > y_b, z_c > z_d).
    y_e, y_f : the side planes of eqs (36)-(37).
    beta_max : the tool angle limit of eq (39).
    q_mid, dq_max : mid positions and ranges Δq_max of the task joints, eq (38).
    """

    y_a: float
    y_b: float
    z_c: float
    z_d: float
    y_e: float
    y_f: float
    beta_max: float
    q_mid: list[float]
    dq_max: list[float]


@dataclass(kw_only=True)
class SprayLayout(SprayFields):
    """`SprayFields` read and checked from a case's parameters (`of`)."""

    @classmethod
    def of(cls, params: Any, n: int) -> SprayLayout:
        """The layout of a case's parameters (``n`` task joints); a `ParameterError` naming
        every missing or bad field."""
        names = [f.name for f in fields(SprayFields)]
        where = type(params).__name__
        missing = [k for k in names if not hasattr(params, k)]
        if missing:
            raise ParameterError(
                f"{where} has no {', '.join(repr(k) for k in missing)}: the spray-task figures "
                "(Figs 5, 8, 10) and q_norm (eq 38) need the canvas planes y_a, y_b, z_c, z_d, "
                "the side planes y_e, y_f, beta_max and the joint ranges q_mid, dq_max "
                "(use diagrams.fig1.spray.SprayParams, or a parameter class with these fields)")
        scalars = {k: check_number(where, k, getattr(params, k), positive=False)
                   for k in names[:7]}
        vectors = {}
        for k in ("q_mid", "dq_max"):
            arr = check_values(where, k, getattr(params, k))
            if arr.shape != (n,) or not np.isfinite(arr).all():
                raise ParameterError(f"{where}: {k!r} must be {n} finite values (one per task "
                                     f"joint), got {getattr(params, k)!r}")
            vectors[k] = [float(v) for v in arr]
        if not min(vectors["dq_max"]) > 0:
            raise ParameterError(f"{where}: 'dq_max' must be > 0, got {params.dq_max!r}")
        return cls(**scalars, **vectors)


def check_spray_task(task: Any) -> None:
    """Refuse a task the spray figures cannot draw (naming what it lacks)."""
    missing = [a for a in TASK_ATTRIBUTES if not hasattr(task, a)]
    if missing:
        raise ParameterError(f"{type(task).__name__} has no {missing}: the spray-task figures "
                             "need a blocks.robot.SprayTask (or a task with its link end-points "
                             "and tool angle); a case with another task writes its own figures")


@dataclass(kw_only=True)
class SprayParams(SchemeParams, SprayFields):
    """`SchemeParams` plus the spray geometry of `SprayFields` (keyword-only, no defaults)."""

    def validate(self, n: int | None = None) -> SprayParams:
        """`SchemeParams.validate`, and the layout (`SprayLayout.of`) when ``n`` is known."""
        super().validate(n)
        if n is not None:
            SprayLayout.of(self, n)
        return self
