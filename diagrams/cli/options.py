"""Options more than one ``smcosim`` command takes."""

from __future__ import annotations

from typing import Any

__all__ = ["MODES", "add_mode"]

#: The simulators ``--mode`` chooses between.
MODES = ("auto", "compiled", "interpreted")


def add_mode(cmd: Any) -> None:
    """Add ``--mode auto|compiled|interpreted`` (default auto) to the sub-parser ``cmd``."""
    cmd.add_argument("--mode", choices=MODES, default="auto",
                     help="auto (default): compiled C when the diagram traces and a C "
                          "compiler is there, else interpreted; or force one")
