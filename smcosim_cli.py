"""The ``smcosim`` console script: `diagrams.cli.main`, imported inside a guard so that Ctrl-C
during the start-up imports (NumPy, CasADi, Matplotlib: seconds) ends like any other
interrupt of the command: one line on stderr, exit status 130, nothing written.

It lives outside the packages because importing anything inside them runs their
``__init__``, which is where those imports happen.
"""

from __future__ import annotations

import sys

__all__ = ["main", "interrupted_at_start"]


def interrupted_at_start(argv: list[str]) -> int:
    """Say (one line) that the command was interrupted before it ran; return 130."""
    cmd = next((a for a in argv if not a.startswith("-")), "")
    sys.stderr.write(f"smcosim{' ' + cmd if cmd else ''}: interrupted while starting; "
                     "nothing was written\n")
    return 130


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``smcosim`` console script; returns the exit status."""
    args = list(sys.argv[1:] if argv is None else argv)
    try:
        from diagrams.cli import main as cli_main
    except KeyboardInterrupt:
        if "--debug" in args:
            raise
        return interrupted_at_start(args)
    return cli_main(args)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
