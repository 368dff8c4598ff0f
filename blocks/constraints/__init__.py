"""Constraints in CasADi, the Section 7.1 constraint sets and the u+ bounds of eqs (22), (30).

- `Constraint`, `ConstraintSet` — σ(x), ∇σ, H, φ = σ + K ∇σᵀẋ (eqs 17, 25), compiled.
- `section7` — the SAA (11-12), PCA canvas (32-35) and RRS (36-39) constraints.
- `bounds` — lower bounds on u_PC+ (22-23) and u_RR+ (30-31), in u+ and amplitude form;
  `PCBoundCheck` / `RRBoundCheck` compile them for a whole `ConstraintSet`.
- `BoundMonitor` — records gain against bound during a run and reports where it fell short.
"""

from blocks.constraints.bounds import (
    BoundResult,
    PCBoundCheck,
    RRBoundCheck,
    pc_bound,
    rr_bound,
)
from blocks.constraints.constraint import Constraint, ConstraintSet, ConstraintValues
from blocks.constraints.monitor import BoundMonitor, BoundWarning
from blocks.constraints.section7 import pca_canvas, rrs_constraints, sigma_SA_J, sigma_SA_W

__all__ = [
    "Constraint",
    "ConstraintSet",
    "ConstraintValues",
    "BoundResult",
    "pc_bound",
    "rr_bound",
    "PCBoundCheck",
    "RRBoundCheck",
    "BoundMonitor",
    "BoundWarning",
    "pca_canvas",
    "rrs_constraints",
    "sigma_SA_W",
    "sigma_SA_J",
]
