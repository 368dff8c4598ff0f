"""A URDF reader for serial chains: from a ``<robot>`` file to a `SerialChain` (no ROS needed).

``SerialChain.from_urdf(path, base=..., tip=...)`` reads the file with `urdf_chain_parts`,
which walks the joints from the ``base`` link to the ``tip`` link and gives the chain of their
movable joints:

- ``revolute``, ``continuous`` (a revolute joint without range) and ``prismatic`` joints
  become `blocks.robot.links.JointLink` rows: the joint ``origin`` (``xyz``, fixed-axis
  ``rpy``) is the fixed transform, ``axis`` (default ``1 0 0``, normalised) the motion axis;
  frame ``i`` of the chain is the frame of the joint's child link;
- ``fixed`` joints are folded in: into the next movable joint's origin, or, after the last
  one, into the chain's ``tool`` (frame n to the tip link);
- each moving body is the child link of its joint plus every link rigidly attached to it
  (fixed joints, on the path or off it); their ``<inertial>`` (``mass``, ``origin`` of the
  centre-of-mass frame, ``inertia`` tensor in that frame) are combined about the body's COM
  in frame ``i``;
- ``<limit lower upper velocity effort>`` give ``qlim``, ``qd_max`` and ``tau_max``; a
  missing or zero ``velocity``/``effort`` (how many files write "unknown") is no limit, and
  placeholders are flagged with a `URDFPlaceholderWarning`: a missing limit, the same
  ``velocity`` (or ``effort``) on every joint (e.g. 10 rad/s throughout), the same mass and
  inertia on every moving body;
  ``<dynamics damping friction>`` give the joint-side viscous ``B`` and Coulomb
  ``Tc = (friction, -friction)`` (with ``G = 1``); URDF has no motor model, so ``drives``
  may supply ``Jm``, ``G``, ``B``, ``Tc`` per joint.

What a serial chain cannot be is refused with a `ParameterError` naming the element: a link
with two parent joints (closed loop), several root links, a movable joint branching off the
chain (another finger, a second arm on a moving link), a ``mimic`` joint, ``floating`` and
``planar`` joints, a tip that is not below the base; a malformed number names the element and
attribute. Links without ``<inertial>`` are allowed for kinematics; the dynamics methods then
refuse to run, naming them. Links rigidly attached to the base (before the first movable
joint) are fixed to the world and play no part, nor do branches hanging off them.
"""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..core import ParameterError
from .links import JointLink, homogeneous, rpy_matrix

__all__ = ["URDFPlaceholderWarning", "joint_child_link", "urdf_chain_parts"]

_MOVABLE = ("revolute", "continuous", "prismatic")


@dataclass
class _Joint:
    name: str
    type: str
    parent: str
    child: str
    origin: np.ndarray
    element: ET.Element


@dataclass
class _Body:
    """One rigid body: mass, COM and inertia about the COM, in the body's frame."""

    m: float = 0.0
    c: np.ndarray = field(default_factory=lambda: np.zeros(3))
    I: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))  # noqa: E741
    has_inertial: bool = False

    def add(self, m: float, c: np.ndarray, I: np.ndarray) -> None:  # noqa: E741
        """Merge a part (mass, COM, inertia about its COM, all in this body's frame)."""
        total = self.m + m
        c_new = (self.m * self.c + m * c) / total if total > 0 else self.c
        shift = np.zeros((3, 3))
        for mk, ck in ((self.m, self.c), (m, c)):
            d = ck - c_new
            shift += mk * (float(d @ d) * np.eye(3) - np.outer(d, d))
        self.I = self.I + I + shift
        self.m, self.c, self.has_inertial = total, c_new, True


def _numbers(where: str, el: ET.Element | None, attr: str, n: int,
             default: Sequence[float] | None) -> np.ndarray:
    text = None if el is None else el.get(attr)
    if text is None:
        if default is None:
            raise ParameterError(f"{where}: missing attribute {attr!r}")
        return np.asarray(default, dtype=float)
    try:
        vals = np.array([float(v) for v in text.split()])
    except ValueError as exc:
        raise ParameterError(f"{where}: attribute {attr}={text!r} is not {n} numbers") from exc
    if vals.shape != (n,) or not np.all(np.isfinite(vals)):
        raise ParameterError(f"{where}: attribute {attr}={text!r} must be {n} finite numbers")
    return vals


def _number(where: str, el: ET.Element | None, attr: str, default: float | None) -> float | None:
    if el is None or el.get(attr) is None:
        return default
    return float(_numbers(where, el, attr, 1, None)[0])


def _pose(where: str, el: ET.Element | None) -> np.ndarray:
    """The 4x4 transform of an ``<origin xyz rpy>`` element (identity when absent)."""
    xyz = _numbers(where + " <origin>", el, "xyz", 3, (0.0, 0.0, 0.0))
    rpy = _numbers(where + " <origin>", el, "rpy", 3, (0.0, 0.0, 0.0))
    return homogeneous(rpy_matrix(rpy), xyz)


def _load(source: str | Path) -> tuple[ET.Element, str]:
    text = str(source)
    if isinstance(source, Path) or not text.lstrip().startswith("<"):
        path = Path(source)
        label = path.name
        try:
            root = ET.parse(path).getroot()
        except ET.ParseError as exc:
            raise ParameterError(f"URDF {label!r}: not well-formed XML ({exc})") from exc
    else:
        label = "<string>"
        try:
            root = ET.fromstring(text)
        except ET.ParseError as exc:
            raise ParameterError(f"URDF {label}: not well-formed XML ({exc})") from exc
    if root.tag != "robot":
        raise ParameterError(f"URDF {label!r}: the root element is <{root.tag}>, not <robot>")
    return root, label


def _parse(root: ET.Element, label: str) -> tuple[dict[str, ET.Element], list[_Joint]]:
    links: dict[str, ET.Element] = {}
    for el in root.findall("link"):
        nm = el.get("name")
        if not nm:
            raise ParameterError(f"URDF {label!r}: a <link> has no name")
        if nm in links:
            raise ParameterError(f"URDF {label!r}: two links named {nm!r}")
        links[nm] = el
    joints: list[_Joint] = []
    for el in root.findall("joint"):
        nm, kind = el.get("name", ""), el.get("type", "")
        where = f"URDF {label!r}: joint {nm!r}"
        if kind not in _MOVABLE + ("fixed",):
            raise ParameterError(f"{where}: type {kind!r} is not handled (serial chains take "
                                 "revolute, continuous, prismatic and fixed joints)")
        ends = []
        for tag in ("parent", "child"):
            sub = el.find(tag)
            ln = None if sub is None else sub.get("link")
            if ln not in links:
                raise ParameterError(f"{where}: <{tag} link={ln!r}> is not a link of the file")
            ends.append(ln)
        joints.append(_Joint(nm, kind, ends[0], ends[1], _pose(where, el.find("origin")), el))
    return links, joints


def _tree(label: str, links: Mapping[str, ET.Element],
          joints: Sequence[_Joint]) -> tuple[dict[str, _Joint], dict[str, list[_Joint]]]:
    parent_of: dict[str, _Joint] = {}
    children: dict[str, list[_Joint]] = {nm: [] for nm in links}
    for j in joints:
        if j.child in parent_of:
            raise ParameterError(
                f"URDF {label!r}: link {j.child!r} is the child of joints "
                f"{parent_of[j.child].name!r} and {j.name!r}: a closed loop, not a tree")
        parent_of[j.child] = j
        children[j.parent].append(j)
    return parent_of, children


def _path(label: str, links: Mapping[str, ET.Element], parent_of: Mapping[str, _Joint],
          children: Mapping[str, list[_Joint]], base: str | None,
          tip: str | None) -> tuple[str, str, list[_Joint]]:
    roots = [nm for nm in links if nm not in parent_of]
    if base is None:
        if len(roots) != 1:
            raise ParameterError(f"URDF {label!r}: {len(roots)} root links {roots}; "
                                 "give base=")
        base = roots[0]
    if tip is None:
        leaves = [nm for nm in links if not children[nm]]
        if len(leaves) != 1:
            raise ParameterError(f"URDF {label!r}: the tree branches (leaf links {leaves}); "
                                 "give tip=")
        tip = leaves[0]
    for role, nm in (("base", base), ("tip", tip)):
        if nm not in links:
            raise ParameterError(f"URDF {label!r}: {role} link {nm!r} is not in the file")
    path: list[_Joint] = []
    link, seen = tip, {tip}
    while link != base:
        if link not in parent_of:
            raise ParameterError(f"URDF {label!r}: tip link {tip!r} is not below base "
                                 f"link {base!r}")
        j = parent_of[link]
        path.append(j)
        link = j.parent
        if link in seen:
            raise ParameterError(f"URDF {label!r}: joint {j.name!r} closes a loop")
        seen.add(link)
    return base, tip, path[::-1]


def _inertial(label: str, link: ET.Element) -> tuple[float, np.ndarray, np.ndarray] | None:
    el = link.find("inertial")
    if el is None:
        return None
    where = f"URDF {label!r}: link {link.get('name')!r} <inertial>"
    m = _number(where + " <mass>", el.find("mass"), "value", None)
    if m is None or m < 0:
        raise ParameterError(f"{where}: needs <mass value> >= 0, got {m!r}")
    T = _pose(where, el.find("origin"))
    ie = el.find("inertia")
    if ie is None:
        raise ParameterError(f"{where}: has no <inertia>")
    v = {k: _number(where + " <inertia>", ie, k, None)
         for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
    missing = [k for k, x in v.items() if x is None]
    if missing:
        raise ParameterError(f"{where}: <inertia> lacks {missing}")
    Ic = np.array([[v["ixx"], v["ixy"], v["ixz"]], [v["ixy"], v["iyy"], v["iyz"]],
                   [v["ixz"], v["iyz"], v["izz"]]])
    R = T[:3, :3]
    return m, T[:3, 3].copy(), R @ Ic @ R.T


def _body(label: str, links: Mapping[str, ET.Element], children: Mapping[str, list[_Joint]],
          root: str, on_path: set[str], tip: str) -> _Body:
    """The rigid body of link ``root``: it and every link fixed to it, in its frame."""
    body = _Body()
    stack = [(root, np.eye(4))]
    while stack:
        name, T = stack.pop()
        part = _inertial(label, links[name])
        if part is not None:
            m, c, I = part  # noqa: E741
            R = T[:3, :3]
            body.add(m, T[:3, :3] @ c + T[:3, 3], R @ I @ R.T)
        for j in children[name]:
            if j.type == "fixed":
                stack.append((j.child, T @ j.origin))
            elif j.name not in on_path:
                what = "a mimic joint" if j.element.find("mimic") is not None else j.type
                raise ParameterError(
                    f"URDF {label!r}: joint {j.name!r} ({what}) branches off the chain at "
                    f"link {name!r}; branches are not handled (tip is {tip!r})")
    return body


def _limits(where: str, j: _Joint) -> dict[str, Any]:
    el = j.element.find("limit")
    out: dict[str, Any] = {}
    if j.type != "continuous":
        if el is None:
            raise ParameterError(f"{where}: a {j.type} joint needs <limit> (use type "
                                 "'continuous' for an unlimited revolute joint)")
        out["qlim"] = (_number(where + " <limit>", el, "lower", 0.0),
                       _number(where + " <limit>", el, "upper", 0.0))
    for attr, key in (("velocity", "qd_max"), ("effort", "tau_max")):
        v = _number(where + " <limit>", el, attr, None)
        if v is not None and v < 0:
            raise ParameterError(f"{where}: <limit {attr}> must be > 0 (or 0: unknown), got {v!r}")
        out[key] = v if v else None  # 0 is how many URDF files write "unknown"
    dyn = j.element.find("dynamics")
    damping = _number(where + " <dynamics>", dyn, "damping", 0.0)
    fric = _number(where + " <dynamics>", dyn, "friction", 0.0)
    if damping < 0 or fric < 0:
        raise ParameterError(f"{where}: <dynamics damping friction> must be >= 0")
    out.update(B=damping, Tc=(fric, -fric))
    return out


def joint_child_link(source: str | Path, joint: str) -> str:
    """The child link of the joint named ``joint`` (to cut a chain at that joint: its
    ``tip``); a `ParameterError` listing the movable joints when there is none of that name."""
    root, label = _load(source)
    _, joints = _parse(root, label)
    for j in joints:
        if j.name == joint:
            return j.child
    movable = [j.name for j in joints if j.type != "fixed"]
    raise ParameterError(f"URDF {label!r}: no joint {joint!r}; its movable joints: {movable}")


class URDFPlaceholderWarning(UserWarning):
    """A URDF value that looks like a placeholder, not the robot's (see `urdf_chain_parts`)."""


def _flag_placeholders(label: str, links: Sequence[JointLink]) -> None:
    """Warn about limits and inertials that are missing or look made up (module docstring)."""
    names = [lk.name for lk in links]
    for key, attr, use in (("qd_max", "velocity", "the joint speed limits q̇_max (eq 12)"),
                           ("tau_max", "effort", "the torque limits")):
        values = [getattr(lk, key) for lk in links]
        unknown = [nm for nm, v in zip(names, values, strict=True) if v is None]
        if unknown:
            warnings.warn(f"URDF {label!r}: joints {unknown} have no <limit {attr}> (or 0): "
                          f"{use} are unknown there; take them from the robot's datasheet",
                          URDFPlaceholderWarning, stacklevel=3)
        elif len(links) >= 3 and len(set(values)) == 1:
            warnings.warn(f"URDF {label!r}: every joint has <limit {attr}={values[0]:g}>: a "
                          f"placeholder, not {use} of the robot; take them from its datasheet",
                          URDFPlaceholderWarning, stacklevel=3)
    bodies = {(lk.m, *np.round(np.asarray(lk.I, float).ravel(), 12)) for lk in links}
    if len(links) >= 3 and len(bodies) == 1 and links[0].m > 0:
        warnings.warn(f"URDF {label!r}: every moving body has the same mass ({links[0].m:g} kg) "
                      "and inertia: placeholder inertials, so the dynamics are not the robot's",
                      URDFPlaceholderWarning, stacklevel=3)


def urdf_chain_parts(
    source: str | Path,
    *,
    base: str | None = None,
    tip: str | None = None,
    name: str | None = None,
    drives: Sequence[Mapping[str, Any] | None] | None = None,
) -> dict[str, Any]:
    """The `SerialChain` keywords (``links``, ``name``, ``tool``, ``missing_inertial``) of the
    serial chain from link ``base`` to link ``tip`` of a URDF file (`SerialChain.from_urdf`
    builds the chain from them).

    Parameters
    ----------
    source : str or Path
        A file path, or the URDF text itself (a string starting with ``<``).
    base, tip : str, optional
        Link names; defaults: the root link and the only leaf link.
    name : str, optional
        The chain's name; default the ``<robot name>``.
    drives : sequence of n mappings (or None), optional
        Per movable joint, overrides of the drive data ``Jm``, ``G``, ``B``, ``Tc``
        (motor side, see `blocks.robot.chain`), which URDF cannot hold.

    Returns
    -------
    dict
        For `SerialChain`: frame ``i`` is the child link of the ``i``-th movable joint;
        ``tool`` is the fixed transform from frame n to the tip link; ``links[i].name`` the
        joint names.

    Raises
    ------
    ParameterError
        For anything outside a serial chain, naming the element (see the module docstring).
    """
    root, label = _load(source)
    links, joints = _parse(root, label)
    parent_of, children = _tree(label, links, joints)
    base, tip, path = _path(label, links, parent_of, children, base, tip)
    movable = [j for j in path if j.type != "fixed"]
    if not movable:
        raise ParameterError(f"URDF {label!r}: no movable joint between {base!r} and {tip!r}")
    if drives is not None and len(drives) != len(movable):
        raise ParameterError(f"SerialChain.from_urdf: 'drives' must have {len(movable)} "
                             f"entries (one per movable joint), got {len(drives)}")
    on_path = {j.name for j in path}
    out, missing = [], []
    fixed = np.eye(4)
    for j in path:
        if j.type == "fixed":
            fixed = fixed @ j.origin
            continue
        where = f"URDF {label!r}: joint {j.name!r}"
        if j.element.find("mimic") is not None:
            raise ParameterError(f"{where}: mimic joints are not handled")
        axis = _numbers(where + " <axis>", j.element.find("axis"), "xyz", 3, (1.0, 0.0, 0.0))
        if not np.linalg.norm(axis) > 1e-9:
            raise ParameterError(f"{where}: <axis xyz> must not be zero")
        body = _body(label, links, children, j.child, on_path, tip)
        if not body.has_inertial:
            missing.append(j.child)
        kw = _limits(where, j)
        extra = drives[len(out)] if drives is not None else None
        kw.update(dict(extra or {}))
        out.append(JointLink(origin=fixed @ j.origin, axis=tuple(axis), name=j.name,
                             prismatic=j.type == "prismatic", m=body.m, r=tuple(body.c),
                             I=0.5 * (body.I + body.I.T), **kw))
        fixed = np.eye(4)
    _flag_placeholders(label, out)
    chain_name = name if name is not None else (root.get("name") or label)
    return dict(links=out, name=chain_name, tool=fixed, missing_inertial=missing)

