"""Linear analysis of any diagram (docs/linear.md): `linearize` at an operating point or a
snapshot of a run, `trim` (equilibria), and the frequency-response helpers `bode` and
`margins` (python-control's own functions)."""

from .frequency import bode, bode_figure, channel, margins
from .linearize import linearize
from .signals import LinearizationError, OperatingPoint, label
from .snapshots import from_simulator, run_to
from .trim import TrimError, trim

__all__ = ["LinearizationError", "OperatingPoint", "TrimError", "bode", "bode_figure",
           "channel", "from_simulator", "label", "linearize", "margins", "run_to", "trim"]
