"""A QP alternative to the PCA and the RRS: differential inverse kinematics with the
constraints as linear inequalities on q̇ (velocity dampers / discrete control barrier functions).

At every tick `QPResolution` solves, for v = q̇_d,

    minimise    ‖W^½ (J v − ṗ_d)‖² + ε ‖P_N v‖²                                   (QP)
    subject to  ∇σ_RR,iᵀ v ≤ −γ_i σ_RR,i(q)             for the RRS constraints (eqs 36-39)
                ∇σ_PC,jᵀ J v ≤ −γ_j σ_PC,j(l(q))        for the canvas on the tool point (32-35)
                −q̇_lim ≤ v ≤ q̇_lim                      joint velocity limits

with ṗ_d = ṗ*_ref + K_p e_p the kinematic controller's output (main loop line 8), J the task
Jacobian (eq 2) and P_N = I − J†J the projector on the null space of J. The regulariser acts
on the null space only, so without active constraints the optimum is exactly eq (5) with
b = 0, q̇_d = J†ṗ_d (tested to 1e-10), and the Hessian is positive definite (J full rank).

The rows are built from the same CasADi σ and ∇σ as the sliding-mode laws (each
`ConstraintSet`'s ``sigma_sx``, ``grad_sx``; the canvas set composed with the task point
l(q)), compiled into one function of q. With the default γ_i = 1/K_i each inequality is
exactly φ_i(q, q̇_d) = σ_i + K_i ∇σ_iᵀ q̇_d ≤ 0 (eqs 17, 25): the QP imposes directly the
condition the switching laws enforce on average (their sliding surface). γ is tied to the
sample period T: σ_{k+1} ≈ (1 − γT) σ_k at the boundary, which neither overshoots nor
oscillates only if γT ≤ 1, so γT > 1 is refused.

Constraints whose σ does not depend on q (structurally zero gradient, `ConstraintSet.constant`)
are left out of the QP (they can never be active).

The solver is one dense QP solver through `qpsolvers` (default DAQP, a dual active-set
solver: the fastest of daqp, quadprog and proxqp on this 5-variable, 22-row problem, see
``bench/qp.py`` and docs/performance.md). The previous solution is this block's discrete
state and warm-starts the next solve (``update``; ``output`` stays a pure function of the
state and the inputs). An infeasible or failed solve raises `QPSolveError` with the time,
the constraints active at the previous solution and those already violated; nothing is
substituted for the missing solution.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np
import qpsolvers

from ..compiled import CompiledFunction
from ..constraints.constraint import ConstraintSet
from ..core import Block, Input, Output, ParameterError, check_positive

__all__ = ["QPConditioning", "QPResolution", "QPSolveError", "SOLVERS"]

#: Solvers `QPResolution` accepts (dense, installed with ``qpsolvers``).
SOLVERS = ("daqp", "quadprog", "proxqp")
#: A row counts as active when its residual h_i − G_i v is within this of 0 (relative).
ACTIVE_TOL = 1e-8


class QPSolveError(RuntimeError):
    """The QP of a tick had no solution (infeasible, or the solver failed).

    Attributes
    ----------
    t : float
        Simulation time of the tick, s.
    active : tuple of str
        Rows active at the previous tick's solution (the warm start).
    violated : tuple of str
        Constraints with σ ≥ 0 at this tick.
    """

    def __init__(self, message: str, t: float, active: tuple[str, ...],
                 violated: tuple[str, ...]) -> None:
        super().__init__(message)
        self.t, self.active, self.violated = t, active, violated


def _rate(who: str, gamma: Any, K: np.ndarray, period: float) -> np.ndarray:
    """γ_i (1/s): 1/K_i by default; refused when not finite, ≤ 0 or γT > 1."""
    g = 1.0 / K if gamma is None else np.broadcast_to(np.asarray(gamma, float), K.shape).copy()
    if not (np.isfinite(g).all() and (g > 0).all()):
        raise ParameterError(f"{who}: parameter 'gamma' must be finite and > 0, got {gamma!r}")
    if (g * period > 1.0).any():
        raise ParameterError(
            f"{who}: parameter 'gamma' = {g.max():g} 1/s is too fast for the period "
            f"{period:g} s (gamma*T must be <= 1, or sigma overshoots the boundary)")
    return g


class QPResolution(Block):
    """q̇_d from the QP of the module docstring; replaces the RRS sub-diagram of Fig. 4.

    Parameters
    ----------
    q : casadi.SX (n,)
        The joint symbol vector of the task (``SprayTask.q``).
    point : casadi.SX (m,)
        The tracked point l(q) as an expression of ``q`` (``SprayTask.p``, eq 1).
    rrs_constraints : ConstraintSet
        C-space constraints on q (eqs 36-39) with their K (used for the default γ).
    pca_constraints : ConstraintSet
        Workspace constraints on the point (the canvas, eqs 32-35), applied to l(q).
    qdot_limit : float or array_like (n,)
        Joint velocity limits q̇_lim, rad/s.
    period : float
        Sample period T, s (keyword).
    gamma_rrs, gamma_pca : float, array_like or None
        Rates γ (1/s) of σ̇ ≤ −γσ; None: 1/K_i of each constraint. γT ≤ 1 is required.
    weights : float or array_like (m,)
        W, the weights of the task coordinates.
    regularisation : float
        ε of the null-space regulariser.
    solver : str
        One of `SOLVERS`.
    """

    q = Input("n", doc="joint positions (sensor)", unit="rad")
    qd = Input("n", doc="joint velocities q̇ (sensor); unused, kept for the RRS's ports",
                  unit="rad/s")
    pd_dot = Input("m", doc="desired workspace velocity ṗ_d", unit="m/s")
    qd_d = Output("n", feedthrough=True, doc="desired joint velocities, the QP optimum",
                  unit="rad/s")
    phi = Output("N", feedthrough=True,
                 doc="σ_i + ∇σ_iᵀ q̇_d / γ_i of the RRS constraints (< 0; exactly 0 when active)")
    phi_pc = Output("N_pc", feedthrough=True,
                    doc="the same for the canvas constraints on the tool point")
    active = Output("n_rows", feedthrough=True,
                    doc="1 where a row is active: RRS, canvas, then the joint limits")
    task_residual = Output("m", feedthrough=True, doc="J q̇_d − ṗ_d", unit="m/s")
    f_rr = Output("n", feedthrough=True, doc="null-space part P_N q̇_d (B b of eq 5)",
                  unit="rad/s")

    def __init__(self, q: ca.SX, point: ca.SX, rrs_constraints: ConstraintSet,
                 pca_constraints: ConstraintSet, qdot_limit: Any, *, period: Any,
                 gamma_rrs: Any = None, gamma_pca: Any = None, weights: Any = 1.0,
                 regularisation: float = 1e-6, solver: str = "daqp") -> None:
        super().__init__(period=period)
        who = "QPResolution"
        for nm, cs in (("rrs_constraints", rrs_constraints), ("pca_constraints", pca_constraints)):
            if not isinstance(cs, ConstraintSet):
                raise ParameterError(f"{who}: {nm!r} must be a ConstraintSet, got {cs!r}")
        if not isinstance(q, ca.SX) or not isinstance(point, ca.SX):
            raise ParameterError(f"{who}: 'q' and 'point' must be casadi SX expressions")
        self.n, self.m = q.size1(), point.size1()
        if rrs_constraints.n != self.n or pca_constraints.n != self.m:
            raise ParameterError(
                f"{who}: 'rrs_constraints' must be on {self.n} joints and 'pca_constraints' on "
                f"{self.m} task coordinates, got {rrs_constraints.n} and {pca_constraints.n}")
        if solver not in SOLVERS:
            raise ParameterError(f"{who}: parameter 'solver' must be one of {SOLVERS}, "
                                 f"got {solver!r}")
        self.solver = solver
        T = float(self.period)
        self.gamma_rrs = _rate(who, gamma_rrs, rrs_constraints.K, T)
        self.gamma_pca = _rate(who, gamma_pca, pca_constraints.K, T)
        self.qdot_limit = self._vector(who, "qdot_limit", qdot_limit, self.n)
        self.weights = self._vector(who, "weights", weights, self.m)
        self.regularisation = check_positive(who, "regularisation", regularisation)
        self.N, self.N_pc = rrs_constraints.N, pca_constraints.N
        self.n_rows = self.N + self.N_pc + self.n
        self.row_names = (rrs_constraints.names + pca_constraints.names
                          + tuple(f"qdot{i + 1}" for i in range(self.n)))
        keep_r = np.array([nm not in rrs_constraints.constant for nm in rrs_constraints.names])
        keep_p = np.array([nm not in pca_constraints.constant for nm in pca_constraints.names])
        self._keep = np.flatnonzero(np.concatenate([keep_r, keep_p]))
        self._gamma = np.concatenate([self.gamma_rrs, self.gamma_pca])
        self._lb = -self.qdot_limit
        self._fn = self._rows_function(q, point, rrs_constraints, pca_constraints)

    @staticmethod
    def _vector(who: str, name: str, value: Any, n: int) -> np.ndarray:
        v = np.asarray(value, dtype=float)
        v = np.broadcast_to(v, (n,)).copy() if v.ndim == 0 else v
        if v.shape != (n,) or not (np.isfinite(v).all() and (v > 0).all()):
            raise ParameterError(f"{who}: parameter {name!r} must be > 0, a scalar or {n} "
                                 f"values, got {value!r}")
        return v

    def _rows_function(self, q: ca.SX, point: ca.SX, rr: ConstraintSet,
                       pc: ConstraintSet) -> CompiledFunction:
        """One compiled call (q, ṗ_d) -> the QP data, from the sets' own σ and ∇σ.

        Outputs: P = 2(JᵀWJ + εP_N), f = −2JᵀWṗ_d, G (rows of the non-constant constraints),
        h = −γσ, σ (all N + N_pc), J and P_N.
        """
        pd = ca.SX.sym("pd_dot", self.m)
        J = ca.jacobian(point, q)
        s_rr = ca.substitute(rr.sigma_sx, rr.x, q)
        g_rr = ca.substitute(rr.grad_sx, rr.x, q).T
        s_pc = ca.substitute(pc.sigma_sx, pc.x, point)
        g_pc = ca.mtimes(ca.substitute(pc.grad_sx, pc.x, point).T, J)
        sigma = ca.vertcat(s_rr, s_pc)
        G = ca.vertcat(g_rr, g_pc)
        PN = ca.SX.eye(self.n) - ca.mtimes(J.T, ca.solve(ca.mtimes(J, J.T), J))
        JW = J.T * ca.repmat(ca.DM(self.weights).T, self.n, 1)
        P = 2.0 * (ca.mtimes(JW, J) + self.regularisation * PN)
        keep = [int(i) for i in self._keep]
        return CompiledFunction(ca.Function(
            "qp_rows", [q, pd],
            [P, -2.0 * ca.mtimes(JW, pd), G[keep, :], -ca.DM(self._gamma[keep]) * sigma[keep],
             sigma, J, PN], ["q", "pd_dot"], ["P", "f", "G", "h", "sigma", "J", "PN"]))

    def initial_state(self) -> np.ndarray:
        return np.zeros(self.n)  # the warm start of the first solve: at rest

    def _solve(self, t: float, x: np.ndarray, q: np.ndarray, pd_dot: np.ndarray
               ) -> tuple[np.ndarray, ...]:
        P, f, G, h, sigma, J, PN = (a.copy() for a in self._fn(q, pd_dot))
        if not (np.isfinite(P).all() and np.isfinite(G).all() and np.isfinite(h).all()):
            self._fail(t, x, G, h, sigma, "the QP data are not finite (J singular?)")
        prob = qpsolvers.Problem(P, f, G, h, lb=self._lb, ub=self.qdot_limit)
        # the solver may write into its warm start: hand it a copy (block state is read-only)
        sol = qpsolvers.solve_problem(prob, solver=self.solver, initvals=np.array(x, float))
        if not sol.found or sol.x is None or not np.isfinite(sol.x).all():
            self._fail(t, x, G, h, sigma, f"{self.solver} found no solution (infeasible?)")
        v = np.asarray(sol.x, dtype=float)
        return v, *self._report(v, J, sigma, G, h, pd_dot), PN.dot(v)

    def _report(self, v: np.ndarray, J: np.ndarray, sigma: np.ndarray, G: np.ndarray,
                h: np.ndarray, pd_dot: np.ndarray) -> tuple[np.ndarray, ...]:
        """φ (RRS, canvas), the active rows and the task residual at the solution v."""
        gv = G.dot(v)
        phi = sigma.copy()
        k = self._keep
        phi[k] += gv / self._gamma[k]
        active = np.zeros(self.n_rows)
        active[k] = h - gv <= ACTIVE_TOL * (1.0 + np.abs(h))
        active[-self.n:] = self.qdot_limit - np.abs(v) <= ACTIVE_TOL * (1.0 + self.qdot_limit)
        phi[active[: self.N + self.N_pc] > 0] = 0.0  # φ >= 0 marks the active set, as in (20)
        return phi[: self.N], phi[self.N:], active, J.dot(v) - pd_dot

    def _fail(self, t: float, x: np.ndarray, G: np.ndarray, h: np.ndarray, sigma: np.ndarray,
              why: str) -> None:
        names = np.array(self.row_names, dtype=object)
        rows = np.concatenate([self._keep, np.arange(self.n) + self.N + self.N_pc])
        prev = np.concatenate([h - G.dot(x), self.qdot_limit - np.abs(x)])
        with np.errstate(invalid="ignore"):
            active = tuple(names[rows[prev <= ACTIVE_TOL * (1 + np.abs(prev))]])
            violated = tuple(names[: len(sigma)][sigma >= 0])
        raise QPSolveError(
            f"{self.name}: QP failed at t={t:.6g} s: {why}; active at the previous solution: "
            f"{', '.join(active) or 'none'}; violated (sigma >= 0): "
            f"{', '.join(violated) or 'none'}", t, active, violated)

    def output(self, t: float, x: np.ndarray, u: Any) -> tuple[np.ndarray, ...]:
        return self._solve(t, x, u.q, u.pd_dot)

    def update(self, t: float, x: np.ndarray, u: Any) -> np.ndarray:
        # the next tick's warm start: the same QP solved again from the same (x, u), as
        # output() keeps no cache (a deterministic solver gives the same solution)
        return self._solve(t, x, u.q, u.pd_dot)[0]


class QPConditioning(Block):
    """Path conditioning as a projection: p*_ref = argmin ‖p − p_ref‖² over the workspace
    constraints linearised at p_ref, ∇σ_iᵀ(p − p_ref) ≤ −σ_i(p_ref) (exact for the canvas
    planes of eqs 32-35). The QP counterpart of the PCA (Fig. 3), with its ports.

    Without it the kinematic controller would chase a reference beyond the canvas that the
    tool point cannot follow, and the SAA (eq 11), seeing ‖ṗ_d‖ = K_p ‖e_p‖ ≥ ṗ_max, would
    stop the path for good. The QP is solved only when p_ref violates a constraint (else
    p*_ref = p_ref); it has no state.

    Parameters
    ----------
    constraints : ConstraintSet
        Workspace constraints on p (the canvas).
    period : float
        Sample period, s.
    solver : str
        One of `SOLVERS`.
    """

    p_ref = Input("m", doc="original reference p_ref", unit="m")
    p_star = Output("m", feedthrough=True, doc="p*_ref, the projection of p_ref", unit="m")
    f_pc = Output("m", feedthrough=True, doc="p*_ref − p_ref (f_PC of eq 18)", unit="m")
    phi = Output("N", feedthrough=True,
                 doc="linearised σ_i at p*_ref (< 0; exactly 0 when active)", unit="m")
    active = Output("N", feedthrough=True, doc="1 where the projection is on constraint i")

    def __init__(self, constraints: ConstraintSet, *, period: Any, solver: str = "daqp") -> None:
        super().__init__(period=period)
        who = "QPConditioning"
        if not isinstance(constraints, ConstraintSet):
            raise ParameterError(f"{who}: 'constraints' must be a ConstraintSet")
        if solver not in SOLVERS:
            raise ParameterError(f"{who}: parameter 'solver' must be one of {SOLVERS}, "
                                 f"got {solver!r}")
        self.cset, self.m, self.N, self.solver = constraints, constraints.n, constraints.N, solver
        self._P = 2.0 * np.eye(self.m)
        self._rest = np.zeros(self.m)  # ṗ for σ, ∇σ (φ is not used here)
        self._zero_m = np.zeros(self.m)  # f_PC when p_ref is inside
        self._none = np.zeros(self.N)

    def output(self, t: float, x: None, u: Any) -> tuple[np.ndarray, ...]:
        p = u.p_ref
        sigma, grad = (a.copy() for a in self.cset.evaluate(p, self._rest)[:2])
        if (sigma < 0).all():
            return p.copy(), self._zero_m, sigma, self._none
        G, h = grad.T.copy(), -sigma
        sol = qpsolvers.solve_problem(qpsolvers.Problem(self._P.copy(), np.zeros(self.m), G, h),
                                      solver=self.solver)
        if not sol.found or sol.x is None or not np.isfinite(sol.x).all():
            names = tuple(np.array(self.cset.names, dtype=object)[sigma >= 0])
            raise QPSolveError(
                f"{self.name}: projection QP failed at t={t:.6g} s ({self.solver}: no "
                f"solution); violated (sigma >= 0): {', '.join(names)}", t, (), names)
        d = np.asarray(sol.x, dtype=float)
        lin = sigma + G.dot(d)
        active = (lin >= -ACTIVE_TOL * (1.0 + np.abs(sigma))).astype(float)
        lin[active > 0] = 0.0  # φ >= 0 marks the active set, as for the PCA's law (eq 20)
        return p + d, d, lin, active
