"""Two sweep targets on the Section 7 case (docs/sweeps.md): the Section 6 gain study and the
Monte-Carlo robustness study. Each is a class the sweep instantiates once per worker: the
PUMA-560, the spray task, the constraint sets, the compiled functions and the diagram are
built there, and a point only sets numbers (gains, perturbations, seeds) and runs.

`GainStudy` varies the switching amplitudes u_SMp (PCA, eq 20) and u_SMb (RRS, eq 28) and the
algorithm period T_s (one diagram per T_s); `RobustnessStudy` perturbs the plant (payload on
link 6, friction, sensor noise, initial joint error) while the controller keeps the nominal
model. Both return the run's `CaseStudy` with a ``study`` section added to its summary: the
numbers the studies plot (`study_numbers`).

Both run compiled by default (``mode="auto"``: compiled whenever a C compiler is there,
`diagrams.compiled.choose_simulator`; docs/compiled.md): what a point changes is a tunable
parameter of the compiled diagram (the amplitudes; the plant's perturbation ``theta``), an
initial state (q0) or a stream (the sensor noise drawn from the seed), so one compiled
diagram serves every point. ``mode="interpreted"`` runs `diagrams.Simulator`.
"""

from __future__ import annotations

import warnings
from dataclasses import replace
from typing import Any

import numpy as np

from blocks import NoisyZeroOrderHold
from blocks.core import check_choice, check_positive, check_vector
from blocks.robot import PerturbedRobotPlant
from diagrams.compiled import CompiledSimulator
from diagrams.compiled.choose import choose_simulator, stopped_at_symbolic_limit
from diagrams.errors import NonFiniteValueError
from diagrams.fig1 import Fig1Model, build_fig1
from diagrams.fig1.analysis import SIGNALS
from diagrams.fig1.case import CaseStudy
from diagrams.protocol import SimulatorProtocol
from diagrams.simulator import Simulator

from .params import Section7Params, section7_models
from .path import flower_path

__all__ = ["GainStudy", "RobustnessStudy", "study_numbers", "chattering"]


def chattering(res: Any, box: str) -> dict[str, float]:
    """Chattering of a switching box: ``box`` is ``"pc"`` (PCA) or ``"rr"`` (RRS).

    ``total_variation_per_s``: total variation of the filtered signal f_PC / f_RR per second;
    ``switching_per_s``: ticks at which the discontinuous u_PC / u_RR (eqs 20 and 28)
    changes, per second. Both over the whole run. A change below 1e-9 of u's largest
    magnitude is roundoff, not a switch (the compiled mode recomputes the RRS action at every
    tick from inputs equal to ~1e-17, where the interpreted law reuses it).
    """
    f, u = res[SIGNALS[f"f_{box}"]], res[SIGNALS[f"u_{box}"]]
    t = res.time(SIGNALS[f"f_{box}"])
    span = float(t[-1] - t[0]) if len(t) > 1 else 1.0
    step = np.abs(np.diff(u, axis=0))
    scale = float(np.abs(u).max()) if u.size else 0.0
    return {"total_variation_per_s": float(np.linalg.norm(np.diff(f, axis=0), axis=1).sum())
            / span,
            "switching_per_s": float((step > 1e-9 * scale).any(axis=1).sum()) / span}


def study_numbers(case: CaseStudy) -> dict[str, Any]:
    """What the studies plot, from one run: violations, chattering, u+ bounds held or not.

    ``u_plus_pca`` / ``u_plus_rrs`` are the largest lower bounds of eqs (22)-(23) and
    (30)-(31) met on the run (the bound checker, `BoundMonitor.smallest_gain` at no margin);
    ``bounds_held`` is 1 when every tick's amplitude was above its bound in both laws.
    ``u_plus_pca_exact`` / ``u_plus_rrs_exact`` and ``exact_held_*`` are the same for the
    exact bound (`blocks.constraints.exact`).
    """
    s, res, law = case.summary, case.results, case.model.diagram
    pca_v = max(v["max_violation_p_ref_star"] for v in s["pca"].values())
    rrs_v = max(v["max_violation"] for k, v in s["rrs"].items() if k != "simultaneous")
    out: dict[str, Any] = {"max_violation_pca": pca_v, "max_violation_rrs": rrs_v,
                           "max_violation": max(pca_v, rrs_v)}
    held = []
    for box, key in (("pca", "pc"), ("rrs", "rr")):
        mon = law.blocks[box].blocks["law"].bound_monitor(res)
        out[f"u_plus_{box}"] = mon.smallest_gain(margin=0.0) if len(mon) else 0.0
        margin = mon.min_margin() if len(mon) else None
        out[f"bounds_held_{box}"] = 1.0 if margin is None or margin >= 0 else 0.0
        exact = law.blocks[box].blocks["law"].bound_monitor(res, exact=True)
        out[f"u_plus_{box}_exact"] = exact.smallest_gain(margin=0.0) if len(exact) else 0.0
        out[f"exact_held_{box}"] = 1.0 if exact.problems() is None else 0.0
        held.append(out[f"bounds_held_{box}"])
        for k, v in chattering(res, key).items():
            out[f"chattering_{box}_{k}"] = v
    out["bounds_held"] = min(held)
    return out


#: The studies' run modes (`diagrams.compiled.choose_simulator`'s).
MODES = ("auto", "compiled", "interpreted")


class _LamReached:
    """The ``until`` condition λ >= λ_end (one object per diagram: the compiled simulator
    memoises its chunk function by the condition it was built for)."""

    def __init__(self, lam_end: float) -> None:
        self.lam_end = lam_end

    def __call__(self, v: Any) -> Any:
        return v[0] >= self.lam_end


class StudySimulator:
    """The simulator of one study diagram, built once, and the ``until`` it runs to.

    Compiled (`CompiledSimulator` with ``tunable`` as tunable parameters) or interpreted.
    A compiled run that stops on a non-finite u+ ``bound`` (more than two active constraints,
    beyond the compiled closed forms, docs/compiled.md) is run again interpreted, with a
    `RuntimeWarning` (recorded in the sweep table's ``warnings``): the point's numbers are
    the interpreted ones either way, and ``summary["study"]["compiled"]`` says which ran.
    """

    def __init__(self, model: Fig1Model, mode: str, tunable: list[str]) -> None:
        self.diagram = model.diagram
        self.until = ("lam.lam", _LamReached(model.lam_end))
        self.sim: SimulatorProtocol = choose_simulator(
            model.diagram, mode, progress=False, until=self.until,
            progress_of=("lam.lam", None), tunable=tunable).sim
        self._interpreted: Simulator | None = None

    def run(self, t_max: float) -> Any:
        """Run to λ_end or ``t_max``; the `Results`."""
        lam_end = self.until[1].lam_end
        progress = ("lam.lam", lambda v: v[0] / lam_end)
        try:
            return self.sim.run(t_max, until=self.until, progress_of=progress)
        except NonFiniteValueError as exc:
            if not (isinstance(self.sim, CompiledSimulator) and stopped_at_symbolic_limit(exc)):
                raise
            warnings.warn(f"{exc}; this point ran interpreted", RuntimeWarning, stacklevel=2)
        if self._interpreted is None:
            self._interpreted = Simulator(self.diagram, progress=False)
        return self._interpreted.run(t_max, until=self.until, progress_of=progress)


def run_model(model: Fig1Model, sim: StudySimulator, t_max: float, plant: str) -> CaseStudy:
    """Run ``sim`` (the `StudySimulator` of ``model.diagram``, built once) until λ reaches
    ``model.lam_end`` or ``t_max``, and analyse it as `run_case_study` does."""
    res = sim.run(t_max)
    res.metadata["params"] = model.params.to_dict()
    res.metadata["plant"] = plant
    case = CaseStudy(model, res)
    res.summary["case_study"] = case.summary
    return case


class _Section7Target:
    """Shared: the Section 7 models, built once from the fixed parameters."""

    def __init__(self, t_max: float = 60.0, mode: str = "auto", **fixed: Any) -> None:
        self.t_max = check_positive(type(self).__name__, "t_max", t_max)
        self.mode = check_choice(type(self).__name__, "mode", mode, MODES)
        self.base = Section7Params(**fixed).validate()
        self.task, self.pca_set, self.rrs_set = section7_models(self.base)

    def _build(self, p: Section7Params, plant: Any = "native") -> Fig1Model:
        q0 = np.concatenate([np.asarray(p.q0, float), [0.0]])
        return build_fig1(p, self.task, self.pca_set, self.rrs_set, flower_path, q0,
                          plant=plant)

    def _finish(self, case: CaseStudy) -> CaseStudy:
        case.summary["study"] = study_numbers(case)
        case.summary["study"]["compiled"] = float(case.results.metadata.get("mode")
                                                  == "compiled")
        return case


class GainStudy(_Section7Target):
    """Sweep target: ``u_SMp``, ``u_SMb`` and ``T_s`` over the Section 7 case.

    Parameters
    ----------
    t_max : float
        Stop each run here if λ has not reached 2π, s (a small value for short test sweeps).
    mode : {"auto", "compiled", "interpreted"}
        Compiled: one compiled diagram per T_s, the amplitudes its tunable parameters.
    **fixed
        Any other `Section7Params` field, the same for every point.
    """

    def __init__(self, t_max: float = 60.0, mode: str = "auto", **fixed: Any) -> None:
        super().__init__(t_max, mode, **fixed)
        self._models: dict[float, tuple[Fig1Model, Any]] = {}

    def __call__(self, params: dict[str, Any], seed: int) -> CaseStudy:
        p = replace(self.base, **params).validate()
        if p.T_s not in self._models:  # the period shapes the diagram: one per T_s
            model = self._build(p)
            self._models[p.T_s] = (model, StudySimulator(
                model, self.mode, ["pca.law.amplitude", "rrs.law.amplitude"]))
        model, sim = self._models[p.T_s]
        blocks = model.diagram.blocks
        blocks["pca"].blocks["law"].set_amplitude(p.u_SMp)
        blocks["rrs"].blocks["law"].set_amplitude(p.u_SMb)
        return self._finish(run_model(replace(model, params=p), sim, self.t_max, "native"))


class RobustnessStudy(_Section7Target):
    """Sweep target: the Section 7 case with the plant perturbed, the controller nominal.

    Parameters
    ----------
    t_max, mode : float, str
        As for `GainStudy`; compiled, the plant's ``theta`` is a tunable parameter and the
        sensor noise a stream drawn from the seed (the same numbers as interpreted).
    noise_q, noise_qd : float
        Standard deviation of the white noise on the sampled q (rad) and q̇ (rad/s).
    **fixed
        Other `Section7Params` fields (the nominal model and conditions).

    Point parameters (all optional): ``payload_mass`` (kg), ``payload_com_z`` (m, along the
    tool axis z_6), ``payload_radius`` (m: inertia ``m r² / 2.5`` about each axis, a solid
    sphere), ``viscous_scale``, ``coulomb_scale`` (x the nominal friction), ``dq0`` (5 joint
    offsets added to the nominal q0, rad: the initial error). The seed drives the noise.
    """

    def __init__(self, t_max: float = 60.0, noise_q: float = 0.0, noise_qd: float = 0.0,
                 mode: str = "auto", **fixed: Any) -> None:
        super().__init__(t_max, mode, **fixed)
        chain = self.task.chain
        self.q0 = np.concatenate([np.asarray(self.base.q0, float), [0.0]])
        self.plant = PerturbedRobotPlant(chain, self.q0)
        self.model = self._build(self.base, plant=self.plant)
        d = self.model.diagram
        TR = self.base.T_R
        self.sensors = (NoisyZeroOrderHold(chain.n, period=TR, std=noise_q),
                        NoisyZeroOrderHold(chain.n, period=TR, std=noise_qd))
        d.replace("sensor_q", self.sensors[0])
        d.replace("sensor_qd", self.sensors[1])
        self.sim = StudySimulator(self.model, self.mode, ["robot.theta"])

    def __call__(self, params: dict[str, Any], seed: int) -> CaseStudy:
        unknown = sorted(set(params) - {"payload_mass", "payload_com_z", "payload_radius",
                                        "viscous_scale", "coulomb_scale", "dq0"})
        if unknown:
            raise KeyError(f"RobustnessStudy: unknown point parameter(s) {unknown}")
        m = float(params.get("payload_mass", 0.0))
        r = float(params.get("payload_radius", 0.0))
        self.plant.set_perturbation(
            payload_mass=m, payload_com=(0.0, 0.0, float(params.get("payload_com_z", 0.0))),
            payload_inertia=[m * r * r / 2.5] * 3 + [0.0] * 3,
            viscous_scale=float(params.get("viscous_scale", 1.0)),
            coulomb_scale=float(params.get("coulomb_scale", 1.0)))
        dq0 = np.zeros(self.task.chain.n)
        dq0[:5] = check_vector("RobustnessStudy", "dq0", params.get("dq0", np.zeros(5)), 5)
        self.plant.q0 = self.q0 + dq0
        ss = np.random.SeedSequence(seed).generate_state(2)
        self.sensors[0].seed, self.sensors[1].seed = int(ss[0]), int(ss[1])
        return self._finish(run_model(self.model, self.sim, self.t_max, "perturbed"))
