"""The task file of ``smcosim run --robot ROBOT.urdf --task TASK.toml``: `TaskSpec`.

The TOML places the paper's Section 7 task (the flower of eq (40) painted on a vertical
canvas, docs/own_robot.md) for one robot. Every key is checked on reading: an unknown key, a
missing required one or a value of the wrong kind is a `ParameterError` naming the table and
key, before anything is built.

Tables and keys (units m, rad, s; "paper" = the Section 7.3 value):

``[robot]`` ``base``, ``tip`` (link names; default the root and the only leaf),
    ``gun_joint`` (the joint whose axis is the spray gun's; it is held at 0; default the last
    movable joint before ``tip``), ``friction``, ``motor_inertia`` (URDF ``<dynamics>``,
    default false).
``[tool]`` ``wrist_to_nozzle`` (required: from the *wrist*, the gun joint's point on its
    axis, to the nozzle), ``standoff`` (d_S, paper 0.25), ``points`` (``"chosen"``, the
    default: `blocks.robot.points.choose_endpoints`; or a list of frame numbers, with the
    wrist and the nozzle after them), ``direction`` (1, the default: the gun points along the
    gun joint's axis as the URDF declares it; −1: against it).
``[path]`` ``centre`` (required: where the flower's centre goes; eq (40) is centred at
    (0.7818, −0.1501, 0.0266)).
``[canvas]`` ``y_a``, ``y_b``, ``z_c``, ``z_d`` (the PCA planes, eqs 32-35; default the
    paper's moved with the path).
``[side_planes]`` ``y_e``, ``y_f`` (eqs 36-37; default the paper's moved with the path),
    ``beta_max`` (eq 39, paper 0.5).
``[joint_speed]`` ``limits`` (``"urdf"``: the URDF's ``<limit velocity>``; or one value per
    task joint, rad/s), ``source`` (required: where the numbers come from, e.g. "KR 16-2
    datasheet"; it is written into ``summary.json``).
``[gains]`` ``u_SMp``, ``u_SMb``: a number, or ``"from the bound check"``: a pilot run with
    the paper's amplitudes (0.15, 5), then the smallest amplitude the u+ bound check of that
    run asks for with a 10 % margin (eqs 22-23, 30-31).
``[start]`` ``e_p0`` (p_ref(0) − p(0), paper (0.05, 0.1, −0.05)), ``tool_axis`` (the gun's
    direction at t = 0, default +x: β(0) = 0), ``guess`` (a first start of the inverse
    kinematics, task joints).
``[scheme]`` any of ``T_s``, ``T_R``, ``K_dj``, ``K_p``, ``alpha_SA``, ``pdot_max``,
    ``lam_dot_d``, ``alpha_PC``, ``alpha_RR``, ``K_PC``, ``K_RR_planes``, ``K_RR_joints``,
    ``K_RR_or`` (default the paper's), ``t_max`` (give up after, default 60 s).
"""

from __future__ import annotations

import math
import numbers
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from blocks import ParameterError

__all__ = ["BOUND_CHECK", "FLOWER_CENTRE", "PAPER", "TaskSpec"]

#: The value of a gain that is to be chosen from the u+ bound check.
BOUND_CHECK = "from the bound check"
#: The centre of the flower of eq (40), m.
FLOWER_CENTRE = (0.7818, -0.1501, 0.0266)
#: Section 7.3's values (i)-(xiii) that a task file may leave out.
PAPER: dict[str, Any] = {
    "T_s": 0.0005, "T_R": 0.005, "K_dj": 100.0, "K_p": 20.0, "alpha_SA": 20.0,
    "pdot_max": 0.6, "lam_dot_d": 1.0, "alpha_PC": 20.0, "alpha_RR": 20.0, "K_PC": 0.03,
    "K_RR_planes": 0.1, "K_RR_joints": 0.1, "K_RR_or": 0.03, "u_SMp": 0.15, "u_SMb": 5.0,
    "standoff": 0.25, "y_a": 0.07, "y_b": -0.37, "z_c": 0.177, "z_d": -0.123, "y_e": 0.01,
    "y_f": -0.26, "beta_max": 0.5, "e_p0": [0.05, 0.1, -0.05], "t_max": 60.0,
}

_TABLES: dict[str, tuple[str, ...]] = {
    "robot": ("base", "tip", "gun_joint", "friction", "motor_inertia"),
    "tool": ("wrist_to_nozzle", "standoff", "points", "direction"),
    "path": ("centre",),
    "canvas": ("y_a", "y_b", "z_c", "z_d"),
    "side_planes": ("y_e", "y_f", "beta_max"),
    "joint_speed": ("limits", "source"),
    "gains": ("u_SMp", "u_SMb"),
    "start": ("e_p0", "tool_axis", "guess"),
    "scheme": ("T_s", "T_R", "K_dj", "K_p", "alpha_SA", "pdot_max", "lam_dot_d", "alpha_PC",
               "alpha_RR", "K_PC", "K_RR_planes", "K_RR_joints", "K_RR_or", "t_max"),
}
_REQUIRED = (("tool", "wrist_to_nozzle"), ("path", "centre"), ("joint_speed", "limits"),
             ("joint_speed", "source"))


def _number(where: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v):
        raise ParameterError(f"{where} must be a finite number, got {v!r}")
    return float(v)


def _numbers(where: str, v: Any, size: int | None = None) -> list[float]:
    if not isinstance(v, list) or (size is not None and len(v) != size):
        raise ParameterError(f"{where} must be a list of {size or 'some'} numbers, got {v!r}")
    return [_number(where, x) for x in v]


@dataclass
class TaskSpec:
    """A task file, read and checked (the module docstring lists the keys).

    Attributes
    ----------
    source : str
        The file it was read from (or ``"<dict>"``).
    table : dict
        The tables as read, with the defaults of `PAPER` filled in where a key was left out.
    """

    source: str
    table: dict[str, dict[str, Any]] = field(default_factory=dict)

    @classmethod
    def from_toml(cls, path: str | Path) -> TaskSpec:
        """Read and check a task file."""
        p = Path(path)
        try:
            data = tomllib.loads(p.read_text())
        except OSError as exc:
            raise ParameterError(f"task file {str(p)!r}: {exc.strerror or exc}") from exc
        except tomllib.TOMLDecodeError as exc:
            raise ParameterError(f"task file {str(p)!r}: not valid TOML ({exc})") from exc
        return cls.from_dict(data, source=str(p))

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "<dict>") -> TaskSpec:
        """Check the tables of a task (as `tomllib` reads them)."""
        where = f"task file {source!r}"
        for name, tbl in data.items():
            if name not in _TABLES or not isinstance(tbl, dict):
                raise ParameterError(f"{where}: unknown table [{name}]; the tables: "
                                     f"{', '.join(_TABLES)}")
            bad = sorted(set(tbl) - set(_TABLES[name]))
            if bad:
                raise ParameterError(f"{where}: [{name}] has unknown keys {bad}; its keys: "
                                     f"{', '.join(_TABLES[name])}")
        for tbl, key in _REQUIRED:
            if key not in data.get(tbl, {}):
                raise ParameterError(f"{where}: [{tbl}] {key} is required (docs/own_robot.md)")
        spec = cls(source, {k: dict(data.get(k, {})) for k in _TABLES})
        spec._check(where)
        return spec

    def get(self, table: str, key: str, default: Any = None) -> Any:
        """A value of the file, else the paper's (`PAPER`), else ``default``."""
        return self.table[table].get(key, PAPER.get(key, default))

    @property
    def shift(self) -> list[float]:
        """Where the flower is moved from eq (40), m: ``centre − FLOWER_CENTRE``."""
        return [c - f for c, f in zip(self.table["path"]["centre"], FLOWER_CENTRE, strict=True)]

    def plane(self, table: str, key: str) -> float:
        """A plane of [canvas] or [side_planes]: given, or the paper's moved with the path."""
        if key in self.table[table]:
            return float(self.table[table][key])
        return float(PAPER[key] + self.shift[1 if key.startswith("y") else 2])

    def _check(self, where: str) -> None:
        t = self.table
        _numbers(f"{where}: [path] centre", t["path"]["centre"], 3)
        for tbl in ("canvas", "side_planes", "scheme"):
            for key, v in t[tbl].items():
                _number(f"{where}: [{tbl}] {key}", v)
        for key in ("wrist_to_nozzle", "standoff"):
            if key in t["tool"] and not _number(f"{where}: [tool] {key}", t["tool"][key]) > 0:
                raise ParameterError(f"{where}: [tool] {key} must be > 0, got {t['tool'][key]}")
        pts = t["tool"].get("points", "chosen")
        if pts != "chosen" and not (isinstance(pts, list) and all(
                isinstance(k, int) and not isinstance(k, bool) for k in pts)):
            raise ParameterError(f"{where}: [tool] points must be \"chosen\" or a list of frame "
                                 f"numbers, got {pts!r}")
        if t["tool"].get("direction", 1) not in (1, -1) or isinstance(
                t["tool"].get("direction", 1), bool):
            raise ParameterError(f"{where}: [tool] direction must be 1 or -1, got "
                                 f"{t['tool']['direction']!r}")
        for key in ("friction", "motor_inertia"):
            if not isinstance(t["robot"].get(key, False), bool):
                raise ParameterError(f"{where}: [robot] {key} must be true or false")
        for key in ("base", "tip", "gun_joint"):
            if key in t["robot"] and not isinstance(t["robot"][key], str):
                raise ParameterError(f"{where}: [robot] {key} must be a name (a string)")
        lim = t["joint_speed"]["limits"]
        if lim != "urdf":
            _numbers(f"{where}: [joint_speed] limits (\"urdf\" or rad/s per task joint)", lim)
        if not isinstance(t["joint_speed"]["source"], str) or not t["joint_speed"]["source"]:
            raise ParameterError(f"{where}: [joint_speed] source must say where the limits "
                                 "come from (a string)")
        for key, v in t["gains"].items():
            if v != BOUND_CHECK and not _number(f"{where}: [gains] {key} (a number or "
                                                f"\"{BOUND_CHECK}\")", v) > 0:
                raise ParameterError(f"{where}: [gains] {key} must be > 0, got {v!r}")
        for key, size in (("e_p0", 3), ("tool_axis", 3), ("guess", None)):
            if key in t["start"]:
                _numbers(f"{where}: [start] {key}", t["start"][key], size)
