"""The CasADi standard-DH model and the PUMA-560 against roboticstoolbox-python (the oracle).

rtb's DH ``Puma560`` has the same table as Release 7.1 ``puma560.m`` plus a 0.6718 m pedestal
as ``d_1``; the oracle used here is that model with ``d_1 = 0``, and one test checks that the
pedestal is the only difference.
"""

from __future__ import annotations

import math
import warnings

import casadi as ca
import numpy as np
import pytest

from blocks.core import ParameterError
from blocks.robot import (
    DHLink,
    NullSpaceBasis,
    SerialChain,
    SprayTask,
    pseudo_inverse,
    svd_null_basis,
)
from blocks.robot.rne import COULOMB_SMOOTHING
from diagrams.cases.section7.puma560 import PUMA560_TABLE, puma560

rtb = pytest.importorskip("roboticstoolbox")
SE3 = pytest.importorskip("spatialmath").SE3

N_CONFIGS = 25
TOL = 1e-10
PEDESTAL = 26.45 * 0.0254
Q0 = np.array([-0.316, 1.368, -3.821, -0.401, 0.923])  # Section 7.3 (xiii)
P_REF0 = np.array([0.7818, -0.1501, 0.0266])  # eq (40) at lambda = 0
E_P0 = np.array([0.05, 0.1, -0.05])  # Section 7.3 (xiii)


def _states(seed: int, n: int = 6, count: int = N_CONFIGS):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield (rng.uniform(-math.pi, math.pi, n), rng.uniform(-2, 2, n), rng.uniform(-5, 5, n))


@pytest.fixture(scope="module")
def chain() -> SerialChain:
    """The PUMA-560 with the toolbox's exact Coulomb step, to compare with RTB at any speed
    (the default smooth law is `test_smooth_coulomb_friction_is_the_default`'s)."""
    return puma560(coulomb_smoothing=None)


@pytest.fixture(scope="module")
def task(chain: SerialChain) -> SprayTask:
    return SprayTask(chain)


@pytest.fixture(scope="module")
def oracle():
    robot = rtb.models.DH.Puma560()
    robot.links[0].d = 0.0  # remove the pedestal: the paper's base is at shoulder height
    return robot


def _rtb_variant(robot, friction: bool, motor_inertia: bool):
    out = robot.nofriction(coulomb=True, viscous=True) if not friction else robot.copy()
    if not motor_inertia:
        for link in out.links:
            link.Jm = 0.0
    return out


# -- the data table ----------------------------------------------------------------------------
def test_table_equals_rtb_values_except_pedestal():
    robot = rtb.models.DH.Puma560()
    assert robot.links[0].d == pytest.approx(PEDESTAL, abs=1e-12)
    for i, (row, link) in enumerate(zip(PUMA560_TABLE, robot.links, strict=True)):
        ours = DHLink(**row)
        assert ours.a == link.a and ours.alpha == pytest.approx(link.alpha, abs=1e-15)
        assert ours.d == (0.0 if i == 0 else link.d)
        assert ours.m == link.m and ours.Jm == link.Jm and ours.G == link.G and ours.B == link.B
        np.testing.assert_array_equal(ours.r, link.r)
        np.testing.assert_array_equal(ours.I, link.I)
        np.testing.assert_array_equal(ours.Tc, link.Tc)
        np.testing.assert_allclose(ours.qlim, link.qlim, atol=1e-12)


def test_pedestal_is_a_pure_z_shift(chain):
    frames = chain.frames_function()
    robot = rtb.models.DH.Puma560()
    for q, _, _ in _states(1, count=5):
        for T, Tr in zip(frames(q), robot.fkine_all(q)[1:], strict=True):
            T = np.array(T)
            np.testing.assert_allclose(Tr.A[:3, :3], T[:3, :3], atol=TOL)
            np.testing.assert_allclose(Tr.A[:3, 3] - T[:3, 3], [0, 0, PEDESTAL], atol=TOL)


def test_dhlink_validation():
    with pytest.raises(ValueError, match="'m'"):
        DHLink(m=-1.0)
    with pytest.raises(ValueError, match="'I'"):
        DHLink(I=[[1, 2, 0], [0, 1, 0], [0, 0, 1]])
    with pytest.raises(ValueError, match="'Tc'"):
        DHLink(Tc=(1.0,))
    with pytest.raises(ValueError, match="'a'"):
        DHLink(a=float("nan"))
    np.testing.assert_array_equal(DHLink(I=(1, 2, 3, 4, 5, 6)).I,
                                  [[1, 4, 6], [4, 2, 5], [6, 5, 3]])


# -- kinematics --------------------------------------------------------------------------------
def test_frames_and_jacobian_vs_rtb(chain, oracle):
    frames, jac = chain.frames_function(), chain.jacobian_function()
    err_T = err_J = 0.0
    for q, _, _ in _states(2):
        for T, Tr in zip(frames(q), oracle.fkine_all(q)[1:], strict=True):
            err_T = max(err_T, np.abs(np.array(T) - Tr.A).max())
        err_J = max(err_J, np.abs(np.array(jac(q)) - oracle.jacob0(q)).max())
    assert err_T < TOL and err_J < TOL


def test_spray_point_and_jacobian_vs_rtb_tool(task, oracle):
    robot = oracle.copy()
    robot.tool = SE3(0, 0, 0.45)
    err_p = err_J = 0.0
    for q, _, _ in _states(3, n=5):
        p, J = task.compiled.kinematics(q)
        q6 = np.r_[q, 0.0]
        err_p = max(err_p, np.abs(p - robot.fkine(q6).t).max())
        err_J = max(err_J, np.abs(J - robot.jacob0(q6)[:3, :5]).max())
    assert err_p < TOL and err_J < TOL


def test_p_of_q0_matches_section_7_3(task):
    p, J = task.compiled.kinematics(Q0)
    target = P_REF0 - E_P0  # [0.7318, -0.2501, 0.0766]
    assert np.linalg.norm(p - target) < 5e-4
    # the residual is what rounding q(0) to 3 decimals explains: a joint step within the
    # rounding box (|dq_i| <= 5e-4 rad) reaches the target exactly
    dq = pseudo_inverse(J) @ (target - p)
    assert np.abs(dq).max() < 5e-4
    p1, _ = task.compiled.kinematics(Q0 + dq)
    assert np.linalg.norm(p1 - target) < 1e-6


def test_endpoints_geometry(task):
    ends = task.compiled.endpoints
    tool = ca.Function("z6", [task.q], [task.tool_axis])
    for q, _, _ in _states(4, n=5, count=10):
        P = ends(q).copy()
        p, _ = task.compiled.kinematics(q)
        z6 = np.array(tool(q)).ravel()
        np.testing.assert_array_equal(P[:, 0], 0.0)  # p_1 = o1: static at the base origin
        np.testing.assert_allclose(P[:, 3], P[:, 4], atol=1e-15)  # o4 = o5 = wrist centre
        np.testing.assert_allclose(P[:, 5], P[:, 4] + 0.2 * z6, atol=1e-14)  # nozzle
        np.testing.assert_allclose(p, P[:, 5] + 0.25 * z6, atol=1e-14)  # stand-off d_S
        assert np.linalg.norm(z6) == pytest.approx(1.0, abs=1e-14)
        # upper arm: o2 is a2 = 0.4318 from the shoulder o1; forearm: |o4 - o2| is fixed
        assert np.linalg.norm(P[:, 1]) == pytest.approx(0.4318, abs=1e-12)
        assert np.linalg.norm(P[:, 3] - P[:, 1]) == pytest.approx(
            math.sqrt(0.0203**2 + 0.15005**2 + 0.4318**2), abs=1e-12)


def test_beta_value_and_gradient(task):
    tool = ca.Function("z6", [task.q], [task.tool_axis])
    grad = ca.Function("g", [task.q], [ca.jacobian(task.beta, task.q),
                                       ca.hessian(task.beta, task.q)[0]])
    for q, _, _ in _states(5, n=5, count=10):
        exact = math.acos(float(np.array(tool(q))[0, 0]))
        assert task.compiled.beta(q)[0] == pytest.approx(exact, abs=1.1e-6)
        g = np.array(grad(q)[0]).ravel()
        h = 1e-6
        fd = [(task.compiled.beta(q + h * e)[0] - task.compiled.beta(q - h * e)[0]) / (2 * h)
              for e in np.eye(5)]
        np.testing.assert_allclose(g, fd, atol=1e-6)
    # beta = 0 exactly (arm stretched along x): acos' gradient would be infinite here
    qs = np.array([0.0, 0.0, -math.pi / 2, 0.0, 0.0])
    assert task.compiled.beta(qs)[0] == pytest.approx(0.0, abs=1e-12)
    g, H = (np.array(v) for v in grad(qs))
    assert np.all(np.isfinite(g)) and np.all(np.isfinite(H))
    assert np.abs(g).max() < 1e-9
    # beta at Section 7.3's start: the tool is 0.8 mrad from the normal
    assert task.compiled.beta(Q0)[0] == pytest.approx(7.845e-4, abs=1e-6)


# -- dynamics ----------------------------------------------------------------------------------
@pytest.mark.parametrize("friction", [True, False])
@pytest.mark.parametrize("motor_inertia", [True, False])
def test_rne_vs_rtb(chain, oracle, friction, motor_inertia):
    rne = chain.inverse_dynamics_function(friction=friction, motor_inertia=motor_inertia)
    robot = _rtb_variant(oracle, friction, motor_inertia)
    err_c = err_py = 0.0
    for q, qd, qdd in _states(6):
        tau = np.array(rne(q, qd, qdd)).ravel()
        err_c = max(err_c, np.abs(tau - robot.rne(q, qd, qdd)).max())
        err_py = max(err_py, np.abs(tau - robot.rne_python(q, qd, qdd)).max())
    assert err_c < TOL and err_py < TOL
    # the flags matter: the drive terms are tens of N m at these speeds
    if friction or motor_inertia:
        q, qd, qdd = next(_states(7))
        bare = np.array(chain.inverse_dynamics_function(friction=False, motor_inertia=False)(
            q, qd, qdd)).ravel()
        assert np.abs(np.array(rne(q, qd, qdd)).ravel() - bare).max() > 1.0


def _friction_torque(chain: SerialChain, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    rne = chain.inverse_dynamics_function(friction=True, motor_inertia=False)
    bare = chain.inverse_dynamics_function(friction=False, motor_inertia=False)
    return np.array(rne(q, qd, np.zeros(6)) - bare(q, qd, np.zeros(6))).ravel()


def test_friction_convention():
    """The exact step (coulomb_smoothing=None): |G| Tc+ for qd > 0, |G| Tc- for qd < 0, 0 at
    rest, even at a round-off speed of 1e-20; viscous |G|² B qd."""
    exact = puma560(coulomb_smoothing=None)
    q = np.array([0.1, 0.2, -0.3, 0.4, -0.5, 0.6])
    for qd in (np.full(6, 0.5), np.full(6, -0.5), np.zeros(6), np.full(6, 1e-20),
               np.full(6, -1e-20)):
        fr = _friction_torque(exact, q, qd)
        for j, row in enumerate(PUMA560_TABLE):
            g = abs(row["G"])
            tc = row["Tc"][0] if qd[j] > 0 else row["Tc"][1] if qd[j] < 0 else 0.0
            assert fr[j] == pytest.approx(g * g * row["B"] * qd[j] + g * tc, rel=1e-12, abs=1e-14)


def test_smooth_coulomb_friction_is_the_default():
    """The default law (ε = 0.01 rad/s): a tanh(qd/ε) + b tanh²(qd/ε); the exact step once
    |qd| >= 50 ε; at a round-off speed the torque is round-off too (no sign decided by it)."""
    chain = puma560()
    assert chain.coulomb_smoothing == COULOMB_SMOOTHING == 0.01
    q = np.array([0.1, 0.2, -0.3, 0.4, -0.5, 0.6])
    for qd in (np.full(6, 0.5), np.full(6, -0.5), np.full(6, 0.01), np.full(6, -0.003)):
        fr = _friction_torque(chain, q, qd)
        for j, row in enumerate(PUMA560_TABLE):
            g, (tcp, tcm) = abs(row["G"]), row["Tc"]
            w = math.tanh(qd[j] / 0.01)
            coulomb = 0.5 * (tcp - tcm) * w + 0.5 * (tcp + tcm) * w * w
            want = g * g * row["B"] * qd[j] + g * coulomb
            assert fr[j] == pytest.approx(want, rel=1e-12, abs=1e-14)
            if abs(qd[j]) >= 0.5:
                tc = tcp if qd[j] > 0 else tcm
                assert fr[j] == pytest.approx(g * g * row["B"] * qd[j] + g * tc, rel=1e-12)
    for speed in (0.0, 1e-20, -1e-20):
        assert np.abs(_friction_torque(chain, q, np.full(6, speed))).max() < 1e-15
    with pytest.raises(ParameterError, match="'coulomb_smoothing' must be None or a speed > 0"):
        puma560(coulomb_smoothing=0.0)


@pytest.mark.parametrize("motor_inertia", [True, False])
def test_inertia_spd_and_vs_rtb(chain, oracle, motor_inertia):
    Mf = chain.inertia_function(motor_inertia=motor_inertia)
    robot = _rtb_variant(oracle, True, motor_inertia)
    err = 0.0
    for q, _, _ in _states(8):
        M = np.array(Mf(q))
        err = max(err, np.abs(M - robot.inertia(q)).max())
        np.testing.assert_array_equal(M, M.T)
        assert np.linalg.eigvalsh(M)[0] > (0.1 if motor_inertia else 1e-5)
    assert err < TOL


@pytest.mark.parametrize("friction", [True, False])
def test_forward_dynamics_inverts_rne_and_matches_rtb(chain, oracle, friction):
    fd = chain.forward_dynamics_function(friction=friction)
    rne = chain.inverse_dynamics_function(friction=friction)
    assert fd.name() == "fd" and fd.name_in() == ["q", "qd", "tau"] and fd.name_out() == ["qdd"]
    assert [fd.size_in(i) for i in range(3)] == [(6, 1)] * 3
    robot = _rtb_variant(oracle, friction, True)
    err_inv = err_rtb = 0.0
    for q, qd, qdd in _states(9):
        tau = np.array(rne(q, qd, qdd)).ravel()
        err_inv = max(err_inv, np.abs(np.array(fd(q, qd, tau)).ravel() - qdd).max())
        err_rtb = max(err_rtb, np.abs(np.array(fd(q, qd, tau)).ravel()
                                      - robot.accel(q, qd, tau)).max())
    assert err_inv < 1e-9 and err_rtb < 1e-9


def test_general_chain_with_prismatic_joints_vs_rtb():
    """A random RPRRP chain with offsets, products of inertia and negative gear ratios."""
    rng = np.random.default_rng(10)
    kinds = "RPRRP"
    ours, theirs = [], []
    for kind in kinds:
        a, d, off = rng.uniform(-0.5, 0.5, 3)
        alpha = rng.uniform(-math.pi, math.pi)
        m = rng.uniform(0.5, 3)
        r = rng.uniform(-0.2, 0.2, 3)
        L = rng.standard_normal((3, 3))
        inertia = L @ L.T * 0.05
        vec = [inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[1, 2],
               inertia[0, 2]]
        Jm, B = rng.uniform(1e-5, 1e-4), rng.uniform(1e-4, 1e-3)
        G = rng.choice([-1, 1]) * rng.uniform(10, 100)
        Tc = (rng.uniform(0.01, 0.1), -rng.uniform(0.01, 0.1))
        kw = dict(a=a, alpha=alpha, offset=off, m=m, r=r, I=vec, Jm=Jm, G=G, B=B, Tc=Tc)
        if kind == "R":
            ours.append(DHLink(d=d, **kw))
            theirs.append(rtb.RevoluteDH(d=d, **kw))
        else:
            ours.append(DHLink(prismatic=True, **kw))
            theirs.append(rtb.PrismaticDH(theta=0.0, **kw))
    chain = SerialChain(ours, name="rprrp", coulomb_smoothing=None)  # RTB: the step
    robot = rtb.DHRobot(theirs, name="rprrp")
    frames, jac = chain.frames_function(), chain.jacobian_function()
    rne, Mf = chain.inverse_dynamics_function(), chain.inertia_function()
    fd = chain.forward_dynamics_function()
    errs = dict(T=0.0, J=0.0, tau=0.0, M=0.0, qdd=0.0)
    for q, qd, qdd in _states(11, n=5, count=20):
        for T, Tr in zip(frames(q), robot.fkine_all(q)[1:], strict=True):
            errs["T"] = max(errs["T"], np.abs(np.array(T) - Tr.A).max())
        errs["J"] = max(errs["J"], np.abs(np.array(jac(q)) - robot.jacob0(q)).max())
        tau = np.array(rne(q, qd, qdd)).ravel()
        errs["tau"] = max(errs["tau"], np.abs(tau - robot.rne_python(q, qd, qdd)).max())
        errs["M"] = max(errs["M"], np.abs(np.array(Mf(q)) - robot.inertia(q)).max())
        errs["qdd"] = max(errs["qdd"], np.abs(np.array(fd(q, qd, tau)).ravel() - qdd).max())
    assert max(errs.values()) < 1e-9, errs


# -- eq (5): pseudo-inverse and null-space basis -------------------------------------------------
@pytest.mark.parametrize("backend", ["auto", "newton_schulz", "numpy"])
def test_null_basis_properties(task, backend):
    nb = NullSpaceBasis(5, 3, backend=backend)
    for q, _, _ in _states(12, n=5, count=20):
        _, J = task.compiled.kinematics(q)
        if np.linalg.svd(J, compute_uv=False)[-1] < 1e-2:
            continue
        Jp, B = nb(J, q)
        np.testing.assert_allclose(Jp, pseudo_inverse(J), atol=1e-9)
        np.testing.assert_allclose(J @ Jp, np.eye(3), atol=1e-10)
        assert np.abs(J @ B).max() < 1e-12
        np.testing.assert_allclose(B[:, :2].T @ B[:, :2], np.eye(2), atol=1e-12)
        np.testing.assert_array_equal(B[:, 2:], 0.0)


def test_null_basis_first_call_is_svd_and_fixed_point(task):
    _, J = task.compiled.kinematics(Q0)
    nb = NullSpaceBasis(5, 3)
    _, B = nb(J, Q0)
    np.testing.assert_allclose(B[:, :2], svd_null_basis(J), atol=1e-12)
    _, B2 = nb(J, Q0)  # same J: the closest basis is the previous one
    np.testing.assert_allclose(B2, B, atol=1e-14)


def test_null_basis_is_the_closest(task):
    """Procrustes: no other orthonormal basis of null(J) is nearer the previous one."""
    rng = np.random.default_rng(13)
    nb = NullSpaceBasis(5, 3)
    _, J0 = task.compiled.kinematics(Q0)
    prev = svd_null_basis(J0)
    _, J1 = task.compiled.kinematics(Q0 + 0.05 * rng.standard_normal(5))
    _, B = nb.basis(J1, prev)
    d_best = np.linalg.norm(B[:, :2] - prev)
    for _ in range(200):
        th = rng.uniform(-math.pi, math.pi)
        R = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
        R = R @ np.diag([1, rng.choice([-1, 1])])
        assert np.linalg.norm(B[:, :2] @ R - prev) >= d_best - 1e-12


@pytest.mark.parametrize("backend", ["auto", "newton_schulz", "numpy"])
def test_null_basis_continuous_along_a_path(task, backend):
    """Along a smooth joint path the basis moves by O(step); the raw SVD basis jumps."""
    nb = NullSpaceBasis(5, 3, backend=backend)
    s = np.linspace(0, 1, 401)
    path = Q0 + np.outer(np.sin(math.pi * s), [0.6, -0.4, 0.5, 1.5, -0.8])
    prev = None
    max_rate = max_step = 0.0
    for k, q in enumerate(path):
        _, J = task.compiled.kinematics(q)
        _, B = nb(J, q)
        basis = B[:, :2]
        if prev is not None:
            step = np.linalg.norm(basis - prev)
            max_step = max(max_step, step)
            max_rate = max(max_rate, step / np.linalg.norm(q - path[k - 1]))
        prev = basis.copy()
    # |dB/dq| stays O(1): no jump (a sign flip would be a step of 2 over |dq| ~ 1e-2)
    assert max_rate < 3.0 and max_step < 0.03


def test_null_basis_follows_any_previous_basis(task):
    """A rotated/reflected previous basis is kept, not replaced by LAPACK's choice."""
    _, J = task.compiled.kinematics(Q0)
    _, J1 = task.compiled.kinematics(Q0 + 1e-3)
    V = svd_null_basis(J)
    for th, flip in ((1.0, 1), (2.5, -1)):
        R = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
        prev = V @ R @ np.diag([1, flip])
        _, B = NullSpaceBasis(5, 3).basis(J, prev)
        np.testing.assert_allclose(B[:, :2], prev, atol=1e-12)
        _, B1 = NullSpaceBasis(5, 3).basis(J1, prev)
        assert np.linalg.norm(B1[:, :2] - prev) < 1e-2


def test_null_basis_warns_near_singular(task):
    qs = np.array([0.0, 0.0, -math.pi / 2, 0.0, 0.0])  # arm stretched: elbow singularity
    _, J = task.compiled.kinematics(qs)
    smin = np.linalg.svd(J, compute_uv=False)[-1]
    assert smin < 0.01
    nb = NullSpaceBasis(5, 3, sigma_min=0.02)
    msg = r"near-singular Jacobian at q = \[ ?0\..*sigma_min = 9\.4"
    with pytest.warns(RuntimeWarning, match=msg):
        _, B = nb(J, qs)
    assert np.all(np.isfinite(B))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        NullSpaceBasis(5, 3, sigma_min=1e-3)(J, qs)  # below that threshold: silent


@pytest.mark.parametrize("backend", ["auto", "newton_schulz", "numpy"])
def test_null_basis_singular_raises_not_nan(backend):
    J = np.array([[1.0, 0, 0, 0, 0], [0, 1.0, 0, 0, 0], [1.0, 1.0, 0, 0, 0]])
    nb = NullSpaceBasis(5, 3, backend=backend)
    with pytest.warns(RuntimeWarning, match="sigma_min"):
        msg = r"singular Jacobian at q = \[ ?1\..*sigma_min = "
        with pytest.raises(np.linalg.LinAlgError, match=msg):
            nb(J, q=[1.0, 2.0, 3.0, 4.0, 5.0])


def test_null_basis_shapes_checked():
    nb = NullSpaceBasis(5, 3)
    with pytest.raises(ValueError, match="3x5"):
        nb(np.zeros((5, 3)))
    with pytest.raises(ValueError, match="0 < m < n"):
        NullSpaceBasis(3, 3)


def test_native_task_functions_and_basis_equal_interpreted(task):
    from blocks.compiled import jit_compile as native

    assert native(task.functions["beta"]).class_name() == "External"  # really compiled
    fast = task.compile(native=True)
    nb, nb_c = NullSpaceBasis(5, 3), NullSpaceBasis(5, 3, native=True)
    for q, _, _ in _states(14, n=5, count=5):
        p, J = (a.copy() for a in task.compiled.kinematics(q))
        p_c, J_c = fast.kinematics(q)
        np.testing.assert_allclose(p_c, p, atol=1e-14)
        np.testing.assert_allclose(J_c, J, atol=1e-14)
        np.testing.assert_allclose(fast.endpoints(q), task.compiled.endpoints(q), atol=1e-14)
        np.testing.assert_allclose(fast.beta(q), task.compiled.beta(q), atol=1e-15)
        for a, b in zip(nb_c(J, q), nb(J, q), strict=True):
            np.testing.assert_allclose(a, b, atol=1e-12)
