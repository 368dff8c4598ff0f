"""The import rules of docs/architecture.md, checked on the source: which room may import which,
and the page's picture, which is the room-level import graph of the code (regenerate it with
``python tests/test_architecture.py``).

Every ``import``/``from`` statement of every module (at any depth, including imports inside
functions) is read with `ast`; a module's room is the longest prefix of its dotted name in
`ROOMS`. The rules: the framework core (``blocks.core``, the generic library, ``diagrams``
core) imports no robot, scheme, FMU or case; nothing outside ``diagrams.cases`` imports a
case, except the ``smcosim`` command line (``diagrams.cli``) that runs them.

Two rules on the code itself: no module reads another module's private attribute (``x._name``
where ``x`` is not ``self``/``cls`` and ``_name`` is not defined in the reading module), and
the simulator's modules (``diagrams`` core, ``diagrams.compiled``, ``diagrams.export``) import
each other without a cycle (``TYPE_CHECKING`` imports count: a helper that needs the
simulator's type takes the `diagrams.plan.Plan` or `diagrams.context.Context` instead), nor
does any module of the project (``from <own package> import <submodule>`` imports only the
submodule: Python imported the package before the module).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest
from helpers.imports import imported_test_modules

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
            subs = [f"{name}.{a.name}" for a in node.names]
            # ``from <own package> import <submodule>`` does not read the package's __init__
            # (Python imported it before this module): only the submodules count
            if not (_within(mod, name) and all(_is_project_module(s) for s in subs)):
                out.add(name)
            out.update(subs)
    return {n for n in out if n.split(".")[0] in PACKAGES}


def _is_project_module(name: str) -> bool:
    path = ROOT.joinpath(*name.split("."))
    return path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()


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
           if not _within(mod, "diagrams.cases") and not _within(mod, "diagrams.cli")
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


# ------------------------------------------------------------------ private reads, cycles
#: Underscore names that are public API: the named tuple's methods, CPython's frame access.
PUBLIC_UNDERSCORE = {"_replace", "_asdict", "_fields", "_make", "_getframe"}

def _defined_names(tree: ast.AST) -> set[str]:
    """Names a module defines: functions, classes, assigned names and attributes, and the
    strings it names (``__slots__``, ``getattr(self, "_x")``)."""
    out: set[str] = set()
    for n in ast.walk(tree):
        if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            out.add(n.name)
        elif isinstance(n, ast.Attribute) and isinstance(n.ctx, (ast.Store, ast.Del)):
            out.add(n.attr)
        elif isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store):
            out.add(n.id)
        elif isinstance(n, ast.Constant) and isinstance(n.value, str):
            out.add(n.value)
    return out


def private_reads(path: Path) -> list[str]:
    """``x._name`` in ``path`` where ``x`` is not ``self``/``cls`` and the module does not
    define ``_name`` itself (another module's private attribute), or ``x`` is an imported
    module (a private name of another module, whatever this one defines)."""
    tree = ast.parse(path.read_text(), str(path))
    mine = _defined_names(tree)
    modules = {a.asname or a.name for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)
               for a in n.names if (n.module or "").split(".")[0] in PACKAGES or n.level}
    modules |= {(a.asname or a.name).split(".")[0] for n in ast.walk(tree)
                if isinstance(n, ast.Import) for a in n.names}
    bad = []
    for n in ast.walk(tree):
        if not (isinstance(n, ast.Attribute) and n.attr.startswith("_")
                and not n.attr.startswith("__")) or n.attr in PUBLIC_UNDERSCORE:
            continue
        v = n.value
        if isinstance(v, ast.Name) and v.id in ("self", "cls"):
            continue
        imported_module = isinstance(v, ast.Name) and v.id in modules and \
            isinstance(n.ctx, ast.Load) and _is_module(v.id, path)
        if n.attr in mine and not imported_module:
            continue
        bad.append(ast.unparse(n))
    return bad


def _is_module(name: str, path: Path) -> bool:
    """True when ``name`` is bound to a module in ``path`` (``from pkg import mod as name``
    or ``import name``)."""
    tree = ast.parse(path.read_text(), str(path))
    for n in ast.walk(tree):
        if isinstance(n, ast.Import) and any((a.asname or a.name) == name for a in n.names):
            return True
        if isinstance(n, ast.ImportFrom):
            for a in n.names:
                if (a.asname or a.name) == name:
                    base = (n.module or "").split(".") if not n.level else \
                        module_name(path).split(".")[:-n.level] + \
                        ([n.module] if n.module else [])
                    target = ROOT.joinpath(*base, a.name)
                    return target.with_suffix(".py").is_file() or target.is_dir()
    return False


def test_the_private_read_check_sees_a_private_read(tmp_path):
    src = tmp_path / "m.py"
    src.write_text("def f(sim):\n    return sim._aliases, sim.plan, self_._x\n")
    assert private_reads(src) == ["sim._aliases", "self_._x"]
    src.write_text("class A:\n    def f(self, o):\n"
                   "        o._x = 1\n        return o._x, self._y\n")
    assert private_reads(src) == []  # the module's own attribute, on another instance


def test_no_module_reads_another_modules_private_attribute():
    bad = []
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            mod = module_name(path)
            bad += [(mod, r) for r in private_reads(path)]
    assert bad == []


#: The simulator's modules: no import cycle among them.
SIMULATOR_ROOMS = ("diagrams", "diagrams.compiled", "diagrams.export")


def import_cycles(modules: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    graph = {m: sorted(i for i in imps if i in modules and i != m) for m, imps in modules.items()}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return cycles


def test_the_cycle_finder_finds_a_cycle():
    assert import_cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_cycle_anywhere_in_the_project():
    """Not among the simulator's modules (`SIMULATOR_ROOMS`), nor in ``blocks.robot``,
    ``fmus``, ``diagrams.fig1`` or anywhere else (package ``__init__`` modules included)."""
    mods = project_modules()
    assert {"diagrams.plan", "diagrams.context", "blocks.robot.chain", "fmus.block",
            "diagrams.fig1.case"} <= set(mods)
    assert import_cycles(mods) == []


def test_importing_a_submodule_of_ones_own_package_is_not_importing_the_package():
    mods = project_modules()
    assert "blocks.named" in mods["blocks.core"] and "blocks" not in mods["blocks.core"]
    assert "diagrams.cli" in mods["diagrams.cli.__main__"]  # its main: a name, not a module


# ----------------------------------------------------------------------------- the picture
#: The rooms of docs/architecture.md, most specific first (a module is in the first that
#: prefixes its name). ``blocks`` is the framework core (core, checks, cache, compiled,
#: symbolic) and the package facade that re-exports the library.
def test_the_test_import_check_sees_a_test_module_imported(tmp_path):
    src = tmp_path / "test_m.py"
    code = ("from TEST_linear import _pd_loop\nimport CONFtest\nfrom . import TEST_x\n"
            "from helpers.reference import H\nargs = ['--diagram', 'tests.TEST_y:f']\n"
            "CHILD = 'import os\\nfrom TEST_z import f'\n")
    src.write_text(code.replace("TEST", "test").replace("CONF", "conf"))  # (not in this file)
    assert sorted(imported_test_modules(src)) == ["conftest", "test_linear", "test_x", "test_z",
                                                  "tests.TEST_y:f".lower()]


def test_no_test_module_imports_another_test_module_or_a_conftest():
    """Tests share helpers through the `helpers` package (tests/helpers/) or fixtures."""
    bad = {str(p.relative_to(ROOT)): imported_test_modules(p)
           for p in sorted((ROOT / "tests").rglob("*.py"))}
    assert {k: v for k, v in bad.items() if v} == {}


ROOMS = ("diagrams.cases.section7", "diagrams.cases.panda", "diagrams.cases.robot",
         "diagrams.cases", "diagrams.fig1",
         "diagrams.cli", "diagrams.compiled", "diagrams.export", "diagrams.ssp",
         "diagrams.linear", "diagrams",
         "blocks.library",
         "blocks.robot", "blocks.constraints", "blocks.scheme", "blocks", "fmus")

#: What each room may import (besides itself). The picture must stay inside these rules.
ALLOWED = {
    "blocks": {"blocks.library"},
    "blocks.library": {"blocks"},
    "blocks.robot": {"blocks"},
    "blocks.constraints": {"blocks"},
    "blocks.scheme": {"blocks", "blocks.constraints", "blocks.robot"},
    # the facade's from_ssp, linearize and trim, imported on first use
    "diagrams": {"blocks", "diagrams.ssp", "diagrams.linear"},
    "diagrams.compiled": {"blocks", "diagrams"},
    "diagrams.linear": {"blocks", "diagrams"},
    "diagrams.export": {"blocks", "diagrams", "diagrams.compiled", "fmus"},
    "diagrams.ssp": {"blocks", "blocks.library", "diagrams", "diagrams.export", "fmus"},
    "diagrams.fig1": {"blocks", "blocks.library", "blocks.constraints", "blocks.robot",
                      "blocks.scheme", "diagrams", "diagrams.compiled", "diagrams.export",
                      "fmus"},
    "diagrams.cases": set(),
    "diagrams.cases.section7": {"blocks", "blocks.constraints", "blocks.robot",
                                "blocks.scheme", "diagrams", "diagrams.compiled", "diagrams.export",
                                "diagrams.fig1", "fmus"},
    "diagrams.cases.panda": {"blocks", "blocks.constraints", "blocks.robot", "blocks.scheme",
                             "diagrams", "diagrams.fig1", "fmus"},
    "diagrams.cases.robot": {"blocks", "blocks.constraints", "blocks.robot", "diagrams",
                             "diagrams.fig1"},
    "diagrams.cli": {"diagrams", "diagrams.export", "diagrams.ssp", "diagrams.fig1",
                     "diagrams.cases.section7", "diagrams.cases.panda", "diagrams.cases.robot",
                     "diagrams.linear", "fmus"},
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


def simulator_picture() -> str:
    """The Mermaid graph of the imports among the simulator's modules (the ``diagrams`` core
    modules, the compiled mode and the FMU export; not the sub-packages they serve), as
    docs/architecture.md shows it under "The simulator's modules" (``diagrams.errors``, which
    most import, is left out)."""
    mods = {m: imps for m, imps in project_modules().items()
            if m not in ("diagrams.errors", "diagrams.sweep")
            and (room_of(m) == "diagrams" and m.count(".") == 1)
            or (room_of(m) in SIMULATOR_ROOMS[1:] and m.count(".") == 2)}
    short = {m: m.split(".", 1)[1] for m in mods}
    lines = ["```mermaid", "graph TD"]
    lines += [f'    {short[m].replace(".", "_")}["{short[m]}"]' for m in sorted(mods)]
    for m in sorted(mods):
        for i in sorted(i for i in mods[m] if i in mods and i != m):
            lines.append(f"    {short[m].replace('.', '_')} --> {short[i].replace('.', '_')}")
    return "\n".join(lines + ["```"])


def test_every_room_imports_only_what_its_paragraph_allows():
    bad = {a: bs - ALLOWED[a] for a, bs in room_edges().items() if bs - ALLOWED[a]}
    assert bad == {}


def test_the_page_shows_the_import_graph_of_the_code():
    text = DOC.read_text(encoding="utf-8")
    assert picture() in text, "docs/architecture.md is stale: python tests/test_architecture.py"
    assert simulator_picture() in text, "docs/architecture.md's simulator picture is stale"
    for room in ROOMS:
        assert f"### `{room}`" in text, room  # a paragraph per room


if __name__ == "__main__":
    print(picture())
    print()
    print(simulator_picture())
