"""Serial chains in CasADi: frames, geometric Jacobian, RNE, M(q), forward dynamics.

A `SerialChain` is a list of links, each a joint transform (`blocks.robot.links`): standard DH
(`blocks.robot.dh.DHLink`), modified DH (`blocks.robot.dh.modified_dh_link`) or a URDF joint
(`blocks.robot.urdf`), built by ``SerialChain(links)``, `SerialChain.from_dh`,
`SerialChain.from_modified_dh` and `SerialChain.from_urdf`. The algorithms only use each
link's transform, joint axis and joint point (see `blocks.robot.links`), so they are the same
for every convention; for standard DH they reduce to the textbook DH recursion term for term.

Everything is built as CasADi SX expressions of symbolic joint vectors, once, and exported
as `casadi.Function` objects; per-tick code calls them through
`blocks.compiled.CompiledFunction`.

Dynamics conventions (identical to the Robotics Toolbox, MATLAB release 7.1 ``rne`` and
roboticstoolbox-python ``DHRobot.rne``):

- gravity is ``[0, 0, -9.81]`` m/s² in the base frame by default (the base is accelerated
  upwards by ``-gravity`` in the recursion);
- the joint torque includes, when switched on, the reflected motor inertia ``G² Jm q̈`` and
  the friction torque ``|G| (B |G| q̇ + Tc(q̇))`` that the motor must overcome; ``B``, ``Tc``
  and ``Jm`` are referred to the motor side, hence the ``|G|`` factors (the PUMA has negative
  gear ratios on joints 1 and 3). The toolbox's ``Tc(q̇)`` is ``Tc+`` for q̇ > 0, ``Tc-`` for
  q̇ < 0, 0 at rest; ours is smoothed over ``|q̇| ~ ε`` (``coulomb_smoothing``; None: the step;
  `blocks.robot.rne.coulomb_torque`), so that no torque is decided by the round-off sign of a
  held joint's q̇ (docs/choices.md, "Friction at rest").

The robot equation is then ``tau = M(q) q̈ + h(q, q̇)`` and the forward dynamics
``q̈ = M(q)⁻¹ (tau − h(q, q̇))`` (Section 7 of the paper simulates the PUMA-560 this way).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from ..core import ParameterError, check_flag, check_vector
from .dh import DHLink, modified_dh_link
from .links import ChainLink
from .rne import COULOMB_SMOOTHING, check_coulomb_smoothing, newton_euler
from .urdf import urdf_chain_parts

__all__ = ["SerialChain", "GRAVITY"]

GRAVITY = (0.0, 0.0, -9.81)


def _check_flag(value: bool | None, default: bool) -> bool:
    return default if value is None else check_flag("SerialChain", "friction/motor_inertia",
                                                    value)


def _rotate(R: ca.SX, v: np.ndarray) -> ca.SX:
    """``R v`` for a constant vector; a column of R when ``v`` is ``e_z``."""
    if v[0] == 0.0 and v[1] == 0.0 and v[2] == 1.0:
        return R[:, 2]
    return ca.mtimes(R, ca.SX(v))


def _point(T: ca.SX, x: np.ndarray) -> ca.SX:
    """The point ``x`` of a frame in base coordinates (the origin when ``x`` is zero)."""
    if not np.any(x):
        return T[:3, 3]
    return T[:3, 3] + ca.mtimes(T[:3, :3], ca.SX(x))


class SerialChain:
    """A serial manipulator: frames, Jacobians, RNE, M(q), forward dynamics.

    Parameters
    ----------
    links : sequence of ChainLink
        Base to tip (`DHLink`, `JointLink`).
    name : str
        Used in Function names and messages.
    gravity : sequence of 3 floats
        Gravitational acceleration in the base frame (m/s²); default ``[0, 0, -9.81]``.
    friction : bool
        Default for the friction flag of the dynamics methods (viscous + Coulomb).
    motor_inertia : bool
        Default for the reflected motor inertia ``G² Jm`` flag of the dynamics methods.
    tool : array_like (4, 4), optional
        Constant transform from frame n to the tip (a URDF tip link, a flange); identity
        by default.
    missing_inertial : sequence of str
        Links without inertial data (the URDF reader fills it): the dynamics methods refuse
        to run, naming them; kinematics works.
    coulomb_smoothing : float or None
        ε > 0 of the smooth Coulomb law (`blocks.robot.rne.coulomb_torque`), rad/s (m/s for
        a prismatic joint), default 0.01; None: the exact step.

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
        links: Sequence[ChainLink],
        name: str = "chain",
        gravity: Sequence[float] = GRAVITY,
        friction: bool = True,
        motor_inertia: bool = True,
        tool: Any = None,
        missing_inertial: Sequence[str] = (),
        coulomb_smoothing: float | None = COULOMB_SMOOTHING,
    ) -> None:
        links = tuple(links)
        if not links:
            raise ParameterError(f"SerialChain {name!r}: needs at least one link")
        for i, link in enumerate(links):
            if not isinstance(link, ChainLink):
                raise ParameterError(f"SerialChain {name!r}: link {i} is "
                                     f"{type(link).__name__}, not a ChainLink (DHLink, "
                                     "JointLink)")
        g = check_vector(f"SerialChain {name!r}", "gravity", gravity, 3)
        if tool is not None:
            tool = np.asarray(tool, dtype=float)
            if tool.shape != (4, 4) or not np.all(np.isfinite(tool)):
                raise ParameterError(f"SerialChain {name!r}: tool must be a finite 4x4 "
                                     "transform")
            if np.array_equal(tool, np.eye(4)):
                tool = None
        self.links = links
        self.name = str(name)
        self.n = len(links)
        self.gravity = g
        self.friction = check_flag(f"SerialChain {name!r}", "friction", friction)
        self.motor_inertia = check_flag(f"SerialChain {name!r}", "motor_inertia", motor_inertia)
        self.tool = tool
        self.coulomb_smoothing = check_coulomb_smoothing(f"SerialChain {name!r}", coulomb_smoothing)
        self.missing_inertial = tuple(str(s) for s in missing_inertial)
        self.q = ca.SX.sym("q", self.n)
        self.qd = ca.SX.sym("qd", self.n)
        self.qdd = ca.SX.sym("qdd", self.n)
        self.tau = ca.SX.sym("tau", self.n)
        self._cache: dict[tuple, ca.Function] = {}

    # -- constructors ---------------------------------------------------------------------
    @classmethod
    def from_dh(cls, table: Sequence[Mapping[str, Any]], **kwargs: Any) -> SerialChain:
        """A chain from a standard-DH table: one dict of `DHLink` keywords per link;
        ``kwargs`` go to `SerialChain` (name, gravity, friction, coulomb_smoothing, ...)."""
        return cls([DHLink(**row) for row in table], **kwargs)

    @classmethod
    def from_modified_dh(cls, table: Sequence[Mapping[str, Any]], **kwargs: Any) -> SerialChain:
        """A chain from a modified-DH (Craig) table: one dict of `modified_dh_link` keywords
        per link (``a``, ``alpha`` of the previous link, ``d``, ``offset``, inertial data).

        ``kwargs`` go to `SerialChain` (name, gravity, ..., tool — e.g. the flange ``Tz(d_F)``).
        """
        return cls([modified_dh_link(**row) for row in table], **kwargs)

    @classmethod
    def from_urdf(cls, source: str | Path, **kwargs: Any) -> SerialChain:
        """A chain from a URDF file (path) or a URDF string: ``base``, ``tip``, ``name`` and
        ``drives`` go to `blocks.robot.urdf.urdf_chain_parts`, the other ``kwargs`` to
        `SerialChain` (gravity, friction, motor_inertia, ...)."""
        read = {k: kwargs.pop(k) for k in ("base", "tip", "name", "drives") if k in kwargs}
        return cls(**urdf_chain_parts(source, **read), **kwargs)

    def __repr__(self) -> str:
        kinds = "".join("P" if lk.prismatic else "R" for lk in self.links)
        return f"<SerialChain {self.name!r} {kinds}>"

    # -- limits ---------------------------------------------------------------------------
    @property
    def qlim(self) -> np.ndarray:
        """Joint ranges (n, 2) ``[lower, upper]``; ``±inf`` where a joint has none."""
        return np.array([lk.qlim if lk.qlim is not None else (-np.inf, np.inf)
                         for lk in self.links])

    @property
    def qd_max(self) -> np.ndarray:
        """Joint speed limits (n,); ``inf`` where not given."""
        return np.array([np.inf if lk.qd_max is None else lk.qd_max for lk in self.links])

    @property
    def tau_max(self) -> np.ndarray:
        """Joint effort limits (n,); ``inf`` where not given."""
        return np.array([np.inf if lk.tau_max is None else lk.tau_max for lk in self.links])

    # -- kinematics -----------------------------------------------------------------------
    def _vector(self, q: Any, what: str = "q") -> ca.SX:
        q = ca.SX(q) if not isinstance(q, ca.SX) else q
        if q.shape != (self.n, 1):
            raise ParameterError(f"SerialChain {self.name!r}: {what} must be {self.n}x1, "
                                 f"got {q.shape}")
        return q

    def link_transform(self, i: int, qi: Any) -> ca.SX:
        """``A_i``: frame ``i-1`` to frame ``i`` (``i`` is 1-based), for joint value ``qi``."""
        return self.links[i - 1].transform(qi)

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

    def tip_frame(self, q: Any = None) -> ca.SX:
        """Base-to-tip frame ``T_n · tool`` (4x4 SX)."""
        T = self.frames(q)[-1]
        return T if self.tool is None else ca.mtimes(T, ca.SX(self.tool))

    def link_origins(self, q: Any = None) -> ca.SX:
        """Origins of frames ``1 .. n`` and of the tip as columns (3 x (n+1) SX)."""
        frames = self.frames(q)
        tip = frames[-1] if self.tool is None else ca.mtimes(frames[-1], ca.SX(self.tool))
        return ca.horzcat(*[T[:3, 3] for T in frames], tip[:3, 3])

    def jacobian(self, q: Any = None, tool: Any = None) -> ca.SX:
        """Geometric Jacobian (6 x n, ``[v; omega]`` in the base frame) of the tip.

        Parameters
        ----------
        q : SX, optional
            Joint vector expression (defaults to the chain's symbol).
        tool : array_like (4x4), optional
            Constant transform from frame n to the point; default the chain's ``tool``.
        """
        q = self.q if q is None else self._vector(q)
        frames = self.frames(q)
        tool = self.tool if tool is None else np.asarray(tool, dtype=float)
        tip = frames[-1] if tool is None else ca.mtimes(frames[-1], ca.SX(tool))
        p_tip = tip[:3, 3]
        cols = []
        prev = [ca.SX.eye(4)] + frames[:-1]
        for i, link in enumerate(self.links):
            z = _rotate(prev[i][:3, :3], link.joint_axis)
            if link.prismatic:
                cols.append(ca.vertcat(z, ca.SX.zeros(3)))
            else:
                cols.append(ca.vertcat(ca.cross(z, p_tip - _point(prev[i], link.joint_point)), z))
        return ca.horzcat(*cols)

    # -- dynamics -------------------------------------------------------------------------
    def _require_inertial(self) -> None:
        if self.missing_inertial:
            raise ParameterError(
                f"SerialChain {self.name!r}: no <inertial> for link(s) "
                f"{', '.join(repr(s) for s in self.missing_inertial)}; the dynamics (RNE, M(q), "
                "forward dynamics) need mass and inertia for every moving link"
            )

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
        moment ``nm`` (about the joint point of link ``i``: the origin ``i-1`` in standard
        DH) that link ``i-1`` exerts on link ``i``, expressed in frame ``i``; the joint
        torque is the projection on the joint axis, plus the drive terms of the module
        docstring when switched on.

        Parameters
        ----------
        q, qd, qdd : SX, optional
            Joint position, velocity, acceleration expressions (default: the chain symbols).
        gravity : 3 floats, optional
            Overrides the chain's gravity (``[0, 0, 0]`` for the inertia matrix).
        friction, motor_inertia : bool, optional
            Override the chain's defaults.
        """
        self._require_inertial()
        q = self.q if q is None else self._vector(q, "q")
        qd = self.qd if qd is None else self._vector(qd, "qd")
        qdd = self.qdd if qdd is None else self._vector(qdd, "qdd")
        g = self.gravity if gravity is None else np.asarray(gravity, dtype=float)
        use_fric = _check_flag(friction, self.friction)
        use_jm = _check_flag(motor_inertia, self.motor_inertia)
        return newton_euler(self.links, q, qd, qdd, g, use_fric, use_jm,
                            self.coulomb_smoothing)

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

    def tip_frame_function(self) -> ca.Function:
        """``Function("tip", [q], [T])``: the base-to-tip 4x4 frame ``T_n · tool``."""
        return self._cached(
            ("tip",), lambda: ca.Function("tip", [self.q], [self.tip_frame()], ["q"], ["T"]))

    def jacobian_function(self) -> ca.Function:
        """``Function("jacob0", [q], [J])``: geometric 6 x n Jacobian of the tip."""
        return self._cached(
            ("jacob0",),
            lambda: ca.Function("jacob0", [self.q], [self.jacobian()], ["q"], ["J"]),
        )

    def inverse_dynamics_function(
        self, *, friction: bool | None = None, motor_inertia: bool | None = None
    ) -> ca.Function:
        """``Function("rne", [q, qd, qdd], [tau])``: inverse dynamics (RNE)."""
        return self._dynamics_function("rne", self.rne, (self.qdd, "qdd"), "tau", friction,
                                       motor_inertia)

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
        return self._dynamics_function("fd", self.forward_dynamics, (self.tau, "tau"), "qdd",
                                       friction, motor_inertia)

    def _dynamics_function(self, name: str, expression: Any, third: tuple[Any, str],
                           out: str, friction: bool | None,
                           motor_inertia: bool | None) -> ca.Function:
        """``Function(name, [q, qd, third], [out])`` of ``expression(friction, motor_inertia)``."""
        fr = _check_flag(friction, self.friction)
        jm = _check_flag(motor_inertia, self.motor_inertia)

        def build() -> ca.Function:
            value = expression(friction=fr, motor_inertia=jm)
            return ca.Function(name, [self.q, self.qd, third[0]], [value],
                               ["q", "qd", third[1]], [out])
        return self._cached((name, fr, jm), build)
