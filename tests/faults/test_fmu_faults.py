"""Faults of FMUs and of the plant-FMU cache (issue 8): damaged binaries, bad parameters and
input values, FMU errors during events, scheduled-execution-only FMUs, a corrupted or stale
cache entry. Each case checks the exception (or warning) type and that the message names the
culprit; the ones that touch files also check that nothing is left behind."""

from __future__ import annotations

import tempfile
import zipfile

import pytest
from fmu_fixtures import with_model_description
from fmu_fixtures.models import event_fmu

from blocks import Constant
from blocks.cache import CacheEntryWarning
from blocks.robot import SerialChain
from blocks.robot.dh import DHLink
from diagrams import Diagram, SimulationError, Simulator
from fmus import (
    FMUBinaryError,
    FMUBlock,
    FMUInterfaceError,
    FMUStatusError,
    FMUUnsupportedError,
    FMUValueError,
)


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    d = tmp_path_factory.mktemp("fault_fmus")
    return {"ball": event_fmu("ball", "2", d), "types": event_fmu("types", "2", d),
            "arr3": event_fmu("arr3", "3", d), "dir": d}


@pytest.fixture
def private_tmp(tmp_path, monkeypatch):
    """Temporary folders of this test only, to check none is left behind."""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp))
    return tmp


def with_binary(src, dest, edit):
    """A copy of the FMU ``src`` whose shared library is ``edit(bytes)``."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dest, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename.endswith(".so"):
                data = edit(data)
            zout.writestr(item.filename, data)
    return dest


@pytest.mark.parametrize("defect,edit,msg", [
    ("truncated", lambda b: b[: len(b) // 2], r"truncated ELF library"),
    ("random", lambda b: bytes((i * 37 + 11) % 256 for i in range(len(b))),
     r"not an ELF shared library"),
    ("empty", lambda b: b"", r"not an ELF shared library \(0 bytes"),
])
def test_damaged_binary_is_refused_before_loading(built, private_tmp, defect, edit, msg):
    p = with_binary(built["ball"], built["dir"] / f"{defect}.fmu", edit)
    with pytest.raises(FMUBinaryError, match=rf"{defect}.fmu: binaries/linux64/ball.so: {msg}"):
        FMUBlock(p, mode="me")
    assert list(private_tmp.glob("smcosim_fmu_*")) == []


def test_nan_parameter_is_refused_naming_the_parameter(built):
    # it used to pass construction and fail at the first tick as a "misdeclared feedthrough"
    with pytest.raises(FMUValueError, match=r"ball2.fmu: parameter 'h0': nan is not a valid "
                                            r"Real value for 'h0'"):
        FMUBlock(built["ball"], mode="me", parameters={"h0": float("nan")})


def test_infinite_start_value_is_refused_naming_it(built):
    with pytest.raises(FMUValueError, match=r"start value 'f_in': inf is not a valid Real value"):
        FMUBlock(built["types"], period=0.1, start={"f_in": float("inf")})


def test_bool_for_a_real_parameter_is_refused(built):
    with pytest.raises(FMUValueError, match=r"parameter 'e': True is not a valid Real value"):
        FMUBlock(built["ball"], mode="me", parameters={"e": True})


def test_value_that_does_not_fit_an_integer_input_stops_the_run_cleanly(built, private_tmp):
    d = Diagram("fit")
    blk = FMUBlock(built["types"], period=0.1)
    d.add(m=blk, b=Constant([1.0]), i=Constant([2.5]), f=Constant([0.0]))
    for p in ("b", "i", "f"):
        d.connect(f"{p}.y", f"m.{p}_in")
    with pytest.raises(SimulationError, match=r"block 'm'.*input port 'i_in': 2.5 does not fit "
                                              r"the Integer variable 'i_in'") as ei:
        Simulator(d, progress=False).run(t_end=1.0)
    assert ei.value.block == "m" and "m.x" in ei.value.results.names
    assert not blk.running and list(private_tmp.glob("smcosim_fmu_*")) == []


def test_fmu_error_inside_an_event_keeps_results_and_frees_the_fmu(built, private_tmp):
    p = with_model_description(
        built["ball"], built["dir"] / "bad_indicators.fmu",
        lambda s: s.replace('numberOfEventIndicators="1"', 'numberOfEventIndicators="3"'))
    blk = FMUBlock(p, mode="me")
    d = Diagram("ev")
    d.add(ball=blk)
    with pytest.raises(SimulationError, match=r"block 'ball'.*bad_indicators.fmu.*"
                                              r"getEventIndicators returned error") as ei:
        Simulator(d, dt=0.01, progress=False).run(t_end=1.0)
    assert "failed in event_indicators() at t=0 s: FMUStatusError" in str(ei.value)
    assert not blk.running and list(private_tmp.glob("smcosim_fmu_*")) == []


def test_scheduled_execution_only_fmu_gets_one_clear_message(built):
    def scheduled_only(text: str) -> str:
        start = text.index("<ModelExchange")
        end = text.index("<ModelVariables")
        return text[:start] + '<ScheduledExecution modelIdentifier="arr3"/>\n  ' + text[end:]

    p = with_model_description(built["arr3"], built["dir"] / "sched.fmu", scheduled_only)
    for kw in ({"mode": "me"}, {"period": 0.1}):
        with pytest.raises(FMUInterfaceError, match=r"sched.fmu: the FMU provides scheduled "
                                                    r"execution only \(FMI 3 clocks\); "
                                                    r"FMUBlock runs co-simulation or model "
                                                    r"exchange FMUs only$"):
            FMUBlock(p, validate=False, **kw)


def test_debug_logging_message_when_logging_was_already_on(built):
    b = FMUBlock(built["types"], period=0.1, debug_logging=True)
    b.initial_state()
    with pytest.raises(FMUStatusError, match=r"logged nothing, although debug_logging=True "
                                             r"asked it to") as ei:
        b._need().check(3, "fmi2DoStep", 0.0)
    assert "FMUBlock(..., debug_logging=True) asks it" not in str(ei.value)
    b.close()


def test_structural_parameter_of_the_wrong_kind_is_refused(built):
    with pytest.raises(FMUValueError, match=r"arr33.fmu: structural parameter 'n'"):
        FMUBlock(built["arr3"], mode="me", parameters={"n": [2, 3]})


def test_string_port_is_refused_by_name(built):
    def add_string(text: str) -> str:
        var = ('<ScalarVariable name="note" valueReference="20" causality="input" '
               'variability="discrete"><String start=""/></ScalarVariable>')
        return text.replace("</ModelVariables>", var + "</ModelVariables>")

    p = with_model_description(built["types"], built["dir"] / "str_in.fmu", add_string)
    with pytest.raises(FMUUnsupportedError, match=r"input port 'note': variable 'note' is of "
                                                  r"type String"):
        FMUBlock(p, period=0.1, inputs=["note"], validate=False)


# -- the plant-FMU cache ---------------------------------------------------------------------
def _pendulum(length: float = 0.5) -> SerialChain:
    link = DHLink(a=length, m=1.0, r=(-length / 2, 0, 0), I=[0.01, 0.01, 0.01], B=1e-3,
                  Tc=(0.01, -0.01))
    return SerialChain([link], name="pendulum")


def test_plant_fmu_cache_key_hashes_the_model_and_the_tool_chain(tmp_path, monkeypatch):
    from fmus.plant import plant_fmu_key

    monkeypatch.setenv("SMCOSIM_CACHE", str(tmp_path))
    k1, meta = plant_fmu_key(_pendulum(0.5))
    k2, _ = plant_fmu_key(_pendulum(0.6))  # a changed DH table: another FMU
    k3, _ = plant_fmu_key(_pendulum(0.5), friction=False)
    k4, _ = plant_fmu_key(_pendulum(0.5), coulomb_smoothing=0.02)  # not the chain's 0.01
    assert len({k1, k2, k3, k4}) == 4 and plant_fmu_key(_pendulum(0.5))[0] == k1
    assert plant_fmu_key(_pendulum(0.5), coulomb_smoothing=0.01)[0] == k1  # the chain's law
    assert set(meta) >= {"casadi", "cc", "cc_version", "cflags"}


def test_corrupted_cached_plant_fmu_is_removed_and_rebuilt(tmp_path, monkeypatch):
    from fmus.plant import cached_plant_fmu

    monkeypatch.setenv("SMCOSIM_CACHE", str(tmp_path))
    chain = _pendulum()
    path = cached_plant_fmu(chain)
    good = path.read_bytes()
    path.write_bytes(good[: len(good) // 3])  # truncated in place
    with pytest.warns(CacheEntryWarning, match=rf"plant FMU of 'pendulum'.*{path.name}.*"
                                               r"truncated"):
        again = cached_plant_fmu(chain)
    assert again == path and zipfile.is_zipfile(path)
    assert FMUBlock(path, mode="me").nx == 2


# -- exporting a diagram as an FMU (diagrams.export) -------------------------------------------
def _exportable(fn=None, period=0.0005):
    from blocks import FunctionBlock, ZeroOrderHold

    d = Diagram("ctl")
    d.add(sensor=ZeroOrderHold(1, period=0.005),
          law=FunctionBlock(fn or (lambda t, x: 2 * x), inputs={"x": 1}, outputs={"y": 1},
                            period=period))
    d.connect("sensor.y", "law.x")
    d.expose_input("x", "sensor.u")
    d.expose_output("y", "law.y")
    return d


def test_export_refuses_a_step_that_is_not_a_multiple_of_the_base_tick(tmp_path):
    from diagrams.export import export_fmu
    from fmus import FMUExportError

    with pytest.raises(FMUExportError, match=r"communication step 0\.00075 s .* base tick "
                                             r"0\.0005 s"):
        export_fmu(_exportable(), tmp_path / "x.fmu", step=0.00075)
    assert not list(tmp_path.iterdir())


def test_export_refuses_a_diagram_without_outputs_or_with_a_bad_start(tmp_path):
    from blocks import ZeroOrderHold
    from diagrams.export import export_fmu
    from fmus import FMUExportError

    d = Diagram("mute")
    d.add(sensor=ZeroOrderHold(1, period=0.005))
    d.expose_input("x", "sensor.u")
    with pytest.raises(FMUExportError, match="'mute' exposes no outputs"):
        export_fmu(d, tmp_path / "x.fmu", step=0.005)
    with pytest.raises(FMUExportError, match=r"input_start names \['z'\]"):
        export_fmu(_exportable(), tmp_path / "x.fmu", step=0.0005, input_start={"z": 1.0})
    with pytest.raises(FMUExportError, match=r"input_start\['x'\] must be finite"):
        export_fmu(_exportable(), tmp_path / "x.fmu", step=0.0005,
                   input_start={"x": float("nan")})


def test_export_names_a_block_that_does_not_trace(tmp_path):
    from blocks.core import NotTraceableError
    from diagrams.export import export_fmu

    d = _exportable(lambda t, x: x if x[0] > 0 else -x)
    with pytest.raises(NotTraceableError, match=r"block 'ctl\.law' \(FunctionBlock\)"):
        export_fmu(d, tmp_path / "x.fmu", step=0.0005)


def test_non_finite_output_in_dostep_is_an_fmi_error_naming_the_output(tmp_path):
    import numpy as np

    from diagrams.export import export_fmu

    path = export_fmu(_exportable(lambda t, x: 1.0 / x), tmp_path / "inv.fmu", step=0.005,
                      input_start={"x": 1.0})
    d = Diagram("loop")
    d.add(zero=Constant([0.0], period=0.005), inv=FMUBlock(path, period=0.005))
    d.connect("zero.y", "inv.x")
    with pytest.raises(SimulationError, match="inv") as err:
        Simulator(d, progress=False).run(0.1)
    cause = err.value.__cause__
    assert isinstance(cause, FMUStatusError)
    assert "fmi2DoStep: output y is not finite (inf)" in str(cause)
    assert np.isfinite(err.value.results["inv.y"]).all()  # the samples before are kept


def test_export_refuses_a_block_that_draws_a_stream(tmp_path):
    from blocks import FunctionBlock, NoisyZeroOrderHold
    from diagrams.export import export_fmu
    from fmus import FMUExportError

    d = Diagram("noisy")
    d.add(sensor=NoisyZeroOrderHold(1, period=0.005, std=0.1, seed=1),
          law=FunctionBlock(lambda t, x: 2 * x, inputs={"x": 1}, outputs={"y": 1},
                            period=0.005))
    d.connect("sensor.y", "law.x")
    d.expose_input("x", "sensor.u")
    d.expose_output("y", "law.y")
    with pytest.raises(FMUExportError, match=r"\['noisy\.sensor'\] draw per-firing values"):
        export_fmu(d, tmp_path / "x.fmu", step=0.005)
    assert not list(tmp_path.iterdir())


def test_export_names_an_unknown_or_undeclared_tunable_attribute(tmp_path):
    from blocks import ParameterError
    from diagrams.export import export_fmu

    with pytest.raises(ParameterError, match=r"'ctl\.nope\.k': no block 'ctl\.nope'"):
        export_fmu(_exportable(), tmp_path / "x.fmu", step=0.0005, tunable=["nope.k"])
    with pytest.raises(ParameterError, match=r"law"):
        export_fmu(_exportable(), tmp_path / "x.fmu", step=0.0005, tunable=["law.fn"])
