"""An exported controller runs wherever the native one does (docs/fmu.md, "Diagnostics of an
exported controller"): no output of the FMU is non-finite because of a diagnostic; a bound
that is undefined or infinite is reported through the ``status_<role>`` outputs and an FMI
logger warning, and the control outputs go on.

The conditions the native runs go through, forced early by steeper approach gains (the RRS
constraints become active within 10-20 ms): the bound above the gain (status 1),
transversality failures (status 2, including more active constraints than the rank n − m)
and, for the 7-joint arm (n − m = 3), three active constraints, for which the compiled form
has no closed-form bound (status 3, infinite; before this status output the FMU died there
with ``output bound_rr is not finite (inf)``). Each case: the exported controller closed
around the arm's plant FMU (`fmus.build_chain_fmu`, cached) against the native controller
closed around the native plant with the same sampling (`controller_loop(..., delay=T)`).
"""

from __future__ import annotations

import warnings

import casadi as ca
import numpy as np
import pytest

from blocks.robot.plant import RobotPlant
from diagrams import Simulator
from diagrams.export import export_fmu
from diagrams.export.status import BOUND_STATUS, BoundStatus
from diagrams.fig1.loop import controller_loop
from fmus import FMUBlock
from fmus.errors import FMULogWarning
from fmus.plant import plant_fmu_block

#: The approach gains that make the RRS constraints active at once (s; defaults 0.1, 0.03).
STEEP = {"K_RR_planes": 0.6, "K_RR_or": 0.2, "K_RR_joints": 0.3}


def _puma():
    from diagrams.cases.section7 import Section7Params
    from diagrams.cases.section7.export import CONTROLLER_STEP, controller, initial_state
    from diagrams.cases.section7.puma560 import puma560

    p = Section7Params(**STEEP)
    return controller(p), initial_state(p)[0], puma560(), CONTROLLER_STEP, 2


def _panda():
    from diagrams.cases.panda import PandaParams, panda
    from diagrams.cases.panda.export import CONTROLLER_STEP, controller, initial_state

    p = PandaParams(**STEEP)
    return controller(p), initial_state(p)[0], panda(), CONTROLLER_STEP, 3


CASES = {"puma560": (_puma, 0.1), "panda": (_panda, 0.1)}


@pytest.fixture(scope="module", params=sorted(CASES))
def case_run(request, tmp_path_factory):
    build, t_end = CASES[request.param]
    spec, q0, chain, step, rank = build()
    path = export_fmu(spec.diagram, tmp_path_factory.mktemp(request.param) / "controller.fmu",
                      step=step, **spec.options())
    fmu_loop = controller_loop(FMUBlock(path, period=step),
                               plant_fmu_block(chain, q0=q0, mode="cs", period=step), q0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fmu = Simulator(fmu_loop, progress=False).run(t_end)
    native_loop = controller_loop(build()[0].diagram, RobotPlant(chain, q0=q0), q0, delay=step)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the u+ bound reports of the native laws
        native = Simulator(native_loop, progress=False).run(t_end)
    logged = [str(w.message) for w in caught if issubclass(w.category, FMULogWarning)]
    return fmu, native, logged, rank, request.param, path


def test_every_port_has_its_unit_in_the_model_description(case_run):
    from fmpy import read_model_description

    md = read_model_description(str(case_run[5]))
    unit = {v.name: v.unit for v in md.modelVariables if v.causality in ("input", "output")}
    assert all(unit.values()), [n for n, u in unit.items() if not u]
    assert (unit["q[1]"], unit["qd[1]"], unit["tau[1]"], unit["lam"]) == (
        "rad", "rad/s", "N.m", "rad")
    assert unit["p_ref[1]"] == unit["phi_pc[1]"] == unit["bound_pc"] == "m"
    assert unit["bound_rr"] == unit["u_rr[1]"] == "rad/s" and unit["status_rr"] == "1"
    # φ_RR: one unit per constraint, side planes in m, joint limits and tool angle in rad
    phi = [u for n, u in unit.items() if n.startswith("phi_rr[")]
    assert phi[0] == "m" and phi[-1] == "rad" and set(phi) == {"m", "rad"}
    assert {u.name for u in md.unitDefinitions} == set(unit.values())


def test_every_output_stays_finite_and_the_control_goes_on(case_run):
    fmu, native, _, _, name, _ = case_run
    for port in fmu.names:
        if port.startswith("controller."):
            assert np.isfinite(fmu[port]).all(), port
    # the control is the native one: the same trajectory through every condition
    assert fmu["robot.q"].shape == native["robot.q"].shape
    assert np.abs(fmu["robot.q"] - native["robot.q"]).max() < 1e-9, name
    assert np.abs(fmu["robot.q"][-1] - fmu["robot.q"][0]).max() > 1e-3  # the robot moved


def test_the_status_outputs_report_every_condition(case_run):
    fmu, native, _, rank, name, _ = case_run
    st, ref = fmu["controller.status_rr"][:, 0], native["controller.status_rr"][:, 0]
    active = (fmu["controller.phi_rr"] >= 0).sum(axis=1)
    assert np.array_equal(active, (native["controller.phi_rr"] >= 0).sum(axis=1))
    assert (st == 1).any(), "the bound above the gain"
    assert (st == 2).any(), "transversality fails"
    assert (active > rank).any() and (st[active > rank] == 2).all()  # more than the rank
    closed = (active <= 2) | (active > rank)  # where the compiled form has the bound
    assert np.array_equal(st[closed], ref[closed])
    if rank >= 3:  # three active: no closed form, the bound is infinite in compiled form
        three = (active >= 3) & (active <= rank)
        assert three.any() and (st[three] == 3).all()
        # the interpreted laws have the eigenvalue: never an infinite bound
        assert not (ref == 3).any()
    bound = fmu["controller.bound_rr"][:, 0]
    assert (bound[st >= 2] == 0).all()
    ok = st < 2
    assert np.abs(bound[ok] - native["controller.bound_rr"][ok, 0]).max() <= 1e-9 * max(
        1.0, np.abs(bound).max())


def test_each_change_of_a_status_is_an_fmi_logger_warning(case_run):
    fmu, _, logged, rank, _, _ = case_run
    st = fmu["controller.status_rr"][:, 0]
    t = fmu.time("controller.status_rr")
    changes = [i for i in range(len(st)) if st[i] != 0 and (i == 0 or st[i] != st[i - 1])]
    assert len(changes) > 1
    first = changes[0]
    text = next(m for m in logged if "status_rr = " in m)
    assert "logStatusWarning" in text and f"at t={t[first]:g}:" in text
    assert BOUND_STATUS[int(st[first])] in text
    n_rr = sum("status_rr" in m for m in logged)
    assert n_rr == min(len(changes), 21)  # 20 changes, then one note that more go unlogged
    if rank >= 3:
        assert any("status_rr = 3" in m and "infinite" in m for m in logged)


@pytest.mark.parametrize("bound,trans,gain,value,code", [
    (0.0, 1.0, 2.0, 0.0, 0),  # nothing active
    (1.5, 1.0, 2.0, 1.5, 0),
    (2.5, 1.0, 2.0, 2.5, 1),  # above the gain
    (np.nan, 0.0, 2.0, 0.0, 2),  # transversality fails (interpreted laws)
    (0.0, 0.0, 2.0, 0.0, 2),  # transversality fails (compiled form)
    (np.inf, np.inf, 2.0, 0.0, 3),  # three active, no closed form
])
def test_bound_status_numeric_and_symbolic_forms_agree(bound, trans, gain, value, code):
    blk = BoundStatus(period=0.001)
    u = [np.array([bound]), np.array([trans]), np.array([gain])]
    v, c = blk.output(0.0, None, u)
    assert (float(v[0]), float(c[0])) == (value, code)
    sym = [ca.MX.sym(n) for n in ("b", "t", "g")]
    fn = ca.Function("f", sym, list(blk.symbolic_output(0.0, None, sym)))
    sv, sc = fn(bound, trans, gain)
    assert (float(sv), float(sc)) == (value, code)


def test_the_exact_bound_output_is_the_native_one_at_every_tick(case_run):
    """``exact_rr`` / ``exact_feasible_rr`` of the exported controller (the compiled form of
    blocks.constraints.exact: closed form to h = 3, the simplex of exact_lp to h = 6) against
    the native laws (HiGHS above h = 3) at every tick, through more active constraints than
    the rank (the Panda: h >= 4)."""
    fmu, native, _, rank, name, _ = case_run
    active = (fmu["controller.phi_rr"] >= 0).sum(axis=1)
    for role in ("pc", "rr"):
        feas = fmu[f"controller.exact_feasible_{role}"][:, 0]
        ref = native[f"controller.exact_feasible_{role}"][:, 0]
        assert not (feas == -1).any() and np.array_equal(feas, ref), (name, role)
        got, want = (r[f"controller.exact_{role}"][:, 0] for r in (fmu, native))
        assert np.abs(got - want).max() <= 1e-9 * max(1.0, np.abs(want).max()), (name, role)
    got = fmu["controller.exact_rr"][:, 0]
    assert (got[active >= 1] > 0).any()
    if rank >= 3:  # the Panda: four and more active constraints, the simplex's ticks
        assert (active >= 4).any() and (active.max() <= 6)
        assert (got[active >= 4] > 0).any()
