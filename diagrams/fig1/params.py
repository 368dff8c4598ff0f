"""The parameters of the Fig. 1 scheme for any robot and task, and their checks.

`SchemeParams` holds what every Fig. 1 diagram needs (rates, gains, SAA limits, switching
amplitudes, filter cutoffs); it has no defaults for the paper's numbers: a case supplies them.
`PaperSchemeParams` is the same with Section 7.3's values as defaults, written once for the
cases that follow the paper (`diagrams.cases.section7.Section7Params` and the Panda's, which
change what their robot needs). `validate` refuses bad values with a `ParameterError` naming
the parameter, before anything is built.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

from blocks import ParameterError
from blocks.core import as_period
from blocks.library.filters import check_cutoff

__all__ = ["SchemeParams", "PaperSchemeParams", "check_number", "check_flag", "check_values"]


def check_number(where: str, name: str, value: Any, *, positive: bool = True) -> float:
    """``value`` as a float: a real number (not a bool, not a string), finite (and > 0)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ParameterError(f"{where}: {name!r} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v) or (positive and v <= 0):
        raise ParameterError(f"{where}: {name!r} must be finite{' and > 0' if positive else ''}"
                             f", got {value!r}")
    return v


def check_flag(where: str, name: str, value: Any) -> bool:
    """``value`` as a bool: only True or False (a string such as ``"no"`` is refused)."""
    if not isinstance(value, (bool, np.bool_)):
        raise ParameterError(f"{where}: {name!r} must be True or False, got {value!r}")
    return bool(value)


def check_values(where: str, name: str, value: Any) -> np.ndarray:
    """``value`` as an array of numbers: no bool, no string among them (else `ParameterError`)."""
    items = np.ravel(np.asarray(value, dtype=object))
    if any(isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Real) for v in items):
        raise ParameterError(f"{where}: {name!r} must hold numbers only, got {value!r}")
    return np.asarray(value, dtype=float)


def _positive_values(where: str, name: str, value: Any, n: int | None) -> None:
    """A scalar or (when ``n`` is known) ``n`` values, each a finite number > 0."""
    if np.ndim(value) == 0:
        check_number(where, name, value)
        return
    arr = check_values(where, name, value)
    if arr.dtype.kind not in "iuf" or (n is not None and arr.shape != (n,)) or arr.ndim != 1 \
            or not (np.isfinite(arr).all() and (arr > 0).all()):
        size = f"{n} values" if n is not None else "values"
        raise ParameterError(f"{where}: {name!r} must be > 0, a scalar or {size}, got {value!r}")


@dataclass
class SchemeParams:
    """Parameters of the Fig. 1 scheme (units: s, m, rad); no paper values built in.

    Attributes
    ----------
    T_s : algorithms' sampling period (main loop), s.
    T_R : robot sampling period of the sensors and the joint-controller inputs, s.
    K_dj : joint-controller gain, 1/s.
    K_p : kinematic position gain, eq (4), 1/s.
    alpha_SA, pdot_max, qdot_max, lam_dot_d : SAA, eqs (11)-(15): filter cutoff (rad/s),
        workspace speed limit (m/s), joint speed limits (rad/s, a scalar or one per task
        joint), desired motion rate λ̇_d (1/s).
    alpha_PC, u_SMp : PCA filter cutoff (rad/s) and switching amplitude, eqs (18)-(21).
    alpha_RR, u_SMb : RRS filter cutoff (rad/s) and switching amplitude, eqs (26)-(29).
    lam_end : stop when λ reaches it.
    joint_controller_period : None = continuous servo reading the robot's own state; a
        number = a discrete controller at that period.
    b_c : classical performance vector of eq (5) (one per task joint); None = zero.
    check_bounds : evaluate the u+ lower bounds of eqs (22)-(23) and (30)-(31) every tick.
    """

    T_s: float
    T_R: float
    K_dj: float
    K_p: float
    alpha_SA: float
    pdot_max: float
    qdot_max: float | list[float]
    lam_dot_d: float
    alpha_PC: float
    u_SMp: float
    alpha_RR: float
    u_SMb: float
    lam_end: float
    joint_controller_period: float | None = None
    b_c: list[float] | None = None
    check_bounds: bool = True

    #: Fields that are positive numbers (checked by `validate`).
    _POSITIVE = ("T_s", "T_R", "K_dj", "K_p", "alpha_SA", "pdot_max", "lam_dot_d", "alpha_PC",
                 "u_SMp", "alpha_RR", "u_SMb", "lam_end")
    #: Fields that are flags.
    _FLAGS = ("check_bounds",)

    def validate(self, n: int | None = None) -> SchemeParams:
        """Refuse bad values with a `ParameterError` naming the parameter.

        Parameters
        ----------
        n : int, optional
            Number of task joints, for the sizes of ``qdot_max`` and ``b_c``.
        """
        where = type(self).__name__
        for name in self._POSITIVE:
            check_number(where, name, getattr(self, name))
        for name in self._FLAGS:
            check_flag(where, name, getattr(self, name))
        for name in ("T_s", "T_R"):
            as_period(getattr(self, name), f"{where}.{name}")
        if self.joint_controller_period is not None:
            as_period(self.joint_controller_period, f"{where}.joint_controller_period")
        _positive_values(where, "qdot_max", self.qdot_max, n)
        if self.b_c is not None:
            arr = check_values(where, "b_c", self.b_c)
            if arr.ndim != 1 or (n is not None and arr.shape != (n,)) \
                    or not np.isfinite(arr).all():
                raise ParameterError(f"{where}: 'b_c' must be {n or 'n'} finite values, got "
                                     f"{self.b_c!r}")
        for a in ("alpha_SA", "alpha_PC", "alpha_RR"):
            check_cutoff(where, getattr(self, a), self.T_s, name=a)
        return self

    def qdot_max_vector(self, n: int) -> np.ndarray:
        """``qdot_max`` as ``n`` values (a scalar is the limit of every joint)."""
        return np.broadcast_to(np.asarray(self.qdot_max, float), (n,)).copy()

    def to_dict(self) -> dict[str, Any]:
        """Plain dict (for the results' metadata)."""
        return asdict(self)

    def field_names(self) -> tuple[str, ...]:
        """The names of every parameter, in order."""
        return tuple(f.name for f in fields(self))


@dataclass
class PaperSchemeParams(SchemeParams):
    """`SchemeParams` with the values of Section 7.3 as defaults: T_s (viii); T_R, K_dj (i);
    K_p (iii); the SAA's alpha_SA, pdot_max, qdot_max, lam_dot_d (v); the PCA's alpha_PC,
    u_SMp (vi); the RRS's alpha_RR, u_SMb (vii); lam_end, one turn of the path (2π); and the
    approaching parameters K of the constraints (iv), s: K_PC,i = K_RR,or, the planes'
    K_RR,pie = K_RR,pif, the joints' K_RR,qi."""

    T_s: float = 0.0005
    T_R: float = 0.005
    K_dj: float = 100.0
    K_p: float = 20.0
    alpha_SA: float = 20.0
    pdot_max: float = 0.6
    qdot_max: float | list[float] = 1.0
    lam_dot_d: float = 1.0
    alpha_PC: float = 20.0
    u_SMp: float = 0.15
    alpha_RR: float = 20.0
    u_SMb: float = 5.0
    lam_end: float = 2 * math.pi
    K_PC: float = 0.03
    K_RR_planes: float = 0.1
    K_RR_joints: float = 0.1
    K_RR_or: float = 0.03

    _POSITIVE = SchemeParams._POSITIVE + ("K_PC", "K_RR_planes", "K_RR_joints", "K_RR_or")
