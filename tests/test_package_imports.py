"""`diagrams` imports its public names on first use: the console script's guard
(`diagrams.cli.main`) is in place before NumPy loads, and every public name still resolves."""

import subprocess
import sys
from pathlib import Path

import diagrams

ROOT = Path(__file__).resolve().parents[1]


def test_every_public_name_resolves_from_the_module_that_defines_it():
    for name in diagrams.__all__:
        value = getattr(diagrams, name)
        assert value.__module__.split(".")[0] in ("diagrams", "blocks"), name
    assert set(diagrams.__all__) <= set(dir(diagrams))


def test_an_unknown_name_is_an_attribute_error_naming_it():
    try:
        diagrams.no_such_thing  # noqa: B018
    except AttributeError as err:
        assert "no_such_thing" in str(err)
    else:
        raise AssertionError("diagrams.no_such_thing resolved")


def test_the_command_line_module_imports_no_numpy():
    code = "import sys, diagrams.cli; print('numpy' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                          text=True, timeout=60, env={"PYTHONPATH": str(ROOT)})
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "False"
