"""Standard Denavit-Hartenberg serial chains in CasADi: kinematics and rigid-body dynamics.

A chain is a list of `DHLink` rows. Link ``i`` (1-based) carries frame ``i``; the transform
from frame ``i-1`` to frame ``i`` is the standard (distal) DH product

    A_i(q_i) = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i),

with ``theta_i = q_i + offset_i`` for a revolute joint (``d_i = q_i + offset_i`` for a
prismatic one). Joint ``i`` moves about/along the z axis of frame ``i-1``.

Everything is built as CasADi SX expressions of symbolic joint vectors, once, and exported
as `casadi.Function` objects; per-tick code calls them through
`blocks.compiled.CompiledFunction`.

Dynamics conventions (identical to the Robotics Toolbox, MATLAB release 7.1 ``rne`` and
roboticstoolbox-python ``DHRobot.rne``):

- gravity is ``[0, 0, -9.81]`` m/s² in the base frame by default (the base is accelerated
  upwards by ``-gravity`` in the recursion);
- the joint torque includes, when switched on, the reflected motor inertia
  ``G² Jm q̈`` and the friction torque ``|G| (B |G| q̇ + Tc(q̇))`` that the motor must
  overcome, where ``Tc(q̇) = Tc+`` for ``q̇ > 0``, ``Tc-`` for ``q̇ < 0`` (``Tc-`` is normally
  negative) and 0 at rest. ``B``, ``Tc`` and ``Jm`` are referred to the motor side, hence
  the ``|G|`` factors (the PUMA has negative gear ratios on joints 1 and 3).

The robot equation is then ``tau = M(q) q̈ + h(q, q̇)`` and the forward dynamics
``q̈ = M(q)⁻¹ (tau − h(q, q̇))`` (Section 7 of the paper simulates the PUMA-560 this way).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

__all__ = ["DHLink", "SerialChain", "dh_transform"]

GRAVITY = (0.0, 0.0, -9.81)


def _finite(name: str, value: Any) -> float:
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"DHLink: parameter {name!r} must be finite, got {value!r}")
    return v


def _inertia_matrix(value: Any) -> np.ndarray:
    """A 3x3 inertia about the COM from a 3x3 array or ``[Ixx Iyy Izz Ixy Iyz Ixz]``."""
    arr = np.asarray(value, dtype=float)
    if arr.shape == (3, 3):
        mat = arr.copy()
    elif arr.shape == (6,):
        xx, yy, zz, xy, yz, xz = arr
        mat = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    elif arr.shape == (3,):
        mat = np.diag(arr)
    else:
        raise ValueError(
            f"DHLink: parameter 'I' must be 3x3, a 6-vector [Ixx Iyy Izz Ixy Iyz Ixz] or a "
            f"3-vector of principal moments, got shape {arr.shape}"
        )
    if not np.all(np.isfinite(mat)):
        raise ValueError(f"DHLink: parameter 'I' must be finite, got {mat.tolist()}")
    if not np.allclose(mat, mat.T, rtol=0.0, atol=1e-12):
        raise ValueError(f"DHLink: parameter 'I' must be symmetric, got {mat.tolist()}")
    return 0.5 * (mat + mat.T)


@dataclass(frozen=True)
class DHLink:
    """One row of a standard-DH table with the link's inertial and drive parameters.

    Parameters
    ----------
    a, d, alpha : float
        DH link length (m), link offset (m) and twist (rad).
    offset : float
        Joint-coordinate offset: ``theta = q + offset`` (revolute) or ``d = q + offset``
        (prismatic; then the ``d`` field is ignored).
    m : float
        Link mass (kg), >= 0.
    r : sequence of 3 floats
        Centre of mass in the link's own frame ``i`` (m).
    I : array_like
        Inertia about the COM in frame ``i`` axes (kg m²): 3x3, or the 6-vector
        ``[Ixx Iyy Izz Ixy Iyz Ixz]`` (Robotics Toolbox order), or 3 principal moments.
    Jm : float
        Motor (armature) inertia, motor side (kg m²).
    G : float
        Gear ratio (motor speed / joint speed); may be negative.
    B : float
        Viscous friction, motor side (N m s/rad).
    Tc : (float, float)
        Coulomb friction ``(Tc+, Tc-)``, motor side (N m): the torque for positive and for
        negative joint velocity (``Tc-`` is normally negative).
    prismatic : bool
        True for a sliding joint.
    qlim : (float, float) or None
        Joint range, informative only.
    """

    a: float = 0.0
    d: float = 0.0
    alpha: float = 0.0
    offset: float = 0.0
    m: float = 0.0
    r: Sequence[float] = (0.0, 0.0, 0.0)
    I: Any = field(default_factory=lambda: np.zeros((3, 3)))  # noqa: E741
    Jm: float = 0.0
    G: float = 1.0
    B: float = 0.0
    Tc: Sequence[float] = (0.0, 0.0)
    prismatic: bool = False
    qlim: Sequence[float] | None = None

    def __post_init__(self) -> None:
        for name in ("a", "d", "alpha", "offset", "m", "Jm", "G", "B"):
            object.__setattr__(self, name, _finite(name, getattr(self, name)))
        if self.m < 0:
            raise ValueError(f"DHLink: parameter 'm' must be >= 0, got {self.m!r}")
        if self.Jm < 0:
            raise ValueError(f"DHLink: parameter 'Jm' must be >= 0, got {self.Jm!r}")
        r = np.asarray(self.r, dtype=float)
        if r.shape != (3,) or not np.all(np.isfinite(r)):
            raise ValueError(f"DHLink: parameter 'r' must be 3 finite numbers, got {self.r!r}")
        tc = np.asarray(self.Tc, dtype=float)
        if tc.shape != (2,) or not np.all(np.isfinite(tc)):
            raise ValueError(
                f"DHLink: parameter 'Tc' must be (Tc+, Tc-), 2 finite numbers, got {self.Tc!r}"
            )
        object.__setattr__(self, "r", tuple(r.tolist()))
        object.__setattr__(self, "Tc", tuple(tc.tolist()))
        object.__setattr__(self, "I", _inertia_matrix(self.I))
        object.__setattr__(self, "prismatic", bool(self.prismatic))
        if self.qlim is not None:
            lo, hi = (float(v) for v in self.qlim)
            object.__setattr__(self, "qlim", (lo, hi))


def dh_transform(theta: Any, d: Any, a: float, alpha: float) -> ca.SX:
    """The standard-DH homogeneous transform ``Rz(theta) Tz(d) Tx(a) Rx(alpha)`` (4x4 SX)."""
    ct, st = ca.cos(theta), ca.sin(theta)
    ca_, sa = math.cos(alpha), math.sin(alpha)
    # exact zeros for the common twists keep the expressions small
    ca_ = 0.0 if abs(ca_) < 1e-15 else ca_
    sa = 0.0 if abs(sa) < 1e-15 else sa
    return ca.vertcat(
        ca.horzcat(ct, -st * ca_, st * sa, a * ct),
        ca.horzcat(st, ct * ca_, -ct * sa, a * st),
        ca.horzcat(0.0, sa, ca_, d),
        ca.horzcat(0.0, 0.0, 0.0, 1.0),
    )


def _check_flag(value: bool | None, default: bool) -> bool:
    return default if value is None else bool(value)


class SerialChain:
    """A standard-DH serial manipulator: frames, Jacobians, RNE, M(q), forward dynamics.

    Parameters
    ----------
    links : sequence of DHLink
        Base to tip.
    name : str
        Used in Function names and messages.
    gravity : sequence of 3 floats
        Gravitational acceleration in the base frame (m/s²); default ``[0, 0, -9.81]``.
    friction : bool
        Default for the friction flag of the dynamics methods (viscous + Coulomb).
    motor_inertia : bool
        Default for the reflected motor inertia ``G² Jm`` flag of the dynamics methods.

    Attributes
    ----------
    n : int
        Number of joints.
    q, qd, qdd, tau : casadi.SX
        The symbols (n x 1) the exported Functions are built from.

    Notes
    -----
    The CasADi `Function` objects are built on first request and cached per flag setting,
    so ``chain.forward_dynamics_function()`` can be called by several blocks for free.
    """

    def __init__(
        self,
        links: Sequence[DHLink],
        name: str = "chain",
        gravity: Sequence[float] = GRAVITY,
        friction: bool = True,
        motor_inertia: bool = True,
    ) -> None:
        links = tuple(links)
        if not links:
            raise ValueError(f"SerialChain {name!r}: needs at least one link")
        for i, link in enumerate(links):
            if not isinstance(link, DHLink):
                raise TypeError(f"SerialChain {name!r}: link {i} is {type(link).__name__}, "
                                "not DHLink")
        g = np.asarray(gravity, dtype=float)
        if g.shape != (3,) or not np.all(np.isfinite(g)):
            raise ValueError(f"SerialChain {name!r}: gravity must be 3 finite numbers, "
                             f"got {gravity!r}")
        self.links = links
        self.name = str(name)
        self.n = len(links)
        self.gravity = g
        self.friction = bool(friction)
        self.motor_inertia = bool(motor_inertia)
        self.q = ca.SX.sym("q", self.n)
        self.qd = ca.SX.sym("qd", self.n)
        self.qdd = ca.SX.sym("qdd", self.n)
        self.tau = ca.SX.sym("tau", self.n)
        self._cache: dict[tuple, ca.Function] = {}

    def __repr__(self) -> str:
        kinds = "".join("P" if lk.prismatic else "R" for lk in self.links)
        return f"<SerialChain {self.name!r} {kinds}>"

    # -- kinematics -----------------------------------------------------------------------
    def _vector(self, q: Any, what: str = "q") -> ca.SX:
        q = ca.SX(q) if not isinstance(q, ca.SX) else q
        if q.shape != (self.n, 1):
            raise ValueError(f"SerialChain {self.name!r}: {what} must be {self.n}x1, "
                             f"got {q.shape}")
        return q

    def link_transform(self, i: int, qi: Any) -> ca.SX:
        """``A_i``: frame ``i-1`` to frame ``i`` (``i`` is 1-based), for joint value ``qi``."""
        link = self.links[i - 1]
        if link.prismatic:
            return dh_transform(0.0, qi + link.offset, link.a, link.alpha)
        return dh_transform(qi + link.offset, link.d, link.a, link.alpha)

    def frames(self, q: Any = None) -> list[ca.SX]:
        """Base-to-link frames ``T_1 .. T_n`` (4x4 SX each) at joint vector ``q``.

        ``q`` defaults to the chain's symbol; pass any n x 1 SX expression (e.g. with some
        joints fixed) to get frames of that expression.
        """
        q = self.q if q is None else self._vector(q)
        out = []
        T = ca.SX.eye(4)
        for i in range(self.n):
            T = ca.mtimes(T, self.link_transform(i + 1, q[i]))
            out.append(T)
        return out

    def jacobian(self, q: Any = None, tool: Any = None) -> ca.SX:
        """Geometric Jacobian (6 x n, ``[v; omega]`` in the base frame) of the tip frame.

        Parameters
        ----------
        q : SX, optional
            Joint vector expression (defaults to the chain's symbol).
        tool : array_like (4x4), optional
            Constant transform from frame n to the tool point.
        """
        q = self.q if q is None else self._vector(q)
        frames = self.frames(q)
        tip = frames[-1] if tool is None else ca.mtimes(frames[-1], ca.SX(np.asarray(tool)))
        p_tip = tip[:3, 3]
        cols = []
        prev = [ca.SX.eye(4)] + frames[:-1]
        for i, link in enumerate(self.links):
            z = prev[i][:3, 2]
            if link.prismatic:
                cols.append(ca.vertcat(z, ca.SX.zeros(3)))
            else:
                cols.append(ca.vertcat(ca.cross(z, p_tip - prev[i][:3, 3]), z))
        return ca.horzcat(*cols)

    # -- dynamics -------------------------------------------------------------------------
    def rne(
        self,
        q: Any = None,
        qd: Any = None,
        qdd: Any = None,
        *,
        gravity: Sequence[float] | None = None,
        friction: bool | None = None,
        motor_inertia: bool | None = None,
    ) -> ca.SX:
        """Joint torques by the recursive Newton-Euler algorithm (n x 1 SX).

        Outward recursion of the angular velocity ``w``, angular acceleration ``wd`` and
        linear acceleration ``a`` of each frame origin (expressed in the link's own frame,
        base accelerated by ``-gravity``), then inward recursion of the force ``f`` and
        moment ``nm`` (about origin ``i-1``) that link ``i-1`` exerts on link ``i``,
        expressed in frame ``i``; the joint torque is the projection on the joint axis, plus the
        drive terms of the module docstring when switched on.

        Parameters
        ----------
        q, qd, qdd : SX, optional
            Joint position, velocity, acceleration expressions (default: the chain symbols).
        gravity : 3 floats, optional
            Overrides the chain's gravity (``[0, 0, 0]`` for the inertia matrix).
        friction, motor_inertia : bool, optional
            Override the chain's defaults.
        """
        q = self.q if q is None else self._vector(q, "q")
        qd = self.qd if qd is None else self._vector(qd, "qd")
        qdd = self.qdd if qdd is None else self._vector(qdd, "qdd")
        g = self.gravity if gravity is None else np.asarray(gravity, dtype=float)
        use_fric = _check_flag(friction, self.friction)
        use_jm = _check_flag(motor_inertia, self.motor_inertia)

        z = ca.SX([0.0, 0.0, 1.0])
        w = ca.SX.zeros(3)
        wd = ca.SX.zeros(3)
        acc = ca.SX(-g)
        rots: list[ca.SX] = []   # R_i: rotation of frame i in frame i-1
        pstars: list[ca.SX] = []  # origin i relative to origin i-1, in frame i
        forces: list[ca.SX] = []
        moments: list[ca.SX] = []
        for i, link in enumerate(self.links):
            A = self.link_transform(i + 1, q[i])
            R = A[:3, :3]
            Rt = R.T
            dval = q[i] + link.offset if link.prismatic else link.d
            pstar = ca.vertcat(link.a, dval * math.sin(link.alpha), dval * math.cos(link.alpha))
            if link.prismatic:
                w_new = ca.mtimes(Rt, w)
                wd_new = ca.mtimes(Rt, wd)
                acc_new = (ca.mtimes(Rt, acc + z * qdd[i]) + ca.cross(wd_new, pstar)
                           + 2 * ca.cross(w_new, ca.mtimes(Rt, z * qd[i]))
                           + ca.cross(w_new, ca.cross(w_new, pstar)))
            else:
                wd_new = ca.mtimes(Rt, wd + z * qdd[i] + ca.cross(w, z * qd[i]))
                w_new = ca.mtimes(Rt, w + z * qd[i])
                acc_new = (ca.cross(wd_new, pstar) + ca.cross(w_new, ca.cross(w_new, pstar))
                           + ca.mtimes(Rt, acc))
            w, wd, acc = w_new, wd_new, acc_new
            r = ca.SX(np.asarray(link.r))
            Ic = ca.SX(link.I)
            a_com = ca.cross(wd, r) + ca.cross(w, ca.cross(w, r)) + acc
            forces.append(link.m * a_com)
            moments.append(ca.mtimes(Ic, wd) + ca.cross(w, ca.mtimes(Ic, w)))
            rots.append(R)
            pstars.append(pstar)

        tau = []
        f = ca.SX.zeros(3)
        nm = ca.SX.zeros(3)
        for i in range(self.n - 1, -1, -1):
            link = self.links[i]
            r = ca.SX(np.asarray(link.r))
            if i == self.n - 1:
                f_next, n_next = ca.SX.zeros(3), ca.SX.zeros(3)
            else:
                Rn = rots[i + 1]
                f_next, n_next = ca.mtimes(Rn, f), ca.mtimes(Rn, nm)
            # moment about origin i-1 of: the outer link's reaction (acting at origin i) and
            # this link's inertial force (acting at its COM)
            nm = (n_next + ca.cross(pstars[i], f_next)
                  + ca.cross(pstars[i] + r, forces[i]) + moments[i])
            f = f_next + forces[i]
            axis = ca.mtimes(rots[i].T, z)  # joint axis z_{i-1} in frame i
            t = ca.dot(f if link.prismatic else nm, axis)
            if use_jm and link.Jm != 0.0:
                t = t + link.G**2 * link.Jm * qdd[i]
            if use_fric:
                gabs = abs(link.G)
                if link.B != 0.0:
                    t = t + gabs * gabs * link.B * qd[i]
                tcp, tcm = link.Tc
                if tcp != 0.0 or tcm != 0.0:
                    t = t + gabs * (tcp * (qd[i] > 0) + tcm * (qd[i] < 0))
            tau.append(t)
        return ca.vertcat(*reversed(tau))

    def inertia(self, q: Any = None, *, motor_inertia: bool | None = None) -> ca.SX:
        """Joint-space inertia matrix M(q) (n x n SX), the Jacobian of RNE w.r.t. q̈."""
        q = self.q if q is None else self._vector(q)
        qdd = ca.SX.sym("qdd_unit", self.n)
        tau = self.rne(q, ca.SX.zeros(self.n), qdd, gravity=(0.0, 0.0, 0.0), friction=False,
                       motor_inertia=motor_inertia)
        M = ca.jacobian(tau, qdd)
        return ca.densify(0.5 * (M + M.T))

    def bias(self, q: Any = None, qd: Any = None, *, friction: bool | None = None) -> ca.SX:
        """``h(q, q̇)``: Coriolis, centrifugal, gravity (and friction) torques, RNE at q̈ = 0."""
        return self.rne(q, qd, ca.SX.zeros(self.n), friction=friction, motor_inertia=False)

    def forward_dynamics(
        self,
        q: Any = None,
        qd: Any = None,
        tau: Any = None,
        *,
        friction: bool | None = None,
        motor_inertia: bool | None = None,
    ) -> ca.SX:
        """``q̈ = M(q)⁻¹ (tau − h(q, q̇))`` as an SX expression (casadi ``solve``)."""
        tau = self.tau if tau is None else self._vector(tau, "tau")
        M = self.inertia(q, motor_inertia=motor_inertia)
        h = self.bias(q, qd, friction=friction)
        return ca.solve(M, tau - h)

    # -- exported Functions ---------------------------------------------------------------
    def _cached(self, key: tuple, build: Any) -> ca.Function:
        fn = self._cache.get(key)
        if fn is None:
            fn = build()
            self._cache[key] = fn
        return fn

    def frames_function(self) -> ca.Function:
        """``Function("frames", [q], [T_1, ..., T_n])``: base-to-link 4x4 frames."""
        def build() -> ca.Function:
            Ts = self.frames()
            return ca.Function("frames", [self.q], Ts, ["q"], [f"T{i + 1}" for i in range(self.n)])
        return self._cached(("frames",), build)

    def jacobian_function(self) -> ca.Function:
        """``Function("jacob0", [q], [J])``: geometric 6 x n Jacobian of frame n."""
        return self._cached(
            ("jacob0",),
            lambda: ca.Function("jacob0", [self.q], [self.jacobian()], ["q"], ["J"]),
        )

    def inverse_dynamics_function(
        self, *, friction: bool | None = None, motor_inertia: bool | None = None
    ) -> ca.Function:
        """``Function("rne", [q, qd, qdd], [tau])``: inverse dynamics (RNE)."""
        fr = _check_flag(friction, self.friction)
        jm = _check_flag(motor_inertia, self.motor_inertia)

        def build() -> ca.Function:
            tau = self.rne(friction=fr, motor_inertia=jm)
            return ca.Function("rne", [self.q, self.qd, self.qdd], [tau],
                               ["q", "qd", "qdd"], ["tau"])
        return self._cached(("rne", fr, jm), build)

    def inertia_function(self, *, motor_inertia: bool | None = None) -> ca.Function:
        """``Function("inertia", [q], [M])``: joint-space inertia matrix."""
        jm = _check_flag(motor_inertia, self.motor_inertia)
        return self._cached(
            ("inertia", jm),
            lambda: ca.Function("inertia", [self.q], [self.inertia(motor_inertia=jm)],
                                ["q"], ["M"]),
        )

    def forward_dynamics_function(
        self, *, friction: bool | None = None, motor_inertia: bool | None = None
    ) -> ca.Function:
        """``Function("fd", [q, qd, tau], [qdd])``: forward dynamics.

        The signature (names, order, n x 1 shapes) is fixed: the FMU build generates C
        from this Function.
        """
        fr = _check_flag(friction, self.friction)
        jm = _check_flag(motor_inertia, self.motor_inertia)

        def build() -> ca.Function:
            qdd = self.forward_dynamics(friction=fr, motor_inertia=jm)
            return ca.Function("fd", [self.q, self.qd, self.tau], [qdd],
                               ["q", "qd", "tau"], ["qdd"])
        return self._cached(("fd", fr, jm), build)
