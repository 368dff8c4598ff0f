"""Constraints in CasADi and the u+ bounds of eqs (22), (30), for any robot and task.

- `Constraint`, `ConstraintSet` — σ(x), ∇σ, H, φ = σ + K ∇σᵀẋ (eqs 17, 25), compiled.
- `speed` — the SAA's velocity constraints (11-12).
- `bounds` — lower bounds on u_PC+ (22-23) and u_RR+ (30-31), in u+ and amplitude form;
  `exact` — the least amplitude for which the sliding regime exists (docs/constraints.md);
  `checks` — `pc_bound` / `rr_bound` on arrays, `PCBoundCheck` / `RRBoundCheck` compiled for
  a whole `ConstraintSet`.
- `BoundMonitor` — records gain against bound during a run and reports where it fell short.

The Section 7.1 sets (PCA canvas, RRS) belong to the application:
`diagrams.cases.section7.constraints`.
"""

from blocks.constraints.bounds import BoundResult
from blocks.constraints.checks import PCBoundCheck, RRBoundCheck, pc_bound, rr_bound
from blocks.constraints.constraint import Constraint, ConstraintSet, ConstraintValues
from blocks.constraints.monitor import BoundMonitor, BoundWarning
from blocks.constraints.speed import sigma_SA_J, sigma_SA_W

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
    "sigma_SA_W",
    "sigma_SA_J",
]
