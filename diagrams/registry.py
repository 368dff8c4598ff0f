"""The case registry: every application the ``smcosim`` commands can run, by name.

A *case* is an application of the Fig. 1 scheme (robot, task, constraints, parameter values,
analysis, figures): the two shipped ones are ``section7`` (the paper's PUMA-560) and ``panda``
(the same study on the Franka Panda). `cases()` lists them, `case(name)` finds one; every
command (``smcosim run --case``, ``compare --case``, ``export-fmu --case``, ``export-ssp
--case``, sweep targets
``case:NAME:STUDY``, ``smcosim cases``) goes through them.

Where cases come from
---------------------
1. The built-in cases, registered here directly (`BUILTIN`), so that a source tree run with
   ``PYTHONPATH`` and no installed metadata finds them too.
2. The Python entry-point group ``smcosim.cases`` (`ENTRY_POINT_GROUP`) of every installed
   distribution: a package of one's own adds a case without touching this project, e.g. in
   its ``pyproject.toml``::

       [project.entry-points."smcosim.cases"]
       mine = "my_package.my_case:CASE"

   where ``CASE`` is a `Case` (or a callable returning one). The entry point's name is the
   case's name on the command line (``smcosim run --case mine``). This project declares its
   two built-ins the same way; an entry point whose name is a built-in's and whose target is
   another object is ignored with a `CaseRegistryWarning` (the built-in stays).
3. `register(case)` at run time (Python only).

Everything a `Case` names is a ``"module:attribute"`` string (or the object itself), imported
only when that command runs it, so listing the cases imports no simulation code.
"""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from importlib import metadata
from typing import Any

__all__ = ["BUILTIN", "ENTRY_POINT_GROUP", "PANDA", "SECTION7", "Case", "CaseRegistryWarning",
           "UnknownCaseError", "case", "cases", "describe", "register", "resolve"]

#: The entry-point group that lists cases.
ENTRY_POINT_GROUP = "smcosim.cases"


class UnknownCaseError(ValueError):
    """No case of that name (the message lists the known ones), or the case lacks what the
    command needs."""


class CaseRegistryWarning(UserWarning):
    """An entry point of ``smcosim.cases`` that could not be used (it is skipped)."""


def resolve(ref: Any, what: str) -> Any:
    """The object a ``"module:attribute"`` string names (other objects are returned as is).

    ``what`` names the reference in the error (e.g. ``"case 'panda' run"``).
    """
    if not isinstance(ref, str):
        return ref
    mod, sep, attr = ref.partition(":")
    if not sep or not mod or not attr:
        raise UnknownCaseError(f"{what}: {ref!r} must be 'module:attribute'")
    obj: Any = importlib.import_module(mod)
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise UnknownCaseError(f"{what}: module {mod!r} has no attribute {attr!r}")
        obj = getattr(obj, part)
    return obj


@dataclass(frozen=True)
class Case:
    """One application the commands can run (every callable may be a ``"module:attr"``).

    Attributes
    ----------
    name : str
        The name on the command line (``--case NAME``).
    summary : str
        One line for ``smcosim cases``.
    run : callable
        ``run(out: Path, plant=, integrator=, progress=) -> str``: run the case, write its
        outputs (figures, ``results.npz``, ``summary.json``) into ``out``, return the report
        the command prints. ``smcosim run --case NAME``.
    comparison : callable, optional
        ``comparison() -> (build, analyse)`` for ``smcosim compare --case NAME``
        (`diagrams.fig1.compare.run_variants`).
    build : callable, optional
        ``build(params=None, plant="native") -> Fig1Model``: the case's diagram.
    export : str, optional
        The ``MODULE:ATTR`` diagram ``smcosim export-fmu --case NAME`` exports.
    ssp : str, optional
        ``MODULE:ATTR`` of ``ssp_loop() -> dict``, the loop of FMUs ``smcosim export-ssp
        --case NAME`` packs (`diagrams.fig1.export.servo_loop_ssp`).
    studies : mapping of str to callable
        Sweep targets by name: a sweep spec's ``target = "case:NAME:STUDY"``.
    origin : str
        Where the case came from: ``"built-in"``, ``"entry point <dist>"`` or ``"register"``.
    """

    name: str
    summary: str
    run: Any
    comparison: Any = None
    build: Any = None
    export: str | None = None
    ssp: str | None = None
    studies: Mapping[str, Any] = field(default_factory=dict)
    origin: str = "register"

    def load(self, what: str) -> Any:
        """The object of field ``what`` (imported now); `UnknownCaseError` if the case has
        none."""
        ref = getattr(self, what)
        if ref is None:
            raise UnknownCaseError(f"case {self.name!r} has no {what!r} (it is "
                                   f"{self.origin}; see `diagrams.registry.Case`)")
        return resolve(ref, f"case {self.name!r} {what}")

    def study(self, name: str) -> Any:
        """The sweep target ``name`` of `studies`."""
        if name not in self.studies:
            raise UnknownCaseError(f"case {self.name!r} has no study {name!r}; its studies: "
                                   f"{sorted(self.studies)}")
        return resolve(self.studies[name], f"case {self.name!r} study {name!r}")


_S7 = "diagrams.cases.section7"
#: The shipped cases (also declared as entry points in pyproject.toml, pointing here).
SECTION7 = Case(
    "section7", "the paper's Section 7: the PUMA-560 spray-painting the flower of eq (40)",
    run=f"{_S7}.run:run", comparison=f"{_S7}:comparison", build=f"{_S7}:build_section7",
    export=f"{_S7}.export:controller", ssp=f"{_S7}.export:ssp_loop",
    studies={"gains": f"{_S7}.studies:GainStudy", "robustness": f"{_S7}.studies:RobustnessStudy"},
    origin="built-in")
PANDA = Case(
    "panda", "the Section 7 study on the Franka Emika Panda (7 joints, docs/panda.md)",
    run="diagrams.cases.panda:run_and_write_panda", comparison="diagrams.cases.panda:comparison",
    build="diagrams.cases.panda:build_panda", ssp="diagrams.cases.panda.export:ssp_loop",
    origin="built-in")
BUILTIN: dict[str, Case] = {c.name: c for c in (SECTION7, PANDA)}

_registered: dict[str, Case] = {}
_found: dict[str, Case] | None = None
#: Entry points that failed to load: name -> the error (raised again when that case is asked).
_broken: dict[str, Exception] = {}


def register(new: Case) -> Case:
    """Add ``new`` to the registry for this process (a name already taken is refused)."""
    if not isinstance(new, Case):
        raise TypeError(f"register: expected a diagrams.registry.Case, got {new!r}")
    if new.name in cases():
        raise UnknownCaseError(f"register: a case named {new.name!r} exists already "
                               f"({cases()[new.name].origin})")
    _registered[new.name] = new
    return new


def _from_entry_point(ep: metadata.EntryPoint) -> Case:
    dist = getattr(getattr(ep, "dist", None), "name", None) or "?"
    obj = ep.load()
    got = obj() if callable(obj) and not isinstance(obj, Case) else obj
    if not isinstance(got, Case):
        raise TypeError(f"{ep.value!r} gave {type(got).__name__}, not a diagrams.registry.Case")
    return replace(got, name=ep.name, origin=f"entry point of {dist}")


def _entry_points() -> dict[str, Case]:
    out: dict[str, Case] = {}
    for ep in metadata.entry_points(group=ENTRY_POINT_GROUP):
        if ep.name in BUILTIN:
            if ep.value != f"{__name__}:{ep.name.upper()}":
                warnings.warn(f"entry point {ep.name} = {ep.value!r} of group "
                              f"{ENTRY_POINT_GROUP!r} is ignored: {ep.name!r} is a built-in "
                              "case", CaseRegistryWarning, stacklevel=3)
            continue
        if ep.name in out:
            continue  # the same distribution seen twice on sys.path: the first one counts
        try:
            out[ep.name] = _from_entry_point(ep)
        except Exception as exc:  # a broken plug-in must not stop the other cases
            _broken[ep.name] = exc
            warnings.warn(f"case {ep.name!r} (entry point {ep.value!r}) cannot be loaded: "
                          f"{type(exc).__name__}: {exc}", CaseRegistryWarning, stacklevel=3)
    return out


def cases(refresh: bool = False) -> dict[str, Case]:
    """Every case by name: built-ins, then entry points, then `register`\\ ed ones.

    The entry points are read once per process (``refresh=True`` reads them again, e.g.
    after a distribution was added to ``sys.path``).
    """
    global _found
    if _found is None or refresh:
        _broken.clear()
        _found = _entry_points()
    return {**BUILTIN, **_found, **_registered}


def case(name: str) -> Case:
    """The case ``name``; `UnknownCaseError` listing the known ones (or why it is broken)."""
    known = cases()
    if name in known:
        return known[name]
    if name in _broken:
        exc = _broken[name]
        raise UnknownCaseError(f"case {name!r} cannot be loaded: {type(exc).__name__}: "
                               f"{exc}") from exc
    raise UnknownCaseError(f"no case {name!r}; the cases: {', '.join(sorted(known))} "
                           "(smcosim cases)")


def describe() -> list[tuple[str, str, str, tuple[str, ...]]]:
    """``(name, summary, origin, commands)`` of every case, for ``smcosim cases``."""
    rows = []
    for c in cases().values():
        cmds = ("run",) + tuple(cmd for cmd, fld in (("compare", "comparison"),
                                                     ("export-fmu", "export"),
                                                     ("export-ssp", "ssp"))
                                if getattr(c, fld) is not None)
        cmds += ("sweep",) if c.studies else ()
        rows.append((c.name, c.summary, c.origin, cmds))
    return rows

