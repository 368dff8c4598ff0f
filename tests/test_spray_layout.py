"""The generic Fig. 1 outputs need no field of one case: what the spray figures draw is a
`SprayLayout` read from the case's parameters, and a case without it is refused before the
run (`CaseStudy.check`), naming what is missing."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from blocks import ParameterError
from diagrams import simulator
from diagrams.cases.panda import PandaParams, build_panda
from diagrams.fig1 import SchemeParams
from diagrams.fig1.case import CaseStudy, run_case
from diagrams.fig1.spray import SprayLayout, SprayParams

SCHEME = [f.name for f in dataclasses.fields(SchemeParams)]


def _generic(params: PandaParams) -> SchemeParams:
    return SchemeParams(**{k: getattr(params, k) for k in SCHEME})


def test_a_case_without_the_layout_is_refused_before_the_run(monkeypatch):
    def build(params, plant="native"):
        model = build_panda(PandaParams(), plant=plant)
        return dataclasses.replace(model, params=_generic(model.params))

    def never(*args, **kwargs):
        raise AssertionError("the run started")

    monkeypatch.setattr(simulator.Simulator, "run", never)
    with pytest.raises(ParameterError, match=r"SchemeParams has no 'y_a', 'y_b', 'z_c', 'z_d', "
                                             r"'y_e', 'y_f', 'beta_max', 'q_mid', 'dq_max'"):
        run_case(build, None, cache=False)


def test_the_layout_is_read_from_any_case_that_has_it():
    p = PandaParams()
    lay = SprayLayout.of(p, 6)
    assert (lay.y_a, lay.z_d, lay.beta_max) == (p.y_a, p.z_d, p.beta_max)
    assert lay.q_mid == list(p.q_mid) and lay.dq_max == list(p.dq_max)
    with pytest.raises(ParameterError, match="'q_mid' must be 5 finite values"):
        SprayLayout.of(p, 5)
    sp = SprayParams(**{k: getattr(p, k) for k in SCHEME}, y_a=p.y_a, y_b=p.y_b, z_c=p.z_c,
                     z_d=p.z_d, y_e=p.y_e, y_f=p.y_f, beta_max=p.beta_max, q_mid=p.q_mid,
                     dq_max=[0.0] + p.dq_max[1:])
    with pytest.raises(ParameterError, match="'dq_max' must be > 0"):
        sp.validate(6)


def test_q_norm_uses_the_layout():
    class Fake(CaseStudy):
        pass

    model = build_panda(PandaParams())
    case = Fake.__new__(Fake)
    case.model = model
    q = np.array([[0.1] * 6, [-0.2] * 6])
    case.__dict__["q"] = q
    lay = case.layout
    assert np.allclose(case.q_norm, (q - np.array(lay.q_mid)) / (np.array(lay.dq_max) / 2))


def test_a_case_brings_its_own_analysis_and_figures(tmp_path):
    """No spray layout needed when the case's analysis draws its own figure: the run, the
    summary (claims included) and the files go through the same generic code."""
    from matplotlib.figure import Figure

    from diagrams.fig1.case import write_outputs

    class ErrorOnly(CaseStudy):
        @staticmethod
        def check(model):
            return None  # this case's figure needs nothing beyond SchemeParams

        def write_figures(self, out):
            fig = Figure()
            fig.subplots().plot(self.t, self.e_norm)
            fig.savefig(out / "error.png")
            return {"error": out / "error.png"}

    def build(params, plant="native"):
        model = build_panda(PandaParams(), plant=plant)
        return dataclasses.replace(model, params=_generic(model.params))

    case = run_case(build, None, t_max=0.05, progress=False, analysis=ErrorOnly, cache=False)
    assert isinstance(case, ErrorOnly) and case.summary["t_finish"] == pytest.approx(0.05)
    with pytest.raises(ParameterError, match="SchemeParams has no 'y_a'"):
        CaseStudy.check(case.model)  # the spray figures would need it; this case never asks
    summary = write_outputs(case, tmp_path, "native")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["error.png", "results.npz",
                                                          "summary.json"]
    assert summary["_figures"] == 1 and len(summary["claims"]) == 13
    with pytest.raises(TypeError, match="'analysis' must be a CaseStudy subclass"):
        run_case(build, None, analysis=dict)
