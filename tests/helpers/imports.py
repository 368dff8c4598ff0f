"""Which test modules a test file imports: the scanner of tests/test_architecture.py's rule
that tests share helpers through this package or fixtures, never by importing another test
module or a conftest."""

from __future__ import annotations

import ast
import re
from pathlib import Path

__all__ = ["imported_test_modules"]

TEST_MODULE = re.compile(r"^(tests\.)?(faults\.)?(test_\w+|conftest)(\.|$)")
CODE_IMPORT = re.compile(r"^\s*(?:from|import)\s+([\w.]+)", re.M)  # a child's code
TEST_MODULE_STRING = re.compile(r"^tests\.(faults\.)?(test_\w+|conftest)(\.\w+)*(:\w+)?$")


def imported_test_modules(path: Path) -> list[str]:
    """The test modules and conftests ``path`` imports (``import``/``from``, relative, in a
    child's code in a string) or names in a string alone (``--diagram tests.test_x:f``)."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            names = [node.module or ""] + ([a.name for a in node.names] if node.level else [])
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            names = [node.value] if TEST_MODULE_STRING.match(node.value) else \
                CODE_IMPORT.findall(node.value)
        found += [n for n in names if TEST_MODULE.match(n) or TEST_MODULE_STRING.match(n)]
    return found
