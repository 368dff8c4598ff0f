"""Helpers for tests that run a command in a child process or check what it left."""

from __future__ import annotations

import signal
from pathlib import Path

__all__ = ["leftovers", "one_line", "sigint_default"]


def sigint_default() -> None:
    """``preexec_fn`` for a child the tests Ctrl-C: a shell's background job (as CI may be)
    inherits SIGINT ignored, and Python then installs no KeyboardInterrupt handler; restore
    the default so the test's SIGINT reaches the child as a user's would."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def one_line(err: str) -> str:
    """The single line a command wrote on stderr (no traceback)."""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def leftovers(folder: Path) -> list[str]:
    """Hidden staging folders (``.tmp``, ``.old``) left in ``folder``."""
    return sorted(p.name for p in folder.iterdir() if p.name.endswith((".tmp", ".old")))
