"""A robot of one's own, end to end: ``smcosim run --robot ROBOT.urdf --task TASK.toml``.

The Section 7 study on any serial arm of a URDF file, placed by a task file
(`spec.TaskSpec`, docs/own_robot.md): `run_robot` runs it and returns the `CaseStudy` (the same
analysis, claims and figures as the shipped cases, `diagrams.fig1.case`), `run_and_write_robot`
writes the figures, ``results.npz`` and ``summary.json`` (with a ``robot`` entry saying how
every value was chosen), and `robot_case` makes a registry `Case` of it, so that a package of
one's own can ship ``smcosim run --case mine`` (`diagrams.registry`).
"""

from __future__ import annotations

import dataclasses
import functools
import time
from pathlib import Path
from typing import Any

from diagrams.fig1.case import CaseStudy, run_case, write_and_report
from diagrams.registry import Case

from .build import RobotParams, build_robot, robot_params, robot_task
from .spec import BOUND_CHECK, TaskSpec

__all__ = ["BOUND_CHECK", "RobotParams", "TaskSpec", "build_robot", "robot_case",
           "robot_params", "robot_task", "run_and_write_robot", "run_robot"]

#: The u+ report of each box and the amplitude it sets.
_BOXES = (("u_SMp", "pca"), ("u_SMb", "rrs"))


def _spec(task: str | Path | TaskSpec) -> TaskSpec:
    return task if isinstance(task, TaskSpec) else TaskSpec.from_toml(task)


def run_robot(urdf: str | Path, task: str | Path | TaskSpec, *, plant: Any = "native",
              t_max: float | None = None, progress: bool | None = None,
              integrator: str = "rk4", mode: str = "interpreted") -> CaseStudy:
    """Run the task file's study on the URDF's robot; the `CaseStudy` of the run.

    Everything is checked and chosen before the run (`robot_params`: the points, the joint
    limits and speeds, q(0) by inverse kinematics). Gains ``"from the bound check"`` first take
    a pilot run with the paper's amplitudes, then the smallest amplitude its u+ check asks for
    with a 10 % margin (a box never active in the pilot keeps the paper's). ``t_max``
    (default the task file's, 60 s) bounds each run. ``summary["robot"]`` records every
    choice.
    """
    spec = _spec(task)
    params, account = robot_params(str(urdf), spec)
    limit = float(t_max if t_max is not None else spec.get("scheme", "t_max"))
    kw = dict(plant=plant, t_max=limit, progress=progress, integrator=integrator, mode=mode)
    if any(account["pilot"].values()):
        pilot = run_case(build_robot, params, **kw)
        chosen = {}
        for amp, box in _BOXES:
            if not account["pilot"][amp]:
                continue
            need = (pilot.summary["u_plus"].get(box) or {}).get("smallest_gain_10pct")
            entry = account["gains"][amp]
            entry["pilot"] = {"amplitude": getattr(params, amp), "u_plus_10pct": need}
            if need:
                chosen[amp] = float(need)
                entry.update(value=float(need), **{"from": "the u+ bound check of a pilot run "
                                                   "with the paper's amplitude (10 % margin)"})
            else:
                entry["from"] = "the paper's amplitude (the box was never active in the pilot)"
        params = dataclasses.replace(params, **chosen)
    case = run_case(build_robot, params, **kw)
    case.summary["robot"] = account
    return case


def run_and_write_robot(urdf: str | Path, task: str | Path | TaskSpec, out: Path,
                        plant: Any = "native", integrator: str = "rk4",
                        progress: bool | None = None, figures: dict[str, Any] | None = None,
                        **kwargs: Any) -> str:
    """``smcosim run --robot URDF --task TOML``: `run_robot`, then the outputs into ``out``
    (`diagrams.fig1.case.write_and_report`; ``figures``: the figures' ``fmt`` and ``dpi``);
    returns the report for stdout."""
    t0 = time.perf_counter()
    case = run_robot(urdf, task, plant=plant, integrator=integrator, progress=progress,
                     **kwargs)
    Path(out).mkdir(parents=True, exist_ok=True)
    return write_and_report(case, Path(out), plant, time.perf_counter() - t0, figures)


def robot_case(name: str, urdf: str | Path, task: str | Path, summary: str = "",
               **kwargs: Any) -> Case:
    """A registry `Case` running ``task`` on ``urdf`` (for an entry point of one's own
    package: ``CASE = robot_case("mine", URDF, TASK)``); ``kwargs`` go to `run_robot`."""
    run = functools.partial(run_and_write_robot, str(urdf), str(task), **kwargs)

    def comparison() -> tuple:
        params, _ = robot_params(str(urdf), _spec(task))
        return functools.partial(build_robot, params), CaseStudy

    return Case(name, summary or f"the Section 7 task of {Path(task).name} on {Path(urdf).name}",
                run=run, comparison=comparison)
