"""Alternatives on the same Fig. 1 diagram: adaptive switching gains, and a QP in place of the
PCA and the RRS.

Both edit a built `Fig1Model` in place with `Diagram.replace` (same ports), so everything else
(the path, the SAA, the kinematic controller, the robot and its joint controllers, the
analysis) is the diagram the paper describes.

``use_adaptive_gains(model, ...)``
    the PCA and RRS switching laws with `AdaptiveGain` amplitudes (eqs 22-23, 30-31 followed
    with a margin, `blocks.scheme.switching`); ``use_exact_adaptive_gains`` follows the
    exact bound instead (`blocks.constraints.exact`), with no ceiling.
``use_qp(model, ...)``
    the PCA sub-diagram (Fig. 3) becomes `qp_conditioning` (p*_ref the projection of p_ref
    on the canvas) and the RRS sub-diagram (Fig. 4) becomes `qp_supervisor`, whose
    `QPResolution` returns q̇_d with the canvas also imposed on the tool point.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from blocks import Constant, UnitDelay
from blocks.scheme import PCASwitchingLaw, RRSSwitchingLaw
from blocks.scheme.qp import QPConditioning, QPResolution
from blocks.scheme.switching import AdaptiveGain

from ..diagram import Diagram
from .builder import Fig1Model

__all__ = ["EXACT_MARGIN", "EXACT_RELEASE", "use_adaptive_gains", "use_exact_adaptive_gains",
           "use_qp", "qp_conditioning", "qp_supervisor", "QP_SPEED_HEADROOM"]

#: The QP's joint-speed limit sits this fraction above the SAA's q̇_max: the SAA slows the
#: path when |q̇_d,i| >= q̇_max (eq 12), which a QP saturating exactly at q̇_max would reach
#: or miss by the solver's rounding; 1% is the band the case study's claim of Fig. 12 allows.
QP_SPEED_HEADROOM = 0.01
#: The ``adaptive-exact`` variant's margin over the exact bound and its release time, s: the
#: setting of the margin study (docs/comparison.md) that meets the goals on Section 7.
EXACT_MARGIN = 1.0
EXACT_RELEASE = 0.2


def use_adaptive_gains(model: Fig1Model, margin: float = 0.2, floor_pc: float | None = None,
                       floor_rr: float | None = None, release: float = 0.05,
                       ceiling: float | None = 1.0, follow: str = "paper",
                       reach: float | None = None) -> Fig1Model:
    """Give the PCA and RRS switching laws adaptive amplitudes (in place; returns ``model``).

    Parameters
    ----------
    model : Fig1Model
        From `build_fig1` (the gains follow the bound, whatever ``check_bounds`` says).
    margin : float
        Relative margin over the bound of eqs (22)-(23) and (30)-(31).
    floor_pc, floor_rr : float, optional
        Smallest amplitudes; default 1% of the fixed ones (Section 7.3 vi, vii).
    release : float
        Time constant of the decay to a lower bound, s.
    ceiling : float or None
        Largest amplitude, as a multiple of the fixed one; None: follow the bound however
        high (see docs/comparison.md for what that does on Section 7).
    follow : str
        The bound followed: "paper" (eqs 22-23, 30-31) or "exact".
    reach : float or None
        Largest bound followed, as a multiple of the fixed amplitude; above it the law applies
        the fixed amplitude (`AdaptiveGain.reach`). None: follow the bound however high.
    """
    p = model.params
    T = p.T_s
    pca, rrs = model.diagram.blocks["pca"], model.diagram.blocks["rrs"]
    pca.replace("law", PCASwitchingLaw(
        model.pca_constraints, p.u_SMp, p.alpha_PC, check_bound=True,
        adaptive=AdaptiveGain(margin, floor_pc or 0.01 * p.u_SMp, release,
                              None if ceiling is None else ceiling * p.u_SMp, follow, reach),
        period=T))
    rrs.replace("law", RRSSwitchingLaw(
        model.rrs_constraints, p.u_SMb, p.alpha_RR, m=model.task.p.size1(), check_bound=True,
        adaptive=AdaptiveGain(margin, floor_rr or 0.01 * p.u_SMb, release,
                              None if ceiling is None else ceiling * p.u_SMb, follow, reach),
        period=T))
    return model


def use_exact_adaptive_gains(model: Fig1Model, margin: float = EXACT_MARGIN,
                             release: float = EXACT_RELEASE, floor: float = 0.01,
                             reach: float | None = None) -> Fig1Model:
    """`use_adaptive_gains` following the exact bound (`blocks.constraints.exact`) with the
    relative ``margin``, the ``release`` time constant (s) and no ceiling (the
    ``adaptive-exact`` variant of ``smcosim compare``); ``floor`` is the smallest amplitude as
    a fraction of the fixed ones. The defaults are the setting of the margin study
    (`diagrams.fig1.margin`, docs/comparison.md) that meets the goals on Section 7. ``reach``
    (default None: none) is `AdaptiveGain.reach`, a limit: a bound above ``reach`` times the
    fixed amplitude is not followed (the fixed amplitude is applied there).
    """
    p = model.params
    return use_adaptive_gains(model, margin=margin, floor_pc=floor * p.u_SMp,
                              floor_rr=floor * p.u_SMb, release=release, ceiling=None,
                              follow="exact", reach=reach)


def qp_conditioning(model: Fig1Model, solver: str = "daqp") -> Diagram:
    """The PCA's place (Fig. 3's ports): p*_ref the projection of p_ref on the canvas
    (`QPConditioning`).

    ṗ_ref, p̈_ref and ṗ*_ref (inputs ``p_ref_dot``, ``p_ref_ddot``, ``p_star_dot``) are not
    needed; each ends in a unit delay, so the ports stay those of Fig. 3 without an
    algebraic loop. ``u`` is f_PC itself (no switching signal), ``bound`` 0, ``transversal`` 1.
    """
    T = model.params.T_s
    cs = model.pca_constraints
    d = Diagram("pca")
    d.add(law=QPConditioning(cs, period=T, solver=solver),
          **{f"sink_{k}": UnitDelay(n=cs.n, period=T) for k in ("dot", "ddot", "star_dot")},
          zero=Constant([0.0], period=T), one=Constant([1.0], period=T))
    d.expose_input("p_ref", "law.p_ref")
    d.expose_input("p_ref_dot", "sink_dot.u")
    d.expose_input("p_ref_ddot", "sink_ddot.u")
    d.expose_input("p_star_dot", "sink_star_dot.u")
    for name, src in (("p_star", "law.p_star"), ("f_pc", "law.f_pc"), ("u", "law.f_pc"),
                      ("phi", "law.phi"), ("bound", "zero.y"), ("transversal", "one.y")):
        d.expose_output(name, src)
    return d


def qp_supervisor(model: Fig1Model, **qp: Any) -> Diagram:
    """The RRS's place (Fig. 4's exposed ports) filled by a `QPResolution`.

    ``f_rr`` and ``b`` are the null-space part of q̇_d (P_N q̇_d, what the supervisor adds
    to J†ṗ_d in eq 5); ``u`` is zero (no switching law), ``bound`` 0, ``transversal`` 1.
    Keyword arguments go to `QPResolution` (default joint-speed limit: the SAA's q̇_max plus
    `QP_SPEED_HEADROOM`).
    """
    p = model.params
    n = model.rrs_constraints.n
    qmax = p.qdot_max_vector(n)
    qp.setdefault("qdot_limit", qmax * (1.0 + QP_SPEED_HEADROOM))
    block = QPResolution(model.task.q, model.task.p, model.rrs_constraints,
                         model.pca_constraints, period=p.T_s, **qp)
    d = Diagram("rrs")
    d.add(law=block, zeros=Constant(np.zeros(n), period=p.T_s),
          zero=Constant([0.0], period=p.T_s), one=Constant([1.0], period=p.T_s))
    d.expose_input("q", "law.q")
    d.expose_input("qd", "law.qd")
    d.expose_input("pd_dot", "law.pd_dot")
    for name, src in (("qd_d", "law.qd_d"), ("f_rr", "law.f_rr"), ("u", "zeros.y"),
                      ("phi", "law.phi"), ("bound", "zero.y"),
                      ("transversal", "one.y"), ("b", "law.f_rr")):
        d.expose_output(name, src)
    return d


def use_qp(model: Fig1Model, **qp: Any) -> Fig1Model:
    """Replace the PCA and the RRS of ``model`` by the QP (in place; returns ``model``).

    Keyword arguments go to `QPResolution` (``solver``, ``qdot_limit``, ``gamma_rrs``, ...).
    """
    model.diagram.replace("pca", qp_conditioning(model, qp.get("solver", "daqp")))
    model.diagram.replace("rrs", qp_supervisor(model, **qp))
    return model
