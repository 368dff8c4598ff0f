"""Helpers for tests that run a command in a child process or check what it left."""

from __future__ import annotations

import signal
from pathlib import Path

__all__ = ["catches_sigint", "leftovers", "one_line", "sigint_blocked", "sigint_default",
           "signal_state"]


def sigint_default() -> None:
    """``preexec_fn`` for a child the tests Ctrl-C, so that the test's SIGINT reaches it as a
    user's would: a shell's background job (as CI may be) inherits SIGINT ignored, and Python
    then installs no KeyboardInterrupt handler; and a child inherits the signal mask of the
    thread that forked it, so a SIGINT blocked there would stay pending in the child for the
    whole run. Restore the default disposition and unblock SIGINT."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


def sigint_blocked() -> None:
    """``preexec_fn`` for a child started as from a thread that blocks SIGINT (a child
    inherits that thread's signal mask): SIGINT's default disposition, but blocked."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})


def signal_state(pid: int) -> dict[str, dict[str, str]]:
    """Each thread's ``SigBlk``, ``SigIgn``, ``SigCgt`` and ``SigPnd`` masks of process
    ``pid`` (from ``/proc``; ``{}`` where there is none): what it would do with a signal."""
    out: dict[str, dict[str, str]] = {}
    try:
        for task in sorted(Path(f"/proc/{pid}/task").iterdir()):
            lines = (task / "status").read_text().splitlines()
            out[task.name] = dict(line.split(":\t", 1) for line in lines
                                  if line.startswith(("SigBlk", "SigIgn", "SigCgt", "SigPnd")))
    except OSError:
        pass
    return out


def catches_sigint(state: dict[str, dict[str, str]]) -> bool:
    """Whether a process in `signal_state` ``state`` has a handler for SIGINT (Python's, that
    raises KeyboardInterrupt) that a SIGINT reaches: caught, not ignored, and not blocked in
    every thread."""
    bit = 1 << (signal.SIGINT - 1)

    def has(masks: dict[str, str], name: str) -> bool:
        return bool(int(masks[name], 16) & bit)

    return bool(state) and all(has(m, "SigCgt") and not has(m, "SigIgn")
                               for m in state.values()) \
        and not all(has(m, "SigBlk") for m in state.values())


def one_line(err: str) -> str:
    """The single line a command wrote on stderr (no traceback)."""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def leftovers(folder: Path) -> list[str]:
    """Hidden staging folders (``.tmp``, ``.old``) left in ``folder``."""
    return sorted(p.name for p in folder.iterdir() if p.name.endswith((".tmp", ".old")))
