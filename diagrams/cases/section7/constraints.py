"""The constraints of the paper's simulation, Section 7.1, with the Section 7.3 values as defaults.

* PCA canvas, eqs (32)-(35): planes a, b (vertical) and c, d (horizontal) on p*_ref —
  `pca_canvas`.
* RRS, eqs (36)-(39): side planes e, f for every link end-point p_1..p_6 (p1e..p6e,
  p1f..p6f), normalised joint limits q1..q5 and the tool orientation ``or`` — `rrs_constraints`.
  The robot model is an argument (SX expressions of q), so this module does not depend on it.

p_1 (the end-point of link 1, DH origin o1) is static: σ_p1e and σ_p1f do not depend on q, so
their gradient is zero and φ = σ is constant. `ConstraintSet` keeps them (the paper's 18
constraints) when they hold — they can never become active — and refuses them when violated
(no motion could fix it); see `blocks.constraints.constraint`.

If two end-points coincide (e.g. p_5 = p_4 when both are taken at the wrist centre), their
plane constraints are the same function of q: they become active together with identical
gradients. The switching law is unaffected (k is normalised), but the bound check of
`blocks.constraints.bounds` reports the pair as linearly dependent (transversality failure,
both names), as eq (30) is then undefined.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import casadi as ca
import numpy as np

from blocks.constraints.constraint import Constraint, ConstraintSet
from blocks.core import ParameterError, check_vector
from diagrams.fig1.params import PaperSchemeParams

__all__ = [
    "Q_MID",
    "DQ_MAX",
    "pca_canvas",
    "rrs_constraints",
    "PCA_NAMES",
    "CANVAS",
    "SIDE_PLANES",
    "APPROACH",
    "rrs_names",
]

#: Mid joint positions q_mid of joints 1..5, rad (Section 7.3 xii).
Q_MID = (0.0, math.pi / 2, -math.pi / 2, math.pi / 6, 0.0)
#: Joint maximum ranges of motion Δq_max of joints 1..5, rad (Section 7.3 xii, ref. [23]).
DQ_MAX = (5.55, 4.643, 4.521, 4.887, 3.491)
#: Names of the PCA canvas constraints, eqs (32)-(35).
PCA_NAMES = ("a", "b", "c", "d")
#: Canvas planes y_a, y_b (vertical) and z_c, z_d (horizontal), m (Section 7.3 x).
CANVAS = {"y_a": 0.07, "y_b": -0.37, "z_c": 0.177, "z_d": -0.123}
#: Side planes y_e, y_f, m, and the tool-angle limit β_max, rad (Section 7.3 xi).
SIDE_PLANES = {"y_e": 0.01, "y_f": -0.26, "beta_max": 0.5}
#: Constraint approaching parameters K, s (Section 7.3 iv), as `PaperSchemeParams` holds them:
#: K_PC,i = K_RR,or; the planes' K_RR,pie = K_RR,pif; the joints' K_RR,qi.
APPROACH = {k: getattr(PaperSchemeParams, k) for k in ("K_PC", "K_RR_or", "K_RR_planes",
                                                          "K_RR_joints")}


# ------------------------------------------------------------------------------ validation
def _finite(where: str, name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        msg = f"{where}: parameter {name!r} must be a number, got {value!r}"
        raise ParameterError(msg) from exc
    if not math.isfinite(v):
        raise ParameterError(f"{where}: parameter {name!r} must be finite, got {value!r}")
    return v


def _positive_vector(where: str, name: str, value: float | Sequence[float], n: int) -> np.ndarray:
    """A scalar (broadcast) or a length-n vector of finite values > 0."""
    arr = np.atleast_1d(np.asarray(value, dtype=float))
    if arr.ndim != 1 or arr.size not in (1, n):
        raise ParameterError(
            f"{where}: parameter {name!r} must be a scalar or have length {n}, got shape "
            f"{np.shape(value)}"
        )
    if not np.all(np.isfinite(arr) & (arr > 0)):
        raise ParameterError(f"{where}: parameter {name!r} must be finite and > 0, got {value!r}")
    return np.broadcast_to(arr, (n,)).copy()


def _symbol_vector(where: str, name: str, x: ca.SX | None, n: int, default: str) -> ca.SX:
    if x is None:
        return ca.SX.sym(default, n)
    if not isinstance(x, ca.SX) or x.shape != (n, 1) or not x.is_valid_input():
        raise ParameterError(
            f"{where}: {name!r} must be an SX symbol vector of {n} elements (ca.SX.sym), got "
            f"{getattr(x, 'shape', type(x).__name__)}"
        )
    return x


# ----------------------------------------------------------------------------- PCA (32-35)
def pca_canvas(
    p: ca.SX | None = None,
    y_a: float = CANVAS["y_a"],
    y_b: float = CANVAS["y_b"],
    z_c: float = CANVAS["z_c"],
    z_d: float = CANVAS["z_d"],
    K_PC: float | Sequence[float] = APPROACH["K_PC"],
) -> ConstraintSet:
    """The canvas planes a, b, c, d of the PCA on p*_ref = [x y z]ᵀ, eqs (32)-(35).

    σ_a = y − y_a, σ_b = −(y − y_b), σ_c = z − z_c, σ_d = −(z − z_d).

    Parameters
    ----------
    p : casadi.SX (3,), optional
        Symbol vector of p*_ref; a new ``SX.sym("p_ref_star", 3)`` when None.
    y_a, y_b : float
        Vertical planes, m (Section 7.3 x: 0.07, −0.37); y_a > y_b.
    z_c, z_d : float
        Horizontal planes, m (0.177, −0.123); z_c > z_d.
    K_PC : float or sequence of 4
        Approaching parameters K_PC,i, s (0.03, Section 7.3 iv), in the order a, b, c, d.

    Returns
    -------
    ConstraintSet
        Names ``a, b, c, d`` on x = p.

    Raises
    ------
    ParameterError
        Non-finite planes, y_a <= y_b, z_c <= z_d, or a bad K_PC; the message names it.
    """
    where = "pca_canvas"
    p = _symbol_vector(where, "p", p, 3, "p_ref_star")
    ya, yb = _finite(where, "y_a", y_a), _finite(where, "y_b", y_b)
    zc, zd = _finite(where, "z_c", z_c), _finite(where, "z_d", z_d)
    if not ya > yb:
        raise ParameterError(f"{where}: parameter 'y_a' ({ya}) must be greater than 'y_b' ({yb})")
    if not zc > zd:
        raise ParameterError(f"{where}: parameter 'z_c' ({zc}) must be greater than 'z_d' ({zd})")
    K = _positive_vector(where, "K_PC", K_PC, 4)
    y, z = p[1], p[2]
    sig = (y - ya, -(y - yb), z - zc, -(z - zd))
    cons = [Constraint(nm, s, p, k) for nm, s, k in zip(PCA_NAMES, sig, K, strict=True)]
    return ConstraintSet(cons, p, name="pca")


# ----------------------------------------------------------------------------- RRS (36-39)
def rrs_names(n_points: int = 6, n_joints: int = 5) -> tuple[str, ...]:
    """Constraint names of `rrs_constraints`, in order: p{i}e, p{i}f, q{i}, or."""
    return (
        tuple(f"p{i}e" for i in range(1, n_points + 1))
        + tuple(f"p{i}f" for i in range(1, n_points + 1))
        + tuple(f"q{i}" for i in range(1, n_joints + 1))
        + ("or",)
    )


def _rrs_symbols(where: str, q: ca.SX, points: ca.SX, beta: ca.SX) -> tuple[int, ca.SX, ca.SX]:
    """Check the symbolic arguments of `rrs_constraints`: (n, points 3 x P, beta 1 x 1)."""
    if not isinstance(q, ca.SX) or q.size2() != 1 or not q.is_valid_input():
        raise ParameterError(f"{where}: 'q' must be an SX symbol vector (ca.SX.sym)")
    try:
        pts = ca.SX(points)
    except (TypeError, NotImplementedError, RuntimeError) as exc:
        raise ParameterError(f"{where}: 'points' must be a 3 x P casadi SX matrix") from exc
    if pts.size1() != 3 or pts.size2() < 1:
        raise ParameterError(
            f"{where}: parameter 'points' must be 3 x P (columns p_1..p_P), got {pts.shape}"
        )
    try:
        b = ca.SX(beta)
    except (TypeError, NotImplementedError, RuntimeError) as exc:
        raise ParameterError(f"{where}: 'beta' must be a scalar casadi SX expression") from exc
    if b.shape != (1, 1):
        raise ParameterError(f"{where}: parameter 'beta' must be scalar, got shape {b.shape}")
    return q.size1(), pts, b


def _side_planes(where: str, y_e: float, y_f: float, beta_max: float) -> tuple[float, ...]:
    """y_e > y_f, finite; β_max in (0, π]."""
    ye, yf = _finite(where, "y_e", y_e), _finite(where, "y_f", y_f)
    if not ye > yf:
        raise ParameterError(f"{where}: parameter 'y_e' ({ye}) must be greater than 'y_f' ({yf})")
    bmax = _finite(where, "beta_max", beta_max)
    if not 0 < bmax <= math.pi:
        raise ParameterError(f"{where}: parameter 'beta_max' must be in (0, pi], got {beta_max!r}")
    return ye, yf, bmax


def _joint_ranges(where: str, q_mid: Sequence[float], dq_max: Sequence[float],
                  n: int) -> tuple[np.ndarray, np.ndarray]:
    """q_mid and Δq_max of eq (38): n finite values each, Δq_max > 0."""
    qm = check_vector(where, "q_mid", q_mid, n)
    dq = check_vector(where, "dq_max", dq_max, n)
    if not np.all(dq > 0):
        raise ParameterError(f"{where}: parameter 'dq_max' must be > 0, got {list(dq_max)}")
    return qm, dq


def rrs_constraints(
    q: ca.SX,
    points: ca.SX,
    beta: ca.SX,
    y_e: float = SIDE_PLANES["y_e"],
    y_f: float = SIDE_PLANES["y_f"],
    K_planes: float | Sequence[float] = APPROACH["K_RR_planes"],
    q_mid: Sequence[float] = Q_MID,
    dq_max: Sequence[float] = DQ_MAX,
    K_joints: float | Sequence[float] = APPROACH["K_RR_joints"],
    beta_max: float = SIDE_PLANES["beta_max"],
    K_or: float = APPROACH["K_RR_or"],
) -> ConstraintSet:
    """The C-space constraints of the RRS, eqs (36)-(39), on the joint vector q.

    σ_pie = y_i − y_e, σ_pif = −(y_i − y_f) (eqs 36-37) for each link end-point p_i; σ_qi =
    −1 + |q_norm,i|, q_norm,i = (q_i − q_mid,i)/(Δq_max,i/2) (eq 38); σ_or = β − β_max (39).

    Parameters
    ----------
    q, points, beta : casadi.SX
        The joint symbol vector (n = 5 for the PUMA-560 with joint 6 held); the link
        end-points p_1..p_P (3 x P, P = 6; a static one, like p_1, may be constant) and the
        angle between the tool axis and the painted surface's normal, expressions of q.
    y_e, y_f, beta_max : float
        Side planes, m, y_e > y_f; maximum tool angle, rad, in (0, π] (`SIDE_PLANES`).
    q_mid, dq_max : sequence of n
        Mid joint positions and maximum ranges of motion Δq_max > 0, rad (`Q_MID`, `DQ_MAX`).
    K_planes, K_joints, K_or : float or sequence (2P, n, 1)
        K_RR for p1e..pPe then p1f..pPf, for q1..qn, and for the orientation, s (`APPROACH`).

    Returns
    -------
    ConstraintSet on x = q: p1e..pPe, p1f..pPf, q1..qn, or (2P + n + 1 = 18 for the paper).

    Raises
    ------
    ParameterError
        A bad shape or value, naming the parameter; a static end-point that violates its
        side plane (see the module docstring).
    """
    where = "rrs_constraints"
    n, pts, b = _rrs_symbols(where, q, points, beta)
    P = pts.size2()  # number of link end-points
    ye, yf, bmax = _side_planes(where, y_e, y_f, beta_max)
    Kp = _positive_vector(where, "K_planes", K_planes, 2 * P)
    qm, dq = _joint_ranges(where, q_mid, dq_max, n)
    Kq = _positive_vector(where, "K_joints", K_joints, n)
    Kor = _positive_vector(where, "K_or", K_or, 1)[0]

    cons: list[Constraint] = []
    for i in range(P):
        cons.append(Constraint(f"p{i + 1}e", pts[1, i] - ye, q, Kp[i]))
    for i in range(P):
        cons.append(Constraint(f"p{i + 1}f", -(pts[1, i] - yf), q, Kp[P + i]))
    for i in range(n):
        qn = (q[i] - qm[i]) / (dq[i] / 2)
        cons.append(Constraint(f"q{i + 1}", -1 + ca.fabs(qn), q, Kq[i]))
    cons.append(Constraint("or", b - bmax, q, Kor))
    return ConstraintSet(cons, q, name="rrs")
