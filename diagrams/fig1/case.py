"""A finished Fig. 1 run of the spray task on any robot: analysis, claims, outputs.

`CaseStudy` is the one analysis of a run (`diagrams.fig1.analysis.Fig1Analysis`) plus what
only the spray task has (link end-points, tool angle, normalised joints, the `SprayLayout`
the figures draw, read from the case's parameters) and the summary:
the analysis' numbers and the claims of Section 7.4 (`diagrams.fig1.claims`); all of that is
its base `diagrams.fig1.spray_run.SprayRun`, what the figures read, and `CaseStudy` adds
writing them. `run_case`
builds a case's diagram with its ``build`` function, runs it until λ reaches its end and
returns the `CaseStudy`; `write_outputs` writes the figures (`diagrams.fig1.figures`),
``results.npz`` and ``summary.json``. Every case (the PUMA-560 of Section 7, the Panda) goes
through these, so their numbers, claims and figures come from the same code. What the
figures need beyond `SchemeParams` (`CaseStudy.check`: a spray task and its layout) is
checked before the run, so a case that lacks it is refused before any time is spent.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from diagrams.results import jsonable

from .limits import signal_limits
from .spray_run import SprayRun

__all__ = ["CaseStudy", "run_case", "run_and_write", "write_and_report", "write_outputs"]

#: The runs of this process, by `memo_key` (every case shares it).
RUNS: dict[str, CaseStudy] = {}


class CaseStudy(SprayRun):
    """A finished case-study run and everything derived from it (a `SprayRun`, see there for
    the attributes), which writes its figures (`diagrams.fig1.figures`)."""

    def write_figures(self, out: Path, **options: Any) -> dict[str, Path]:
        """Write this run's figures into ``out`` (the spray task's Figs 5-12,
        `diagrams.fig1.figures.write_all`; ``options``: its ``fmt`` and ``dpi``); a case with
        figures of its own overrides this, with `check` and `summary`
        (``run_case(..., analysis=ThatClass)``)."""
        from .figures import write_all  # matplotlib: imported only to draw

        return write_all(self, out, **options)

    def figure_tasks(self, out: Path, **options: Any
                     ) -> tuple[dict[str, Path], list[Callable[[], Any]]]:
        """The figures' paths and one task per figure drawing it (`write_outputs` spreads them
        over processes, `diagrams.forked`; ``options``: `write_all`'s ``fmt`` and ``dpi``); a
        case that overrides `write_figures` gets one task calling it (with ``options``) in
        this process (the first task runs in the caller)."""
        if type(self).write_figures is not CaseStudy.write_figures:
            paths: dict[str, Path] = {}
            return paths, [lambda: paths.update(self.write_figures(out, **options))]
        from .figures import DPI, check_figure_options, figure_paths, figure_tasks

        fmt, dpi = options.pop("fmt", "png"), options.pop("dpi", DPI)
        if options:
            raise TypeError(f"figure options {sorted(options)}: only fmt and dpi")
        check_figure_options(fmt, dpi)
        self.signals  # noqa: B018  (computed once here, before `run_forked` forks)
        paths = figure_paths(out, fmt)
        return paths, figure_tasks(self, paths, dpi, fmt)


def memo_key(params: Any, plant: Any, t_max: float, integrator: str,
             build: Callable[..., Any]) -> str | None:
    """A key over everything the run depends on, or None when it cannot be one (a Block)."""
    if isinstance(plant, os.PathLike):
        plant = ["fmu file", str(plant), hashlib.sha256(Path(plant).read_bytes()).hexdigest()]
    elif not isinstance(plant, str):
        return None
    prm = params.to_dict() if params is not None else None
    return json.dumps([type(params).__name__, prm, plant, float(t_max), integrator,
                       f"{build.__module__}.{build.__qualname__}"],
                      sort_keys=True, default=jsonable)


def run_case(build: Callable[..., Any], params: Any = None, plant: Any = "native",
             t_max: float = 60.0, progress: bool | None = None, integrator: str = "rk4",
             cache: bool = True, mode: str = "auto",
             analysis: type[CaseStudy] | None = None) -> CaseStudy:
    """Build a case with ``build``, run it until λ reaches its end; analyse it and measure
    the claims.

    Parameters
    ----------
    build : callable
        ``build(params, plant=...) -> Fig1Model``: the case's diagram
        (`diagrams.cases.section7.build_section7`, `diagrams.cases.panda.build_panda`).
    params : optional
        The parameters ``build`` takes (None: its defaults).
    plant : "native", "fmu", an FMU path or a Block
        See `diagrams.fig1.build_fig1`.
    t_max : float
        Give up (and say so in the summary) if λ has not reached 2π by then, s.
    progress : bool, optional
        Progress bar (default: on a terminal).
    mode : {"auto", "compiled", "interpreted"}
        `diagrams.compiled.CompiledSimulator` whenever the diagram traces and a C compiler
        is there (``"auto"``, with an `InterpretedFallbackWarning` when not), always
        (``"compiled"``) or never (``"interpreted"``: `diagrams.Simulator`); see
        `diagrams.compiled.choose_simulator`. ``results.metadata["mode"]`` and the written
        ``summary.json`` say which ran.
    cache : bool
        Reuse a run of this process with the same parameters, plant, ``t_max``, integrator,
        mode and ``build`` (keyed on all their values; a Block plant is never reused).
    analysis : type, optional
        The case's own analysis: a `CaseStudy` subclass whose `check`, `summary` and
        `write_figures` say what it needs, what it claims and what it draws (default
        `CaseStudy`, the spray task's).
    """
    from diagrams.compiled.choose import check_mode, choose_simulator, run_chosen

    study = CaseStudy if analysis is None else analysis
    if not (isinstance(study, type) and issubclass(study, CaseStudy)):
        raise TypeError(f"run_case: 'analysis' must be a CaseStudy subclass, got {analysis!r}")
    check_mode(mode)

    def key_of(m: str) -> str | None:
        key = memo_key(params, plant, t_max, f"{integrator} {m}", build) if cache else None
        if key is not None and analysis is not None:
            key += f" {study.__module__}.{study.__qualname__}"
        return key

    key = key_of(mode)
    if key is not None and key in RUNS:
        return RUNS[key]
    model = build(params, plant=plant)
    study.check(model)  # what the figures need, before any time is spent
    lam_end = model.lam_end
    until = ("lam.lam", lambda v: v[0] >= lam_end)
    progress_of = ("lam.lam", lambda v: v[0] / lam_end)
    chosen = choose_simulator(model.diagram, mode, integrator, progress, until, progress_of)
    res = run_chosen(chosen, model.diagram, t_max, until, progress_of, integrator, progress)
    res.metadata["mode"] = chosen.mode
    res.metadata["mode_reason"] = chosen.reason
    res.metadata["params"] = model.params.to_dict()
    res.metadata["params_type"] = _ref(type(model.params))
    res.metadata["build"] = _ref(build)  # what a replay rebuilds the case with
    res.metadata["plant"] = plant if isinstance(plant, str) else str(plant) \
        if isinstance(plant, os.PathLike) else type(plant).__name__
    case = study(model, res)
    res.summary["case_study"] = case.summary
    if key is not None:
        RUNS[key] = case
        if mode == "auto":  # the same run as the mode it chose
            RUNS.setdefault(key_of(chosen.mode), case)
    return case


def _ref(obj: Any) -> str | None:
    """``"module:qualname"`` of a module-level function or class, else None."""
    name = f"{getattr(obj, '__module__', '')}:{getattr(obj, '__qualname__', '')}"
    return None if "<" in name or name.startswith(":") or name.endswith(":") else name


def write_outputs(case: CaseStudy, out: Path, plant: str, jobs: int | None = None,
                  figures: dict[str, Any] | None = None) -> dict[str, Any]:
    """Write the figures (``figures``: `write_all`'s ``fmt`` and ``dpi``), ``results.npz``
    (with the signals' limits, `signal_limits`) and ``summary.json`` of ``case`` into ``out``;
    the figures and ``results.npz`` over ``jobs`` processes (`diagrams.forked.run_forked`;
    None: one per core).

    Returns the summary as written (with ``wall_s_simulation``, ``plant`` and ``mode``, the
    simulator that ran: ``"compiled"`` or ``"interpreted"``, added).
    """
    from diagrams.forked import run_forked

    paths, tasks = case.figure_tasks(out, **(figures or {}))  # options checked here
    summary = dict(case.summary)  # computed once, before the processes fork
    case.results.metadata["limits"] = signal_limits(case)
    summary["wall_s_simulation"] = case.results.metadata["wall_s"]
    summary["plant"] = plant
    summary["mode"] = case.results.metadata.get("mode", "interpreted")
    out.mkdir(parents=True, exist_ok=True)
    tasks.append(lambda: case.results.save(out / "results.npz"))  # the figures first
    run_forked(tasks, jobs)
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=jsonable))
    summary["_figures"] = len(paths)
    return summary


def run_and_write(build: Callable[..., Any], out: Path, params: Any = None,
                  plant: Any = "native", integrator: str = "rk4",
                  progress: bool | None = None, figures: dict[str, Any] | None = None,
                  **kwargs: Any) -> str:
    """`run_case` (``kwargs``: its other options, e.g. ``analysis``, ``mode``), then
    `write_and_report` into ``out`` (``figures``: the figures' ``fmt`` and ``dpi``); returns
    the report for stdout."""
    t0 = time.perf_counter()
    case = run_case(build, params, plant=plant, progress=progress, integrator=integrator,
                    **kwargs)
    return write_and_report(case, out, plant, time.perf_counter() - t0, figures)


def write_and_report(case: CaseStudy, out: Path, plant: Any, wall: float,
                     figures: dict[str, Any] | None = None) -> str:
    """`write_outputs` of a finished run, and the report the command prints (``wall``: s)."""
    try:
        summary = write_outputs(case, out, plant if isinstance(plant, str) else "fmu",
                                figures=figures)
    except KeyboardInterrupt as exc:  # the run is complete: keep its results for the caller
        exc.results = case.results
        raise
    held = sum(c["holds"] for c in summary["claims"])
    return (
        f"case study: lambda reached 2*pi at t = {summary['t_finish']:.4f} s "
        f"({summary['steps']} ticks, {case.results.metadata['wall_s']:.2f} s simulation "
        f"{summary['mode']}, "
        f"{wall:.2f} s with post-processing)\n"
        f"claims of Section 7.4: {held} of {len(summary['claims'])} hold (see summary.json)\n"
        f"wrote {summary['_figures']} figures, results.npz and summary.json to {out}\n"
    )
