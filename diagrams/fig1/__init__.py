"""The Fig. 1-4 scheme of the paper for any robot, task and constraint sets.

- `SchemeParams` (`params`): rates, gains, limits of the scheme, validated;
  `PaperSchemeParams`, the same with Section 7.3's values as defaults.
- `build_fig1` (`builder`): the Fig. 1 diagram from a task on a `SerialChain`, the PCA and
  RRS `ConstraintSet`s, a path and the initial configuration; the sub-diagrams of Figs 2-4
  are in `subdiagrams`.

A case (robot data, path, constraint sets, parameter values) lives in `diagrams.cases`.
"""

from .builder import Fig1Model, build_fig1, check_constraint_set
from .params import PaperSchemeParams, SchemeParams, check_flag, check_number, check_values
from .subdiagrams import path_conditioning, redundancy_supervisor, speed_autoregulation

__all__ = [
    "Fig1Model",
    "PaperSchemeParams",
    "SchemeParams",
    "build_fig1",
    "check_constraint_set",
    "check_flag",
    "check_number",
    "check_values",
    "path_conditioning",
    "redundancy_supervisor",
    "speed_autoregulation",
]
