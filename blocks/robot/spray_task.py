"""The spray-painting task of Section 7: tracked point, Jacobian, link end-points, tool angle.

Geometry (Section 7 and 7.3 (ix)): the spray gun's axis is the axis of joint 6; the nozzle
is 0.2 m from the wrist centre along it (0.056 m flange + 0.144 m tool), and the tracked
point ``p`` a further stand-off ``d_S`` = 0.25 m away, i.e. 0.45 m from the wrist centre.
Joint 6 does not move ``p`` and is held at 0, so the task uses the first ``n = 5`` joints
for ``m = 3`` coordinates: two degrees of redundancy.

For the PUMA-560 the wrist centre is the common origin ``o4 = o5 = o6`` of DH frames 4-6,
and the joint-6 axis is ``z6`` (= ``z5``, as ``alpha6 = 0``).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from ..compiled import CompiledFunction
from .dh import SerialChain

__all__ = ["SprayTask", "SprayTaskFunctions"]


@dataclass
class SprayTaskFunctions:
    """Per-tick functions of a `SprayTask`, each with its own bound buffers.

    Attributes
    ----------
    kinematics : CompiledFunction
        ``q (5) -> (p (3,), J (3, 5))``, eqs (1)-(2).
    endpoints : CompiledFunction
        ``q (5) -> P (3, 6)``, columns ``p_1 .. p_6`` of eqs (36)-(37).
    beta : CompiledFunction
        ``q (5) -> beta (1,)``, eq (39).
    """

    kinematics: CompiledFunction
    endpoints: CompiledFunction
    beta: CompiledFunction


class SprayTask:
    """Section 7's task: SX expressions of the 5 used joints and their compiled functions.

    Parameters
    ----------
    chain : SerialChain
        A 6-joint chain with a spherical wrist (the PUMA-560 of `puma560`).
    tool_to_point : float
        Distance (m) from the wrist centre to the tracked point along the joint-6 axis:
        nozzle distance 0.2 + stand-off ``d_S`` 0.25 = 0.45 (Section 7.3 (ix)).
    wrist_to_nozzle : float
        Distance (m) from the wrist centre to the spray-gun nozzle, 0.2.
    q6 : float
        The value joint 6 is held at (rad).
    beta_eps : float
        Smoothing of the tool angle at beta = 0 (see `beta`), rad.
    native : bool or None
        Build the `compiled` bundle from C-compiled copies (see `compile`).
    p5_offset : float
        Where the link end-point p_5 sits on the tool axis, m from the wrist centre. 0 (the
        default) is the DH origin o5 = o4; footnote 7 of the paper suggests a p_5 between p_4
        and p_6, e.g. the flange at 0.056 m (docs/choices.md measures the difference).

    Attributes
    ----------
    q : casadi.SX (5 x 1)
        The joint symbol ``[q1 .. q5]``.
    p : casadi.SX (3 x 1)
        Tracked point ``l(q)`` of eq (1), base frame (m).
    J : casadi.SX (3 x 5)
        ``dp/dq``, eq (2).
    endpoints : casadi.SX (3 x 6)
        ``[p_1 .. p_6]`` of eqs (36)-(37): the DH origins ``o1 .. o5`` (``o1`` is static at
        the base origin; ``o4 = o5`` is the wrist centre) and ``p_6`` the nozzle.
    tool_axis : casadi.SX (3 x 1)
        Unit joint-6 axis ``z6`` (the spray direction).
    beta : casadi.SX (1 x 1)
        Eq (39): angle between the tool axis and the painted surface's normal ``+x``,
        computed as ``atan2(sqrt(z6y² + z6z² + eps²) − eps, z6x)``. The exact angle
        ``acos(z6x)`` has an infinite gradient at beta = 0 (and ``atan2(|z6 × x|, z6x)``
        a 0/0 one), and Section 7.3's start is 0.8 mrad from it; with ``eps`` the gradient
        is finite everywhere (bounded by ``|d(z6y, z6z)/dq|``, zero at beta = 0), the
        Hessian is bounded by ~1/eps, and the value differs from the exact angle by
        less than ``eps``.
    compiled : SprayTaskFunctions
        Compiled per-tick functions; blocks that need their own buffers call `compile`.
    """

    n = 5
    m = 3

    def __init__(
        self,
        chain: SerialChain,
        tool_to_point: float = 0.45,
        wrist_to_nozzle: float = 0.2,
        q6: float = 0.0,
        beta_eps: float = 1e-6,
        native: bool | None = None,
        p5_offset: float = 0.0,
    ) -> None:
        if chain.n != 6:
            raise ValueError(f"SprayTask: chain {chain.name!r} has {chain.n} joints, needs 6")
        for name, val in (("tool_to_point", tool_to_point), ("wrist_to_nozzle", wrist_to_nozzle),
                          ("beta_eps", beta_eps)):
            if not (float(val) > 0 and float(val) < float("inf")):
                raise ValueError(f"SprayTask: parameter {name!r} must be finite and > 0, "
                                 f"got {val!r}")
        self.chain = chain
        self.tool_to_point = float(tool_to_point)
        self.wrist_to_nozzle = float(wrist_to_nozzle)
        self.q6 = float(q6)
        self.beta_eps = float(beta_eps)
        self.p5_offset = float(p5_offset)
        if not 0.0 <= self.p5_offset <= self.wrist_to_nozzle:
            raise ValueError(f"SprayTask: parameter 'p5_offset' must be in "
                             f"[0, {self.wrist_to_nozzle}] (between wrist and nozzle), "
                             f"got {p5_offset!r}")

        self.q = ca.SX.sym("q", self.n)
        frames = chain.frames(ca.vertcat(self.q, self.q6))
        origins = [T[:3, 3] for T in frames]
        wrist = origins[4]
        self.tool_axis = frames[5][:3, 2]
        self.p = wrist + self.tool_to_point * self.tool_axis
        self.J = ca.jacobian(self.p, self.q)
        nozzle = wrist + self.wrist_to_nozzle * self.tool_axis
        p5 = wrist + self.p5_offset * self.tool_axis  # o5 (= o4) unless p5_offset > 0
        self.endpoints = ca.horzcat(*origins[:4], p5, nozzle)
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
