"""The one analysis of a finished Fig. 1 run, for any robot, task and constraint sets.

`Fig1Analysis(model, results)` computes every quantity once (each a cached property) from the
logged signals named in `SIGNALS` and the model's own task and `ConstraintSet`s: the tracked
point p(q) from the robot's continuous state, the tracking error ‖p*_ref − p‖, the activity
(φ >= 0) of every PCA and RRS constraint, the constraint values at p*_ref, p and q, the
workspace and joint speeds, the torques. `numbers()` is the JSON-able account of the run that
a case's claims, figures, doc tables and examples read. Nothing here is tuned: where a
number is undefined (e.g. the error never falls below 1 mm) it is None.

"After the initial phase" means t >= t_1mm, the first time the tracking error falls below
`ERROR_AFTER` (1 mm); "before" means t < t_1cm (`ERROR_BEFORE`, 1 cm).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import casadi as ca
import numpy as np

from ..results import Results
from .builder import Fig1Model
from .rows import map_rows
from .signals import BOUND_REPORTS, SIGNALS

__all__ = ["SIGNALS", "Fig1Analysis", "runs", "intervals", "episodes", "first_true",
           "held", "sigma_along", "ERROR_BEFORE", "ERROR_AFTER"]

#: Tracking-error levels (m) that end the initial phase: t_1cm and t_1mm.
ERROR_BEFORE, ERROR_AFTER = 0.01, 0.001


# ----------------------------------------------------------------------------- run lengths
def runs(flag: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Maximal runs of consecutive True in ``flag``: start indices and stop indices (exclusive)."""
    d = np.diff(np.concatenate([[0], np.asarray(flag, bool).astype(np.int8), [0]]))
    return np.flatnonzero(d == 1), np.flatnonzero(d == -1)


def intervals(t: np.ndarray, flag: np.ndarray, dt: float) -> list[list[float]]:
    """Maximal intervals [t0, t1] where ``flag`` holds (samples ``dt`` apart)."""
    starts, stops = runs(flag)
    # times are multiples of a period of at most 9 decimals: round away the float noise
    return [[round(float(t[a]), 9), round(float(t[b - 1] + dt), 9)]
            for a, b in zip(starts, stops, strict=True)]


def episodes(flag: np.ndarray, dt: float) -> tuple[int, float | None, float | None]:
    """The runs of ``flag``: their number, median length (s) and median start-to-start time,
    counting gaps under 0.25 s (s)."""
    starts, stops = runs(flag)
    if starts.size == 0:
        return 0, None, None
    gaps = np.diff(starts) * dt
    gaps = gaps[gaps < 0.25]
    return (int(starts.size), float(np.median(stops - starts) * dt),
            float(np.median(gaps)) if gaps.size else None)


def first_true(t: np.ndarray, flag: np.ndarray) -> float | None:
    """The first time ``flag`` holds (None if it never does)."""
    idx = np.flatnonzero(flag)
    return float(t[idx[0]]) if idx.size else None


def held(res: Results, name: str, t: np.ndarray) -> np.ndarray:
    """A logged signal resampled (zero-order hold) on the times ``t``."""
    ts = res.time(name)
    idx = np.clip(np.searchsorted(ts, t + 1e-12, side="right") - 1, 0, len(ts) - 1)
    return res[name][idx]


def sigma_along(cset: Any, X: np.ndarray) -> np.ndarray:
    """σ_i of a `ConstraintSet` at every row of ``X`` (N, n) -> (N, N_constraints)."""
    f = ca.Function("sigma_along", [cset.x], [cset.sigma_sx])
    return map_rows(f, X)[0].T


def _max0(x: np.ndarray) -> float:
    return max(float(x.max()), 0.0)


@dataclass
class Fig1Analysis:
    """Every quantity of a finished Fig. 1 run, each computed once (see the module docstring).

    Attributes
    ----------
    model : Fig1Model
        The diagram and the models it used.
    results : Results
        The run's logs.
    """

    model: Fig1Model
    results: Results

    def name_of(self, role: str) -> str:
        """The logged signal playing ``role`` (`SIGNALS`: exposed names, which a variant's
        replacement sub-diagrams expose too, `diagrams.fig1.variants`)."""
        return SIGNALS[role]

    def sig(self, role: str) -> np.ndarray:
        """The logged signal of a role of `SIGNALS`."""
        return self.results[self.name_of(role)]

    def time(self, role: str) -> np.ndarray:
        """The log times of a role of `SIGNALS`."""
        return self.results.time(self.name_of(role))

    @cached_property
    def dt(self) -> float:
        """The algorithms' period T_s, s."""
        return float(self.model.params.T_s)

    # ------------------------------------------------------------- robot state, base ticks
    @cached_property
    def t(self) -> np.ndarray:
        """Base-tick times (s) of the robot's continuous state."""
        return self.time("q")

    @cached_property
    def q(self) -> np.ndarray:
        """Task joints q (N, n), from the robot's state."""
        return self.sig("q")[:, : self.model.task.n]

    @cached_property
    def qd(self) -> np.ndarray:
        """Task joint velocities q̇ (N, n), from the robot's state."""
        return self.sig("qd")[:, : self.model.task.n]

    def along(self, *exprs: Any) -> list[np.ndarray]:
        """SX expressions of the task's ``q`` evaluated at every row of `q` (one array each)."""
        f = ca.Function("along", [self.model.task.q], list(exprs))
        return map_rows(f, self.q)

    @cached_property
    def _p_and_jacobian(self) -> tuple[np.ndarray, np.ndarray]:
        task, n = self.model.task, len(self.t)
        P, J = self.along(task.p, task.J)
        return P.T, J.reshape(task.m, n, task.n).transpose(1, 0, 2)

    @cached_property
    def p(self) -> np.ndarray:
        """Tracked point p = l(q) (N, m), eq (1)."""
        return self._p_and_jacobian[0]

    @cached_property
    def speed_ratio(self) -> np.ndarray:
        """‖ṗ‖/ṗ_max with ṗ = J(q) q̇ (N,), eqs (2), (11)."""
        pdot = np.einsum("nij,nj->ni", self._p_and_jacobian[1], self.qd)
        return np.linalg.norm(pdot, axis=1) / self.model.params.pdot_max

    @cached_property
    def p_star(self) -> np.ndarray:
        """p*_ref held on the base ticks (N, m)."""
        return held(self.results, self.name_of("p_star"), self.t)

    @cached_property
    def e_norm(self) -> np.ndarray:
        """Tracking error ‖p*_ref − p‖ (N,), m."""
        return np.linalg.norm(self.p_star - self.p, axis=1)

    @cached_property
    def tau(self) -> np.ndarray:
        """Joint torques held on the base ticks (N, chain.n)."""
        return held(self.results, self.name_of("tau"), self.t)

    # ------------------------------------------------------------------- initial phase
    @cached_property
    def t_1cm(self) -> float | None:
        """First time ‖e_p‖ < 1 cm (None if never)."""
        return first_true(self.t, self.e_norm < ERROR_BEFORE)

    @cached_property
    def t_1mm(self) -> float | None:
        """First time ‖e_p‖ < 1 mm (None if never): the end of the initial phase."""
        return first_true(self.t, self.e_norm < ERROR_AFTER)

    @cached_property
    def after(self) -> np.ndarray:
        """Base ticks after the initial phase (t >= t_1mm)."""
        return self.t >= (self.t_1mm if self.t_1mm is not None else np.inf)

    @cached_property
    def before(self) -> np.ndarray:
        """Base ticks before the error falls below 1 cm (t < t_1cm)."""
        return self.t < (self.t_1cm if self.t_1cm is not None else np.inf)

    # ------------------------------------------------------------- constraints, activity
    @cached_property
    def active_pc(self) -> np.ndarray:
        """φ_PC,i >= 0 at every algorithm tick (N_T, N_PC), eq (17)."""
        return self.sig("phi_pc") >= 0

    @cached_property
    def active_rr(self) -> np.ndarray:
        """φ_RR,i >= 0 at every algorithm tick (N_T, N_RR), eq (25)."""
        return self.sig("phi_rr") >= 0

    @cached_property
    def sigma_pc_star(self) -> np.ndarray:
        """σ_PC,i at the logged p*_ref (N_T, N_PC)."""
        return sigma_along(self.model.pca_constraints, self.sig("p_star"))

    @cached_property
    def sigma_pc_p(self) -> np.ndarray:
        """σ_PC,i at the tracked point p (N, N_PC)."""
        return sigma_along(self.model.pca_constraints, self.p)

    @cached_property
    def sigma_rr(self) -> np.ndarray:
        """σ_RR,i at the robot's q (N, N_RR)."""
        return sigma_along(self.model.rrs_constraints, self.q)

    @cached_property
    def norm_f_pc(self) -> np.ndarray:
        """‖f_PC‖ at every algorithm tick, m."""
        return np.linalg.norm(self.sig("f_pc"), axis=1)

    @cached_property
    def norm_f_rr(self) -> np.ndarray:
        """‖f_RR‖ at every algorithm tick, rad/s."""
        return np.linalg.norm(self.sig("f_rr"), axis=1)

    @cached_property
    def lam_dot(self) -> np.ndarray:
        """λ̇ at every algorithm tick (N_T,)."""
        return self.sig("lam_dot")[:, 0]

    @cached_property
    def qdot_max(self) -> np.ndarray:
        """q̇_max per task joint."""
        return self.model.params.qdot_max_vector(self.model.task.n)

    # ------------------------------------------------------------------------- summary
    def numbers(self) -> dict[str, Any]:
        """The JSON-able numbers of the run (a case's summary adds its claims)."""
        res = self.results
        lam_t = self.time("lam_dot")
        lam_before = lam_t < (self.t_1cm if self.t_1cm is not None else np.inf)
        e, after = self.e_norm, self.after
        return {
            "t_finish": float(res.metadata["t_final"]),
            "finished": res.metadata["stop_reason"].startswith("until"),
            "steps": int(res.metadata["ticks"]),
            "initial_error": {
                "e_p0": float(e[0]), "t_below_1cm": self.t_1cm, "t_below_1mm": self.t_1mm,
                "lambda_dot_max_before_1cm": float(np.abs(self.lam_dot[lam_before]).max())
                if lam_before.any() else None,
            },
            "tracking_error_after": {
                "max": float(e[after].max()) if after.any() else None,
                "rms": float(np.sqrt(np.mean(e[after] ** 2))) if after.any() else None,
            },
            "pca": self._pca_summary(),
            "pca_correction": self._pca_correction(),
            "rrs": self._rrs_summary(),
            "saa": self._saa_summary(),
            "torque_peak": np.abs(self.tau).max(axis=0).tolist(),
            "torque_peak_after": np.abs(self.tau[after]).max(axis=0).tolist()
            if after.any() else None,
            "u_plus": {k: _bound_summary(res.summary.get(v)) for k, v in BOUND_REPORTS.items()},
        }

    def _pca_summary(self) -> dict[str, Any]:
        tp, act = self.time("phi_pc"), self.active_pc
        return {name: {"active_intervals": intervals(tp, act[:, i], self.dt),
                       "max_violation_p_ref_star": _max0(self.sigma_pc_star[:, i]),
                       "max_violation_p": _max0(self.sigma_pc_p[:, i])}
                for i, name in enumerate(self.model.pca_constraints.names)}

    @cached_property
    def first_pc_activation(self) -> int:
        """Index of the first algorithm tick with a PCA constraint active (N_T if none)."""
        any_act = self.active_pc.any(axis=1)
        return int(np.argmax(any_act)) if any_act.any() else len(any_act)

    def _pca_correction(self) -> dict[str, float]:
        first = self.first_pc_activation
        return {"max_norm_f_pc": float(self.norm_f_pc.max()),
                "max_norm_f_pc_before_first_activation":
                    float(self.norm_f_pc[:first].max()) if 0 < first < len(self.norm_f_pc)
                    else 0.0}

    @cached_property
    def simultaneous_rr(self) -> dict[str, float]:
        """Pairs ``"n1+n2"`` of RRS constraints active together -> seconds."""
        names, act, out = self.model.rrs_constraints.names, self.active_rr, {}
        for i, j in itertools.combinations(range(len(names)), 2):
            both = act[:, i] & act[:, j]
            if both.any():
                out[f"{names[i]}+{names[j]}"] = float(both.sum() * self.dt)
        return out

    def _rrs_summary(self) -> dict[str, Any]:
        tr, act = self.time("phi_rr"), self.active_rr
        out: dict[str, Any] = {
            name: {"active_intervals": intervals(tr, act[:, i], self.dt),
                   "max_violation": _max0(self.sigma_rr[:, i])}
            for i, name in enumerate(self.model.rrs_constraints.names)}
        out["simultaneous"] = self.simultaneous_rr
        return out

    def _saa_summary(self) -> dict[str, Any]:
        after, before = self.after, self.before
        ratio, qd = self.speed_ratio, np.abs(self.qd)
        return {
            "max_workspace_speed_ratio_after": float(ratio[after].max()) if after.any() else None,
            "max_joint_speed_after": qd[after].max(axis=0).tolist() if after.any() else None,
            # None when the run starts within 1 cm of the path (no initial phase)
            "max_workspace_speed_ratio_before_1cm": float(ratio[before].max())
            if before.any() else None,
            "max_joint_speed_before_1cm": qd[before].max(axis=0).tolist()
            if before.any() else None,
            "lambda_dot_max": float(self.lam_dot.max()),
        }


def _bound_summary(rep: dict[str, Any] | None) -> dict[str, Any] | None:
    if rep is None:
        return None
    return {
        "min_margin": rep["min_margin"],
        "intervals_below": rep["intervals_below"],
        "transversality_failures": rep["transversality_failures"],
        "smallest_gain_10pct": rep["smallest_gain"],
        **({"exact": rep["exact"]} if "exact" in rep else {}),
    }
