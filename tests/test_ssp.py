"""SSP 1.0 packages (docs/fmu.md, "SSP packages"): ``smcosim export-ssp --case section7``
writes the Section 7 loop (the algorithm FMU and the servoed-robot FMU, both with direct
feedthrough), its ``SystemStructure.ssd`` validates against the SSP 1.0 schemas shipped in
tests/data/ssp1 (FMPy's copies, 2-clause BSD), FMPy's SSP reader reads it, libcosim runs it
from the ``.ssp`` itself exactly as our `servo_loop` reads the two FMUs as a Jacobi master,
and `diagrams.from_ssp` wires it (and a hand-written SSD with another order) into a
Diagram that runs the same loop.
"""

from __future__ import annotations

import warnings
import zipfile
from pathlib import Path

import numpy as np
import pytest
from lxml import etree

from diagrams import Simulator, UnconnectedInputWarning, from_ssp
from diagrams.cases.section7 import Section7Params
from diagrams.cases.section7.export import CONTROLLER_STEP
from diagrams.fig1.loop import servo_loop
from diagrams.ssp import SSPError, export_ssp, read_ssp
from diagrams.ssp.cli import case_fmus
from fmus import FMUBlock
from fmus.errors import FMULogWarning

SCHEMAS = Path(__file__).parent / "data" / "ssp1"
STEPS = 400  # 0.2 s of the Section 7 run: the robot moves, the constraints are not yet met


@pytest.fixture(scope="module")
def package(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("ssp")
    loop = case_fmus("section7", tmp)
    path = export_ssp(tmp / "loop.ssp", loop["components"], loop["connections"],
                      step=loop["step"], parameters=loop["parameters"], name=loop["name"])
    return path, loop


def _run(diagram, t_end):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the u+ bound reports, the FMU status warnings
        return Simulator(diagram, progress=False).run(t_end)


@pytest.fixture(scope="module")
def ours(package):
    """Our servo_loop on the two FMUs, read as a Jacobi master reads them."""
    comps = package[1]["components"]
    loop = servo_loop(FMUBlock(comps["controller"], period=CONTROLLER_STEP),
                      FMUBlock(comps["robot"], period=CONTROLLER_STEP))
    return _run(loop, STEPS * CONTROLLER_STEP)


def _schema(name: str) -> etree.XMLSchema:
    return etree.XMLSchema(etree.parse(str(SCHEMAS / name)))


def test_the_ssd_and_ssv_validate_against_the_ssp_1_0_schemas(package):
    with zipfile.ZipFile(package[0]) as zf:
        ssd = etree.fromstring(zf.read("SystemStructure.ssd"))
        ssv = etree.fromstring(zf.read("resources/controller.ssv"))
        assert sorted(zf.namelist()) == ["SystemStructure.ssd", "resources/controller.fmu",
                                         "resources/controller.ssv", "resources/robot.fmu"]
    schema = _schema("SystemStructureDescription.xsd")
    assert schema.validate(ssd), schema.error_log
    values = _schema("SystemStructureParameterValues.xsd")
    assert values.validate(ssv), values.error_log
    # the check can fail: a connector without its required kind is refused
    ssd.find(".//{*}Connector").attrib.pop("kind")
    assert not schema.validate(ssd)


def test_the_package_says_what_a_master_needs(package):
    spec, root = read_ssp(package[0])
    assert [c.name for c in spec.components] == ["controller", "robot"]
    assert spec.step == CONTROLLER_STEP and all(c.step_hint == CONTROLLER_STEP
                                                for c in spec.components)
    assert len(spec.connections) == 18  # q, q̇ (6 each) to the controller, q̇_cmd back
    ctl = spec.component("controller")
    assert ctl.connectors["q[1]"] == ("input", "rad")
    assert ctl.connectors["qd_cmd[1]"] == ("output", "rad/s")
    assert all(unit for c in spec.components for _, unit in c.connectors.values())
    assert ctl.parameters["rrs.law.amplitude"] == Section7Params().u_SMb
    assert set(ctl.parameters) == set(package[1]["parameters"]["controller"])
    assert (root / "resources" / "robot.fmu").read_bytes() == \
        Path(package[1]["components"]["robot"]).read_bytes()


def test_fmpy_reads_the_package(package):
    from fmpy.ssp.ssd import read_ssd

    ssd = read_ssd(str(package[0]))  # validates against its own schema copy
    assert [e.name for e in ssd.system.elements] == ["controller", "robot"]
    assert len(ssd.system.connections) == 18
    binding = ssd.system.elements[0].parameterBindings[0]
    names = {p.name for p in binding.parameterValues[0].parameters}
    assert "pca.law.amplitude" in names


def test_libcosim_runs_the_ssp_as_our_servo_loop(package, ours):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_ssp_file(str(package[0]))  # its step: the SSD's algorithm
    robot = ex.slave_index_from_instance_name("robot")
    refs = {v.name.decode(): v.reference for v in ex.slave_variables(robot)}
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    q_refs = [refs[f"q[{i}]"] for i in range(1, 7)]
    theirs = []
    for _ in range(STEPS):
        assert ex.step()
        theirs.append(obs.last_real_values(robot, q_refs))
    q = ours["robot.q"]
    assert np.abs(q[-1] - q[0]).max() > 1e-3  # the robot moved
    assert np.abs(np.array(theirs) - q[1:]).max() < 1e-9


def test_from_ssp_runs_our_package_as_servo_loop(package, ours):
    d = from_ssp(package[0])
    assert sorted(d.blocks) == ["controller", "robot"]  # whole ports wired port to port
    r = _run(d, STEPS * CONTROLLER_STEP)
    assert np.array_equal(r["robot.q"], ours["robot.q"])
    assert np.array_equal(r["controller.qd_cmd"], ours["controller.qd_cmd"])


def test_from_ssp_reads_the_algorithm_as_direct_feedthrough_when_asked(package):
    comps = package[1]["components"]
    exact = _run(servo_loop(FMUBlock(comps["controller"], period=CONTROLLER_STEP,
                                     feedthrough=True),
                            FMUBlock(comps["robot"], period=CONTROLLER_STEP)), 0.05)
    r = _run(from_ssp(package[0], feedthrough={"controller"}), 0.05)
    assert np.array_equal(r["robot.q"], exact["robot.q"])
    with pytest.raises(SSPError, match=r"feedthrough names \['nope'\]"):
        from_ssp(package[0], feedthrough={"nope"})


def test_a_feedthrough_controller_logs_each_status_change_at_its_point(package):
    # the default run's first status change: transversality fails at t = 1.305 s (p4f, p5f)
    d = from_ssp(package[0], feedthrough={"controller"})
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = Simulator(d, progress=False).run(1.31)
    logs = [str(w.message) for w in caught if issubclass(w.category, FMULogWarning)]
    st, t = r["controller.status_rr"][:, 0], r.time("controller.status_rr")
    changes = [i for i in range(1, len(st)) if st[i] != st[i - 1] and st[i] != 0]
    assert changes and len(logs) == len(changes)
    for i, text in zip(changes, logs, strict=True):
        assert f"status_rr = {st[i]:g} at t={t[i]:g}:" in text


_HAND_SSD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="by_hand"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon">
  <ssd:System name="by_hand">
    <ssd:Elements>
      <ssd:Component name="robot" source="resources/robot.fmu"/>
      <ssd:Component name="controller" source="resources/controller.fmu"/>
    </ssd:Elements>
    <ssd:Connections>
{connections}
    </ssd:Connections>
  </ssd:System>
</ssd:SystemStructureDescription>
"""


def _hand_built(package, tmp: Path, connections: list[tuple[str, str, str, str]]) -> Path:
    text = "\n".join(f'      <ssd:Connection startElement="{a}" startConnector="{b}" '
                     f'endElement="{c}" endConnector="{e}"/>' for a, b, c, e in connections)
    out = tmp / "by_hand.ssp"
    with zipfile.ZipFile(out, "w") as zf:
        zf.writestr("SystemStructure.ssd", _HAND_SSD.replace("{connections}", text))
        for name, fmu in package[1]["components"].items():
            zf.write(fmu, f"resources/{name}.fmu")
    ssd = etree.fromstring(zipfile.ZipFile(out).read("SystemStructure.ssd"))
    assert _schema("SystemStructureDescription.xsd").validate(ssd)
    return out


def _servo_connections() -> list[tuple[str, str, str, str]]:
    out = [("robot", f"{s}[{i}]", "controller", f"{s}[{i}]") for s in ("q", "qd")
           for i in range(1, 7)]
    return out + [("controller", f"qd_cmd[{i}]", "robot", f"qd_cmd[{i}]") for i in range(1, 7)]


def test_from_ssp_wires_a_hand_written_ssd_in_another_order(package, ours, tmp_path):
    conns = _servo_connections()
    order = np.random.default_rng(7).permutation(len(conns))
    d = from_ssp(_hand_built(package, tmp_path, [conns[i] for i in order]),
                 step=CONTROLLER_STEP)
    assert list(d.blocks) == ["robot", "controller"]
    r = _run(d, STEPS * CONTROLLER_STEP)
    assert np.array_equal(r["robot.q"], ours["robot.q"])


def test_from_ssp_routes_element_by_element_connections(package, tmp_path):
    # q̇ of joints 1 and 2 swapped into the controller: a Mux of Selectors feeds controller.qd
    conns = [c for c in _servo_connections() if not c[1].startswith("qd[")]
    perm = [2, 1, 3, 4, 5, 6]
    conns += [("robot", f"qd[{perm[i - 1]}]", "controller", f"qd[{i}]") for i in range(1, 7)]
    d = from_ssp(_hand_built(package, tmp_path, conns), step=CONTROLLER_STEP)
    assert "ssp_controller_qd" in d.blocks
    sel = [d.blocks[f"ssp_controller_qd_{i}"].indices.tolist() for i in range(1, 7)]
    assert sel == [[1], [0], [2], [3], [4], [5]]
    assert _run(d, 10 * CONTROLLER_STEP)["robot.q"].shape == (11, 6)


def test_an_input_the_ssd_leaves_unconnected_holds_its_start_value(package, tmp_path):
    conns = [c for c in _servo_connections() if not c[1].startswith("qd[")]
    path = _hand_built(package, tmp_path, conns)
    with pytest.warns(UnconnectedInputWarning, match=r"controller\.qd hold their start"):
        r = _run_warned(from_ssp(path, step=CONTROLLER_STEP), 10 * CONTROLLER_STEP)
    assert r["robot.q"].shape == (11, 6)
    from diagrams import UnconnectedInputError

    with pytest.raises(UnconnectedInputError, match=r"controller\.qd.*strict_wiring"):
        Simulator(from_ssp(path, step=CONTROLLER_STEP, strict_wiring=True), progress=False)


def _run_warned(diagram, t_end):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        warnings.simplefilter("always", UnconnectedInputWarning)
        return Simulator(diagram, progress=False).run(t_end)


def test_malformed_packages_are_refused_by_name(package, tmp_path):
    bad = tmp_path / "bad.ssp"
    with zipfile.ZipFile(bad, "w") as zf:
        zf.writestr("other.txt", "")
    with pytest.raises(SSPError, match="has no SystemStructure.ssd"):
        from_ssp(bad)
    conns = _servo_connections()[:-1] + [("controller", "qd_cmd[6]", "robot", "nope")]
    with pytest.raises(SSPError, match="'robot' has no port variable 'nope'"):
        from_ssp(_hand_built(package, tmp_path, conns), step=CONTROLLER_STEP)


def test_the_command_line_writes_the_same_package(package, tmp_path, capsys):
    from diagrams import cli

    out = tmp_path / "loop.ssp"
    assert cli.main(["export-ssp", "--case", "section7", "--out", str(out)]) == 0
    assert capsys.readouterr().out == f"wrote {out}\n"
    with zipfile.ZipFile(out) as a, zipfile.ZipFile(package[0]) as b:
        assert a.namelist() == b.namelist()
        for name in a.namelist():
            assert a.read(name) == b.read(name), name


def test_the_command_line_packs_fmus_made_elsewhere(package, tmp_path, capsys):
    from diagrams import cli

    comps = package[1]["components"]
    out = tmp_path / "given.ssp"
    argv = ["export-ssp", "--out", str(out), "--step", str(CONTROLLER_STEP),
            "--fmu", f"robot={comps['robot']}", "--fmu", f"controller={comps['controller']}",
            "--connect", "robot.q=controller.q", "--connect", "robot.qd=controller.qd",
            "--connect", "controller.qd_cmd=robot.qd_cmd"]
    assert cli.main(argv) == 0
    spec, _ = read_ssp(out)
    assert [c.name for c in spec.components] == ["robot", "controller"]
    assert len(spec.connections) == 18 and spec.step == CONTROLLER_STEP
    assert not any(c.parameters for c in spec.components)  # none given
    assert cli.main(["export-ssp", "--out", str(out), "--fmu", f"robot={comps['robot']}"]) == 2
    assert "--fmu needs --step" in capsys.readouterr().err
    bad = argv[:-2] + ["--connect", "controller.qd_cmd=robot.nope"]
    assert cli.main(bad) == 2
    assert "the FMU has no input 'nope'" in capsys.readouterr().err
