"""Symbolic forms of the Fig. 1-4 blocks: each equals its numeric method, and the robot loop
(PUMA-560 plant and inverse-dynamics joint controller) runs compiled as it runs interpreted."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from helpers.summary_tolerance import assert_same_summary

from blocks import Constant, ZeroOrderHold
from blocks.core import NotTraceableError
from blocks.robot import InverseDynamicsJointController, RobotPlant
from blocks.symbolic import check_traceable
from diagrams import Diagram, Simulator
from diagrams.cases.section7.case_study import build_section7
from diagrams.cases.section7.puma560 import puma560
from diagrams.compiled import CompiledSimulator
from diagrams.flat import LeafPort

#: Blocks of the Section 7 diagram whose symbolic form is given (the rest: NotTraceableError).
TRACED = {"lam": "MotionParameter", "path": "PathGenerator", "kin": "KinematicController",
          "saa.law_w": "WorkspaceSpeedLaw", "saa.law_j": "JointSpeedLaw",
          "rrs.resolve": "RedundancyResolution", "robot": "RobotPlant",
          "jc": "InverseDynamicsJointController", "pca.law": "PCASwitchingLaw",
          "rrs.law": "RRSSwitchingLaw"}


@pytest.fixture(scope="module")
def short_run():
    model = build_section7()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the bound check's warnings are not the subject here
        res = Simulator(model.diagram, progress=False).run(0.06)
    return model.diagram.flatten(), res


def _inputs(flat, res, name, t, ravel=True):
    block = flat.blocks[name]
    ins = [np.asarray(res.at(str(flat.drivers[LeafPort(name, p.name)]), t)) for p in block.inputs]
    return [v.ravel() for v in ins] if ravel else ins


def test_scheme_blocks_symbolic_equal_numeric(short_run):
    flat, res = short_run
    checked = set()
    for name, block in flat.blocks.items():
        try:
            fns = check_traceable(block)
        except NotTraceableError:
            assert name not in TRACED
            continue
        stride = 1 if block.period is None else int(block.period / res.base)
        x0 = block.symbolic_state()
        samples = (0,) if x0 is not None and x0.size else (0, 7, 11)  # a state: tick 0 only
        for j in samples:
            t = j * stride * float(res.base)
            if t > 0.06:
                continue
            args = [t, [] if x0 is None else x0, *_inputs(flat, res, name, t)]
            outs = fns["output"].call(args) if "output" in fns else []
            for k, p in enumerate(block.outputs):
                want = np.asarray(res[f"{name}.{p.name}"][j], float).ravel()
                got = np.asarray(outs[k]).ravel()
                assert np.abs(got - want).max() <= 1e-12 * max(1.0, np.abs(want).max()), \
                    (name, p.name, j)
        checked.add(name)
        if name in TRACED:
            assert type(block).__name__ == TRACED[name]
    assert set(TRACED) <= checked


def test_robot_derivative_and_motion_update_equal_numeric(short_run):
    flat, res = short_run
    robot, lam = flat.blocks["robot"], flat.blocks["lam"]
    x = np.concatenate([res["robot.q"][40], res["robot.qd"][40]])
    tau = np.asarray(res.at("jc.tau", 40 * float(res.base)))
    f = check_traceable(robot)["derivative"]
    assert np.abs(np.asarray(f(0.02, x, tau)).ravel()
                  - robot.derivative(0.02, x, robot.input_tuple(tau))).max() < 1e-12
    g = check_traceable(lam)["update"]
    xl = np.array([0.3, 0.2, 0.1])
    assert np.array_equal(np.asarray(g(0.0, xl, [0.25])).ravel(),
                          lam.update(0.0, xl, lam.input_tuple(np.array([0.25]))))


def test_robot_loop_compiled_equals_interpreted():
    """The PUMA-560 under its inverse-dynamics joint controller, q̇_d held every 5 ms (no
    joint at rest: Coulomb friction switches on the sign of q̇, which a roundoff flips)."""
    def loop() -> Diagram:
        chain = puma560()
        d = Diagram("robot_loop")
        d.add(qd_d=Constant([0.3, -0.2, 0.1, 0.4, -0.3, 0.2], period=0.005),
              hold=ZeroOrderHold(6, period=0.005),
              jc=InverseDynamicsJointController(chain, 100.0),
              robot=RobotPlant(chain, q0=[0.0, 0.5, -0.3, 0.1, 0.2, 0.0]))
        d.connect("qd_d.y", "hold.u")
        d.connect("hold.y", "jc.qd_d")
        d.connect("robot.q", "jc.q")
        d.connect("robot.qd", "jc.qd")
        d.connect("jc.tau", "robot.tau")
        return d

    ri = Simulator(loop(), dt=0.0005, progress=False).run(0.3)
    rc = CompiledSimulator(loop(), dt=0.0005, progress=False, chunk_ticks=200).run(0.3)
    assert rc.names == ri.names
    for n in ri.names:
        scale = max(1.0, float(np.abs(ri[n]).max()))
        assert np.abs(rc[n] - ri[n]).max() <= 1e-9 * scale, n
    assert np.abs(ri["robot.qd"][-1] - [0.3, -0.2, 0.1, 0.4, -0.3, 0.2]).max() < 1e-3


@pytest.fixture(scope="module")
def case():
    from diagrams.cases.section7.case_study import run_case_study

    return run_case_study(progress=False, mode="interpreted")  # cached for the session


@pytest.mark.parametrize("law", ["pca.law", "rrs.law"])
def test_switching_laws_symbolic_equal_numeric_where_active(case, law):
    """u, φ, the u+ amplitude bound, transversality and the exact bound at ticks with 0, 1
    and (RRS) 2 active constraints of the Section 7 run (the eq (30) closed form stops at
    h = 2, the exact one at h = 3, tested in test_exact_bound.py; the PCA never has 2 active
    there, the RRS never 3 for more than 3 ticks)."""
    res = case.results
    flat = case.model.diagram.flatten()
    block = flat.blocks[law]
    fn = check_traceable(block)["output"]
    h = (res[f"{law}.phi"] >= 0).sum(axis=1)
    picked = [int(np.flatnonzero(h == c)[j]) for c in (0, 1, 2) if (h == c).sum() > 3
              for j in (0, (h == c).sum() // 2, -1)]
    assert len(picked) >= 6 and ({1, 2} if law == "rrs.law" else {1}) <= set(h[picked].tolist())
    for i in picked:
        t = i * float(res.base)
        outs = fn.call([t, [], *_inputs(flat, res, law, t)])
        for k, p in enumerate(block.outputs):
            want = np.asarray(res[f"{law}.{p.name}"][i], float).ravel()
            got = np.asarray(outs[k]).ravel()
            assert np.abs(got - want).max() <= 1e-12 * max(1.0, np.abs(want).max()), \
                (law, p.name, i, h[i], got, want)

    # the adaptive amplitude (a state): the same law with AdaptiveGain, numeric vs symbolic
    from blocks.scheme.switching import AdaptiveGain

    extra = {"m": block.m} if law == "rrs.law" else {}
    for ceiling, follow, reach in ((None, "paper", None), (2.0 * block.amplitude, "paper", None),
                                   (None, "exact", None), (None, "exact", 0.5)):
        _adaptive_symbolic_equals_numeric(type(block)(
            block.cset, block.amplitude, block.alpha, period=block.period,
            adaptive=AdaptiveGain(0.2, 0.5 * block.amplitude, 0.05, ceiling, follow, reach),
            **extra), flat, res, law, picked + _failing_ticks(res, law))


def _failing_ticks(res, law):
    """Up to three ticks where a constraint is active and transversality fails."""
    bad = (res[f"{law}.phi"] >= 0).any(axis=1) & (res[f"{law}.transversal"][:, 0] < 0.5)
    return [int(i) for i in np.flatnonzero(bad)[:3]]


def _adaptive_symbolic_equals_numeric(adaptive, flat, res, law, picked):
    f2 = check_traceable(adaptive)
    for i in picked:
        t = i * float(res.base)
        ins = _inputs(flat, res, law, t)
        arrays = adaptive.input_tuple(*_inputs(flat, res, law, t, ravel=False))
        for x in (np.array([0.3 * adaptive.amplitude]), np.array([3.0 * adaptive.amplitude])):
            # the numeric RRS state also holds the last sensor sample: (held, gain)
            xs = adaptive.X(None, x) if law == "rrs.law" else x
            want = adaptive.output(t, xs, arrays)
            got = f2["output"].call([t, x, *ins])
            for w, g in zip(want, got, strict=True):
                w = np.asarray(w, float).ravel()
                assert np.abs(np.asarray(g).ravel() - w).max() <= 1e-12 * max(1.0, np.abs(w).max())
            nxt = adaptive.update(t, xs, arrays)
            nxt = nxt.gain if law == "rrs.law" else nxt
            assert np.asarray(f2["update"].call([t, x, *ins])[0]).ravel() == pytest.approx(
                np.asarray(nxt).ravel(), rel=1e-12)


def test_section7_compiled_equals_interpreted(case):
    """The Section 7 run compiled: same ticks, every logged signal to 1e-9 relative, the same
    summary to the tolerances of tests/helpers/summary_tolerance.py (t_finish, intervals, claims,
    the torques of every joint: the smooth Coulomb law leaves no sign for the round-off of
    the held joint 6 to decide)."""
    from diagrams.cases.section7.case_study import run_case_study

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cc = run_case_study(progress=False, mode="compiled")
    ri, rc = case.results, cc.results
    assert rc.metadata["mode"] == "compiled"
    assert rc.metadata["ticks"] == ri.metadata["ticks"] and rc.metadata["stop_reason"] == \
        ri.metadata["stop_reason"] == "until lam.lam"
    assert rc.names == ri.names
    for n in ri.names:
        a, b = ri[n], rc[n]
        assert a.shape == b.shape, n
        assert np.abs(a - b).max() <= 1e-9 * max(1.0, float(np.abs(a).max())), n
    got, want = dict(cc.summary), dict(case.summary)
    for s in (got, want):
        s.pop("wall_s_simulation", None)
        s.pop("plant", None)
    assert_same_summary(got, want)
    assert cc.summary["t_finish"] == case.summary["t_finish"]
    # the exact bound (issue 18): the compiled law computes it at every active tick
    for law in ("pca", "rrs"):
        e_c, e_i = cc.summary["u_plus"][law]["exact"], case.summary["u_plus"][law]["exact"]
        assert_same_summary(e_c, e_i)
        assert e_c["unavailable"] == [] and e_c["max_bound"] > 0
    assert cc.summary["u_plus"]["rrs"]["exact"]["ticks_below"] == 20
