"""The import rules of docs/architecture.md, checked on the source: which room may import which,
and the page's picture, which is the room-level import graph of the code (regenerate it with
``python tests/test_architecture.py``).

Every ``import``/``from`` statement of every module (at any depth, including imports inside
functions) is read with `ast`; a module's room is the longest prefix of its dotted name in
`ROOMS`. The rules: the framework core (``blocks.core``, the generic library, ``diagrams``
core) imports no robot, scheme, FMU or case; nothing outside ``diagrams.cases`` imports a
case, except the ``smcosim`` command line (``diagrams.cli``) that runs them.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("blocks", "diagrams", "fmus")


def module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def imports_of(path: Path) -> set[str]:
    """Absolute names of the project modules ``path`` imports (relative imports resolved)."""
    mod = module_name(path)
    package = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            out.add(name)
            out.update(f"{name}.{a.name}" for a in node.names)
    return {n for n in out if n.split(".")[0] in PACKAGES}


def project_modules() -> dict[str, set[str]]:
    mods = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            mods[module_name(path)] = imports_of(path)
    return mods


def _within(name: str, prefix: str) -> bool:
    return name == prefix or name.startswith(prefix + ".")


#: Rooms that must stay generic, and the prefixes none of their modules may import.
FORBIDDEN = {
    "blocks": ("diagrams", "fmus"),
    "blocks.core": ("blocks.robot", "blocks.constraints", "blocks.scheme"),
    "diagrams.diagram": ("blocks.robot", "blocks.constraints", "blocks.scheme", "fmus"),
    "diagrams.simulator": ("blocks.robot", "blocks.constraints", "blocks.scheme", "fmus"),
    "diagrams.results": ("blocks.robot", "blocks.constraints", "blocks.scheme", "fmus"),
    "diagrams.errors": ("blocks.robot", "blocks.constraints", "blocks.scheme", "fmus"),
    "diagrams.progress": ("blocks.robot", "blocks.constraints", "blocks.scheme", "fmus"),
    "diagrams.fig1": ("diagrams.cases",),
    "fmus": ("diagrams",),
}


def test_the_scanner_sees_the_imports_it_must_judge():
    mods = project_modules()
    assert "diagrams.cases.section7.params" in mods
    assert "diagrams.fig1.builder" in mods["diagrams.cases.section7.params"]
    assert "diagrams.cases.section7.constraints" in mods["diagrams.cases.section7.params"]


@pytest.mark.parametrize("room", sorted(FORBIDDEN))
def test_generic_rooms_do_not_import_what_they_must_not(room):
    bad = [(mod, imp) for mod, imps in project_modules().items() if _within(mod, room)
           for imp in imps for banned in FORBIDDEN[room] if _within(imp, banned)]
    assert bad == []


def test_nothing_outside_the_cases_imports_a_case():
    bad = [(mod, imp) for mod, imps in project_modules().items()
           if not _within(mod, "diagrams.cases") and mod != "diagrams.cli"
           for imp in imps if _within(imp, "diagrams.cases")]
    assert bad == []


def test_a_case_does_not_import_another_case():
    cases = {m.split(".")[2] for m in project_modules() if m.count(".") >= 2
             and _within(m, "diagrams.cases")}
    for mod, imps in project_modules().items():
        if _within(mod, "diagrams.cases") and mod.count(".") >= 2:
            own = mod.split(".")[2]
            others = [i for i in imps for c in cases - {own}
                      if _within(i, f"diagrams.cases.{c}")]
            assert others == [], mod


# ----------------------------------------------------------------------------- the picture
#: The rooms of docs/architecture.md, most specific first (a module is in the first that
#: prefixes its name). ``blocks`` is the framework core (core, checks, cache, compiled,
#: symbolic) and the package facade that re-exports the library.
ROOMS = ("diagrams.cases.section7", "diagrams.cases.panda", "diagrams.cases", "diagrams.fig1",
         "diagrams.cli", "diagrams.compiled", "diagrams.export", "diagrams", "blocks.library",
         "blocks.robot", "blocks.constraints", "blocks.scheme", "blocks", "fmus")

#: What each room may import (besides itself). The picture must stay inside these rules.
ALLOWED = {
    "blocks": {"blocks.library"},
    "blocks.library": {"blocks"},
    "blocks.robot": {"blocks"},
    "blocks.constraints": {"blocks"},
    "blocks.scheme": {"blocks", "blocks.constraints", "blocks.robot"},
    "diagrams": {"blocks"},
    "diagrams.compiled": {"blocks", "diagrams"},
    "diagrams.export": {"blocks", "diagrams", "diagrams.compiled", "fmus"},
    "diagrams.fig1": {"blocks", "blocks.library", "blocks.constraints", "blocks.robot",
                      "blocks.scheme", "diagrams", "diagrams.compiled", "fmus"},
    "diagrams.cases": set(),
    "diagrams.cases.section7": {"blocks", "blocks.constraints", "blocks.robot",
                                "blocks.scheme", "diagrams", "diagrams.compiled", "diagrams.export",
                                "diagrams.fig1", "fmus"},
    "diagrams.cases.panda": {"blocks", "blocks.constraints", "blocks.robot", "blocks.scheme",
                             "diagrams", "diagrams.fig1", "fmus"},
    "diagrams.cli": {"diagrams", "diagrams.export", "diagrams.fig1", "diagrams.cases.section7",
                     "diagrams.cases.panda", "fmus"},
    "fmus": {"blocks", "blocks.robot"},
}

DOC = ROOT / "docs" / "architecture.md"


def room_of(module: str) -> str | None:
    return next((r for r in ROOMS if _within(module, r)), None)


def room_edges() -> dict[str, set[str]]:
    """Room -> the other rooms its modules import."""
    edges: dict[str, set[str]] = {}
    for mod, imps in project_modules().items():
        a = room_of(mod)
        for imp in imps:
            b = room_of(imp)
            if b is not None and b != a:
                edges.setdefault(a, set()).add(b)
    return edges


def picture() -> str:
    """The Mermaid graph of `room_edges`, as docs/architecture.md shows it."""
    ids = {r: r.replace(".", "_") for r in ROOMS}
    lines = ["```mermaid", "graph TD"]
    lines += [f'    {ids[r]}["{r}"]' for r in ROOMS]
    edges = room_edges()
    lines += [f"    {ids[a]} --> {ids[b]}" for a in ROOMS for b in sorted(edges.get(a, ()))]
    return "\n".join(lines + ["```"])


def test_every_room_imports_only_what_its_paragraph_allows():
    bad = {a: bs - ALLOWED[a] for a, bs in room_edges().items() if bs - ALLOWED[a]}
    assert bad == {}


def test_the_page_shows_the_import_graph_of_the_code():
    text = DOC.read_text(encoding="utf-8")
    assert picture() in text, "docs/architecture.md is stale: python tests/test_architecture.py"
    for room in ROOMS:
        assert f"### `{room}`" in text, room  # a paragraph per room


if __name__ == "__main__":
    print(picture())
