"""Exporting a diagram as an FMI 2.0 co-simulation FMU (`diagrams.export`, docs/compiled.md).

A multirate PD controller (5 ms sensor hold, 0.5 ms law, a sine reference) is exported with
a 1 ms communication step and run in a loop with a native double integrator: the trajectory
equals, to the last bit, the native diagram with the FMU's documented semantics (the inputs
sampled at the communication points and seen one base tick late, the outputs held over the
step). `fmpy validate` finds no problem; the command line writes the same FMU.
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from helpers.fmi_types import assert_types_refused
from helpers.fmu_diagrams import BASE, pd_controller

from blocks import StateSpace, UnitDelay, ZeroOrderHold
from diagrams import Diagram, Simulator
from diagrams.cli import main
from diagrams.export import export_fmu
from fmus import FMUBlock

STEP = 0.001


def _plant() -> StateSpace:
    return StateSpace(([[0, 1], [0, 0]], [[0], [1]], np.eye(2), np.zeros((2, 1))))


def fmu_loop(path) -> Diagram:
    d = Diagram("loop")
    d.add(plant=_plant(), controller=FMUBlock(path, period=STEP))
    d.connect("plant.y", "controller.x")
    d.connect("controller.u", "plant.u")
    return d


def native_equivalent() -> Diagram:
    """x sampled at the communication points, seen one base tick late; u held over a step."""
    d = Diagram("loop")
    d.add(plant=_plant(), controller=pd_controller(), sample=ZeroOrderHold(2, period=STEP),
          late=UnitDelay(n=2, period=BASE), hold=ZeroOrderHold(1, period=STEP))
    for a, b in (("plant.y", "sample.u"), ("sample.y", "late.u"), ("late.y", "controller.x"),
                 ("controller.u", "hold.u"), ("hold.y", "plant.u")):
        d.connect(a, b)
    return d


@pytest.fixture(scope="module")
def pd_fmu(tmp_path_factory):
    return export_fmu(pd_controller(), tmp_path_factory.mktemp("export") / "pd.fmu",
                      step=STEP)


def test_exported_fmu_runs_the_diagram_with_its_documented_semantics(pd_fmu):
    fmu = Simulator(fmu_loop(pd_fmu), dt=BASE, progress=False).run(2.0)
    ref = Simulator(native_equivalent(), progress=False).run(2.0)
    assert fmu["plant.y"].shape == ref["plant.y"].shape == (4001, 2)
    assert np.array_equal(fmu["plant.y"], ref["plant.y"])
    assert abs(fmu["plant.y"][:, 0]).max() > 0.5  # the loop tracks the sine: not a flat run
    # the outputs at a communication point are the diagram's at that point
    r = fmu["controller.r"][:, 0]
    assert r.shape == (2001,)
    np.testing.assert_allclose(r, np.sin(np.arange(2001) * STEP), rtol=0, atol=1e-15)


def test_fmpy_validate_finds_no_problem(pd_fmu):
    out = subprocess.run([sys.executable, "-m", "fmpy.cli", "validate", str(pd_fmu)],
                         capture_output=True, text=True, check=False)
    assert out.returncode == 0 and "No problems found" in out.stdout, out.stdout + out.stderr


def test_model_description_has_the_ports(pd_fmu):
    from fmpy import read_model_description

    md = read_model_description(str(pd_fmu))
    causality = {v.name: (v.causality, v.variability) for v in md.modelVariables}
    assert causality == {"u": ("output", "discrete"), "r": ("output", "discrete"),
                         "x[1]": ("input", "continuous"), "x[2]": ("input", "continuous")}
    assert md.defaultExperiment.stepSize == str(STEP)
    assert md.coSimulation is not None and md.modelExchange is None


def test_types_the_export_has_none_of_are_refused_by_name(pd_fmu):
    """No Integer (nor Boolean, String) variables: an empty request passes, any other is an
    error naming the call and the type."""
    with FMUBlock(pd_fmu, period=STEP) as b:
        b.initial_state()
        assert_types_refused(b._inst, ("Integer", "Boolean", "String"), "Integer", 1)


def test_command_line_writes_the_same_fmu(pd_fmu, tmp_path, capsys):
    out = tmp_path / "cli.fmu"
    assert main(["export-fmu", "--diagram", "tests.helpers.fmu_diagrams:pd_controller",
                 "--step", str(STEP), "--out", str(out)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    assert out.read_bytes() == pd_fmu.read_bytes()  # the same cache entry


def test_command_line_default_step_is_the_base_tick(tmp_path, capsys):
    out = tmp_path / "base.fmu"
    assert main(["export-fmu", "--diagram", "tests.helpers.fmu_diagrams:pd_controller",
                 "--out", str(out)]) == 0
    from fmpy import read_model_description

    assert float(read_model_description(str(out)).defaultExperiment.stepSize) == BASE


def test_tunable_attributes_are_tunable_fmu_parameters(tmp_path):
    from fmpy import read_model_description

    from blocks import Constant, Gain

    d = Diagram("scaled")
    d.add(gain=Gain(2.0, period=BASE))
    d.expose_input("x", "gain.u")
    d.expose_output("y", "gain.y")
    path = export_fmu(d, tmp_path / "scaled.fmu", step=BASE, tunable=["gain.k"])
    var = {v.name: v for v in read_model_description(str(path)).modelVariables}["gain.k"]
    assert (var.causality, var.variability, float(var.start)) == ("parameter", "tunable", 2.0)
    for k, want in ((None, 2.0), (-3.5, -3.5)):
        loop = Diagram("loop")
        loop.add(src=Constant([1.5], period=BASE),
                 fmu=FMUBlock(path, period=BASE,
                              parameters=None if k is None else {"gain.k": k}))
        loop.connect("src.y", "fmu.x")
        y = Simulator(loop, progress=False).run(0.01)["fmu.y"][:, 0]
        # the input's start value 0 at t = 0, then the input seen one base tick late
        assert y[0] == 0.0 and np.all(y[1:] == want * 1.5)


def test_a_second_export_compiles_nothing_and_a_damaged_entry_is_rebuilt(tmp_path,
                                                                          monkeypatch):
    import shutil

    from blocks.cache import CacheEntryWarning

    calls = tmp_path / "cc-calls"
    cc = tmp_path / "cc"  # the system compiler, recording each compilation
    cc.write_text(f'#!/bin/sh\ncase "$*" in *-shared*) echo x >> {calls};; esac\n'
                  f'exec {shutil.which("cc") or shutil.which("gcc")} "$@"\n')
    cc.chmod(0o755)
    monkeypatch.setenv("CC", str(cc))
    monkeypatch.setenv("SMCOSIM_CACHE", str(tmp_path / "cache"))
    first = export_fmu(pd_controller(), tmp_path / "a.fmu", step=STEP)
    second = export_fmu(pd_controller(), tmp_path / "b.fmu", step=STEP)
    assert calls.read_text().count("x") == 1
    assert first.read_bytes() == second.read_bytes()
    entry = next((tmp_path / "cache").glob("export_smcosim_pd_*.fmu"))
    entry.write_bytes(entry.read_bytes()[:100])  # truncated
    with pytest.warns(CacheEntryWarning, match="truncated"):
        third = export_fmu(pd_controller(), tmp_path / "c.fmu", step=STEP)
    assert calls.read_text().count("x") == 2
    assert third.read_bytes() == first.read_bytes()


def test_fmu_archives_are_byte_reproducible(tmp_path):
    """Both FMU builders write through `write_fmu_archive`: fixed entry times, so a rebuild
    (e.g. of a damaged cache entry, above) gives the same bytes whatever the clock says."""
    import zipfile

    from fmus.build import ZIP_TIME, write_fmu_archive

    lib = tmp_path / "m.so"
    lib.write_bytes(b"\x7fELF" + bytes(range(256)) * 4)
    write_fmu_archive(tmp_path / "a.fmu", "<fmiModelDescription/>", lib, "m")
    os.utime(lib, (0, 0))  # a different file time must not matter either
    write_fmu_archive(tmp_path / "b.fmu", "<fmiModelDescription/>", lib, "m")
    assert (tmp_path / "a.fmu").read_bytes() == (tmp_path / "b.fmu").read_bytes()
    with zipfile.ZipFile(tmp_path / "a.fmu") as zf:
        assert [i.date_time for i in zf.infolist()] == [ZIP_TIME, ZIP_TIME]
        assert zf.read("binaries/linux64/m.so") == lib.read_bytes()
