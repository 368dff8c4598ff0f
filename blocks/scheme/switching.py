"""What the PCA and RRS switching laws share: the pseudo-code's normalised action, the
optional adaptive amplitude that follows a bound, and the replay of the logged bounds and gain
into two `BoundMonitor` s (eqs 22/30 and the exact bound) after a run.

Bounds
------
At every active tick a law evaluates both the bound of eqs (22)-(23) / (30)-(31) (output
``bound``, with ``transversal``) and the exact least amplitude of
`blocks.constraints.exact` (``exact_bound``, with ``exact_feasible``: 0 where no amplitude
holds the active constraints, −1 where the compiled form cannot tell, more than
`LP_MAX_H` active: reported as unavailable, never as a bound). ``check`` says which one
the run's `BoundWarning` is about ("exact" by default; the other is quoted in the same
warning).

Adaptive gains
--------------
Section 6 asks for switching gains "as close as possible to their lower bounds" to limit
chattering; Section 7.3 fixes them by hand. With ``adaptive=AdaptiveGain(margin, floor,
release, ceiling, follow)`` a law applies at tick k the amplitude

    target_k = (1 + margin) · A+_k            (A+_k: the bound followed, in amplitude form)
    A_k      = min(ceiling, max(floor, target_k, a A_{k−1} + (1 − a) target_k)),
    a        = exp(−T / release)

(target_k = 0 when nothing is active); ``follow`` is "paper" (eqs 22-23 / 30-31) or "exact".
With ``reach`` (optional) a bound above ``reach`` times the fixed amplitude is not followed:
the law applies the fixed amplitude there.
The rise to a higher bound is immediate and only the decay is low-pass filtered: a filtered
rise would lag a rising bound and leave the gain below it. The ceiling (optional) caps the
gain; at the ceiling the gain may be below the bound, and the bound monitor reports those
ticks as it does for fixed gains. Where the bound followed is undefined (eqs 22/30 without
transversality, or an infeasible exact LP) the law applies the fixed amplitude it was given
(Section 7.3's hand-tuned value). A_{k−1} is the law's discrete state. Why these choices
(the ceiling, the fallback): docs/choices.md.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ..constraints.exact_lp import LP_MAX_H
from ..constraints.monitor import BoundMonitor, BoundWarning
from ..csplit import RARE_SUFFIX
from ..ports import Output
from ..symbolic import only_where
from ..xp import CASADI, NUMPY, Namespace

#: ||k|| at or below which the action is switched off (pseudo-code lines 5-6).
K_TOL = 1e-6
#: Why the compiled exact bound is missing at a tick (`blocks.constraints.exact.UNAVAILABLE`).
_UNAVAILABLE = ("exact bound unavailable (compiled mode: more than "
                f"{LP_MAX_H} active constraints, or its simplex did not finish)")
#: The bounds a law evaluates: eqs (22)/(30), and the exact one.
BOUNDS = ("paper", "exact")


def normalised_action(k: Any, amplitude: Any, zero: np.ndarray, xp: Namespace = NUMPY) -> Any:
    """u = -k A / ||k|| (eqs 20, 28 in the pseudo-code's fixed-amplitude form); ``zero`` (the
    law's zero vector) if ||k|| <= `K_TOL`. One source for both paths (`blocks.xp`)."""
    nk = xp.length(k)
    return xp.select(nk <= K_TOL, zero, k * (-amplitude / xp.select(nk <= K_TOL, 1.0, nk)))


@dataclass(frozen=True)
class AdaptiveGain:
    """The adaptive amplitude of a switching law (module docstring).

    Attributes
    ----------
    margin : float
        Relative margin over the bound, >= 0 (0.2: Section 6's guideline of
        `BoundMonitor.smallest_gain`).
    floor : float
        Smallest amplitude ever applied, > 0 (same unit as the law's amplitude).
    release : float
        Time constant of the decay towards a lower bound, s, > 0.
    ceiling : float or None
        Largest amplitude ever applied (> floor), or None for none. Where (1 + margin) times
        the bound exceeds it the gain stays at the ceiling and the bound monitor reports the
        ticks below the bound.
    follow : str
        The bound followed: "paper" (eqs 22-23 / 30-31) or "exact"
        (`blocks.constraints.exact`).
    reach : float or None
        Largest bound followed, as a multiple of the law's fixed amplitude (> 0), or None for
        none. Where the bound exceeds it the law applies its fixed amplitude, as where the
        bound is undefined, and the bound monitor reports those ticks below the bound: a
        limit, for bounds the sampled loop cannot apply (docs/comparison.md, the Panda).
    """

    margin: float
    floor: float
    release: float
    ceiling: float | None = None
    follow: str = "paper"
    reach: float | None = None

    def checked(self, who: str) -> AdaptiveGain:
        """Itself, or a `ParameterError` naming the bad field."""
        from ..core import ParameterError

        for name in ("margin", "floor", "release"):
            v = getattr(self, name)
            ok = isinstance(v, (int, float)) and math.isfinite(v) and (
                v >= 0 if name == "margin" else v > 0)
            if not ok:
                raise ParameterError(f"{who}: AdaptiveGain.{name} must be finite and "
                                     f"{'>= 0' if name == 'margin' else '> 0'}, got {v!r}")
        c = self.ceiling
        if c is not None and not (isinstance(c, (int, float)) and math.isfinite(c)
                                  and c > self.floor):
            raise ParameterError(f"{who}: AdaptiveGain.ceiling must be None or finite and > "
                                 f"floor ({self.floor}), got {c!r}")
        r = self.reach
        if r is not None and not (isinstance(r, (int, float)) and math.isfinite(r) and r > 0):
            raise ParameterError(f"{who}: AdaptiveGain.reach must be None or finite and > 0, "
                                 f"got {r!r}")
        if self.follow not in BOUNDS:
            raise ParameterError(f"{who}: AdaptiveGain.follow must be one of {BOUNDS}, got "
                                 f"{self.follow!r}")
        return self


class BoundReporting:
    """Mixin of the PCA and RRS switching laws: their logged ``phi``, ``bound`` and
    ``transversal`` outputs, replayed into a `BoundMonitor` after a run.

    The law needs ``cset`` (its ConstraintSet), ``amplitude``, ``period``, ``name`` and a class
    attribute ``gain_name`` ("u_PC+" or "u_RR+").
    """

    # the outputs both laws declare (u and φ first, each law's own declaration replacing
    # these two in place: the ports keep this order)
    u = Output("n", feedthrough=True, doc="discontinuous signal")
    phi = Output("N", feedthrough=True, doc="φ_i, active when >= 0")
    bound = Output(1, feedthrough=True, doc="lower bound on the amplitude (0: none active)")
    transversal = Output(1, feedthrough=True, doc="1 if the transversality condition holds")
    gain = Output(1, feedthrough=True, doc="the amplitude applied at this tick")
    exact_bound = Output(1, feedthrough=True, doc="least amplitude that holds the active "
                         "constraints (blocks.constraints.exact; 0: none active or none holds)")
    exact_feasible = Output(1, feedthrough=True, doc="0 where no amplitude holds them; -1 "
                            "where the compiled mode cannot tell (exact.UNAVAILABLE)")
    gain_name = "u+"
    bound_check: type = type(None)  # PCBoundCheck or RRBoundCheck
    #: The fixed amplitude may change between runs (`set_amplitude`) without a rebuild: the
    #: compiled mode traces it as a parameter when asked (`blocks.core.Block.tunable`).
    tunable = ("amplitude",)
    #: Traced with MX symbols (`blocks.symbolic.check_traceable`): the compiled code evaluates
    #: the u+ bounds only at ticks where a constraint is active (`_symbolic_bounds`), as the
    #: numeric law does.
    symbolic_branches = True
    #: Where more constraints are active than the compiled closed forms of eqs (22)/(30)
    #: cover (docs/compiled.md), the symbolic ``bound`` is inf; the numeric law computes it.
    symbolic_limits = {"bound": "more active constraints than the compiled u+ bound's closed "
                                "forms"}

    def _init_law(self, constraints: Any, amplitude: float, alpha: float,
                  check_bound: bool, adaptive: AdaptiveGain | None = None,
                  check: str = "exact") -> None:
        """The parameters both laws validate and keep (eqs 20-21, 28-29)."""
        from ..constraints.constraint import ConstraintSet
        from ..core import ParameterError, check_flag, check_positive

        who = type(self).__name__
        if not isinstance(constraints, ConstraintSet):
            raise ParameterError(f"{who}: 'constraints' must be a ConstraintSet")
        self.cset = constraints
        self.N = constraints.N
        self.amplitude = check_positive(who, "amplitude", amplitude)
        self._keep_gain()
        self.alpha = check_positive(who, "alpha", alpha)
        self.check_bound = check_flag(who, "check_bound", check_bound)
        if check not in BOUNDS:
            raise ParameterError(f"{who}: parameter 'check' must be one of {BOUNDS}, got "
                                 f"{check!r}")
        self.check = check
        self._bound = self.bound_check(constraints, self.alpha) if self.check_bound else None
        self._u0 = np.zeros(constraints.n)  # the action when nothing is active
        self._zero = np.zeros(1)
        self._one = np.ones(1)
        if adaptive is not None:
            if not isinstance(adaptive, AdaptiveGain):
                raise ParameterError(f"{who}: 'adaptive' must be an AdaptiveGain or None, "
                                     f"got {adaptive!r}")
            if not self.check_bound:
                raise ParameterError(f"{who}: 'adaptive' gains follow the bound: they need "
                                     "check_bound=True")
            adaptive = adaptive.checked(who)
            self._decay = math.exp(-float(self.period) / adaptive.release)
        self.adaptive = adaptive

    def set_amplitude(self, amplitude: float) -> None:
        """Change the fixed amplitude (u_SMp or u_SMb of eqs 20, 28) between runs, e.g. for a
        gain sweep that builds its diagram once."""
        from ..core import check_positive

        self.amplitude = check_positive(type(self).__name__, "amplitude", amplitude)
        self._keep_gain()

    @property
    def _fixed_gain(self) -> np.ndarray:
        """The fixed amplitude as the ``gain`` output (read from ``amplitude`` each time, so a
        new value is seen however it was set): the constant array `_init_law` and
        `set_amplitude` made while it holds that value, else a new one."""
        amp, const = self.amplitude, self._gain_const
        if type(amp) is float and amp == const[0]:
            return const[1]
        return np.array([amp])

    def _keep_gain(self) -> None:
        """The ``gain`` output's constant array for the fixed amplitude now set."""
        const = np.array([self.amplitude])
        const.setflags(write=False)
        self._gain_const = (self.amplitude, const)

    def initial_state(self) -> np.ndarray | None:
        """The previous applied amplitude (adaptive gains: the floor at t = 0), else None."""
        return None if self.adaptive is None else np.array([self.adaptive.floor])

    def output(self, t: float, x: Any, u: list[np.ndarray]) -> tuple[np.ndarray, ...]:
        """u, φ, bound, transversal, the applied gain, the exact bound and its feasibility
        (the law's ``_law``)."""
        return self._law(x, u)

    #: An adaptive gain's next state is the gain ``output`` applied at this tick: the
    #: simulator hands it over (`blocks.core.Block.update_reads_output`), so the law and its
    #: bounds are not evaluated a second time.
    update_reads_output = True

    def update(self, t: float, x: Any, u: Any, y: tuple[np.ndarray, ...] | None = None
               ) -> Any:
        """Adaptive gains: the amplitude applied at this tick (``y[4]``, this tick's ``gain``
        output; the law evaluated again without ``y``); else no state."""
        if self.adaptive is None:
            return x
        return self._law(x, u)[4] if y is None else y[4]

    def _law(self, x: Any, u: list[np.ndarray]) -> tuple[np.ndarray, ...]:
        raise NotImplementedError

    # symbolic form (compiled mode): the laws give (k, φ, bound, transversal, exact,
    # feasible) in `_symbolic_terms`; the applied gain and the action are composed here
    def _symbolic_terms(self, u: list[Any]) -> tuple[Any, ...]:
        raise NotImplementedError

    def _symbolic_bounds(self, active: Any, u: Any, bounds: Any) -> list[Any]:
        """[amplitude bound, transversal, exact bound, feasible]: ``bounds(u)`` (the law's
        named inputs as SX, four scalars out) where a constraint is active, else (0, 1, 0, 1)
        without evaluating it (`blocks.symbolic.only_where`), as the numeric law returns when
        none is."""
        sym = [ca.SX.sym(f"u{i}", v.sparsity()) for i, v in enumerate(u)]
        fn = ca.Function(f"{self.gain_name[2:4].lower()}_bounds{RARE_SUFFIX}", sym,
                         list(bounds(type(u)(*sym))))  # *_rare: compiled at -O1 (blocks.csplit)
        return only_where(ca.sum1(active) > 0.5, fn, list(u), (0.0, 1.0, 0.0, 1.0))

    def symbolic_output(self, t: Any, x: Any, u: Any, p: Any = None) -> tuple[Any, ...]:
        """The outputs of `output` as CasADi expressions; ``p``: the compiled mode's tunable
        ``amplitude`` (`blocks.symbolic.parameter_tuple`), else the block's own."""
        amplitude = self.amplitude if p is None else p.amplitude
        k, phi, bound, trans, exact, feas = self._symbolic_terms(u)
        bound_followed, defined = (exact, feas) if self._follows_exact else (bound, trans)
        gain = self._applied_gain(None if x is None else x[0], bound_followed, defined > 0.5,
                                  amplitude, CASADI)
        return (normalised_action(k, gain, self._u0, CASADI), phi, bound, trans, gain, exact,
                feas)

    def symbolic_update(self, t: Any, x: Any, u: Any, p: Any = None) -> Any:
        return x if self.adaptive is None else self.symbolic_output(t, x, u, p)[4]

    @property
    def _follows_exact(self) -> bool:
        return self.adaptive is not None and self.adaptive.follow == "exact"

    def _applied_gain(self, prev: Any, bound: Any, defined: Any, fixed: Any,
                      xp: Namespace = NUMPY) -> Any:
        """The amplitude applied at this tick (module docstring), one source for both paths:
        ``fixed`` without an adaptive gain or where the bound followed is not ``defined``;
        ``prev`` the previous applied amplitude (the state)."""
        a = self.adaptive
        if a is None:
            return fixed
        target = (1.0 + a.margin) * bound
        filtered = self._decay * prev + (1.0 - self._decay) * target
        gain = xp.maximum(xp.maximum(a.floor, target), filtered)
        if a.ceiling is not None:
            gain = xp.minimum(gain, a.ceiling)
        if a.reach is not None:  # a bound past the reach is not followed (AdaptiveGain.reach)
            defined = xp.logical_and(defined, bound <= a.reach * fixed)
        return xp.select(defined, xp.vector(gain), fixed)

    def _bound_outputs(self, res: Any, x: Any) -> tuple[np.ndarray, ...]:
        """(bound, transversal, gain, exact, feasible) of an active tick's `BoundResult`."""
        feasible = math.isfinite(res.exact)
        if self._follows_exact:
            gain = self._gain(x, res.exact if feasible else None)
        else:
            gain = self._gain(x, res.amplitude_bound if res.transversal else None)
        return ((np.array([res.amplitude_bound]), self._one) if res.transversal else
                (self._zero, self._zero)) + (gain, np.array([res.exact]) if feasible else
                                             self._zero, self._one if feasible else self._zero)

    def _gain(self, x: np.ndarray | None, amplitude_bound: float | None) -> np.ndarray:
        """The amplitude applied at this tick (numeric, `_applied_gain`); ``None``: bound
        undefined (transversality fails), 0.0: nothing active."""
        if self.adaptive is None:
            return self._fixed_gain
        defined = amplitude_bound is not None
        return self._applied_gain(float(x[0]), amplitude_bound if defined else 0.0, defined,
                                  self._fixed_gain)

    def _monitor(self, logs: dict[str, tuple[np.ndarray, np.ndarray]], exact: bool = False,
                 unavailable: bool = False) -> BoundMonitor:
        """The monitor of eqs (22)/(30), of the exact bound, or (``unavailable``) of the ticks
        where the compiled exact bound is `UNAVAILABLE` (recorded as undefined; left out of
        the exact bound's own monitor)."""
        t, phi = logs["phi"]
        bound = logs["exact_bound" if exact else "bound"][1][:, 0]
        flag = logs["exact_feasible" if exact else "transversal"][1][:, 0]
        trans = flag > 0.5
        keep = ~(flag < -0.5) if exact else np.ones(len(t), bool)
        if unavailable:
            keep, trans = ~keep, np.zeros(len(t), bool)
        gain = logs["gain"][1][:, 0] if "gain" in logs else np.full(len(t), self.amplitude)
        which = "exact bound" if exact else f"eq ({'22' if self.gain_name == 'u_PC+' else '30'})"
        mon = BoundMonitor(f"{self.name} ({self.gain_name} amplitude, {which})",
                           period=float(self.period), capacity=max(len(t), 1),
                           failure=_UNAVAILABLE if unavailable else
                           "no amplitude holds the active constraints" if exact
                           else "transversality failed", strict=not exact)
        rows = np.flatnonzero((phi >= 0).any(axis=1) & keep)
        mon.record_many(t[rows], bound[rows], gain[rows], phi[rows] >= 0, self.cset.names,
                        trans[rows])
        return mon

    def bound_monitor(self, results: Any, exact: bool = False) -> BoundMonitor:
        """The `BoundMonitor` of a finished run, from its results (e.g. to ask
        ``smallest_gain(margin=0.2)``, Section 6's guideline).

        Parameters
        ----------
        results : diagrams.Results
            Results of a run in which this block's outputs were logged.
        exact : bool
            The exact bound's monitor instead of that of eqs (22)/(30).
        """
        ports = [p for p in ("phi", "bound", "transversal", "gain", "exact_bound",
                             "exact_feasible") if f"{self.name}.{p}" in results]
        return self._monitor({p: (results.time(f"{self.name}.{p}"), results[f"{self.name}.{p}"])
                              for p in ports}, exact)

    def summarize(self, logs: dict[str, tuple[np.ndarray, np.ndarray]]) -> dict[str, Any] | None:
        """After a run: both bound checks of the logged ticks (`BoundMonitor.report`, the
        exact one under ``"exact"``); one `BoundWarning` when the gain was below the bound
        of ``check`` (or it was undefined), quoting the other."""
        if not {"phi", "bound", "transversal"} <= logs.keys():
            return None
        paper = self._monitor(logs)
        rep = paper.report(warn=False)
        if not {"exact_bound", "exact_feasible"} <= logs.keys():
            paper.report()
            return rep
        exact = self._monitor(logs, exact=True)
        rep["exact"] = exact.exact_summary()
        gaps = self._monitor(logs, exact=True, unavailable=True)
        rep["exact"]["unavailable"] = gaps.transversality_failures()
        if rep["exact"]["unavailable"]:  # compiled mode only: the check falls back to eq 22/30
            warnings.warn(f"{exact.name}: {gaps.problems()}; the check there is "
                          f"{paper.name}'s alone", BoundWarning, stacklevel=2)
        first, second = (exact, paper) if self.check == "exact" else (paper, exact)
        problem = first.problems()
        if problem is not None:
            other = second.problems() or "holds at every tick"
            # the simulator re-issues a warning raised here at the line of the user's run()
            warnings.warn(f"{first.name}: {problem} [{second.name}: {other}]", BoundWarning,
                          stacklevel=2)
        return rep
