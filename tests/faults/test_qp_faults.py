"""Faults of the QP alternative: an infeasible QP is reported with its time and active set,
inside a run as a SimulationError that keeps the partial results."""

from __future__ import annotations

import numpy as np
import pytest

from blocks.scheme.qp import QPResolution, QPSolveError
from diagrams.cases.section7 import Section7Params, build_section7
from diagrams.errors import SimulationError
from diagrams.fig1.variants import use_qp
from diagrams.simulator import Simulator

T = 0.0005


@pytest.fixture(scope="module")
def model():
    return build_section7()


def test_infeasible_qp_raises_with_time_and_violated_constraints(model):
    # joint 3 far beyond its range (sigma_q3 > 0) with speed limits too small to come back
    qp = QPResolution(model.task.q, model.task.p, model.rrs_constraints, model.pca_constraints,
                      qdot_limit=1e-4, period=T)
    q = np.asarray(model.params.q0, float).copy()
    q[2] = model.params.q_mid[2] - 0.6 * model.params.dq_max[2]
    with pytest.raises(QPSolveError, match=r"QP failed at t=1.25 s: daqp found no solution") \
            as info:
        qp.output(1.25, qp.initial_state(), qp.input_tuple(q, np.zeros(5), np.zeros(3)))
    assert info.value.t == 1.25 and "q3" in info.value.violated
    assert "q3" in str(info.value)


def test_infeasible_qp_in_a_run_names_the_block_and_keeps_results():
    prm = Section7Params()
    prm.q0 = list(prm.q0)
    prm.q0[2] = -3.9  # joint 3 starts 3% beyond its range: it must move at >= 0.69 rad/s
    prm.e_p0 = None  # the Section 7.3 e_p0 belongs to the Section 7.3 q0: not checked here
    m = use_qp(build_section7(prm), qdot_limit=0.1)
    sim = Simulator(m.diagram, progress=False)
    with pytest.raises(SimulationError) as info:
        sim.run(0.1)
    msg = str(info.value)
    assert "'rrs.law'" in msg and "QPSolveError" in msg and "QP failed at t=0 s" in msg
    assert "violated (sigma >= 0): q3" in msg
    assert info.value.results is not None and "lam.lam" in info.value.results


def test_compiled_mode_names_the_qp_island():
    """The QP blocks solve with DAQP in Python: the compiled mode refuses them by name."""
    from blocks.core import NotTraceableError
    from diagrams.compiled import CompiledSimulator

    m = use_qp(build_section7())
    with pytest.raises(NotTraceableError, match=r"'pca\.law' \(QPConditioning\) has no "
                                                r"symbolic form"):
        CompiledSimulator(m.diagram)
