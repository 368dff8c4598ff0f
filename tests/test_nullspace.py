"""The null-space basis of eq (5) for any n − m: Newton-Schulz tick, closed forms, SVD polar.

All three give the orthonormal basis of null(J) closest to the previous one (the polar factor
of ``N B_prev``); they must agree to rounding wherever they all apply, and the general tick
must keep every property for n − m = 3 (the Panda task) and beyond.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from blocks.robot import NullSpaceBasis, svd_null_basis
from blocks.robot.redundancy import NS_RESIDUAL
from diagrams.cases.panda.robot import panda

BACKENDS = ("auto", "newton_schulz", "numpy")


def _smooth_jacobians(m: int, n: int, steps: int = 300, seed: int = 0):
    """J(s) = J0 + sin(2πs) J1 + s² J2: a smooth path of full-rank m x n matrices."""
    rng = np.random.default_rng(seed)
    J0, J1, J2 = (rng.standard_normal((m, n)) for _ in range(3))
    for s in np.linspace(0.0, 1.0, steps):
        yield J0 + 0.5 * math.sin(2 * math.pi * s) * J1 + 0.3 * s * s * J2


def _panda_position_jacobian():
    """Position Jacobian of the flange point w.r.t. joints 1-6 (joint 7 held): 3 x 6."""
    import casadi as ca

    chain = panda()
    q6 = ca.SX.sym("q", 6)
    p = chain.tip_frame(ca.vertcat(q6, 0.0))[:3, 3]
    return ca.Function("J", [q6], [ca.jacobian(p, q6)])


@pytest.mark.parametrize(("m", "n"), [(3, 4), (3, 5), (3, 6), (4, 7), (2, 7)])
def test_backends_agree_along_a_path(m, n):
    """Closed form (n − m <= 2), Newton-Schulz and the SVD polar factor: the same bases."""
    bases = {b: NullSpaceBasis(n, m, backend=b) for b in BACKENDS}
    if n - m <= 2:
        assert bases["auto"].backend == "closed"
    worst = 0.0
    for J in _smooth_jacobians(m, n):
        out = {b: nb(J)[1][:, : n - m] for b, nb in bases.items()}
        for b in BACKENDS[:2]:
            worst = max(worst, np.abs(out[b] - out["numpy"]).max())
    assert worst < 1e-12


@pytest.mark.parametrize("backend", BACKENDS)
def test_three_dimensional_basis_on_the_panda(backend):
    """n − m = 3: orthonormal, in null(J), and moving only as much as J does."""
    jac = _panda_position_jacobian()
    nb = NullSpaceBasis(6, 3, backend=backend)
    s = np.linspace(0.0, 1.0, 501)
    q0 = np.array([0.1, -0.4, 0.2, -2.0, 0.3, 1.6])
    path = q0 + np.outer(np.sin(math.pi * s), [0.8, 0.5, -0.6, 0.7, -0.9, 0.4])
    prev = None
    worst = dict(orth=0.0, null=0.0, rate=0.0)
    for k, q in enumerate(path):
        J = np.array(jac(q))
        _, B = nb(J, q)
        Bk = B[:, :3]
        np.testing.assert_array_equal(B[:, 3:], 0.0)
        worst["orth"] = max(worst["orth"], np.abs(Bk.T @ Bk - np.eye(3)).max())
        worst["null"] = max(worst["null"], np.abs(J @ Bk).max())
        if prev is not None:
            worst["rate"] = max(worst["rate"], np.linalg.norm(Bk - prev)
                                / np.linalg.norm(q - path[k - 1]))
        prev = Bk.copy()
    assert worst["orth"] < 1e-12 and worst["null"] < 1e-12, worst
    assert worst["rate"] < 5.0, worst  # |dB/dq| = O(1): no sign flip or swap of columns


def test_newton_schulz_is_the_closest_basis():
    """Procrustes for n − m = 3: no rotation/reflection of the answer is nearer B_prev."""
    rng = np.random.default_rng(5)
    J0 = rng.standard_normal((3, 6))
    J1 = J0 + 0.01 * rng.standard_normal((3, 6))
    prev = svd_null_basis(J0)
    _, B = NullSpaceBasis(6, 3, backend="newton_schulz").basis(J1, prev)
    d_best = np.linalg.norm(B[:, :3] - prev)
    for _ in range(200):
        Q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
        assert np.linalg.norm(B[:, :3] @ Q - prev) >= d_best - 1e-12


def test_large_step_hands_over_to_the_svd():
    """A step too large for three Newton-Schulz steps: the SVD polar factor answers."""
    rng = np.random.default_rng(6)
    J0 = rng.standard_normal((3, 6))
    J1 = J0 + 0.6 * rng.standard_normal((3, 6))
    prev = svd_null_basis(J0)
    ns, ref = NullSpaceBasis(6, 3, backend="newton_schulz"), NullSpaceBasis(6, 3, backend="numpy")
    ns._step(J1.ravel(order="F"), prev.ravel(order="F"))  # the raw tick: not converged
    assert ns._step.res[2][3] > NS_RESIDUAL
    _, B = ns.basis(J1, prev)  # so the basis is the SVD's polar factor
    _, B_ref = ref.basis(J1, prev)
    np.testing.assert_allclose(B, B_ref, atol=1e-13)
    np.testing.assert_allclose(B[:, :3].T @ B[:, :3], np.eye(3), atol=1e-13)


def test_backend_is_checked():
    with pytest.raises(ValueError, match=r"backend must be 'auto', 'newton_schulz' or 'numpy'"):
        NullSpaceBasis(7, 4, backend="qr")
    assert NullSpaceBasis(7, 4).backend == "newton_schulz"
    assert NullSpaceBasis(5, 3).backend == "closed"


@pytest.mark.parametrize("n, m", [(6, 4), (7, 4)])
def test_the_symbolic_step_is_the_numeric_tick_for_every_backend(n, m):
    """`NullSpaceBasis.symbolic_step` (the compiled mode's form) gives the basis the numeric
    tick gives, also for ``backend="numpy"``, whose numeric tick has no CasADi function."""
    import casadi as ca

    rng = np.random.default_rng(11)
    J0 = rng.standard_normal((m, n))
    J1 = J0 + 1e-3 * rng.standard_normal((m, n))
    prev = svd_null_basis(J0)
    for backend in ("auto", "numpy"):
        ns = NullSpaceBasis(n, m, backend=backend)
        J, P = ca.SX.sym("J", m, n), ca.SX.sym("P", n, n - m)
        f = ca.Function("f", [J, P], list(ns.symbolic_step(J, P))[:2])
        pinv, B_sym = f(J1, prev)
        jp, B = ns.basis(J1, prev)
        np.testing.assert_allclose(np.array(B_sym), B[:, : n - m], atol=1e-12)
        np.testing.assert_allclose(np.array(pinv), jp, atol=1e-12)
