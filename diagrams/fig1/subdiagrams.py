"""The sub-diagrams of the paper's Figs 2-4 (SAA, PCA, RRS) for n task joints, m coordinates."""

from __future__ import annotations

from typing import Any

import numpy as np

from blocks import ButterworthLowPass2, Constant, FirstOrderLowPass, Product, Sum, UnitDelay
from blocks.core import Block
from blocks.scheme import (
    JointSpeedLaw,
    NullSpace,
    PCASwitchingLaw,
    RedundancyResolution,
    RRSSwitchingLaw,
    WorkspaceSpeedLaw,
)

from ..diagram import Diagram
from .params import SchemeParams

__all__ = ["speed_autoregulation", "path_conditioning", "redundancy_supervisor"]


def speed_autoregulation(p: SchemeParams, T: Any, m: int = 3, n: int = 5) -> Diagram:
    """Fig. 2 (eqs 13-15, split per Section 7.1.1): λ̇ = f_SA,W f_SA,J λ̇_d.

    Inputs ``pd_dot`` (m), ``qd_d`` (n); outputs ``lam_dot``, ``f_w``, ``f_j``, ``u_w``,
    ``u_j``, ``sigma_w``, ``sigma_j``. The filters start at 0: the task starts at rest.
    """
    d = Diagram("saa")
    d.add(
        law_w=WorkspaceSpeedLaw(p.pdot_max, m=m, period=T),
        law_j=JointSpeedLaw(p.qdot_max, n=n, period=T),
        filt_w=FirstOrderLowPass(p.alpha_SA, period=T),
        filt_j=FirstOrderLowPass(p.alpha_SA, period=T),
        lam_dot_d=Constant([p.lam_dot_d], period=T),
        scale=Product((1, 1, 1), period=T),
    )
    d.wire("""
        law_w.u -> filt_w.u; law_j.u -> filt_j.u; filt_w.y -> scale.u1; filt_j.y -> scale.u2
        lam_dot_d.y -> scale.u3
    """)
    d.expose_input("pd_dot", "law_w.pd_dot")
    d.expose_input("qd_d", "law_j.qd_d")
    for name, src in (("lam_dot", "scale.y"), ("f_w", "filt_w.y"), ("f_j", "filt_j.y"),
                      ("u_w", "law_w.u"), ("u_j", "law_j.u"), ("sigma_w", "law_w.sigma"),
                      ("sigma_j", "law_j.sigma")):
        d.expose_output(name, src)
    return d


def path_conditioning(p: SchemeParams, T: Any, cset: Any, p_ref0: np.ndarray) -> Diagram:
    """Fig. 3 (eqs 18-21): p*_ref = p_ref + f_PC, f_PC the Butterworth-filtered switching law.

    The law reads p*_ref and ṗ*_ref of the previous tick through unit delays (the pseudo-code
    calls PCA(p_ref, p*_ref, ṗ*_ref) before updating them); both start from p_ref(0) and 0.
    Inputs ``p_ref``, ``p_ref_dot``, ``p_ref_ddot``, ``p_star_dot``; outputs ``p_star``,
    ``f_pc``, ``u``, ``phi``, ``bound``, ``transversal``.
    """
    m = len(p_ref0)
    d = Diagram("pca")
    d.add(
        law=PCASwitchingLaw(cset, p.u_SMp, p.alpha_PC, check_bound=p.check_bounds, period=T),
        filt=ButterworthLowPass2(p.alpha_PC, n=m, period=T),
        add=Sum("++", n=m, period=T),
        prev_p_star=UnitDelay(n=m, x0=p_ref0, period=T),
        prev_p_star_dot=UnitDelay(n=m, period=T),
    )
    d.wire("""
        law.u -> filt.u; filt.y -> add.u2; add.y -> prev_p_star.u; prev_p_star.y -> law.p_star
        prev_p_star_dot.y -> law.p_star_dot
    """)
    d.expose_input("p_ref", "add.u1", "law.p_ref")
    d.expose_input("p_ref_dot", "law.p_ref_dot")
    d.expose_input("p_ref_ddot", "law.p_ref_ddot")
    d.expose_input("p_star_dot", "prev_p_star_dot.u")
    for name, src in (("p_star", "add.y"), ("f_pc", "filt.y"), ("u", "law.u"),
                      ("phi", "law.phi"), ("bound", "law.bound"),
                      ("transversal", "law.transversal")):
        d.expose_output(name, src)
    return d


def redundancy_supervisor(p: SchemeParams, T: Any, task: Any, cset: Any,
                          b_c: Block | None = None) -> Diagram:
    """Fig. 4 (eqs 26-29) with eq (5): q̇_d = J†ṗ_d + B (b_c + f_RR).

    ``task`` has ``n`` joints, ``m`` coordinates and ``compile().kinematics`` (q -> p, J).
    Inputs ``q``, ``qd``, ``pd_dot``; outputs ``qd_d``, ``f_rr``, ``u``, ``phi``,
    ``bound``, ``transversal``, ``b`` (the ports a replacement, e.g. the QP, must have).
    """
    n, m = task.n, task.m
    kin = task.compile().kinematics
    d = Diagram("rrs")
    d.add(
        nullspace=NullSpace(lambda q: kin(q)[1], n, m, period=T),
        law=RRSSwitchingLaw(cset, p.u_SMb, p.alpha_RR, check_bound=p.check_bounds, period=T),
        filt=FirstOrderLowPass(p.alpha_RR, n=n, period=T),
        b_c=b_c if b_c is not None else Constant(np.zeros(n) if p.b_c is None else p.b_c,
                                                 period=T),
        add=Sum("++", n=n, period=T),
        resolve=RedundancyResolution(n, m, period=T),
    )
    d.wire("""
        nullspace.B -> law.B resolve.B; nullspace.jpinv -> law.jpinv resolve.jpinv
        b_c.y -> add.u1 law.b_c; law.u -> filt.u; filt.y -> add.u2; add.y -> resolve.b
    """)
    d.expose_input("q", "nullspace.q", "law.q")
    d.expose_input("qd", "law.qd")
    d.expose_input("pd_dot", "law.pd_dot", "resolve.pd_dot")
    for name, src in (("qd_d", "resolve.qd_d"), ("f_rr", "filt.y"), ("u", "law.u"),
                      ("phi", "law.phi"), ("bound", "law.bound"),
                      ("transversal", "law.transversal"), ("b", "add.y")):
        d.expose_output(name, src)
    return d
