"""The PUMA-560 plant FMU, built from scratch here (so CI proves the build works on a fresh
machine): fmpy validates it, fmpy's simulate_fmu runs it, and FMUBlock runs it (co-simulation
and model exchange) with the same responses as the native plant (blocks.robot.RobotPlant)."""

from __future__ import annotations

import subprocess
import sys
import time
import zipfile

import casadi as ca
import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmu_fixtures import read_model_description_text, with_model_description
from helpers.fmi_types import assert_types_refused

from blocks.robot import InverseDynamicsJointController, RobotPlant
from diagrams.cases.section7.puma560 import puma560
from fmus import FMUBlock, FMUBuildError, FMUStatusError, build_chain_fmu, build_plant_fmu
from fmus.build_command import main_build_fmu

#: q(0) of Section 7.3 (xiii), joint 6 held at 0.
Q0 = np.array([-0.316, 1.368, -3.821, -0.401, 0.923, 0.0])
QD0 = np.array([0.1, -0.2, 0.05, 0.3, -0.1, 0.2])


@pytest.fixture(scope="module")
def chain():
    return puma560()


@pytest.fixture(scope="module")
def plant(chain):
    return RobotPlant(chain, q0=Q0, qd0=QD0)


@pytest.fixture(scope="module")
def puma(tmp_path_factory):
    out = tmp_path_factory.mktemp("build") / "puma560.fmu"
    t0 = time.perf_counter()
    path = build_chain_fmu(out, puma560())
    build_s = time.perf_counter() - t0
    return path, build_s


def _torques(k: int) -> np.ndarray:
    """A torque sequence that changes at every step (N m)."""
    return np.array([5.0, -20.0, 10.0, 0.5, -0.3, 0.1]) * np.cos(0.01 * k + np.arange(6))


def _rk4_step(f, x, u, h, substeps=1):
    hs = h / substeps
    for _ in range(substeps):
        k1 = f(x, u)
        k2 = f(x + 0.5 * hs * k1, u)
        k3 = f(x + 0.5 * hs * k2, u)
        k4 = f(x + hs * k3, u)
        x = x + hs / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def test_build_is_quick_and_archive_has_the_fmi2_layout(puma):
    path, build_s = puma
    assert build_s < 30.0  # casadi codegen without the Jacobian + gcc: ~1 s here
    with zipfile.ZipFile(path) as zf:
        assert sorted(zf.namelist()) == ["binaries/linux64/smcosim_puma560.so",
                                         "modelDescription.xml"]
    xml = read_model_description_text(path)
    assert 'fmiVersion="2.0"' in xml and "<ModelExchange" in xml and "<CoSimulation" in xml
    for name in ("q[6]", "qd[1]", "tau[3]", "der(qd[6])", "q0[1]", "qd0[6]", "substeps"):
        assert f'name="{name}"' in xml


def test_fmpy_validate_finds_no_problems(puma):
    from fmpy.validation import validate_fmu

    path, _ = puma
    assert validate_fmu(str(path)) == []
    cli = subprocess.run([sys.executable, "-m", "fmpy.cli", "validate", str(path)],
                         capture_output=True, text=True, check=False)
    assert cli.returncode == 0 and "No problems found" in cli.stdout


def test_fmpy_simulate_fmu_runs_it(puma, plant):
    from fmpy import simulate_fmu

    path, _ = puma
    tau = _torques(0)
    qd0 = np.array([1.0, -1.0, 1.0, 1.0, -1.0, 1.0])  # no joint speed crosses 0 (Coulomb
    # friction's sign(qd) has no event indicator, so a crossing would stall CVode)
    start = {f"tau[{i + 1}]": tau[i] for i in range(6)}
    start.update({f"q0[{i + 1}]": Q0[i] for i in range(6)})
    start.update({f"qd0[{i + 1}]": qd0[i] for i in range(6)})
    h, steps = 0.001, 50
    x = np.concatenate([Q0, qd0])
    for _ in range(steps):
        x = _rk4_step(lambda xx, uu: plant.derivative(0.0, xx, plant.input_tuple(uu)), x, tau, h)
    assert np.all(np.sign(x[6:]) == np.sign(qd0))
    outs = [f"q[{i + 1}]" for i in range(6)] + [f"qd[{i + 1}]" for i in range(6)]
    cs = simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=h * steps,
                      output_interval=h, start_values=start, output=outs)
    got = np.array([cs[n][-1] for n in outs])
    assert cs["time"][-1] == pytest.approx(h * steps)
    assert np.max(np.abs(got - x)) < 1e-9  # fmpy's CS steps = our RK4 steps
    me = simulate_fmu(str(path), fmi_type="ModelExchange", stop_time=h * steps,
                      output_interval=h, start_values=start, output=outs,
                      relative_tolerance=1e-9)
    got = np.array([me[n][-1] for n in outs])
    assert me["time"][-1] == pytest.approx(h * steps)
    assert np.max(np.abs(got - x)) < 1e-6  # CVode to its tolerance
    assert np.max(np.abs(got - np.concatenate([Q0, qd0]))) > 1e-2  # it did move


@pytest.mark.parametrize("substeps", [1, 4])
def test_cosimulation_matches_native_plant(puma, plant, substeps):
    path, _ = puma
    h = 0.0005
    f = lambda xx, uu: plant.derivative(0.0, xx, plant.input_tuple(uu))  # noqa: E731
    with FMUBlock(path, period=h, inputs="tau", outputs=["q", "qd"],
                  parameters={"q0": Q0, "qd0": QD0, "substeps": substeps}) as b:
        assert [(p.name, b.port_shape(p), p.feedthrough) for p in b.outputs] == [
            ("q", (6,), False), ("qd", (6,), False)]
        x = b.initial_state()
        q, qd = b.output(0.0, x, [None])
        assert np.array_equal(q, Q0) and np.array_equal(qd, QD0)
        ref = np.concatenate([Q0, QD0])
        worst_one = 0.0
        worst = 0.0
        for k in range(200):
            u = _torques(k)
            one = _rk4_step(f, np.concatenate(b.output(k * h, x, [u])), u, h, substeps)
            x = b.update(k * h, x, [u])
            ref = _rk4_step(f, ref, u, h, substeps)
            got = np.concatenate(b.output((k + 1) * h, x, [u]))
            worst_one = max(worst_one, np.max(np.abs(got - one)))
            worst = max(worst, np.max(np.abs(got - ref)))
    assert worst_one < 1e-12  # one step from the same state
    assert worst < 1e-9  # 200 steps
    assert np.max(np.abs(ref - np.concatenate([Q0, QD0]))) > 1e-3  # the robot moved


def test_model_exchange_matches_native_plant(puma, plant):
    path, _ = puma
    rng = np.random.default_rng(1)
    with FMUBlock(path, mode="me", parameters={"q0": Q0, "qd0": QD0}) as b:
        assert [p.feedthrough for p in b.outputs] == [False, False] and b.nx == 12
        x0 = b.initial_state()
        assert np.array_equal(x0, np.concatenate([Q0, QD0]))
        for _ in range(20):
            x = x0 + rng.normal(scale=0.3, size=12)
            u = rng.normal(scale=10.0, size=6)
            d = b.derivative(0.1, x, [u])
            assert np.max(np.abs(d - plant.derivative(0.1, x, plant.input_tuple(u)))) < 1e-10
            q, qd = b.output(0.1, x, [None])  # states: read from x, inputs not needed
            assert np.array_equal(q, x[:6]) and np.array_equal(qd, x[6:])
        # RK4 over the ME derivatives == the CS FMU's internal RK4 (substeps 1)
        xm = x0.copy()
        h = 0.0005
        for k in range(100):
            xm = _rk4_step(lambda xx, uu: b.derivative(0.0, xx, [uu]), xm, _torques(k), h)
    with FMUBlock(path, period=h, parameters={"q0": Q0, "qd0": QD0}) as c:
        xc = c.initial_state()
        for k in range(100):
            xc = c.update(k * h, xc, [_torques(k)])
    assert np.max(np.abs(xm - xc)) < 1e-12


def _loop(plant_block, chain, t_end=0.3):
    """The joint-control loop of Section 7.3 (i) around a plant block; returns q(t)."""
    from blocks import Constant
    from diagrams import Diagram, Simulator

    d = Diagram("joint_loop")
    d.add(ref=Constant([0.5, -0.3, 0.2, 0.4, -0.2, 0.0]),
          ctrl=InverseDynamicsJointController(chain, kd=100.0, period=0.005),
          plant=plant_block)
    d.connect("ref.y", "ctrl.qd_d")
    d.connect("plant.q", "ctrl.q")
    d.connect("plant.qd", "ctrl.qd")
    d.connect("ctrl.tau", "plant.tau")
    res = Simulator(d, dt=0.0005, progress=False).run(t_end=t_end)
    return res.time("plant.q"), res["plant.q"], res["plant.qd"]


def test_swapping_the_native_plant_for_the_fmu_in_a_diagram(puma, chain):
    path, _ = puma
    t_n, q_n, qd_n = _loop(RobotPlant(chain, q0=Q0, qd0=QD0), chain)
    cs = FMUBlock(path, period=0.0005, parameters={"q0": Q0, "qd0": QD0})
    t_c, q_c, qd_c = _loop(cs, chain)
    me = FMUBlock(path, mode="me", parameters={"q0": Q0, "qd0": QD0})
    t_m, q_m, qd_m = _loop(me, chain)
    assert not cs.running and not me.running
    assert np.max(np.abs(q_n[-1] - Q0)) > 0.05  # the loop moved the robot
    assert len(t_c) == len(t_n) == 601 and len(t_m) == len(t_n)
    assert np.allclose(t_c, t_n, rtol=0, atol=1e-12)
    assert np.max(np.abs(q_c - q_n)) < 1e-9 and np.max(np.abs(qd_c - qd_n)) < 1e-9
    assert np.max(np.abs(q_m - q_n)) < 1e-9 and np.max(np.abs(qd_m - qd_n)) < 1e-9


def test_wrapper_checks_the_guid(puma, tmp_path):
    path, _ = puma
    bad = with_model_description(
        path, tmp_path / "badguid.fmu",
        lambda s: s.replace('guid="{', 'guid="{0', 1))
    b = FMUBlock(bad, period=0.001)
    with pytest.raises(FMUStatusError, match=r"could not instantiate(.|\n)*GUID mismatch"):
        b.initial_state()
    assert not b.running and b._dir is None


def test_non_finite_torque_is_an_fmu_error_with_its_log(puma):
    path, _ = puma
    tau = np.full(6, np.nan)
    with FMUBlock(path, period=0.001) as b:
        x = b.initial_state()
        with pytest.raises(FMUStatusError,
                           match=r"inputs: tau = \[nan(.|\n)*non-finite input tau at t=0"):
            b.update(0.0, x, [tau])
    with FMUBlock(path, mode="me") as b:
        x = b.initial_state()
        with pytest.raises(FMUStatusError, match=r"non-finite joint acceleration at t=0.25"):
            b.derivative(0.25, x, [tau])


def test_fixed_parameter_cannot_change_after_initialisation(puma):
    path, _ = puma
    with FMUBlock(path, period=0.001) as b:
        b.initial_state()
        inst = b._inst
        with pytest.raises(FMUStatusError, match="parameter q0\\[1\\] is fixed"):
            inst.set_values([(b._by_name["q0[1]"], [1.0])], "parameter")


def test_types_the_plant_has_none_of_are_refused_by_name(puma):
    """No Boolean or String variables: an empty request passes, any other is an error naming
    the call and the type; the status queries without an answer discard (not an error)."""
    path, _ = puma
    with FMUBlock(path, period=0.001) as b:
        b.initial_state()
        inst = b._inst
        assert_types_refused(inst, ("Boolean", "String"), "Boolean", True)
        for query in (inst.fmu.getStatus, inst.fmu.getIntegerStatus, inst.fmu.getStringStatus):
            with pytest.raises(FMICallException, match=r"status 2 \(discard\)"):
                query(0)
        assert inst.get_typed("Integer", [7 * 6], 1, 0.0) == [1]  # substeps: it has Integers


def test_build_plant_fmu_takes_any_forward_dynamics(tmp_path):
    """A 2-link stand-in as an MX Function (the generic path, renamed for the wrapper)."""
    q, qd, tau = ca.MX.sym("q", 2), ca.MX.sym("qd", 2), ca.MX.sym("tau", 2)
    M = ca.vertcat(ca.horzcat(2 + ca.cos(q[1]), 0.5 + 0.5 * ca.cos(q[1])),
                   ca.horzcat(0.5 + 0.5 * ca.cos(q[1]), 0.5))
    g = 9.81 * ca.vertcat(ca.sin(q[0]), 0.3 * ca.sin(q[0] + q[1]))
    fd = ca.Function("arm_fd", [q, qd, tau], [ca.solve(M, tau - 0.1 * qd - g)])
    keep = tmp_path / "src"
    path = build_plant_fmu(tmp_path / "arm.fmu", fd, 2, model_identifier="arm2",
                           q0=[0.1, 0.2], substeps=3, keep_build_dir=keep)
    assert {"smc_fd.c", "smc_model.h", "arm2.so", "modelDescription.xml"} <= {
        p.name for p in keep.iterdir()}
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(path)) == []
    f = lambda xx, uu: np.concatenate([xx[2:], np.asarray(fd(xx[:2], xx[2:], uu)).ravel()])  # noqa: E731
    with FMUBlock(path, period=0.01) as b:  # substeps default 3 from the build
        x = b.initial_state()
        x = b.update(0.0, x, [np.array([1.0, -0.5])])
        ref = _rk4_step(f, np.array([0.1, 0.2, 0.0, 0.0]), np.array([1.0, -0.5]), 0.01, 3)
        assert np.max(np.abs(np.concatenate(b.output(0.01, x, [None])) - ref)) < 1e-13
    with pytest.raises(ValueError, match=r"must all be 3 x 1"):
        build_plant_fmu(tmp_path / "x.fmu", fd, 3)
    with pytest.raises(ValueError, match=r"must map \(q, qd, tau\) -> qdd"):
        build_plant_fmu(tmp_path / "x.fmu", ca.Function("f", [q], [q]))
    with pytest.raises(FMUBuildError, match="no C compiler found"):
        build_plant_fmu(tmp_path / "x.fmu", fd, cc="/nonexistent/cc")


def test_command_line_entry(tmp_path, capsys):
    out = tmp_path / "cli" / "puma.fmu"
    argv = ["--out", str(out), "--substeps", "2", "--q0", "0,1.57,-1.57,0,0,0"]
    assert main_build_fmu(argv, puma560()) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    xml = read_model_description_text(out)
    assert '<Integer start="2" min="1"' in xml and 'name="q0[2]"' in xml
    assert '<Real start="1.57"' in xml
    assert main_build_fmu(["--out", str(out), "--substeps", "0"], puma560()) == 1
    assert "substeps must be >= 1" in capsys.readouterr().err


def test_docs_example_runs(tmp_path, monkeypatch):
    """The runnable snippet of docs/fmu.md (so the docs cannot rot)."""
    import re
    from pathlib import Path

    text = (Path(__file__).parents[1] / "docs" / "fmu.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert len(blocks) == 1
    monkeypatch.chdir(tmp_path)
    exec(compile(blocks[0], "docs/fmu.md", "exec"), {"__name__": "docs_fmu"})
