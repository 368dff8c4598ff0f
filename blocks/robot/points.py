"""The link end-points of the RRS side-plane constraints (eqs 36-37), chosen from a chain.

Section 7 keeps the arm between two side planes by constraining the y coordinate of its link
end-points p_1 .. p_P. Which points to take on another robot is not in the paper; a poor choice
hurts the RRS in two ways:

- **collinear triples.** If three points lie on one line for every configuration (e.g. the
  wrist, the flange and the nozzle on the gun axis: ``p_c = p_a + s (p_b − p_a)`` with ``s``
  constant), their gradients satisfy ``∇y_c = (1 − s) ∇y_a + s ∇y_b``: whenever all three
  constraints are active together, the RRS's gradient matrix (eqs 26-29) loses rank, the
  transversality condition of the u+ bound (eqs 30-31) fails and the sliding mode cannot hold
  the three at once. Two points of a line are enough: the line between them stays between
  the planes when they do.
- **twins and static points.** A point that coincides with another (the PUMA's o5 = o4)
  repeats its constraint exactly (a duplicated gradient); a point that never moves (the base)
  gives a constraint no joint can correct.

`choose_endpoints(chain, wrist_to_nozzle, qlim)` samples configurations within the joint
limits and keeps, in this order, the nozzle, the wrist (the gun joint's point on its axis)
and the origins of frames 1 .. n, dropping each candidate that is static, that coincides with
a kept point, or that is collinear with two kept points at every sample; `collinear_triples`
checks a given set of points the same way.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..core import ParameterError
from .chain import SerialChain, _point, _rotate

__all__ = ["EndpointChoice", "choose_endpoints", "collinear_triples"]

#: Points closer than this (m) over every sample coincide; a point moving less is static.
SAME = 1e-9
#: A triple with sin(angle at the first point) below this at every sample is collinear.
COLLINEAR = 1e-6


@dataclass(frozen=True)
class EndpointChoice:
    """The chosen points and why the others were left out.

    Attributes
    ----------
    frames : tuple of int
        The frames (1-based) whose origins are the first end-points, ascending; then come the
        wrist (`blocks.robot.SprayTask` ``p5_offset = 0``) and the nozzle.
    dropped : dict of str to str
        Each candidate left out ("o3", "wrist", ...) and the reason.
    """

    frames: tuple[int, ...]
    dropped: dict[str, str] = field(default_factory=dict)


def _candidates(chain: SerialChain, wrist_to_nozzle: float,
                direction: int) -> tuple[list[str], ca.Function]:
    """Names and a function ``q (chain.n) -> (3, K)`` of every candidate point."""
    q = ca.SX.sym("q", chain.n)
    frames = chain.frames(q)
    last = chain.links[-1]
    wrist = _point(frames[-2], last.joint_point)
    axis = direction * _rotate(frames[-2][:3, :3], last.joint_axis)
    names = ["nozzle", "wrist"] + [f"o{k}" for k in range(1, chain.n + 1)]
    pts = [wrist + wrist_to_nozzle * axis, wrist] + [frames[k - 1][:3, 3]
                                                      for k in range(1, chain.n + 1)]
    return names, ca.Function("candidates", [q], [ca.horzcat(*pts)])


def _samples(chain: SerialChain, qlim: np.ndarray, count: int, seed: int) -> np.ndarray:
    """``count`` configurations (count, chain.n): the mid-range and uniform ones within
    ``qlim`` (rows for the task joints; further joints at 0)."""
    lo, hi = qlim[:, 0], qlim[:, 1]
    rng = np.random.default_rng(seed)
    task = np.vstack([(lo + hi) / 2, rng.uniform(lo, hi, size=(count - 1, len(lo)))])
    return np.hstack([task, np.zeros((count, chain.n - len(lo)))])


def _sine(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """sin of the angle at ``a`` of the triangle (a, b, c), per sample (rows)."""
    u, v = b - a, c - a
    cross = np.linalg.norm(np.cross(u, v), axis=-1)
    return cross / np.maximum(np.linalg.norm(u, axis=-1) * np.linalg.norm(v, axis=-1), 1e-300)


def collinear_triples(points: np.ndarray, names: list[str]) -> list[tuple[str, str, str]]:
    """The triples of ``points`` (S samples, 3, K) that are collinear at every sample."""
    out = []
    for i, j, k in itertools.combinations(range(points.shape[2]), 3):
        a, b, c = points[:, :, i], points[:, :, j], points[:, :, k]
        if (_sine(a, b, c) < COLLINEAR).all() and (_sine(b, c, a) < COLLINEAR).all():
            out.append((names[i], names[j], names[k]))
    return out


def choose_endpoints(chain: SerialChain, wrist_to_nozzle: float, qlim: np.ndarray, *,
                     direction: int = 1, samples: int = 24, seed: int = 0) -> EndpointChoice:
    """Link end-points for eqs (36)-(37) without twins, static points or collinear triples.

    Parameters
    ----------
    chain : SerialChain
        The robot; its last joint is the spray gun's axis (held at 0 in the samples).
    wrist_to_nozzle : float
        Wrist to nozzle along the gun axis, m (`blocks.robot.SprayTask`).
    qlim : ndarray (n, 2)
        Ranges of the task joints (the first n = chain.n − 1), where the samples are drawn.
    direction : {1, -1}
        The gun along ± the last joint's axis (`blocks.robot.SprayTask`).
    samples, seed
        How many configurations, and their seed.
    """
    names, fn = _candidates(chain, wrist_to_nozzle, direction)
    Q = _samples(chain, np.asarray(qlim, float), samples, seed)
    P = np.stack([np.asarray(fn(q)) for q in Q])  # (S, 3, K)
    kept: list[int] = []
    dropped: dict[str, str] = {}
    for i, name in enumerate(names):
        moves = np.abs(P[:, :, i] - P[0, :, i]).max()
        twin = next((names[k] for k in kept if np.abs(P[:, :, i] - P[:, :, k]).max() < SAME),
                    None)
        line = next(((names[a], names[b]) for a, b in itertools.combinations(kept, 2)
                     if collinear_triples(P[:, :, [a, b, i]], ["a", "b", "c"])), None)
        if moves < SAME and name != "nozzle":
            dropped[name] = "static: no joint moves it, so no joint can correct its constraint"
        elif twin is not None:
            dropped[name] = f"coincides with {twin}: the same constraint twice"
        elif line is not None:
            dropped[name] = (f"collinear with {line[0]} and {line[1]} in every configuration: "
                             "the three side-plane gradients would be dependent")
        else:
            kept.append(i)
    if 1 not in kept:  # the wrist is SprayTask's p5 slot: keep it, it was dropped as a twin
        raise ParameterError(f"choose_endpoints: the wrist of {chain.name!r} was dropped "
                         f"({dropped.get('wrist')}); give the points by hand")
    frames = tuple(sorted(int(names[k][1:]) for k in kept if names[k].startswith("o")))
    return EndpointChoice(frames, dropped)
