"""The path generator v(λ) (eq 3) and the motion-parameter integrator (main loop line 3)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import casadi as ca
import numpy as np

from ..compiled import CompiledFunction
from ..core import Block, Input, Output, ParameterError, check_callable, check_number
from ..xp import NUMPY, Namespace, symbolic

__all__ = ["MotionParameter", "PathGenerator"]


class MotionParameter(Block):
    """λ_{k+1} = λ_k + T λ̇_k: the discrete integrator of Fig. 1 (main loop line 3).

    Outputs depend on the state only (λ̇ computed at tick k moves λ at tick k+1, as in the
    pseudo-code, where line 3 uses the λ̇ of the previous iteration). Besides λ it outputs the
    rate λ̇ used in its last step and λ̈ as the backward difference of that rate, which the
    u_PC+ bound (eq 23) needs for ṗ_ref and p̈_ref.

    Parameters
    ----------
    period : float, keyword-only
        Sample period T, s.
    x0 : float, keyword-only
        Initial motion parameter λ_0, rad.
    """

    lam_dot = Input(1, doc="motion rate from the SAA", unit="rad/s")
    lam = Output(1, doc="motion parameter λ", unit="rad")
    rate = Output(1, doc="λ̇ used in the last step", unit="rad/s")
    accel = Output(1, doc="λ̈, backward difference of the rate", unit="rad/s²")

    def __init__(self, *, period: Any, x0: float = 0.0) -> None:
        super().__init__(period=period)
        self.x0 = check_number("MotionParameter", "x0", x0)
        self._T = float(self.period)

    def initial_state(self) -> np.ndarray:
        return np.array([self.x0, 0.0, 0.0])  # λ_k, λ̇_{k-1}, (λ̇_{k-1} - λ̇_{k-2}) / T

    def output(self, t: float, x: np.ndarray, u: Any) -> tuple[np.ndarray, ...]:
        return x[0:1], x[1:2], x[2:3]

    symbolic_output = output  # slicing traces as it is

    def update(self, t: float, x: Any, u: Any, xp: Namespace = NUMPY) -> Any:
        r, T = u.lam_dot[0], self._T
        return xp.vector(x[0] + T * r, r, (r - x[1]) / T)

    symbolic_update = symbolic(update)


class PathGenerator(Block):
    """p_ref = v(λ) (eq 3), with ṗ_ref = v′(λ) λ̇ and p̈_ref = v″(λ) λ̇² + v′(λ) λ̈.

    Parameters
    ----------
    path : callable
        ``path(lam: casadi.SX) -> casadi.SX`` (m x 1), e.g. the flower of eq (40) in
        `diagrams.cases.section7.path`. It is differentiated symbolically; it must be twice
        differentiable on ``lam_range`` (the kinematic controller's feedforward needs v′,
        the PCA assumptions v″, Section 2.2).
    lam_range : (float, float)
        Range checked for smoothness (a kink or a non-finite value is refused here).
    period : float, keyword-only
        Sample period, s.
    """

    lam = Input(1, doc="motion parameter", unit="rad")
    lam_dot = Input(1, doc="λ̇", unit="rad/s")
    lam_ddot = Input(1, doc="λ̈", unit="rad/s²")
    p_ref = Output("m", feedthrough=True, doc="workspace reference", unit="m")
    p_ref_dot = Output("m", feedthrough=True, doc="its time derivative", unit="m/s")
    p_ref_ddot = Output("m", feedthrough=True, doc="its second derivative", unit="m/s²")

    def __init__(
        self,
        path: Callable[[ca.SX], ca.SX],
        lam_range: tuple[float, float] = (0.0, 2 * np.pi),
        *,
        period: Any,
    ) -> None:
        super().__init__(period=period)
        check_callable("PathGenerator", "path", path)
        if isinstance(lam_range, (str, bytes)) or len(lam_range) != 2:
            raise ParameterError(f"PathGenerator: parameter 'lam_range' must be (start, end), "
                                 f"got {lam_range!r}")
        lo, hi = (check_number("PathGenerator", "lam_range", v) for v in lam_range)
        if not lo < hi:
            raise ParameterError(f"PathGenerator: parameter 'lam_range' needs start < end, "
                                 f"got {lam_range!r}")
        lam = ca.SX.sym("lam")
        try:
            v = ca.SX(path(lam))
        except Exception as exc:  # noqa: BLE001 - re-raised with the parameter named
            raise ParameterError(f"PathGenerator: 'path' failed on a CasADi symbol: {exc}") from exc
        if v.size2() != 1:
            raise ParameterError(f"PathGenerator: 'path' must return a column, got {v.shape}")
        self.m = v.size1()
        dv = ca.jacobian(v, lam)
        ddv = ca.jacobian(dv, lam)
        fn = ca.Function("path", [lam], [v, dv, ddv])
        self._check_smooth(fn, lam_range)
        ld, ldd = ca.SX.sym("lam_dot"), ca.SX.sym("lam_ddot")
        self._f = CompiledFunction(ca.Function(
            "path_t", [lam, ld, ldd], [v, dv * ld, ddv * ld**2 + dv * ldd]))
        self.v = lambda x: np.array(fn(x)[0]).ravel()

    def _check_smooth(self, fn: ca.Function, lam_range: tuple[float, float]) -> None:
        grid = np.linspace(lam_range[0], lam_range[1], 20001)
        v, dv, ddv = (np.array(a) for a in fn.map(grid.size)(grid[None, :]))
        for name, a in (("v", v), ("v'", dv), ("v''", ddv)):
            if not np.isfinite(a).all():
                j = int(np.argmin(np.isfinite(a).all(axis=0)))
                raise ParameterError(
                    f"PathGenerator: 'path' has a non-finite {name} at lambda={grid[j]:.6g}"
                )
        step = grid[1] - grid[0]
        for name, f, d in (("v'", v, dv), ("v''", dv, ddv)):
            secant = np.diff(f, axis=1) / step
            mid = 0.5 * (d[:, 1:] + d[:, :-1])
            scale = np.abs(d).max() + 1.0
            err = np.abs(secant - mid).max(axis=0)
            j = int(np.argmax(err))
            if err[j] > 1e-3 * scale:
                raise ParameterError(
                    f"PathGenerator: 'path' is not differentiable near lambda={grid[j]:.6g} "
                    f"({name} jumps); the kinematic controller's feedforward needs a smooth "
                    "path (Section 2.2: interpolate with splines)"
                )

    # one source: the numeric output is the CasADi function itself, called in place
    def output(self, t: float, x: None, u: Any) -> tuple[np.ndarray, ...]:
        f = self._f
        a = f.args
        a[0][0], a[1][0], a[2][0] = u.lam[0], u.lam_dot[0], u.lam_ddot[0]
        f.trigger()
        r = f.res
        return r[0].copy(), r[1].copy(), r[2].copy()

    def symbolic_output(self, t: Any, x: None, u: Any) -> tuple[Any, ...]:
        return self._f(u.lam, u.lam_dot, u.lam_ddot)  # the same CasADi function
