"""Every dotted name of the project the docs cite in backticks (``module.name``,
``module.Class.method``, ``module:attribute``) imports: its longest importable module prefix is
a module of the project and the rest are attributes of it."""

from __future__ import annotations

import importlib
import re
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = sorted((ROOT / "docs").glob("*.md")) + [ROOT / "README.md"]
_CITED = re.compile(r"`((?:blocks|diagrams|fmus)(?:\.[A-Za-z_]\w*)+)(?::([A-Za-z_]\w*))?")


def _cited() -> list[tuple[str, str]]:
    found = set()
    for page in PAGES:
        for m in _CITED.finditer(page.read_text()):
            name = m.group(1) + (f".{m.group(2)}" if m.group(2) else "")
            found.add((page.name, name))
    return sorted(found)


def _resolve(name: str) -> object:
    """The object ``name`` cites; ImportError / AttributeError when it does not exist."""
    parts = name.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj: object = importlib.import_module(".".join(parts[:i]))
        except ModuleNotFoundError as exc:
            if exc.name is None or not ".".join(parts[:i]).startswith(exc.name):
                raise  # a module that exists but fails to import is a defect too
            continue
        for attr in parts[i:]:
            obj = getattr(obj, attr)
        return obj
    raise ImportError(name)


def test_the_docs_cite_names():
    cited = _cited()
    assert len(cited) > 50
    assert any(isinstance(_resolve(n), ModuleType) for _, n in cited)


@pytest.mark.parametrize("page,name", _cited())
def test_every_cited_name_imports(page, name):
    try:
        _resolve(name)
    except (ImportError, AttributeError) as exc:
        pytest.fail(f"docs/{page} cites `{name}`, which does not import: {exc}")


def test_a_wrong_path_is_caught():
    with pytest.raises(AttributeError):
        _resolve("diagrams.fig1.build_fig1_controller")
    assert callable(_resolve("diagrams.fig1.builder.build_fig1_controller"))
