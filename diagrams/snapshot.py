"""Snapshots: a run's complete state (a saved `~diagrams.context.Context`), to continue from.

A `Snapshot` is taken at the end of a tick k (every output, update and event of ticks 0..k
done): `Simulator.snapshot()` after a run, or ``run(..., snapshot_at=[t, ...])`` during one.
``run(t_end, start=snapshot)`` continues with tick k + 1, and the two pieces of a split run
are bit-identical to the uninterrupted run (docs/simulator.md, "Snapshots").

What it holds (interpreted mode): the value of every output slot (the held outputs), every
block's discrete state, the continuous state vector, the event stepper's guards and time
events, and what a block keeps outside its state ``x`` that the run depends on, through the
block's optional hooks ``snapshot_state() -> tree`` and ``restore_snapshot_state(tree)``
(the noise generator of `~blocks.NoisyZeroOrderHold`, an FMU's state by
``fmi2GetFMUstate``/``fmi2SerializeFMUstate``); the compiled mode saves its fused vector
``S`` and the streams' position. A state is a tree of arrays, numbers, strings, bytes, None,
tuples, lists and dicts with string keys: anything else is refused, naming the block.

A snapshot records its diagram's `~diagrams.plan.Plan.fingerprint` (blocks, types, periods,
slots and shapes, base tick): a snapshot of another diagram is refused with an error naming
both; parameters are not part of it, so they may be changed before the restart.

Files (`Snapshot.save` / `Snapshot.load`) are ``.npz`` archives with a JSON header
(``__head__``: format ``"smcosim-snapshot"``, version, diagram, fingerprint, mode, tick, base
tick and the state's tree, whose arrays are the archive's other members); `Snapshot.load`
checks all of it and raises `SnapshotFormatError` naming the file and the defect.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from .results import read_archive, read_archive_head, write_archive

__all__ = ["FORMAT", "FORMAT_VERSION", "Snapshot", "SnapshotError", "SnapshotFormatError",
           "check_saveable", "decode", "encode"]

FORMAT = "smcosim-snapshot"
FORMAT_VERSION = 1


class SnapshotError(ValueError):
    """A snapshot that cannot be taken (a block's state cannot be saved: the block is named)
    or cannot start this run (another diagram, another mode, a time before it)."""


class SnapshotFormatError(SnapshotError):
    """A snapshot file that is not a complete, consistent file of this format version; the
    message names the file and the defect."""


def check_saveable(entries: Sequence[Any]) -> None:
    """Refuse, before a run, a diagram with a block that says its state cannot be saved (its
    optional ``snapshot_unsupported``: the reason, or None), naming the block."""
    for e in entries:
        why = getattr(e.block, "snapshot_unsupported", None)
        if why is not None:
            raise SnapshotError(f"block {e.label()}: its state cannot be saved in a snapshot: "
                                f"{why}")


def encode(obj: Any, arrays: dict[str, np.ndarray], where: str) -> Any:
    """``obj`` as a JSON-able tree, its arrays (copied) moved into ``arrays``.

    Raises
    ------
    SnapshotError
        For a value that is not an array, number, string, bytes, None, tuple, list or dict
        with string keys (``where`` names whose state it is).
    """
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, (int, float)) and type(obj) in (int, float):
        return {"num": obj}
    if isinstance(obj, (np.ndarray, np.generic, bytes)):
        key = f"a{len(arrays)}"
        if isinstance(obj, bytes):
            arrays[key] = np.frombuffer(obj, dtype=np.uint8).copy()
            return {"bytes": key}
        arrays[key] = np.array(obj, copy=True)
        return {"array" if isinstance(obj, np.ndarray) else "scalar": key}
    if isinstance(obj, (tuple, list)):
        return {"tuple" if isinstance(obj, tuple) else "list":
                [encode(v, arrays, where) for v in obj]}
    if isinstance(obj, dict) and all(isinstance(k, str) for k in obj):
        return {"dict": {k: encode(v, arrays, where) for k, v in obj.items()}}
    raise SnapshotError(f"{where}: holds a {type(obj).__name__}, which a snapshot cannot save "
                        "(arrays, numbers, strings, bytes, None, tuples, lists and dicts)")


def decode(tree: Any, arrays: dict[str, np.ndarray]) -> Any:
    """The object `encode` made ``tree`` of (arrays as saved; read-only flags not kept)."""
    if tree is None or isinstance(tree, (bool, str)):
        return tree
    (kind, v), = tree.items()
    if kind == "num":
        return v
    if kind == "array":
        return arrays[v].copy()
    if kind == "scalar":
        return arrays[v][()]
    if kind == "bytes":
        return arrays[v].tobytes()
    if kind in ("tuple", "list"):
        items = [decode(x, arrays) for x in v]
        return tuple(items) if kind == "tuple" else items
    return {k: decode(x, arrays) for k, x in v.items()}


def _of_head(key: str, cast: Callable[[Any], Any], doc: str) -> property:
    """A read-only property of `Snapshot`: the entry ``key`` of its head, as ``cast``."""
    return property(lambda self: cast(self.head[key]), doc=doc)


class Snapshot:
    """The complete state of a run at the end of a tick (module docstring).

    Parameters
    ----------
    head : dict
        ``diagram``, ``fingerprint``, ``mode`` (``"interpreted"`` or ``"compiled"``),
        ``tick`` (the next tick to run, k + 1), ``base`` ([numerator, denominator]) and
        ``state`` (the tree).
    arrays : dict[str, ndarray]
        The arrays the tree names.
    """

    def __init__(self, head: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
        self.head = dict(head, format=FORMAT, version=FORMAT_VERSION)
        self.arrays = arrays

    diagram = _of_head("diagram", str, "The name of the diagram the run was of.")
    fingerprint = _of_head("fingerprint", str, "Its `~diagrams.plan.Plan.fingerprint`.")
    mode = _of_head("mode", str,
                    '``"interpreted"`` or ``"compiled"``: the simulator that can continue it.')
    tick = _of_head("tick", int, "The next tick to run (ticks 0..tick-1 are done).")

    @property
    def base(self) -> Fraction:
        """The base tick, s."""
        return Fraction(*self.head["base"])

    @property
    def time(self) -> float:
        """The time of the last tick done, s (as the run's tick times are computed)."""
        b = self.base
        return (self.tick - 1) * b.numerator / b.denominator

    def state(self) -> Any:
        """The saved state, decoded (a fresh copy at every call)."""
        return decode(self.head["state"], self.arrays)

    def check_for(self, fingerprint: str, diagram: str, mode: str) -> None:
        """Raise `SnapshotError` unless this snapshot can start a ``mode`` run of the diagram
        ``diagram`` whose plan has ``fingerprint``."""
        if self.fingerprint != fingerprint:
            raise SnapshotError(
                f"a snapshot of diagram {self.diagram!r} cannot start a run of diagram "
                f"{diagram!r}: their blocks, ports or periods differ (plan fingerprints "
                f"{self.fingerprint} and {fingerprint})")
        if self.mode != mode:
            raise SnapshotError(
                f"a snapshot of the {self.mode} mode cannot start a {mode} run of "
                f"{diagram!r}: the two modes cut a tick at different points; continue it with "
                f"the {'CompiledSimulator' if self.mode == 'compiled' else 'Simulator'}")

    def __repr__(self) -> str:
        return (f"<Snapshot of {self.diagram!r} ({self.mode}) after t={self.time:.9g} s, "
                f"next tick {self.tick}>")

    # -- persistence ------------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Save to ``.npz`` (written beside ``path`` and renamed into place); returns the path
        written (``.npz`` appended when missing)."""
        return write_archive(path, json.dumps(self.head), self.arrays)

    @classmethod
    def load(cls, path: str | Path) -> Snapshot:
        """Load a snapshot written by `save`.

        Raises
        ------
        FileNotFoundError
            No such file.
        SnapshotFormatError
            Not a complete snapshot file of this format version: the message names the file
            and the defect.
        """
        path = Path(path)
        text, arrays = read_archive(path, SnapshotFormatError, "snapshot")
        head = _checked_head(path, text, arrays)
        return cls(head, arrays)


def _checked_head(path: Path, text: str, arrays: dict[str, np.ndarray]) -> dict[str, Any]:
    """The header's JSON, with its format, version, fields and array references checked."""
    head = read_archive_head(
        path, text, SnapshotFormatError, FORMAT, FORMAT_VERSION, "not a snapshot file",
        (("diagram", str), ("fingerprint", str), ("mode", str), ("tick", int), ("base", list),
         ("state", dict)))
    if head["mode"] not in ("interpreted", "compiled") or head["tick"] < 1:
        raise SnapshotFormatError(f"{path}: mode {head['mode']!r}, tick {head['tick']!r}")
    try:
        named = set(_array_keys(head["state"]))
    except SnapshotFormatError as exc:
        raise SnapshotFormatError(f"{path}: {exc}") from None
    if named != set(arrays):
        raise SnapshotFormatError(
            f"{path}: the state names arrays {sorted(named - set(arrays))[:5]} that are "
            f"missing, or the file has arrays {sorted(set(arrays) - named)[:5]} it does not "
            "name")
    return head


def _array_keys(tree: Any) -> list[str]:
    if tree is None or isinstance(tree, (bool, str)):
        return []
    if not (isinstance(tree, dict) and len(tree) == 1):
        raise SnapshotFormatError(f"a state node {tree!r:.60} is not of the snapshot format")
    (kind, v), = tree.items()
    if kind in ("array", "scalar", "bytes"):
        return [v]
    if kind in ("tuple", "list"):
        return [k for x in v for k in _array_keys(x)]
    if kind == "dict":
        return [k for x in v.values() for k in _array_keys(x)]
    return []
