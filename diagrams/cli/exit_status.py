"""The ``smcosim`` command's exit statuses: the two errors its commands raise and `guarded`,
which turns every exception into one line on stderr and a status (2: bad input, refused
before the run; 1: the run failed; 130: interrupted)."""

from __future__ import annotations

import sys
import warnings
from collections.abc import Callable
from typing import Any

__all__ = ["RunFailed", "UsageError", "guarded"]


class UsageError(ValueError):
    """A bad combination of options (exit status 2)."""


class RunFailed(RuntimeError):
    """The run started and failed; the message says what and where its results went (exit
    status 1)."""


def guarded(call: Callable[[], int], cmd: str, debug: bool) -> int:
    """Run ``call``; every exception becomes one line on stderr (``--debug``: re-raised), every
    warning one line ``smcosim CMD: Category: message`` (no echoed source line).

    Exit status 2 for input refused before the run (bad options, parameters, files), 1 for a
    run that failed.
    """
    def show(message: Any, category: type, filename: str, lineno: int, file: Any = None,
             line: Any = None) -> None:
        sys.stderr.write(f"smcosim {cmd}: {category.__name__}: {message}\n")

    try:
        with warnings.catch_warnings():
            if not debug:
                warnings.showwarning = show
            return call()
    except KeyboardInterrupt:  # the run itself answers its own (partial results, exit 130)
        if debug:
            raise
        sys.stderr.write(f"smcosim {cmd}: interrupted while starting; nothing was written\n")
        return 130
    except Exception as exc:
        if debug:
            raise
        if isinstance(exc, UsageError):
            sys.stderr.write(f"smcosim {cmd}: {exc}\n")
            return 2
        cause = exc.__cause__ if isinstance(exc, RunFailed) else exc
        sys.stderr.write(f"smcosim {cmd}: {type(cause).__name__}: {exc} "
                         "(--debug shows the traceback)\n")
        return 1 if isinstance(exc, RunFailed) or not isinstance(exc, (ValueError, OSError,
                                                                       TypeError)) else 2
