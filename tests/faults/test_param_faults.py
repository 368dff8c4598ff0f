"""Issue 8, parameters of the Fig. 1 builder and the Section 7 case: every bad value is refused
before anything is built or run, with a `ParameterError` (a `PeriodError` for a period) whose
message names the parameter. A bool is not a number, a string is not a bool, tool lengths are
range-checked, and e_p0 is checked against q0."""

from __future__ import annotations

import math

import numpy as np
import pytest

from blocks import ParameterError, PeriodError
from diagrams.cases.section7 import Section7Params, build_section7
from diagrams.cases.section7.case_study import run_case_study
from diagrams.fig1 import SchemeParams

BAD = [
    # (field, value, words the message must hold)
    ("friction", "no", "'friction' must be True or False, got 'no'"),
    ("motor_inertia", 0, "'motor_inertia' must be True or False"),
    ("check_bounds", "yes", "'check_bounds' must be True or False"),
    ("u_SMp", True, "'u_SMp' must be a number, got True"),
    ("K_p", "20", "'K_p' must be a number, got '20'"),
    ("u_SMb", float("inf"), "'u_SMb' must be finite"),
    ("lam_end", -1.0, "'lam_end' must be finite and > 0"),
    ("standoff", 0.0, "'standoff' must be finite and > 0"),
    ("wrist_to_nozzle", 1e6, "'wrist_to_nozzle' must be at most 1.0 m"),
    ("standoff", 250.0, "'standoff' must be at most 1.0 m"),
    ("y_a", float("nan"), "'y_a' must be finite"),
    ("p5_offset", False, "'p5_offset' must be a number"),
    ("qdot_max", [1, 1, True, 1, 1], "'qdot_max' must hold numbers only"),
    ("qdot_max", [1.0, 1.0], "'qdot_max' must be > 0, a scalar or 5 values"),
    ("b_c", [0, 0, 0, 0, "0"], "'b_c' must hold numbers only"),
    ("b_c", [0.0, 0.0], "'b_c' must be 5 finite values"),
    ("q0", [0.0] * 6, "'q0' must be 5 finite values"),
    ("e_p0", [0.05, 0.1], "'e_p0' must be 3 finite values"),
    ("e_p0", [0.1, 0.1, 0.1], "'e_p0' = [0.1, 0.1, 0.1] m does not match q0"),
    ("alpha_RR", 1000.0, "Section7Params: cutoff alpha_RR=1000.0 rad/s is too fast"),
    ("beta_max", 4.0, "'beta_max' must be in (0, pi]"),
    ("y_e", -0.5, "'y_e' (-0.5) must be greater than 'y_f' (-0.26)"),
    ("p5_offset", 0.3, "'p5_offset' must be in [0, 0.2]"),
]


@pytest.mark.parametrize(("field", "value", "words"), BAD, ids=[f"{b[0]}={b[1]!r}" for b in BAD])
def test_bad_section7_parameter_is_refused_naming_it(field, value, words):
    with pytest.raises(ParameterError) as err:
        build_section7(Section7Params(**{field: value}))
    assert words in str(err.value)


def test_a_bad_period_is_a_period_error_naming_the_field():
    with pytest.raises(PeriodError, match="Section7Params.T_R"):
        build_section7(Section7Params(T_R=1 / 300))
    with pytest.raises(PeriodError, match="joint_controller_period"):
        build_section7(Section7Params(joint_controller_period=True))


def test_e_p0_is_checked_and_can_be_left_unchecked():
    p = Section7Params(q0=[-0.3, 1.368, -3.821, -0.401, 0.923])  # e_p0 no longer matches
    with pytest.raises(ParameterError, match="p_ref\\(0\\) − p\\(q0\\)"):
        build_section7(p)
    p.e_p0 = None
    assert build_section7(p).params.e_p0 is None
    # the Section 7.3 values agree to better than the tolerance
    m = build_section7()
    p0 = np.asarray(m.task.compile().kinematics(np.asarray(m.params.q0))[0]).ravel()
    assert np.abs(m.path.v(0.0) - p0 - m.params.e_p0).max() < Section7Params.E_P0_TOL


def test_generic_scheme_params_name_their_own_class_and_sizes():
    ok = dict(T_s=0.001, T_R=0.01, K_dj=50.0, K_p=10.0, alpha_SA=10.0, pdot_max=1.0,
              qdot_max=[1.0, 2.0], lam_dot_d=1.0, alpha_PC=10.0, u_SMp=0.1, alpha_RR=10.0,
              u_SMb=1.0, lam_end=math.pi)
    assert SchemeParams(**ok).validate(2).qdot_max_vector(2).tolist() == [1.0, 2.0]
    with pytest.raises(ParameterError, match="SchemeParams: 'qdot_max' must be > 0, a scalar "
                                             "or 3 values"):
        SchemeParams(**ok).validate(3)
    with pytest.raises(ParameterError, match="SchemeParams: 'check_bounds' must be True or "
                                             "False, got 'no'"):
        SchemeParams(**ok, check_bounds="no").validate(2)


def test_the_run_memo_tells_parameters_apart(monkeypatch):
    """The memo is keyed on every parameter: a different q0 is a different run, not the first."""
    import diagrams.cases.section7.case_study as cs

    built = []
    monkeypatch.setattr(cs, "_memo", {})
    monkeypatch.setattr(cs, "build_section7", lambda params, plant: built.append(params)
                        or (_ for _ in ()).throw(RuntimeError("built")))
    for q0 in ([-0.316, 1.368, -3.821, -0.401, 0.923], [-0.3, 1.368, -3.821, -0.401, 0.923]):
        with pytest.raises(RuntimeError, match="built"):
            run_case_study(Section7Params(q0=q0, e_p0=None))
    assert [p.q0[0] for p in built] == [-0.316, -0.3]
    key_a = cs._memo_key(Section7Params(), "native", 60.0, "rk4")
    assert key_a == cs._memo_key(None, "native", 60.0, "rk4")
    assert key_a != cs._memo_key(Section7Params(K_p=21.0), "native", 60.0, "rk4")
    assert cs._memo_key(None, object(), 60.0, "rk4") is None  # a Block plant is never reused


def _tunable_loop():
    from blocks import Constant, Gain, StateSpace
    from diagrams import Diagram

    d = Diagram("tunable faults")
    d.add(plant=StateSpace(([[0.0]], [[1.0]], [[1.0]], [[0.0]])), k=Gain(-2.0, period=0.01),
          ref=Constant([1.0], period=0.01))
    d.connect("plant.y", "k.u")
    d.connect("k.y", "plant.u")
    return d


@pytest.mark.parametrize("names, words", [
    (["nope.k"], ["no block 'nope'", "'k'", "'plant'"]),
    (["k.n"], ["block 'k' (Gain)", "attribute 'n' is not tunable", "('k',)"]),
    (["plant.A"], ["block 'plant' (StateSpace)", "'A' is not tunable"]),
    (["k.k", "k.k"], ["'k.k' is named twice"]),
    ("k.k", ["list of 'block.attribute' names", "'k.k'"]),
    (["kk"], ["'kk'", "expected 'block path.attribute'"]),
])
def test_compiled_tunable_names_refused_before_tracing(names, words, monkeypatch):
    """A tunable name that is not a declared tunable attribute of a block of the diagram is
    refused in the constructor, before any block is traced."""
    import diagrams.compiled.fuse as fuse
    from diagrams.compiled import CompiledSimulator

    def no_trace(*args, **kwargs):
        raise AssertionError("traced before the tunable names were checked")

    monkeypatch.setattr(fuse, "check_traceable", no_trace)
    with pytest.raises(ParameterError) as info:
        CompiledSimulator(_tunable_loop(), progress=False, tunable=names)
    for w in words:
        assert w in str(info.value), (w, str(info.value))


def test_compiled_tunable_bad_value_at_run_names_block_and_attribute():
    from diagrams.compiled import CompiledSimulator

    d = _tunable_loop()
    sim = CompiledSimulator(d, progress=False, tunable=["k.k", "ref.value"])
    d.blocks["k"].k = math.nan
    with pytest.raises(ParameterError, match="block 'k': tunable attribute 'k' is not finite"):
        sim.run(0.1)
    d.blocks["k"].k = -2.0
    d.blocks["ref"].value = np.array([1.0, 2.0])
    with pytest.raises(ParameterError, match=r"block 'ref': tunable attribute 'value' was "
                       r"compiled with shape \(1,\), now has shape \(2,\)"):
        sim.run(0.1)
