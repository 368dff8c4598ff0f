"""The issue-2 reference diagram and its exact sampled-data solution.

Reference diagram: a continuous double integrator x'' = u (`blocks.StateSpace`), a
zero-order-hold sensor sampling (x, xdot) every 5 ms, a discrete PD controller
u = -20 (x_s - r) - 5 xdot_s at 0.5 ms, and r = sin t.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from blocks import FunctionBlock, Gain, StateSpace, Sum, TimeFunction, ZeroOrderHold
from diagrams import Diagram

__all__ = ["H", "TS", "build_reference", "exact_reference"]

H = 0.0005  # controller period = base tick, s
TS = 0.005  # sensor period, s


def pd_blocks() -> dict:
    """The PD law as three generic blocks: -20 x_s - 5 xdot_s + 20 r."""
    return {"kx": Gain([[-20.0, -5.0]], period=H), "kr": Gain(20.0, period=H),
            "add": Sum("++", period=H)}


def build_reference(controller: str = "function", reverse: bool = False) -> Diagram:
    """The reference diagram, built with the public API.

    Parameters
    ----------
    controller : {"function", "blocks", "subdiagram"}
        The PD law as one `FunctionBlock` ``ctrl`` (port ``ctrl.u``); as the blocks ``kx``,
        ``kr``, ``add`` at top level; or as those blocks in a sub-diagram ``ctrl`` exposing
        inputs ``xs``, ``r`` and output ``u``.
    reverse : bool
        Add the blocks and make the connections in the reverse order.
    """
    blocks = {
        "plant": StateSpace(([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], np.eye(2), [[0.0], [0.0]])),
        "sensor": ZeroOrderHold(n=2, period=TS),
        "ref": TimeFunction(math.sin),
    }
    wires = [("plant.y", "sensor.u")]
    if controller == "function":
        blocks["ctrl"] = FunctionBlock(lambda t, xs, r: -20.0 * (xs[0] - r[0]) - 5.0 * xs[1],
                                       inputs={"xs": 2, "r": 1}, outputs={"u": 1}, period=H)
        wires += [("sensor.y", "ctrl.xs"), ("ref.y", "ctrl.r"), ("ctrl.u", "plant.u")]
    elif controller == "blocks":
        blocks.update(pd_blocks())
        wires += [("sensor.y", "kx.u"), ("ref.y", "kr.u"), ("kx.y", "add.u1"),
                  ("kr.y", "add.u2"), ("add.y", "plant.u")]
    elif controller == "subdiagram":
        sub = Diagram("pd")
        sub.add(**pd_blocks())
        sub.connect("kx.y", "add.u1")
        sub.connect("kr.y", "add.u2")
        sub.expose_input("xs", "kx.u")
        sub.expose_input("r", "kr.u")
        sub.expose_output("u", "add.y")
        blocks["ctrl"] = sub
        wires += [("sensor.y", "ctrl.xs"), ("ref.y", "ctrl.r"), ("ctrl.u", "plant.u")]
    else:
        raise ValueError(controller)
    d = Diagram("reference")
    items = list(blocks.items())
    for name, blk in reversed(items) if reverse else items:
        d.add(blk, name)
    for src, dst in reversed(wires) if reverse else wires:
        d.connect(src, dst)
    return d


def exact_reference(t_end: float) -> dict[str, np.ndarray]:
    """The same sampled-data loop computed independently: the plant discretised exactly by
    zero-order hold over each 0.5 ms tick with ``scipy.linalg.expm``; u piecewise constant.

    Returns x (ticks, 2), the sensor samples xs (ticks // 10, 2) and u (ticks,).
    """
    aug = np.zeros((3, 3))
    aug[0, 1] = aug[1, 2] = 1.0  # [[A, B], [0, 0]] for A = [[0, 1], [0, 0]], B = [0, 1]
    E = scipy.linalg.expm(aug * H)
    Ad, Bd = E[:2, :2], E[:2, 2]
    n = round(t_end / H)
    X, U = np.zeros((n + 1, 2)), np.zeros(n + 1)
    XS = np.zeros((n // 10 + 1, 2))
    x = np.zeros(2)
    xs = x
    for k in range(n + 1):
        if k % 10 == 0:
            xs = x.copy()
            XS[k // 10] = xs
        X[k] = x
        U[k] = -20.0 * (xs[0] - math.sin(k / 2000)) - 5.0 * xs[1]
        x = Ad @ x + Bd * U[k]
    return {"x": X, "xs": XS, "u": U}
