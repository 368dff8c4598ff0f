"""The block reference page (docs/blocks.md), generated from the blocks' own declarations.

Every public block class of `blocks` (the library), `blocks.robot` and `blocks.scheme` is
listed with its summary line, its constructor signature, its ports (name, shape, unit,
feedthrough, meaning — read from the `Input`/`Output` class attributes) and the
"Parameters" section of its docstring. Regenerate the page with::

    python -m blocks.reference > docs/blocks.md

and `tests/test_block_reference.py` checks that the committed page is this output.
"""

from __future__ import annotations

import importlib
import inspect
import re
import sys
from typing import Any

from .core import Block, Inputs, Output, Outputs

__all__ = ["public_blocks", "reference_markdown", "port_rows"]

#: The packages whose ``__all__`` blocks are listed, with a heading each.
SECTIONS = (
    ("blocks", "Generic library (`from blocks import ...`)"),
    ("blocks.robot", "Robot models (`blocks.robot`)"),
    ("blocks.scheme", "The sliding-mode scheme of Figs 1-4 (`blocks.scheme`)"),
)


def public_blocks(package: str) -> list[type[Block]]:
    """The Block classes a package exports in its ``__all__``, in that order."""
    mod = importlib.import_module(package)
    found = [getattr(mod, n) for n in mod.__all__]
    return [c for c in found if isinstance(c, type) and issubclass(c, Block) and c is not Block]


def _shape(spec: Any) -> str:
    if isinstance(spec, tuple):
        return "(" + ", ".join(str(s) for s in spec) + ")"
    return str(spec)


def _feedthrough(p: Any) -> str:
    ft = p.feedthrough
    if isinstance(ft, str):
        return f"if `{ft}`"
    return "yes" if ft else "no"


def port_rows(cls: type[Block]) -> list[tuple[str, str, str, str, str, str]]:
    """(kind, name, shape, unit, feedthrough, doc) per declared port of ``cls``."""
    rows = []
    for p in (*cls.inputs, *cls.outputs):
        family = isinstance(p, (Inputs, Outputs))
        kind = "input" if type(p).__name__.startswith("Input") else "output"
        name = f"{p.name}… (named by `{p.shape}`)" if family else p.name
        shape = f"per `{p.shape}`" if family else _shape(p.shape)
        ft = _feedthrough(p) if isinstance(p, (Output, Outputs)) else ""
        rows.append((kind, name, shape, p.unit or "—", ft, p.doc.replace("|", "\\|")))
    return rows


def _parameters_section(doc: str) -> str:
    """The docstring's NumPy "Parameters" section, as a literal block (or '')."""
    m = re.search(r"\n\s*Parameters\n\s*-+\n(.*?)(\n\s*\n\s*[A-Z][a-z]+\n\s*-+\n|\Z)", doc,
                  re.S)
    if not m:
        return ""
    return inspect.cleandoc("\n" + m.group(1)).strip()


def _signature(cls: type[Block]) -> str:
    sig = inspect.signature(cls.__init__)
    params = list(sig.parameters.values())[1:]
    text = str(sig.replace(parameters=params, return_annotation=inspect.Signature.empty))
    return re.sub(r"\s+", " ", text)


def _compiled_note(cls: type[Block]) -> str:
    """Whether a library block fuses in the compiled mode (docs/compiled.md), and if not why."""
    from .library import INTERPRETED_ONLY

    why = INTERPRETED_ONLY.get(cls.__name__)
    return ("Compiled mode: symbolic form, fuses." if why is None
            else f"Compiled mode: interpreted only ({why}); refused by name.")


def _block_section(cls: type[Block], library: bool = False) -> list[str]:
    doc = inspect.getdoc(cls) or ""
    body = re.split(r"\n(?:Parameters|Notes|Examples|Attributes)\n-+\n", doc)[0].strip()
    paragraphs = [" ".join(p.split()) if not p.startswith(("``", " ")) else p
                  for p in body.split("\n\n")]
    out = [f"### `{cls.__name__}`", "", paragraphs[0], "",
           f"`{cls.__name__}{_signature(cls)}` — module `{cls.__module__}`", ""]
    for para in paragraphs[1:]:
        out += [para, ""]
    rows = port_rows(cls)
    if rows:
        out += ["| port | name | shape | unit | feedthrough | meaning |",
                "|---|---|---|---|---|---|"]
        out += [f"| {k} | `{n}` | {s} | {u} | {f} | {d} |" for k, n, s, u, f, d in rows]
        out.append("")
    params = _parameters_section(doc)
    if params:
        out += ["Parameters:", "", "```text", params, "```", ""]
    if library:
        out += [_compiled_note(cls), ""]
    return out


def reference_markdown() -> str:
    """The whole of docs/blocks.md."""
    lines = [
        "# Block reference",
        "",
        "Generated from the blocks' port declarations and docstrings by "
        "`python -m blocks.reference > docs/blocks.md` (a test checks it is up to date). "
        "How to write a block of your own: [writing_blocks.md](writing_blocks.md); a first "
        "diagram: [tutorial.md](tutorial.md).",
        "",
        "Shapes are those declared: a number, a tuple, or the name of a constructor "
        "parameter (`n` means a vector of `n` elements). Feedthrough says whether an output "
        "depends on the current input (`if direct`: when the block's `direct` attribute is "
        "true, e.g. a state space with D ≠ 0). Ports named `u1…`/`y1…` come in a family "
        "whose names and sizes the constructor chooses. `period` is always keyword-only; "
        "`period=None` (where allowed) makes a block continuous.",
        "",
    ]
    for package, title in SECTIONS:
        classes = public_blocks(package)
        lines += [f"## {title}", ""]
        lines += [", ".join(f"[`{c.__name__}`](#{c.__name__.lower()})" for c in classes), ""]
        for cls in classes:
            lines += _block_section(cls, library=package == "blocks")
    return "\n".join(lines).rstrip() + "\n"


if __name__ == "__main__":
    sys.stdout.write(reference_markdown())
