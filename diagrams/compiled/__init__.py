"""The compiled mode: a diagram fused into CasADi Functions, generated as C, compiled once.

See docs/compiled.md. `CompiledSimulator` runs any diagram whose blocks all have a symbolic
form with the interpreted `diagrams.Simulator`'s semantics and returns the same `Results`;
`choose_simulator` picks it or the interpreted one (``mode="auto"``).
"""

from .choose import InterpretedFallbackWarning, choose_simulator
from .runner import CompiledSimulator

__all__ = ["CompiledSimulator", "InterpretedFallbackWarning", "choose_simulator"]
