"""Adaptive switching gains (`blocks.scheme.switching.AdaptiveGain`): the amplitude follows
(1 + margin) x the u+ bound of eqs (22)-(23) / (30)-(31), its decay low-pass filtered, floored."""

from __future__ import annotations

import math

import numpy as np
import pytest

from blocks import ParameterError
from blocks.scheme import PCASwitchingLaw
from blocks.scheme.switching import AdaptiveGain
from diagrams.cases.section7 import pca_canvas

T = 0.0005


def law(margin=0.2, floor=0.01, release=0.05) -> PCASwitchingLaw:
    return PCASwitchingLaw(pca_canvas(), 0.15, 20.0,
                           adaptive=AdaptiveGain(margin, floor, release), period=T)


def test_gain_rises_at_once_decays_filtered_and_holds_without_a_bound():
    lw = law()
    a = math.exp(-T / 0.05)
    x = np.array([1.0])
    assert lw._gain(x, 2.0)[0] == pytest.approx(2.4)  # (1 + 0.2) * 2: immediate
    assert lw._gain(x, 0.5)[0] == pytest.approx(a * 1.0 + (1 - a) * 0.6)  # filtered decay
    assert lw._gain(x, None)[0] == 0.15  # transversality fails: the fixed amplitude
    assert lw._gain(np.array([0.0101]), 0.0)[0] == pytest.approx(0.01)  # floored
    assert lw.initial_state().tolist() == [0.01]


def test_a_bound_beyond_reach_is_not_followed():
    """`AdaptiveGain.reach`: a bound above reach x the fixed amplitude (0.15) gets the fixed
    amplitude, as an undefined one; at or below it the gain follows as without a reach."""
    lw = PCASwitchingLaw(pca_canvas(), 0.15, 20.0, period=T,
                         adaptive=AdaptiveGain(0.2, 0.01, 0.05, reach=10.0))
    free = law()
    x = np.array([1.0])
    assert lw._gain(x, 1.5)[0] == free._gain(x, 1.5)[0] == pytest.approx(1.8)  # 1.5 = 10 x 0.15
    assert lw._gain(x, 1.5000001)[0] == 0.15 and free._gain(x, 1.5000001)[0] > 1.8
    assert lw._gain(x, 0.5)[0] == free._gain(x, 0.5)[0]


def test_law_applies_the_adaptive_amplitude_and_keeps_it_as_state():
    lw = law()
    p, pd, z = np.array([0.78, 0.06, 0.0]), np.array([0.0, 1.0, 0.0]), np.zeros(3)
    u_in = lw.input_tuple(p, pd, p, pd, z)
    x = lw.initial_state()
    u, phi, bound, trans, gain, exact, feasible = lw.output(0.0, x, u_in)
    assert feasible[0] == 1 and 0 < exact[0] <= bound[0] + 1e-12
    assert trans[0] == 1 and bound[0] > 0
    assert gain[0] == pytest.approx(max(0.01, 1.2 * bound[0]))
    np.testing.assert_allclose(np.linalg.norm(u), gain[0])  # ||u_SMp|| is the applied gain
    assert lw.update(0.0, x, u_in)[0] == gain[0]


@pytest.mark.parametrize("adaptive, kw, match", [
    (AdaptiveGain(-0.1, 0.01, 0.05), {}, "AdaptiveGain.margin must be finite and >= 0"),
    (AdaptiveGain(0.2, 0.0, 0.05), {}, "AdaptiveGain.floor must be finite and > 0"),
    (AdaptiveGain(0.2, 0.01, math.inf), {}, "AdaptiveGain.release"),
    (AdaptiveGain(0.2, 0.01, 0.05), {"check_bound": False}, "need check_bound=True"),
    (AdaptiveGain(0.2, 0.01, 0.05, reach=0.0), {}, "AdaptiveGain.reach must be None or"),
    (AdaptiveGain(0.2, 0.01, 0.05, reach=math.nan), {}, "AdaptiveGain.reach must be None or"),
    ({"margin": 0.2}, {}, "'adaptive' must be an AdaptiveGain"),
])
def test_bad_adaptive_options_are_refused_by_name(adaptive, kw, match):
    with pytest.raises(ParameterError, match=match):
        PCASwitchingLaw(pca_canvas(), 0.15, 20.0, adaptive=adaptive, **kw, period=T)


@pytest.mark.parametrize("sub", ["pca", "rrs"])
def test_gain_is_below_its_bound_only_at_the_ceiling(section7_runs, sub):
    """Below the ceiling (the fixed amplitude) the applied gain is above its bound at every
    checked tick; the bound monitor reports exactly the ticks where the ceiling stopped it."""
    run = section7_runs("adaptive")
    res = run.analysis.results
    lw = run.model.diagram.blocks[sub].blocks["law"]
    ceiling = lw.adaptive.ceiling
    assert ceiling == lw.amplitude
    phi, bound = res[f"{sub}.law.phi"], res[f"{sub}.law.bound"][:, 0]
    gain, trans = res[f"{sub}.law.gain"][:, 0], res[f"{sub}.law.transversal"][:, 0] > 0.5
    checked = (phi >= 0).any(axis=1) & trans
    assert checked.sum() > 100 and np.ptp(gain[checked]) > 0  # the gain does follow
    below = checked & ~(gain > bound)
    assert (gain[below] == ceiling).all()
    assert (gain[checked & (gain < ceiling)] > bound[checked & (gain < ceiling)]).all()
    rep = lw.bound_monitor(res).report(warn=False)
    assert bool(rep["intervals_below"]) == bool(below.any())
    n_fail = int(((phi >= 0).any(axis=1) & ~trans).sum())
    assert bool(rep["transversality_failures"]) == (n_fail > 0)
    assert (gain[(phi >= 0).any(axis=1) & ~trans] == lw.amplitude).all()  # fixed where undefined
    texts = [w for w in run.warnings if f"{sub}.law" in w or lw.name in w]
    # the warning is about the exact bound (the laws' default check), quoting eq (22)/(30)
    exact = lw.bound_monitor(res, exact=True)
    assert bool(texts) == (exact.problems() is not None)
    for t in texts:
        assert "exact bound" in t and ("eq (22)" in t or "eq (30)" in t)
        assert ("below its lower bound" in t) == bool(below.any() or exact.ticks_below())
