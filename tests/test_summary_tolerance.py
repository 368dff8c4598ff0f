"""The summary comparison of tests/helpers/summary_tolerance.py is tight enough to catch a real
change, and the two reference summaries are what they say."""

from __future__ import annotations

import json
from pathlib import Path

from helpers.summary_tolerance import differences, number_kind

DATA = Path(__file__).parent / "data"
REFERENCE = DATA / "section7_summary.json"
PRE_REDESIGN = DATA / "section7_summary_pre_redesign.json"


def test_the_summary_comparison_catches_a_real_change():
    """The tolerances are tight enough: a change of 1e-7 in any value, of one tick in any
    time, of one in any count, or the pre-redesign torques, is reported."""
    want = json.loads(REFERENCE.read_text())
    assert differences(want, want) == []
    leaves = list(_numeric_leaves(want))
    assert len(leaves) > 2000
    for path, value in leaves:  # each number compared where it sits in the summary
        if isinstance(value, int):
            changed = value + 1
        elif value == 0.0:
            changed = 1e-12
        else:
            time = number_kind(path, value) == "time"
            changed = value + 0.0005 if time else value * (1 + 1e-7)
        assert differences(value, value, path) == []
        assert differences(changed, value, path), path
    old = json.loads(PRE_REDESIGN.read_text())
    assert differences(dict(want, torque_peak=old["torque_peak"]), want)


def _numeric_leaves(tree: object, path: tuple = ()):
    if isinstance(tree, dict):
        for k, v in tree.items():
            yield from _numeric_leaves(v, (*path, k))
    elif isinstance(tree, list):
        for i, v in enumerate(tree):
            yield from _numeric_leaves(v, (*path, i))
    elif isinstance(tree, (int, float)) and not isinstance(tree, bool):
        yield path, tree


def test_each_number_has_the_kind_of_tolerance_it_needs():
    """Times are only the tick-grid quantities; every other float is compared relatively."""
    want = json.loads(REFERENCE.read_text())
    kinds = {path: number_kind(path, v) for path, v in _numeric_leaves(want)}
    for path in (("t_finish",), ("initial_error", "t_below_1mm"), ("rrs", "simultaneous",
                 "p2e+or"), ("pca", "a", "active_intervals", 0, 1),
                 ("u_plus", "rrs", "intervals_below", 0, 1)):
        assert kinds[path] == "time", path
    for path in (("torque_peak", 5), ("u_plus", "rrs", "intervals_below", 0, 2),
                 ("tracking_error_after", "max"), ("pca", "c", "max_violation_p"),
                 ("claims", 7, "numbers", "error_when_lambda_dot_starts")):
        assert kinds[path] == "value", path
    assert kinds[("steps",)] == "int"
    for path, kind in kinds.items():  # a time is a multiple of the 0.5 ms tick
        if kind == "time":
            value = want
            for k in path:
                value = value[k]
            assert abs(value / 0.0005 - round(value / 0.0005)) < 1e-6, path
