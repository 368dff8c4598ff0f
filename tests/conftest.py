"""Shared fixtures: the issue-2 reference diagram and its exact sampled-data solution.

Reference diagram: a continuous double integrator x'' = u (`blocks.StateSpace`), a
zero-order-hold sensor sampling (x, xdot) every 5 ms, a discrete PD controller
u = -20 (x_s - r) - 5 xdot_s at 0.5 ms, and r = sin t.
"""

from __future__ import annotations

import math
import signal
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from blocks import FunctionBlock, Gain, StateSpace, Sum, TimeFunction, ZeroOrderHold
from diagrams import Diagram

H = 0.0005  # controller period = base tick, s
TS = 0.005  # sensor period, s


def _pd_blocks() -> dict:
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
        blocks.update(_pd_blocks())
        wires += [("sensor.y", "kx.u"), ("ref.y", "kr.u"), ("kx.y", "add.u1"),
                  ("kr.y", "add.u2"), ("add.y", "plant.u")]
    elif controller == "subdiagram":
        sub = Diagram("pd")
        sub.add(**_pd_blocks())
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


@pytest.fixture(scope="session")
def exact10() -> dict[str, np.ndarray]:
    """`exact_reference` over the full 10 s."""
    return exact_reference(10.0)


@pytest.fixture(scope="session")
def section7_runs():
    """``runs(name)``: the Section 7 case run once per session as variant ``name`` of
    `diagrams.fig1.compare` (untimed); "fixed" is the cached case study itself."""
    from diagrams.cases.section7 import comparison
    from diagrams.cases.section7.case_study import run_case_study
    from diagrams.fig1.compare import VariantRun, run_variant

    build, analyse = comparison()
    done: dict = {}

    def runs(name: str) -> VariantRun:
        if name not in done:
            if name == "fixed":
                case = run_case_study()
                done[name] = VariantRun("fixed", case.model, case,
                                        float(case.results.metadata["wall_s"]), {})
            else:
                done[name] = run_variant(name, build, analyse, timed=False)
        return done[name]

    return runs


def sigint_default() -> None:
    """``preexec_fn`` for a child the tests Ctrl-C: a shell's background job (as CI may be)
    inherits SIGINT ignored, and Python then installs no KeyboardInterrupt handler; restore
    the default so the test's SIGINT reaches the child as a user's would."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def one_line(err: str) -> str:
    """The single line a command wrote on stderr (no traceback)."""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def leftovers(folder: Path) -> list[str]:
    """Hidden staging folders (``.tmp``, ``.old``) left in ``folder``."""
    return sorted(p.name for p in folder.iterdir() if p.name.endswith((".tmp", ".old")))


@pytest.fixture
def no_run(monkeypatch):
    """Make sure a refused ``smcosim run`` never starts the case study."""
    import diagrams.cases.section7.run as section7_run

    def refuse(*a, **k):
        raise AssertionError("the case study was started")
    monkeypatch.setattr(section7_run, "run_case_study", refuse)
