"""The compiled mode: the same results as the interpreted simulator, tick for tick.

The reference loop of bench/core.py equals its exact ZOH discretisation to 1e-9 and the
interpreted run to 1e-12; a multirate diagram of every generic block gives the interpreted
logs to 1e-12; ``until`` cuts the run at the same tick; blocks that do not trace are named.
"""

from __future__ import annotations

import importlib.util
import shutil
import subprocess
import sys
from pathlib import Path

import control
import numpy as np
import pytest
from helpers.logs import same_logs

from blocks import (
    ODE,
    ButterworthLowPass2,
    Constant,
    DiscreteDerivative,
    DiscreteIntegrator,
    DiscreteLTI,
    FirstOrderLowPass,
    FunctionBlock,
    Gain,
    Product,
    Relay,
    Saturation,
    StateSpace,
    Sum,
    TimeFunction,
    UnitDelay,
    ZeroOrderHold,
)
from blocks.core import NotTraceableError
from diagrams import Diagram, DiagramError, NonFiniteValueError, Simulator
from diagrams.compiled import CompiledSimulator

ROOT = Path(__file__).resolve().parents[1]


def _bench_core():
    spec = importlib.util.spec_from_file_location("bench_core", ROOT / "bench" / "core.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_reference_loop_equals_exact_zoh_and_interpreted(exact10):
    ref = _bench_core().reference_diagram
    rc = CompiledSimulator(ref(0), progress=False).run(10.0)
    x, xs, u = rc["plant.y"], rc["sensor.y"], rc["ctrl.u"][:, 0]
    assert x.shape == (20001, 2) and xs.shape == (2001, 2) and u.shape == (20001,)
    assert np.abs(x - exact10["x"]).max() < 1e-9
    assert np.abs(xs - exact10["xs"]).max() < 1e-9
    assert np.abs(u - exact10["u"]).max() < 1e-9
    assert np.abs(x[:, 0]).max() > 0.9  # a real trajectory, not zeros
    ri = Simulator(ref(0), progress=False).run(10.0)
    same_logs(rc, ri, 1e-12)
    assert rc.metadata["ticks"] == ri.metadata["ticks"] == 20001
    assert rc.metadata["t_final"] == ri.metadata["t_final"] == 10.0
    assert rc.metadata["mode"] == "compiled"


def every_block_diagram() -> Diagram:
    """A multirate loop (0.5, 1 and 5 ms and continuous) through every generic block."""
    d = Diagram("every_block")
    d.add(
        ref=TimeFunction(lambda t: 2.0 * np.sin(6.0 * t)),
        bias=Constant([0.1, -0.2]),
        plant=StateSpace(([[0.0, 1.0], [-4.0, -0.4]], [[0.0], [1.0]], np.eye(2),
                          [[0.0], [0.0]])),
        lag=ODE(lambda t, x, u: -2.0 * x + u, [0.3], n_in=1),
        zoh=ZeroOrderHold(2, period=0.005),
        both=Sum("+-", n=2, period=0.0005),
        mat=Gain([[2.0, 0.5]], period=0.0005),
        err=Sum("-+-", n=1, period=0.0005),
        sat=Saturation(-1.0, 1.0, period=0.0005),
        relay=Relay(0.2, on=0.3, off=-0.1, period=0.001),
        deriv=DiscreteDerivative(1, period=0.001),
        deriv0=DiscreteDerivative(1, period=0.001, x0=0.5),
        integ=DiscreteIntegrator(1, period=0.001, x0=0.1),
        delay=UnitDelay(1, period=0.001, x0=0.2),
        lp1=FirstOrderLowPass(20.0, 2, period=0.001),
        bw=ButterworthLowPass2(10.0, 2, period=0.001),
        tf=DiscreteLTI(control.tf([1.0], [1.0, 3.0, 2.0]), period=0.001),
        prod=Product((1, 2), period=0.001),
        fn=FunctionBlock(lambda t, a, b: (a * b[0], a + b[1]), inputs={"a": 1, "b": 2},
                         outputs={"p": 1, "s": 1}, period=0.001),
        total=Sum("++++", n=1, period=0.0005),
    )
    d.connect("plant.y", "zoh.u")
    d.connect("zoh.y", "both.u1", "lp1.u", "bw.u")
    d.connect("bias.y", "both.u2")
    d.connect("both.y", "mat.u")
    d.connect("mat.y", "err.u1")
    d.connect("ref.y", "err.u2", "deriv.u", "deriv0.u", "tf.u", "prod.u1")
    d.connect("lag.x", "err.u3")
    d.connect("err.y", "sat.u", "relay.u", "integ.u", "delay.u")
    d.connect("bw.y", "prod.u2", "fn.b")
    d.connect("relay.y", "fn.a")
    d.connect("sat.y", "total.u1")
    d.connect("fn.p", "total.u2")
    d.connect("integ.y", "total.u3")
    d.connect("delay.y", "total.u4")
    d.connect("total.y", "plant.u", "lag.u")
    return d


def test_every_generic_block_compiled_equals_interpreted():
    d = every_block_diagram()
    ri = Simulator(d, progress=False).run(0.5)
    rc = CompiledSimulator(every_block_diagram(), progress=False, chunk_ticks=64).run(0.5)
    same_logs(rc, ri, 1e-12)
    assert len(np.unique(ri["relay.y"])) == 2  # the relay switched: both branches ran
    assert np.abs(ri["sat.y"]).max() == 1.0  # the saturation was hit


@pytest.mark.parametrize("traceable", [True, False])
def test_until_cuts_at_the_same_tick(traceable):
    ref = _bench_core().reference_diagram
    pred = (lambda v: v[0] >= 0.5) if traceable else (lambda v: bool(v[0] >= 0.5))
    ri = Simulator(ref(0), progress=False).run(10.0, until=("sensor.y", pred))
    sim = CompiledSimulator(ref(0), progress=False, chunk_ticks=1000)
    rc = sim.run(10.0, until=("sensor.y", pred))
    assert ri.metadata["stop_reason"] == rc.metadata["stop_reason"] == "until sensor.y"
    assert rc.metadata["ticks"] == ri.metadata["ticks"]
    assert 1000 < rc.metadata["ticks"] < 20001  # stops inside a chunk, not at its end
    same_logs(rc, ri, 1e-12)
    short = sim.run(0.0123)  # t_end inside a chunk: cut at the last tick <= t_end
    assert short.metadata["ticks"] == 25 and len(short["ctrl.u"]) == 25


def test_block_without_symbolic_form_is_named():
    import math

    d = _bench_core().reference_diagram(0)
    d.blocks["ref"].fn = math.sin  # math.sin refuses CasADi symbols
    with pytest.raises(NotTraceableError, match="'ref'.*TimeFunction.*NaN constant"):
        CompiledSimulator(d)


def test_wrong_feedthrough_declaration_refused():
    d = Diagram("bad")
    d.add(c=Constant([1.0]),
          f=FunctionBlock(lambda t, a: 2 * a, inputs={"a": 1}, outputs={"y": 1},
                          feedthrough=False, period=0.1))
    d.connect("c.y", "f.a")
    with pytest.raises(DiagramError, match="'f'.*'y'.*feedthrough=False"):
        CompiledSimulator(d)


def test_non_finite_value_named_with_partial_results():
    d = Diagram("blowup")
    d.add(c=Constant([1.0]), p=ODE(lambda t, x, u: x * x, [1.0], n_in=1),
          g=Gain(1.0, period=0.01))
    d.connect("c.y", "p.u")
    d.connect("p.x", "g.u")
    with pytest.raises(NonFiniteValueError, match="'p'|'g'") as info:
        CompiledSimulator(d, progress=False, chunk_ticks=20).run(5.0)
    res = info.value.results
    assert res is not None and res.metadata["stop_reason"] == "error"
    assert np.isfinite(res["p.x"][:10]).all() and len(res["p.x"]) < 501


def test_second_process_pays_no_compile(tmp_path):
    script = (
        "import importlib.util\n"
        f"spec = importlib.util.spec_from_file_location('b', {str(ROOT / 'bench' / 'core.py')!r})\n"
        "m = importlib.util.module_from_spec(spec); spec.loader.exec_module(m)\n"
        "from diagrams.compiled import CompiledSimulator\n"
        "s = CompiledSimulator(m.reference_diagram(2), progress=False, chunk_ticks=50)\n"
        "r = s.run(0.1); print(r['plant.y'][-1, 0])\n"
    )
    calls = tmp_path / "cc-calls"
    cc = tmp_path / "cc"  # the system compiler, recording each compilation
    cc.write_text(f'#!/bin/sh\ncase "$*" in *-shared*) echo x >> {calls};; esac\n'
                  f'exec {shutil.which("cc") or shutil.which("gcc")} "$@"\n')
    cc.chmod(0o755)
    env = {"SMCOSIM_CACHE": str(tmp_path / "cache"), "PATH": "/usr/bin:/bin",
           "PYTHONPATH": str(ROOT), "CC": str(cc)}
    run = [sys.executable, "-W", "error::RuntimeWarning", "-c", script]
    first = subprocess.run(run, env=env, capture_output=True, text=True, check=True)
    assert calls.read_text().count("x") == 1  # one library for the whole fused diagram
    second = subprocess.run(run, env=env, capture_output=True, text=True, check=True)
    assert second.stdout == first.stdout and float(first.stdout) != 0.0
    assert calls.read_text().count("x") == 1  # the second process compiled nothing


def test_docs_compiled_examples_run():
    """Every python block of docs/compiled.md, in order, in one namespace (they assert)."""
    import re

    text = (ROOT / "docs" / "compiled.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert len(blocks) >= 3
    ns: dict = {"__name__": "docs_compiled"}
    for code in blocks:
        exec(compile(code, "docs/compiled.md", "exec"), ns)  # noqa: S102 - the page's examples
    assert ns["fast"].metadata["stop_reason"] == "until plant.y"


def test_block_with_events_is_named():
    from blocks.library.hybrid import BouncingBall

    d = Diagram("ball")
    d.add(ball=BouncingBall(), g=Gain(1.0, n=1, period=0.01))
    d.connect(f"ball.{BouncingBall.outputs[0].name}", "g.u")
    with pytest.raises(NotTraceableError, match="'ball'.*BouncingBall.*events"):
        CompiledSimulator(d)


def test_exposed_names_for_log_and_until():
    """A sub-diagram's exposed output is a name for log=, until= and the Results, as in the
    interpreted simulator."""
    def build() -> Diagram:
        sub = Diagram("sub")
        sub.add(g=Gain(2.0, period=0.1))
        sub.expose_input("x", "g.u")
        sub.expose_output("twice", "g.y")
        d = Diagram("top")
        d.add(src=TimeFunction(lambda t: t), s=sub)
        d.connect("src.y", "s.x")
        return d

    pred = ("s.twice", lambda v: v[0] >= 1.0)
    ri = Simulator(build(), progress=False, log=["s.twice"]).run(5.0, until=pred)
    rc = CompiledSimulator(build(), progress=False, log=["s.twice"]).run(5.0, until=pred)
    assert rc.metadata["ticks"] == ri.metadata["ticks"] == 6
    assert np.array_equal(rc["s.twice"], ri["s.twice"])
