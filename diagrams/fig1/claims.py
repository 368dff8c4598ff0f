"""The claims of Section 7.4, each measured on a finished run (`CaseStudy`).

Each claim is a dict ``{"figure", "claim", "holds", "numbers"}``; `claims` lists them in the
paper's order. A claim only reads quantities the analysis (`diagrams.fig1.analysis`) computed
once; where it does not hold, its numbers say by how much.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["FULFILLED_TOL", "claims"]

#: A constraint violated by at most this much (m, or rad / normalised units) is "fulfilled":
#: sliding modes chatter in a band around the boundary (Sections 2.3 and 6).
FULFILLED_TOL = 1e-3


def _claim(fig: str, text: str, holds: Any, **numbers: Any) -> dict[str, Any]:
    return {"figure": fig, "claim": text, "holds": bool(holds), "numbers": numbers}


def _fig7_8(case: Any, out: dict[str, Any]) -> list[dict[str, Any]]:
    names = case.model.pca_constraints.names
    pca = out["pca"]
    active = [k for k in names if pca[k]["active_intervals"]]
    viol = {k: pca[k]["max_violation_p_ref_star"] for k in names}
    act = case.active_pc.any(axis=1)
    nf, first = case.norm_f_pc, case.first_pc_activation
    return [
        _claim("7", "all four workspace constraints become active at some point",
               len(active) == 4, active=active),
        _claim("7-8", "the PCA keeps p*_ref within the allowed workspace (violations within "
               f"the chattering band, <= {FULFILLED_TOL} m)", max(viol.values()) <= FULFILLED_TOL,
               max_violation_p_ref_star=viol),
        _claim("7", "f_PC is non-zero whenever a PCA constraint is active (and zero before any "
               "activation)", act.any() and (nf[act] > 0).all() and (nf[:first] == 0).all(),
               ticks_active=int(act.sum()),
               min_norm_f_pc_when_active=float(nf[act].min()) if act.any() else None),
    ]


def _fig9_10(case: Any, out: dict[str, Any]) -> list[dict[str, Any]]:
    rrs = {k: v for k, v in out["rrs"].items() if k != "simultaneous"}
    active = [k for k, v in rrs.items() if v["active_intervals"]]
    act = case.active_rr.any(axis=1)
    first = int(np.argmax(act)) if act.any() else len(act)
    nf = case.norm_f_rr
    viol = {k: v["max_violation"] for k, v in rrs.items()}
    return [
        _claim("9", "four different RRS constraints become active at least once",
               len(active) == 4, active=active, count=len(active)),
        _claim("9", "some RRS constraints are simultaneously active on some phases",
               out["rrs"]["simultaneous"], pairs=out["rrs"]["simultaneous"]),
        _claim("9", "f_RR is non-zero whenever an RRS constraint is active (and zero before any "
               "activation)", act.any() and (nf[act] > 0).all() and (nf[:first] == 0).all(),
               ticks_active=int(act.sum()),
               min_norm_f_rr_when_active=float(nf[act].min()) if act.any() else None),
        _claim("10", f"the RRS constraints are fulfilled (violations <= {FULFILLED_TOL})",
               max(viol.values()) <= FULFILLED_TOL,
               max_violation={k: v for k, v in viol.items() if v > 0}),
    ]


def _fig11(case: Any, out: dict[str, Any]) -> list[dict[str, Any]]:
    p = case.model.params
    lam_before = out["initial_error"]["lambda_dot_max_before_1cm"]
    tl, lam_dot = case.time("lam_dot"), case.lam_dot
    moving = np.flatnonzero(lam_dot > 1e-3)
    t_start = float(tl[moving[0]]) if moving.size else None
    e_start = float(np.interp(t_start, case.t, case.e_norm)) if t_start is not None else None
    free = (case.sig("u_w")[:, 0] > 0.5) & (case.sig("u_j")[:, 0] > 0.5)
    settle = int(round(5 / p.alpha_SA / p.T_s))  # five filter time constants
    w = np.convolve(free.astype(float), np.ones(settle), "full")[: len(free)] >= settle
    return [
        _claim("11", "lambda_dot is zero while the initial error is corrected (until ||e_p|| < "
               "1 cm)", lam_before is not None and lam_before < 1e-3,
               lambda_dot_max_before_1cm=lam_before, t_below_1cm=case.t_1cm,
               t_lambda_dot_starts=t_start, error_when_lambda_dot_starts=e_start,
               kp_error_over_pdot_max=(e_start * p.K_p / p.pdot_max) if e_start else None),
        _claim("11", "the desired motion rate is achieved when the speed constraints are not "
               "active", w.any() and (lam_dot[w] >= 0.99 * p.lam_dot_d).all(),
               ticks_unconstrained_settled=int(w.sum()),
               min_lambda_dot_there=float(lam_dot[w].min()) if w.any() else None,
               seconds=float(w.sum() * p.T_s), t_first=float(tl[w][0]) if w.any() else None),
    ]


def _fig12(case: Any, out: dict[str, Any]) -> list[dict[str, Any]]:
    after, saa, qmax = out["tracking_error_after"], out["saa"], case.qdot_max
    tol = 1.0 + FULFILLED_TOL * 10
    ratio_after, joints_after = saa["max_workspace_speed_ratio_after"], \
        saa["max_joint_speed_after"]
    ok_w = ratio_after is not None and ratio_after <= tol
    ok_j = joints_after is not None and (np.asarray(joints_after) <= tol * qmax).all()
    return [
        _claim("12", "the initial position error is made zero (below 1 mm)",
               case.t_1mm is not None, t_below_1mm=case.t_1mm, max_error_after=after["max"],
               rms_error_after=after["rms"]),
        _claim("12", "workspace speed and joint velocities are within limits after the "
               f"initial phase (to {100 * (tol - 1):.0f}% chattering)", ok_w and ok_j,
               max_workspace_speed_ratio_after=ratio_after, max_joint_speed_after=joints_after),
        _claim("12", "velocity limits are exceeded at the beginning (initial error correction)",
               saa["max_joint_speed_before_1cm"] is not None  # None: started within 1 cm
               and (saa["max_workspace_speed_ratio_before_1cm"] > 1.0
                    or (np.asarray(saa["max_joint_speed_before_1cm"]) > qmax).any()),
               max_workspace_speed_ratio_before_1cm=saa["max_workspace_speed_ratio_before_1cm"],
               max_joint_speed_before_1cm=saa["max_joint_speed_before_1cm"]),
    ]


def _task(case: Any, out: dict[str, Any]) -> list[dict[str, Any]]:
    return [_claim("case", "the task completes (lambda reaches 2 pi)", out["finished"],
                   t_finish=out["t_finish"])]


_GROUPS: tuple[Callable[[Any, dict[str, Any]], list[dict[str, Any]]], ...] = (
    _fig7_8, _fig9_10, _fig11, _fig12, _task)


def claims(case: Any, numbers: dict[str, Any]) -> list[dict[str, Any]]:
    """Every Section 7.4 claim, measured: ``numbers`` is the run's `Fig1Analysis.numbers`."""
    return [c for group in _GROUPS for c in group(case, numbers)]
