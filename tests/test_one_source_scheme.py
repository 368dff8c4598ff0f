"""The scheme laws (blocks.scheme.pca, rrs, saa, switching): inputs and states by name, one
source for the numeric and the symbolic path where they are the same mathematics, the twins
that stay agree with their numeric forms, and tunable parameters passed, not set."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from blocks.constraints import Constraint, ConstraintSet
from blocks.scheme.pca import PCASwitchingLaw
from blocks.scheme.rrs import NullSpace, RedundancyResolution, RRSSwitchingLaw
from blocks.scheme.saa import JointSpeedLaw, WorkspaceSpeedLaw
from blocks.scheme.switching import AdaptiveGain, normalised_action
from blocks.symbolic import check_traceable
from blocks.xp import CASADI, NUMPY

RNG = np.random.default_rng(20)


def _plane_set(n: int) -> ConstraintSet:
    """Two planes x_0 <= 0.5 and x_0 + x_1 <= 0.9 on an n-vector (K = 10)."""
    x = ca.SX.sym("x", n)
    return ConstraintSet([Constraint("c0", x[0] - 0.5, x, 10.0),
                          Constraint("c1", x[0] + x[1] - 0.9, x, 10.0)], x, name="planes")


def _agree(block, x, ins, xs=None, p=()):
    """The numeric output (and update) against the block's symbolic Functions."""
    fns = check_traceable(block, tunable=[a for a, _ in p])
    u = block.input_tuple(*ins)
    flat = [np.asarray(v, float).ravel() for v in ins]
    extra = [np.concatenate([np.ravel(v) for _, v in p])] if p else []
    xs = (np.zeros(0) if x is None else np.ravel(x)) if xs is None else xs
    want = block.output(0.0, x, u)
    got = fns["output"](0.0, xs, *flat, *extra)
    for w, g in zip(want, got, strict=True):
        assert np.array_equal(np.ravel(w), g.full().ravel()), (block, w, g)
    return want


@pytest.mark.parametrize("limit", [0.8, [0.8, 0.5, 1.0, 0.8, 2.0]])
def test_speed_laws_one_source_bit_equal(limit):
    """Eqs (11)-(13): one source, the numeric and the compiled values bit-equal, at random
    velocities on both sides of the limits."""
    law_j = JointSpeedLaw(limit, period=0.001)
    law_w = WorkspaceSpeedLaw(0.6, period=0.001)
    assert law_j.symbolic_output.single_source and law_w.symbolic_output.single_source
    signs = set()
    for _ in range(40):
        v = RNG.normal(scale=0.6, size=5)
        u, s = _agree(law_j, None, [v])
        want = max(abs(a) - b for a, b in zip(v, np.broadcast_to(limit, 5), strict=True))
        assert s[0] == want and u[0] == (0.0 if want >= 0 else 1.0)
        u, s = _agree(law_w, None, [v[:3]])
        assert s[0] == np.sqrt(v[:3].dot(v[:3])) - 0.6
        signs.add(u[0])
    assert signs == {0.0, 1.0}


def test_max_excess_numeric_equals_casadi_bitwise():
    """`blocks.xp` max_excess: Python floats (uniform limit or one per element) and CasADi
    give the same bits (rounding is monotone)."""
    v_sym = ca.SX.sym("v", 6)
    for lim in (0.7, [0.2, 0.9, 0.7, 0.7, 1.5, 0.01]):
        f = ca.Function("f", [v_sym], [CASADI.max_excess(v_sym, np.broadcast_to(lim, 6).copy())])
        for _ in range(200):
            v = RNG.normal(size=6) * 10.0 ** RNG.integers(-3, 3)
            assert NUMPY.max_excess(v, lim) == float(f(v))


def test_tunable_parameters_are_passed_not_set():
    """Tracing the laws with their tunable parameters sets nothing on the blocks: the
    symbols come in as ``p`` (no CasADi symbol ever stored on a block)."""

    def frozen(cls):
        class Frozen(cls):
            def __setattr__(self, name, value):
                if getattr(self, "_frozen", False) and name != "_frozen":
                    raise AssertionError(f"{name} set while tracing")
                super().__setattr__(name, value)
        return Frozen

    law_j = frozen(JointSpeedLaw)(0.8, period=0.001)
    law_w = frozen(WorkspaceSpeedLaw)(0.6, period=0.001)
    pca = frozen(PCASwitchingLaw)(_plane_set(3), 0.15, 10.0, period=0.001)
    for block in (law_j, law_w, pca):
        block._limits() if block is law_j else None  # its numeric cache, made before
        block._frozen = True
    v = np.array([0.1, -0.9, 0.3, 0.0, 0.2])
    _agree(law_j, None, [v], p=[("qdot_max", np.full(5, 0.8))])
    law_j._frozen = False
    law_j.qdot_max = np.full(5, 0.95)  # a new value between runs: the numeric path sees it
    assert law_j.output(0.0, None, law_j.input_tuple(v))[1][0] == pytest.approx(0.9 - 0.95)
    f = check_traceable(law_w, tunable=["pdot_max"])["output"]
    assert float(f(0.0, np.zeros(0), v[:3], 0.2)[1]) == np.sqrt(v[:3].dot(v[:3])) - 0.2
    p_star = np.array([0.55, 0.2, 0.0])
    f = check_traceable(pca, tunable=["amplitude"])["output"]
    ins = [p_star, np.array([1.0, 0.0, 0.0]), p_star, np.zeros(3), np.zeros(3)]
    got = f(0.0, np.zeros(0), *ins, 0.3)
    assert np.linalg.norm(got[0].full()) == pytest.approx(0.3) and float(got[4]) == 0.3
    assert pca.amplitude == 0.15


def test_redundancy_resolution_one_source():
    """Eq (5): q̇_d = J† ṗ_d + B b, one source for both paths."""
    rr = RedundancyResolution(5, 3, period=0.001)
    assert rr.symbolic_output.single_source
    ins = [RNG.normal(size=3), RNG.normal(size=5), RNG.normal(size=(5, 3)),
           RNG.normal(size=(5, 5))]
    fn = check_traceable(rr)["output"]
    want = rr.output(0.0, None, rr.input_tuple(*ins))
    assert np.allclose(want, ins[2] @ ins[0] + ins[3] @ ins[1], rtol=1e-15)
    got = fn(0.0, np.zeros(0), *[np.ravel(v) for v in ins]).full().ravel()
    assert np.allclose(want, got, rtol=1e-14, atol=1e-15)  # BLAS and CasADi: round-off


def test_normalised_action_one_source():
    """u = -k A / ||k|| (eqs 20, 28), 0 for ||k|| <= K_TOL: both paths, the same bits."""
    k_sym, a_sym = ca.SX.sym("k", 3), ca.SX.sym("a")
    zero = np.zeros(3)
    f = ca.Function("f", [k_sym, a_sym], [normalised_action(k_sym, a_sym, zero, CASADI)])
    for k in (RNG.normal(size=3), np.zeros(3), np.full(3, 1e-8)):
        want = normalised_action(k, 0.15, zero)
        assert np.array_equal(want, f(k, 0.15).full().ravel())
        nk = np.sqrt(k.dot(k))
        assert np.array_equal(want, zero if nk <= 1e-6 else k * (-0.15 / nk))


@pytest.mark.parametrize("adaptive", [None, AdaptiveGain(0.2, 0.05, 0.05),
                                      AdaptiveGain(0.2, 0.05, 0.05, 0.2, "exact")])
def test_pca_law_twin_agrees(adaptive):
    """The PCA law's twin (the bounds): numeric and symbolic outputs (and the adaptive
    gain's update) agree with none, one and two constraints active."""
    law = PCASwitchingLaw(_plane_set(3), 0.15, 10.0, adaptive=adaptive, period=0.001)
    x = law.initial_state()
    for p_star in ([0.2, 0.1, 0.0], [0.55, 0.1, 0.0], [0.6, 0.5, 0.0]):
        p_star = np.array(p_star)
        ins = [p_star, np.array([1.0, 0.5, 0.0]), p_star - 0.01, np.array([0.9, 0.4, 0.0]),
               np.array([0.1, 0.0, 0.0])]
        fns = check_traceable(law)
        u = law.input_tuple(*ins)
        xs = np.zeros(0) if x is None else x
        flat = [np.ravel(v) for v in ins]
        for w, g in zip(law.output(0.0, x, u), fns["output"](0.0, xs, *flat), strict=True):
            assert np.allclose(np.ravel(w), g.full().ravel(), rtol=1e-12, atol=1e-14)
        if adaptive is not None:
            assert float(fns["update"](0.0, xs, *flat)) == pytest.approx(
                float(law.update(0.0, x, u)[0]), rel=1e-12)
            x = law.update(0.0, x, u)


def test_rrs_law_named_state_and_twin_agrees():
    """The RRS law's numeric state is its named X(held, gain) (the symbolic one: the gain
    alone, `symbolic_state_from`); the outputs agree at a held and a new sample."""
    n, m = 4, 2
    law = RRSSwitchingLaw(_plane_set(n), 2.0, 50.0, m=m, adaptive=AdaptiveGain(0.2, 0.5, 0.05),
                          period=0.001)
    x = law.initial_state()
    assert type(x) is law.X and x.held is None and x.gain.tolist() == [0.5]
    B = np.linalg.qr(RNG.normal(size=(n, n)))[0]
    B[:, n - m:] = 0.0
    ins = [np.array([0.7, 0.4, 0.0, 0.1]), RNG.normal(size=n), B, RNG.normal(size=(n, m)),
           RNG.normal(size=m), RNG.normal(size=n)]
    fns = check_traceable(law)
    for _ in range(2):  # a new sample, then the held one
        u = law.input_tuple(*ins)
        xs = law.symbolic_state_from(x)
        flat = [np.ravel(v) for v in ins]
        want = law.output(0.0, x, u)
        for w, g in zip(want, fns["output"](0.0, xs, *flat), strict=True):
            assert np.allclose(np.ravel(w), g.full().ravel(), rtol=1e-12, atol=1e-14)
        nxt = law.update(0.0, x, u)
        assert type(nxt) is law.X and nxt.held is not None
        assert float(fns["update"](0.0, xs, *flat)) == pytest.approx(float(nxt.gain[0]),
                                                                    rel=1e-12)
        x = nxt


def test_nullspace_twin_agrees():
    """NullSpace's twin: the numeric (q, J†, B) state and the symbolic previous basis give
    the same J† and B, for the first q and the next."""
    J0 = np.array([[1.0, 0.2, 0, 0, 0], [0, 1.0, 0, 0.3, 0], [0, 0, 1.0, 0, 0]])
    ns = NullSpace(lambda q: J0 + q[0] * np.eye(3, 5, 2), 5, 3, period=0.001)
    fns = check_traceable(ns, u0=[np.array([0.1, 0, 0, 0, 0])])
    x = None
    for q in (np.array([0.1, 0, 0, 0, 0]), np.array([0.12, 0, 0, 0, 0])):
        xs = ns.symbolic_state_at([q]) if x is None else ns.symbolic_state_from(x)
        want = ns.output(0.0, x, ns.input_tuple(q))
        for w, g in zip(want, fns["output"](0.0, xs, q), strict=True):
            assert np.allclose(np.ravel(w), g.full().ravel(), rtol=1e-10, atol=1e-12)
        x = ns.update(0.0, x, ns.input_tuple(q))


def test_every_tunable_block_of_the_project_takes_its_parameters_as_p():
    """No block of the project relies on the compiled mode setting its tunable attributes to
    symbols while it is traced (blocks.symbolic.tunable_symbols, kept for users' blocks):
    every class that declares ``tunable`` takes them as ``p`` (blocks.symbolic.parameter_tuple)."""
    import inspect

    import blocks.library
    import blocks.robot
    import blocks.scheme  # noqa: F401 - the classes below are found as subclasses
    from blocks.core import Block

    def subclasses(cls):
        for sub in cls.__subclasses__():
            yield sub
            yield from subclasses(sub)

    tunable = {c for c in subclasses(Block) if c.tunable and c.__module__.startswith("blocks.")}
    assert {JointSpeedLaw, WorkspaceSpeedLaw, PCASwitchingLaw, RRSSwitchingLaw} <= tunable
    for cls in tunable:
        methods = [getattr(cls, m) for m in ("symbolic_output", "symbolic_update",
                                             "symbolic_derivative")
                   if getattr(cls, m) is not getattr(Block, m)]
        assert any("p" in inspect.signature(m).parameters for m in methods), cls
