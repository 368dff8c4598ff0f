"""The case registry (diagrams/registry.py): built-ins without installed metadata, a case of a
third-party distribution found through the ``smcosim.cases`` entry-point group and run by name
from the command line, and the errors of a bad name or a broken plug-in."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import tomllib
import warnings
from pathlib import Path

import pytest

from diagrams import registry
from diagrams.registry import BUILTIN, Case, CaseRegistryWarning, UnknownCaseError

ROOT = Path(__file__).resolve().parents[1]

#: A third-party case: its run writes a file and reports what it was given.
MINE = '''
from pathlib import Path
from diagrams.registry import Case

def run(out, plant="native", integrator="rk4", progress=None):
    Path(out, "mine.txt").write_text(f"plant={plant} integrator={integrator}")
    return f"mine ran into {out}\\n"

CASE = Case("ignored-name", "a case of a package of its own", run=run)
'''


def _distribution(root: Path, entries: dict[str, str], module: str = MINE) -> Path:
    """A distribution 'mine' laid on ``root`` as an installer would: module + dist-info."""
    (root / "mine_case.py").write_text(textwrap.dedent(module))
    info = root / "mine-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: mine\nVersion: 1.0\n")
    lines = "".join(f"{k} = {v}\n" for k, v in entries.items())
    (info / "entry_points.txt").write_text(f"[smcosim.cases]\n{lines}")
    return root


@pytest.fixture
def on_path(tmp_path, monkeypatch):
    """Put a distribution on sys.path; the registry re-reads the entry points after."""
    def put(entries: dict[str, str], module: str = MINE) -> Path:
        (tmp_path / "site").mkdir()
        root = _distribution(tmp_path / "site", entries, module)
        monkeypatch.syspath_prepend(str(root))
        registry.cases(refresh=True)
        return root
    yield put
    sys.modules.pop("mine_case", None)
    monkeypatch.undo()
    registry.cases(refresh=True)


def _cli(*args: str, extra_path: Path | None = None) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT)] + ([str(extra_path)] if extra_path else []))
    return subprocess.run([sys.executable, "-m", "diagrams.cli", *args], capture_output=True,
                          text=True, env=env, timeout=300)


def test_the_shipped_cases_are_there_without_installed_metadata():
    found = registry.cases()
    assert {"section7", "panda"} <= set(found)
    assert found["section7"].origin == "built-in"
    assert callable(found["section7"].load("run")) and callable(found["panda"].load("run"))
    build, analyse = found["panda"].load("comparison")()
    assert build.__name__ == "build_panda" and analyse.__name__ == "CaseStudy"


def test_pyproject_declares_the_shipped_cases_as_entry_points_to_the_same_objects():
    eps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["entry-points"]
    group = eps[registry.ENTRY_POINT_GROUP]
    assert set(group) == set(BUILTIN)
    for name, target in group.items():
        assert registry.resolve(target, name) is BUILTIN[name]


def test_a_third_party_case_runs_by_name(on_path, tmp_path, capsys):
    from diagrams import cli

    site = on_path({"mine": "mine_case:CASE"})
    c = registry.case("mine")
    assert c.name == "mine" and c.origin == "entry point of mine"
    listed = _cli("cases", extra_path=site)  # a fresh process finds it from the metadata
    assert listed.returncode == 0, listed.stderr
    assert "mine" in listed.stdout and "a case of a package of its own" in listed.stdout
    assert "section7" in listed.stdout and "panda" in listed.stdout
    out = tmp_path / "out"
    assert cli.main(["run", "--case", "mine", "--out", str(out), "--no-progress"]) == 0
    assert capsys.readouterr().out == f"mine ran into {out}\n"
    assert (out / "mine.txt").read_text() == "plant=native integrator=rk4"
    assert cli.main(["compare", "--case", "mine", "--out", str(tmp_path / "cmp")]) == 2
    assert "case 'mine' has no 'comparison'" in capsys.readouterr().err


def test_an_unknown_case_is_refused_before_anything_runs(tmp_path, capsys):
    from diagrams import cli

    assert cli.main(["run", "--case", "nope", "--out", str(tmp_path / "o")]) == 2
    assert "no case 'nope'; the cases: panda, section7" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_a_broken_plug_in_warns_and_names_its_error_when_asked_for(on_path):
    with pytest.warns(CaseRegistryWarning, match="'bad'.*ModuleNotFoundError"):
        on_path({"bad": "no_such_module:CASE", "mine": "mine_case:CASE"})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert registry.case("mine").name == "mine"  # the others still load
    with pytest.raises(UnknownCaseError, match="case 'bad' cannot be loaded: "
                                               "ModuleNotFoundError"):
        registry.case("bad")


def test_an_entry_point_cannot_replace_a_built_in(on_path):
    with pytest.warns(CaseRegistryWarning, match="'panda' is a built-in case"):
        on_path({"panda": "mine_case:CASE"})
    assert registry.case("panda") is BUILTIN["panda"]


def test_register_and_sweep_targets_of_a_case():
    from diagrams.sweep.spec import SpecError, resolve

    assert resolve("case:section7:gains").__name__ == "GainStudy"
    with pytest.raises(SpecError, match="no study 'nope'.*'gains', 'robustness'"):
        resolve("case:section7:nope")
    with pytest.raises(UnknownCaseError, match="exists already"):
        registry.register(Case("panda", "again", run=print))


def test_export_fmu_takes_the_diagram_of_the_named_case(tmp_path, capsys):
    from diagrams import cli

    assert cli.main(["export-fmu", "--case", "panda", "--out", str(tmp_path / "p.fmu")]) == 2
    assert "case 'panda' has no 'export'" in capsys.readouterr().err
    assert cli.main(["export-fmu", "--case", "nope", "--out", str(tmp_path / "p.fmu")]) == 2
    assert "no case 'nope'" in capsys.readouterr().err
    assert not (tmp_path / "p.fmu").exists()
    assert registry.case("section7").export == "diagrams.cases.section7.export:controller"
