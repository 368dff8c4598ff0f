"""The spray-painting task of Section 7 on any serial chain: tracked point, Jacobian, link
end-points, tool angle.

Geometry (Section 7 and 7.3 (ix)): the spray gun's axis is the axis of the chain's last
joint; distances along it are measured from that joint's point on the axis, the *wrist*
(the PUMA-560's wrist centre, the common origin ``o4 = o5 = o6`` of its DH frames 4-6; the
Panda's frame-7 origin). The nozzle is ``wrist_to_nozzle`` from the wrist (PUMA: 0.2 m =
0.056 m flange + 0.144 m tool), and the tracked point ``p`` a further stand-off ``d_S``
(0.25 m). The last joint does not move ``p`` and is held, so the task uses the first
``n = chain.n − 1`` joints for ``m = 3`` coordinates (PUMA: 5 − 3 = 2 degrees of redundancy;
Panda: 6 − 3 = 3).

The link end-points ``p_1 .. p_P`` of eqs (36)-(37) are the origins of ``endpoint_frames``
(default frames 1 .. n − 1: the PUMA's ``o1 .. o4``), then the point ``p5_offset`` from the
wrist along the gun axis (0: the wrist itself) and the nozzle.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import casadi as ca

from ..compiled import CompiledFunction
from ..core import ParameterError, check_number, check_positive
from .chain import SerialChain, _point, _rotate

__all__ = ["SprayTask", "SprayTaskFunctions"]


@dataclass
class SprayTaskFunctions:
    """Per-tick functions of a `SprayTask`, each with its own bound buffers.

    Attributes
    ----------
    kinematics : CompiledFunction
        ``q (n) -> (p (3,), J (3, n))``, eqs (1)-(2).
    endpoints : CompiledFunction
        ``q (n) -> P (3, P)``, columns ``p_1 .. p_P`` of eqs (36)-(37).
    beta : CompiledFunction
        ``q (n) -> beta (1,)``, eq (39).
    """

    kinematics: CompiledFunction
    endpoints: CompiledFunction
    beta: CompiledFunction


class SprayTask:
    """Section 7's task on a chain: SX expressions of the used joints, compiled functions.

    Parameters
    ----------
    chain : SerialChain
        The robot; its last joint (revolute) is the spray gun's axis and is held.
    tool_to_point : float
        Distance (m) from the wrist to the tracked point along the gun axis (PUMA: nozzle
        distance 0.2 + stand-off ``d_S`` 0.25 = 0.45, Section 7.3 (ix)).
    wrist_to_nozzle : float
        Distance (m) from the wrist to the spray-gun nozzle along the gun axis (PUMA: 0.2 =
        0.056 flange + 0.144 tool; Panda 0.251), the last end-point of eqs (36)-(37).
    q_held : float
        The value the last joint is held at (rad).
    beta_eps : float
        Smoothing of the tool angle at beta = 0 (see `beta`), rad.
    native : bool or None
        Build the `compiled` bundle from C-compiled copies (see `compile`).
    p5_offset : float
        Where the end-point before the nozzle (the PUMA's p_5) sits on the gun axis, m from
        the wrist. 0 (the default) is the wrist (the PUMA's DH origin o5 = o4); footnote 7
        of the paper suggests a point between p_4 and p_6, e.g. the flange at 0.056 m
        (docs/choices.md measures the difference).
    endpoint_frames : sequence of int, optional
        The frames (1-based, any of 1 .. chain.n) whose origins are the first end-points;
        default ``1 .. chain.n − 2`` (the PUMA's ``o1 .. o4``).
    direction : {1, -1}
        The gun points along ``direction`` times the last joint's axis (−1 for a robot whose
        flange axis is declared pointing back into the arm, e.g. ``axis xyz="-1 0 0"``).

    Attributes
    ----------
    n, m : int
        Task joints (``chain.n − 1``) and task coordinates (3).
    q : casadi.SX (n x 1)
        The joint symbol ``[q1 .. qn]``.
    p : casadi.SX (3 x 1)
        Tracked point ``l(q)`` of eq (1), base frame (m).
    J : casadi.SX (3 x n)
        ``dp/dq``, eq (2).
    endpoints : casadi.SX (3 x P)
        ``[p_1 .. p_P]`` of eqs (36)-(37) (PUMA: the DH origins ``o1 .. o4`` — ``o1``
        static at the base origin —, ``p_5`` = the wrist centre ``o5 = o4``, ``p_6`` the
        nozzle).
    tool_axis : casadi.SX (3 x 1)
        Unit axis of the last joint (the spray direction; the PUMA's ``z6``).
    beta : casadi.SX (1 x 1)
        Eq (39): angle between the tool axis ``z`` and the painted surface's normal ``+x``,
        computed as ``atan2(sqrt(zy² + zz² + eps²) − eps, zx)``. The exact angle
        ``acos(zx)`` has an infinite gradient at beta = 0 (and ``atan2(|z × x|, zx)``
        a 0/0 one), and Section 7.3's start is 0.8 mrad from it; with ``eps`` the gradient
        is finite everywhere (bounded by ``|d(zy, zz)/dq|``, zero at beta = 0), the
        Hessian is bounded by ~1/eps, and the value differs from the exact angle by
        less than ``eps``.
    compiled : SprayTaskFunctions
        Compiled per-tick functions; blocks that need their own buffers call `compile`.
    """

    m = 3

    def __init__(
        self,
        chain: SerialChain,
        tool_to_point: float = 0.45,
        wrist_to_nozzle: float = 0.2,
        q_held: float = 0.0,
        beta_eps: float = 1e-6,
        native: bool | None = None,
        p5_offset: float = 0.0,
        endpoint_frames: Sequence[int] | None = None,
        direction: int = 1,
    ) -> None:
        self._check(chain, tool_to_point, wrist_to_nozzle, beta_eps)
        self.chain = chain
        self.n = chain.n - 1
        self.tool_to_point = check_positive("SprayTask", "tool_to_point", tool_to_point)
        self.wrist_to_nozzle = check_positive("SprayTask", "wrist_to_nozzle", wrist_to_nozzle)
        self.q_held = check_number("SprayTask", "q_held", q_held)
        self.beta_eps = check_positive("SprayTask", "beta_eps", beta_eps)
        self.p5_offset = check_number("SprayTask", "p5_offset", p5_offset)
        if not 0.0 <= self.p5_offset <= self.wrist_to_nozzle:
            raise ParameterError(f"SprayTask: parameter 'p5_offset' must be in "
                                 f"[0, {self.wrist_to_nozzle}] (between wrist and nozzle), "
                                 f"got {p5_offset!r}")
        frames_used = range(1, chain.n - 1) if endpoint_frames is None else endpoint_frames
        self.endpoint_frames = tuple(int(k) for k in frames_used)
        if not all(1 <= k <= chain.n for k in self.endpoint_frames):
            raise ParameterError(f"SprayTask: parameter 'endpoint_frames' must be frames 1.."
                                 f"{chain.n}, got {endpoint_frames!r}")

        self.q = ca.SX.sym("q", self.n)
        frames = chain.frames(ca.vertcat(self.q, self.q_held))
        last = chain.links[-1]
        wrist = _point(frames[-2], last.joint_point)  # the last joint's point on its axis
        if direction not in (1, -1):
            raise ParameterError(f"SprayTask: parameter 'direction' must be 1 or -1, got "
                                 f"{direction!r}")
        self.direction = direction
        self.tool_axis = direction * _rotate(frames[-2][:3, :3], last.joint_axis)
        self.p = wrist + self.tool_to_point * self.tool_axis
        self.J = ca.jacobian(self.p, self.q)
        nozzle = wrist + self.wrist_to_nozzle * self.tool_axis
        p5 = wrist + self.p5_offset * self.tool_axis  # the wrist unless p5_offset > 0
        self.endpoints = ca.horzcat(*[frames[k - 1][:3, 3] for k in self.endpoint_frames],
                                    p5, nozzle)
        z = self.tool_axis
        eps = self.beta_eps
        self.beta = ca.atan2(ca.sqrt(z[1] ** 2 + z[2] ** 2 + eps**2) - eps, z[0])

        self.functions = {
            "kinematics": ca.Function("kinematics", [self.q], [self.p, self.J],
                                      ["q"], ["p", "J"]),
            "endpoints": ca.Function("endpoints", [self.q], [self.endpoints], ["q"], ["P"]),
            "beta": ca.Function("beta", [self.q], [self.beta], ["q"], ["beta"]),
        }
        self.compiled = self.compile(native=native)

    @staticmethod
    def _check(chain: SerialChain, tool_to_point: float, wrist_to_nozzle: float,
               beta_eps: float) -> None:
        if not isinstance(chain, SerialChain) or chain.n < 2:
            raise ParameterError(f"SprayTask: parameter 'chain' must be a SerialChain of at "
                                 f"least 2 joints, got {chain!r}")
        if chain.links[-1].prismatic:
            raise ParameterError(f"SprayTask: the last joint of {chain.name!r} is prismatic; "
                                 "the spray gun turns about a revolute last joint")
        for name, val in (("tool_to_point", tool_to_point), ("wrist_to_nozzle", wrist_to_nozzle),
                          ("beta_eps", beta_eps)):
            check_positive("SprayTask", name, val)  # a bool or a string is not a length

    def compile(self, native: bool | None = None) -> SprayTaskFunctions:
        """A fresh bundle of `CompiledFunction` (own buffers) for one caller.

        Parameters
        ----------
        native : bool or None
            Use C-compiled copies of the Functions (`blocks.compiled.jit_compile`,
            cached on disk); None: by the function's size.
        """
        return SprayTaskFunctions(
            **{k: CompiledFunction(f, jit=native) for k, f in self.functions.items()}
        )
