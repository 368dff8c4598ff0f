"""Choosing the simulator of a run: ``mode="auto" | "compiled" | "interpreted"``.

``"auto"`` (the default of `diagrams.fig1.case.run_case`, ``smcosim run``, ``compare`` and
the sweep studies) runs a diagram compiled (`diagrams.compiled.CompiledSimulator`) whenever
it can: every block traces, the integrator is RK4, a C compiler is there and the fused chunk
compiles. Otherwise it runs the interpreted `diagrams.Simulator` and warns with an
`InterpretedFallbackWarning` that says why. ``"compiled"`` never falls back (a block that
does not trace is an error naming it; a chunk that does not compile runs in CasADi's
interpreter, with the `RuntimeWarning` of `blocks.compiled.jit_compile`); ``"interpreted"``
never traces. Either way the `Results` are the
same to round-off (docs/compiled.md) and ``results.metadata["mode"]`` says which ran.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from blocks.compiled import c_compiler
from blocks.core import NotTraceableError

from ..diagram import Diagram
from ..errors import NonFiniteValueError
from ..simulator import Simulator
from .runner import CompiledSimulator

__all__ = ["MODES", "Chosen", "InterpretedFallbackWarning", "check_mode", "choose_simulator",
           "run_chosen", "stopped_at_symbolic_limit"]

#: The run modes, the default first.
MODES = ("auto", "compiled", "interpreted")


class InterpretedFallbackWarning(RuntimeWarning):
    """``mode="auto"`` could not run the diagram compiled and runs it interpreted."""


@dataclass
class Chosen:
    """The simulator a mode chose.

    Attributes
    ----------
    sim : Simulator or CompiledSimulator
        Ready to `run` (a compiled one already holds its chunk for ``until``).
    mode : {"compiled", "interpreted"}
        Which it is.
    reason : str
        Why (for ``"auto"``: what made it fall back, or that the diagram compiled).
    """

    sim: Any
    mode: str
    reason: str
    asked: str = "auto"


def check_mode(mode: Any, what: str = "mode") -> str:
    """``mode`` if it is one of `MODES`, else a `ValueError` naming the choices."""
    if mode not in MODES:
        raise ValueError(f"{what} must be one of {', '.join(map(repr, MODES))}, got {mode!r}")
    return str(mode)


def _why_not_compiled(integrator: str) -> str | None:
    """What rules the compiled mode out before any tracing, or None."""
    if integrator != "rk4":
        return f"integrator {integrator!r} (the compiled mode integrates with rk4)"
    if os.environ.get("SMCOSIM_JIT", "1") == "0":
        return "SMCOSIM_JIT=0 (no C compilation)"
    try:
        c_compiler()
    except OSError as exc:
        return str(exc)
    return None


def choose_simulator(diagram: Diagram, mode: str = "auto", integrator: str = "rk4",
                     progress: bool | None = None,
                     until: tuple[str, Callable[[np.ndarray], Any]] | None = None,
                     progress_of: tuple[str, Any] | None = None,
                     tunable: Sequence[str] = ()) -> Chosen:
    """The simulator ``mode`` asks for, with the chunk for ``until`` compiled when compiled.

    Parameters
    ----------
    diagram : Diagram
        The diagram to run.
    mode : {"auto", "compiled", "interpreted"}
        See the module docstring.
    integrator : str
        The interpreted simulator's integrator; the compiled mode has RK4 only.
    progress : bool or None
        Progress bar (and the compile's status line) on stderr; None: on a terminal.
    until, progress_of : optional
        What the run will be given (`Simulator.run`): the compiled chunk is built for them
        here, so a chunk that fails to compile is known before the run.
    tunable : sequence of str
        Tunable parameters of the compiled mode (`CompiledSimulator`); ignored interpreted.

    Raises
    ------
    ValueError
        For an unknown mode, or ``mode="compiled"`` with another integrator than RK4.
    NotTraceableError
        ``mode="compiled"`` with a block that has no symbolic form (named).

    Warns
    -----
    InterpretedFallbackWarning
        ``mode="auto"`` falling back to the interpreted simulator (says why).
    """
    check_mode(mode)
    if mode == "interpreted":
        return Chosen(Simulator(diagram, integrator=integrator, progress=progress),
                      "interpreted", "mode='interpreted'")
    if mode == "compiled" and integrator != "rk4":
        raise ValueError(f"mode='compiled' integrates with rk4, not {integrator!r}")
    reason = _why_not_compiled(integrator) if mode == "auto" else None
    if reason is None:
        try:
            sim = CompiledSimulator(diagram, progress=progress, tunable=tunable)
            chunk = sim.prepare(until, None if progress_of is None
                                else sim.plan.slot(progress_of[0], "progress_of"))
        except NotTraceableError as exc:
            if mode == "compiled":
                raise
            reason = str(exc)
        else:
            if mode == "compiled" or chunk.fn.fn.is_a("External"):
                return Chosen(sim, "compiled", f"mode={mode!r}: the diagram traces and its "
                                               "C compiled", mode)
            reason = "its fused C did not compile (see the RuntimeWarning before)"
    warnings.warn(f"mode='auto': diagram {diagram.name!r} runs interpreted: {reason}",
                  InterpretedFallbackWarning, stacklevel=2)
    return Chosen(Simulator(diagram, integrator=integrator, progress=progress),
                  "interpreted", reason)


def stopped_at_symbolic_limit(exc: NonFiniteValueError) -> bool:
    """Whether a compiled run stopped on an output that a block declares can be non-finite in
    its symbolic form only (`blocks.core.Block.symbolic_limits`; the exception's
    ``symbolic_limit`` says why): the one stop that a run repeated interpreted gets past.
    The rule shared by `run_chosen`, ``compare`` and the sweep studies."""
    return getattr(exc, "symbolic_limit", None) is not None


def run_chosen(chosen: Chosen, diagram: Diagram, t_end: float, until: Any = None,
               progress_of: Any = None, integrator: str = "rk4",
               progress: bool | None = None) -> Any:
    """``chosen.sim.run(...)``; under ``mode="auto"`` a compiled run stopped at a block's
    symbolic limit (`stopped_at_symbolic_limit`) runs again interpreted, with an
    `InterpretedFallbackWarning`; ``chosen`` then holds the interpreted simulator."""
    try:
        return chosen.sim.run(t_end, until=until, progress_of=progress_of)
    except NonFiniteValueError as exc:
        if not (chosen.asked == "auto" and chosen.mode == "compiled"
                and stopped_at_symbolic_limit(exc)):
            raise
        warnings.warn(f"mode='auto': {exc}; the run is repeated interpreted",
                      InterpretedFallbackWarning, stacklevel=2)
        reason = exc.symbolic_limit
    chosen.sim = Simulator(diagram, integrator=integrator, progress=progress)
    chosen.mode, chosen.reason = "interpreted", f"compiled run stopped: {reason}"
    return chosen.sim.run(t_end, until=until, progress_of=progress_of)
