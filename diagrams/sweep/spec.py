"""What a sweep runs: the target, its parameters, the points, the metrics (`SweepSpec`).

A spec names a *target* (``"package.module:name"``, or the object itself), ``fixed``
parameters shared by every point, and how the varying parameters are chosen:

- ``grid``: name -> list of values, the full factorial product;
- ``lhs``: name -> ``[low, high]``, a Latin hypercube of ``samples`` points
  (`scipy.stats.qmc.LatinHypercube`, seeded by ``seed``);
- ``distributions``: name -> ``{"dist": "normal", "loc": 0, "scale": 1, "size": 3}`` (also
  ``uniform`` with ``low``/``high``, ``lognormal`` with ``mean``/``sigma``), drawn for each of
  ``samples`` Monte-Carlo points from that point's own generator.

Every point gets a child of ``numpy.random.SeedSequence(seed)`` (one per point, by index) and
the 63-bit ``seed`` it generates: the point's distributions are drawn from
``default_rng(seed)`` and the target receives the same ``seed`` (for noise), so one point is
reproducible on its own. The grid, the hypercube and the Monte-Carlo samples combine as a
product: grid points x samples.

``metrics`` are dotted paths into the run's summary (``"tracking_error_after.max"``; an
integer segment indexes a list) and ``metric_functions`` name -> ``"module:function"`` (or the
callable) of the run's `Results`, returning a number or a dict of numbers.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import itertools
import json
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["Point", "SweepSpec", "SpecError", "resolve", "project_version"]

#: Columns every row has; parameter and metric names must differ from them.
RESERVED = ("point", "key", "seed", "status", "error", "traceback", "warnings", "wall_s",
            "cpu_s", "worker", "version", "results_file")
_DISTS = {"normal": ("loc", "scale"), "uniform": ("low", "high"), "lognormal": ("mean", "sigma")}


class SpecError(ValueError):
    """A sweep spec that cannot be run; the message names the entry."""


@dataclass(frozen=True)
class Point:
    """One run of a sweep: its index, varying parameters, seed and resume key."""

    index: int
    params: dict[str, Any]
    seed: int
    key: str


def resolve(ref: Any) -> Any:
    """The object named ``"package.module:attribute"``, or ``"case:NAME:STUDY"`` (the study
    of a registered case, `diagrams.registry`); objects are returned as they are."""
    if not isinstance(ref, str):
        return ref
    if ref.startswith("case:"):
        from ..registry import UnknownCaseError, case

        _, name, study = (ref.split(":") + ["", ""])[:3]
        try:
            return case(name).study(study)
        except UnknownCaseError as exc:
            raise SpecError(f"sweep spec: {ref!r}: {exc}") from exc
    mod, sep, attr = ref.partition(":")
    if not sep or not mod or not attr:
        raise SpecError(f"sweep spec: {ref!r} must be 'package.module:name'")
    try:
        obj: Any = importlib.import_module(mod)
    except ImportError as exc:
        raise SpecError(f"sweep spec: cannot import {mod!r} for {ref!r}: {exc}") from exc
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise SpecError(f"sweep spec: {mod!r} has no {attr!r} (for {ref!r})")
        obj = getattr(obj, part)
    return obj


def project_version() -> str:
    """The project's version (pyproject.toml beside the package, else installed metadata)."""
    pyproject = Path(__file__).resolve().parents[2] / "pyproject.toml"
    if pyproject.exists():
        return _pyproject_version(str(pyproject), pyproject.stat().st_mtime_ns)
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("smcosim")
    except PackageNotFoundError:
        return "unknown"


@functools.lru_cache(maxsize=4)
def _pyproject_version(path: str, mtime_ns: int) -> str:
    """The version in ``path`` (parsed once per modification time: every point's key asks)."""
    return str(tomllib.loads(Path(path).read_text())["project"]["version"])


def _ref_name(ref: Any) -> str:
    if isinstance(ref, str):
        return ref
    return f"{getattr(ref, '__module__', '?')}:{getattr(ref, '__qualname__', repr(ref))}"


def _plain(v: Any) -> Any:
    """NumPy values as Python numbers/lists (for JSON keys and the table)."""
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    return v


@dataclass
class SweepSpec:
    """A sweep: target, fixed and varying parameters, seeds and metrics (module docstring).

    Examples
    --------
    >>> spec = SweepSpec("diagrams.sweep.demo:pd_loop", grid={"kp": [10.0, 20.0]},
    ...                  samples=2, distributions={"r0": {"dist": "uniform", "low": 0,
    ...                  "high": 1}}, metrics=["max_error"])
    >>> [sorted(p.params) for p in spec.points()]
    [['kp', 'r0'], ['kp', 'r0'], ['kp', 'r0'], ['kp', 'r0']]
    """

    target: Any
    fixed: dict[str, Any] = field(default_factory=dict)
    grid: dict[str, list[Any]] = field(default_factory=dict)
    lhs: dict[str, list[float]] = field(default_factory=dict)
    distributions: dict[str, dict[str, Any]] = field(default_factory=dict)
    samples: int = 0
    seed: int = 0
    metrics: list[str] = field(default_factory=list)
    metric_functions: dict[str, Any] = field(default_factory=dict)
    keep_results: bool = False
    name: str = "sweep"

    @classmethod
    def from_toml(cls, path: str | Path) -> SweepSpec:
        """Read a spec from a TOML file (top-level keys = the fields of this class)."""
        path = Path(path)
        try:
            data = tomllib.loads(path.read_text())
        except (OSError, tomllib.TOMLDecodeError) as exc:
            raise SpecError(f"sweep spec {path}: {exc}") from exc
        unknown = sorted(set(data) - set(cls.__dataclass_fields__))
        if unknown:
            raise SpecError(f"sweep spec {path}: unknown key(s) {unknown}")
        if "target" not in data:
            raise SpecError(f"sweep spec {path}: 'target' is required")
        return cls(**data).validate()

    def validate(self) -> SweepSpec:
        """Refuse a malformed spec with a `SpecError` naming the entry."""
        for name, values in self.grid.items():
            if not isinstance(values, (list, tuple)) or not values:
                raise SpecError(f"sweep spec: grid {name!r} must be a non-empty list")
        for name, rng in self.lhs.items():
            if len(rng) != 2 or not float(rng[0]) < float(rng[1]):
                raise SpecError(f"sweep spec: lhs {name!r} must be [low, high], low < high, "
                                f"got {rng!r}")
        for name, d in self.distributions.items():
            kind = d.get("dist")
            if kind not in _DISTS or any(k not in d for k in _DISTS.get(kind, ())):
                raise SpecError(f"sweep spec: distribution {name!r} must be one of "
                                f"{ {k: v for k, v in _DISTS.items()} } with its arguments, "
                                f"got {d!r}")
        if (self.lhs or self.distributions) and self.samples < 1:
            raise SpecError("sweep spec: 'samples' must be >= 1 with lhs or distributions")
        names = [*self.grid, *self.lhs, *self.distributions]
        clash = sorted({n for n in names if names.count(n) > 1} | (set(names) & set(self.fixed))
                       | (set(names + self.metrics + list(self.metric_functions))
                          & set(RESERVED)))
        if clash:
            raise SpecError(f"sweep spec: name(s) {clash} used twice or reserved")
        return self

    @property
    def target_name(self) -> str:
        return _ref_name(self.target)

    def _lhs_values(self) -> list[dict[str, float]]:
        from scipy.stats import qmc

        if not self.lhs:
            return [{}] * max(self.samples, 1)
        names = list(self.lhs)
        lo = np.array([float(self.lhs[n][0]) for n in names])
        hi = np.array([float(self.lhs[n][1]) for n in names])
        unit = qmc.LatinHypercube(d=len(names), seed=np.random.default_rng(
            np.random.SeedSequence(self.seed, spawn_key=(2**31,)))).random(self.samples)
        return [dict(zip(names, map(float, row), strict=True))
                for row in qmc.scale(unit, lo, hi)]

    def draw(self, seed: int) -> dict[str, Any]:
        """The Monte-Carlo parameters of the point whose seed is ``seed``."""
        rng = np.random.default_rng(seed)
        out = {}
        for name in sorted(self.distributions):
            d = self.distributions[name]
            a, b = (float(d[k]) for k in _DISTS[d["dist"]])
            size = d.get("size")
            out[name] = _plain(getattr(rng, d["dist"])(a, b, size=size))
        return out

    def key_of(self, params: dict[str, Any]) -> str:
        """Resume key of a point: its parameters, the target, the fixed ones, the version."""
        blob = json.dumps([self.target_name, self.fixed, params, project_version()],
                          sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    def points(self) -> list[Point]:
        """Every point, in order: grid product (outer) x samples (inner)."""
        grid = [dict(zip(self.grid, combo, strict=True))
                for combo in itertools.product(*self.grid.values())] or [{}]
        inner = self._lhs_values()
        n = len(grid) * len(inner)
        children = np.random.SeedSequence(self.seed).spawn(n)
        pts = []
        for i, (g, s) in enumerate(itertools.product(grid, inner)):
            seed = int(children[i].generate_state(1, np.uint64)[0] >> np.uint64(1))
            params = {k: _plain(v) for k, v in {**g, **s, **self.draw(seed)}.items()}
            pts.append(Point(i, params, seed, self.key_of(params)))
        return pts

    def to_dict(self) -> dict[str, Any]:
        """JSON-able copy (callables by name), written beside the table."""
        d = {k: getattr(self, k) for k in self.__dataclass_fields__}
        d["target"] = self.target_name
        d["metric_functions"] = {k: _ref_name(v) for k, v in self.metric_functions.items()}
        return d
