"""`Block.update_reads_output`: the simulator hands ``update`` the outputs that ``output``
returned at the same tick (tick 0 included), and the first-order filters take their next
state from it, to the bit the state they compute without it."""

from __future__ import annotations

import numpy as np

from blocks import Block, Constant, FirstOrderLowPass, Input, Output
from diagrams import Diagram, Simulator


class Echo(Block):
    """y = x + u; the next state is y itself, taken from the output handed to update."""

    u = Input(2)
    y = Output(2, feedthrough=True)
    update_reads_output = True

    def __init__(self) -> None:
        super().__init__(period=0.001)
        self.seen: list[tuple[float, bool]] = []  # (t, y was the very array output returned)
        self._last: np.ndarray | None = None  # test bookkeeping only, not block state

    def initial_state(self) -> np.ndarray:
        return np.zeros(2)

    def output(self, t, x, u):
        self._last = x + u.u
        return self._last

    def update(self, t, x, u, y=None):
        self.seen.append((t, y is self._last))
        return x + u.u if y is None else y


def test_update_gets_the_very_outputs_of_its_tick_from_tick_0():
    d = Diagram("echo")
    d.add(c=Constant(np.array([1.0, 2.0]), period=0.001), e=Echo())
    d.connect("c.y", "e.u")
    res = Simulator(d, progress=False).run(0.01)
    seen = d.blocks["e"].seen
    assert len(seen) == 11 and all(same for _, same in seen)
    np.testing.assert_array_equal(res["e.y"], np.outer(np.arange(1, 12), [1.0, 2.0]))


def test_first_order_filters_state_from_the_output_is_the_state_computed_again():
    rng = np.random.default_rng(3)
    for n in (1, 4):  # the scalar form and the per-channel form
        f = FirstOrderLowPass(20.0, n, period=0.0005, x0=rng.standard_normal(n))
        assert f.update_reads_output
        x = f.initial_state()
        for _ in range(50):
            u = f.input_tuple(rng.standard_normal(n))
            y = f.output(0.0, x, u)
            handed = f.update(0.0, x, u, y)
            again = f.update(0.0, x, u)
            assert handed.shape == again.shape == (1, n)
            assert handed.tobytes() == again.tobytes()
            x = handed


def test_a_filter_run_equals_its_recurrence():
    d = Diagram("lp")
    d.add(c=Constant(np.array([1.0, -2.0, 0.5]), period=0.0005),
          f=FirstOrderLowPass(20.0, 3, period=0.0005))
    d.connect("c.y", "f.u")
    res = Simulator(d, progress=False).run(0.05)
    f = d.blocks["f"]
    x, want = np.zeros(3), []
    for _ in range(len(res["f.y"])):
        x = f._a1 * x + f._b1 * np.array([1.0, -2.0, 0.5])
        want.append(x)
    assert res["f.y"].tobytes() == np.array(want).tobytes()
