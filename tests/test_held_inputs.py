"""`held` and `same_values`: what a state keeps of an input, and how the next inputs are
compared with it (the sensor-held results of KinematicController, NullSpace and the RRS law)."""

from __future__ import annotations

import numpy as np

from blocks.core import held, same_values
from blocks.named import input_type
from blocks.scheme.kinematic import KinematicController


def _frozen(values):
    a = np.array(values, dtype=float)
    a.setflags(write=False)
    return a


def test_a_read_only_input_is_kept_itself_a_writable_one_as_a_read_only_copy():
    ro = _frozen([1.0, 2.0])
    assert held(ro) is ro
    rw = np.array([1.0, 2.0])
    kept = held(rw)
    assert kept is not rw and not kept.flags.writeable and np.array_equal(kept, rw)
    rw[0] = 5.0  # the caller changes its own array afterwards: the kept copy does not move
    assert kept[0] == 1.0


def test_same_values_by_identity_and_by_bits():
    a = _frozen([0.1, 0.2])
    assert same_values(a, a)
    assert same_values(a, np.array([0.1, 0.2]))
    assert not same_values(a, np.array([0.1, 0.2 + 1e-16 * 2]))
    assert not same_values(a, np.array([[0.1, 0.2]]))  # another shape
    assert not same_values(np.array([0.0]), np.array([-0.0]))  # bits, not ==


def test_kinematic_controller_recomputes_for_new_values_whatever_the_array():
    calls = []

    def kin(q):
        calls.append(q.copy())
        return np.array([q[0], q[1], 0.0])

    blk = KinematicController(kin, kp=1.0, n=2, m=3, period=0.001)
    zeros = _frozen([0.0, 0.0, 0.0])
    inputs = input_type(blk)  # the block's named inputs (p_star, p_star_dot, q)

    def u(q):
        return inputs(zeros, zeros, q)

    q = _frozen([0.3, 0.4])
    x = blk.update(0.0, blk.initial_state(), u(q))
    assert x[0] is q  # the sensor's read-only array itself
    n = len(calls)
    assert np.array_equal(blk.output(0.0, x, u(q))[2], [0.3, 0.4, 0.0])
    assert blk.update(0.0, x, u(q)) is x and len(calls) == n  # held: no call
    mine = np.array([0.3, 0.4])  # a caller's writable array with the same values
    assert np.array_equal(blk.output(0.0, x, u(mine))[2], [0.3, 0.4, 0.0])
    assert len(calls) == n
    x2 = blk.update(0.0, blk.initial_state(), u(mine))
    mine[0] = 0.9  # changed in place afterwards: the state kept a copy, the output follows
    p = blk.output(0.0, x2, u(mine))[2]
    assert np.array_equal(p, [0.9, 0.4, 0.0])
