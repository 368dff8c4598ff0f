"""The logs keep exactly what each block returned, whichever way a batch is moved
(`diagrams.logs`: joined bytes for C-contiguous float64 samples, `numpy.array` of the list
for any other sample, each checked for its shape)."""

from __future__ import annotations

import numpy as np
import pytest

from blocks import Block, Output
from diagrams import Diagram, Simulator
from diagrams.errors import OutputShapeError
from diagrams.logs import CHECK_EVERY


def _sample(t: float) -> np.ndarray:
    """A (2, 3) matrix that changes every tick."""
    return np.arange(6.0).reshape(2, 3) * (1.0 + t) + t * t


class Kinds(Block):
    """Outputs of several memory layouts and dtypes, all derived from `_sample`."""

    plain = Output((2, 3), feedthrough=True)
    fortran = Output((2, 3), feedthrough=True)
    strided = Output(3, feedthrough=True)
    ints = Output(3, feedthrough=True)
    single = Output(2, feedthrough=True)
    scalar = Output((), feedthrough=True)

    def __init__(self) -> None:
        super().__init__(period=0.001)

    def output(self, t, x, u):
        m = _sample(t)
        return (m, np.asfortranarray(m), m.ravel()[::2], np.array([1, 2, int(1000 * t)]),
                m[0, :2].astype(np.float32), np.array(m[1, 2]))


def test_every_layout_and_dtype_is_logged_as_returned_across_batches():
    d = Diagram("kinds")
    d.add(k=Kinds())
    ticks = 2 * CHECK_EVERY + 10  # two whole batches and a part
    res = Simulator(d, progress=False).run((ticks - 1) * 0.001)
    ts = res.time("k.plain")
    assert len(ts) == ticks
    want = np.array([_sample(t) for t in ts])
    np.testing.assert_array_equal(res["k.plain"], want)
    np.testing.assert_array_equal(res["k.fortran"], want)
    np.testing.assert_array_equal(res["k.strided"], want.reshape(ticks, 6)[:, ::2])
    np.testing.assert_array_equal(res["k.ints"][:, 2], [int(1000 * t) for t in ts])
    np.testing.assert_array_equal(res["k.single"], want[:, 0, :2].astype(np.float32))
    np.testing.assert_array_equal(res["k.scalar"], want[:, 1, 2])


class Swap(Block):
    """A (2, 3) output that becomes ``late(m)`` at t = 1.5 s."""

    y = Output((2, 3), feedthrough=True)

    def __init__(self, late) -> None:
        super().__init__(period=0.001)
        self.late = late

    def output(self, t, x, u):
        m = _sample(t)
        return self.late(m) if t >= 1.5 else m


@pytest.mark.parametrize(("late", "shape"), [
    (lambda m: m.T.copy(), "(3, 2)"),  # as many bytes, another length
    (lambda m: np.hstack([m, m[:, :1]]), "(2, 4)"),  # the same length, more bytes
])
def test_a_sample_of_another_shape_is_refused_by_name(late, shape):
    d = Diagram("swap")
    d.add(s=Swap(late))
    with pytest.raises(OutputShapeError) as info:
        Simulator(d, progress=False).run(3.0)
    err = info.value
    assert err.block == "s" and err.time == pytest.approx(1.5)
    assert f"shape {shape}, declared (2, 3)" in str(err)
    kept = err.results["s.y"]
    assert len(kept) == 1500
    np.testing.assert_array_equal(kept, np.array([_sample(t) for t in err.results.time("s.y")]))
