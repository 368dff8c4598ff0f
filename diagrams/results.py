"""Results of a run: logged signals by ``"block.port"``, their time vectors, metadata.

The API follows one rule: what a `Results` *has* is an attribute or property (``names``,
``aliases``, ``base``, ``metadata``, ``summary``); what it computes for a signal is a method
taking the signal's name (``time(name)``, ``stride(name)``, ``at(name, t)``), and
``res[name]`` is the signal itself. Every method accepts a leaf name (``"pca.add.y"``) or the
name of a sub-diagram's exposed output (``"pca.p_star"``).

Files (`Results.save` / `Results.load`) are ``.npz`` archives with a JSON header
(``__head__``) that carries a format name and version and the schema of every signal (shape,
dtype); `Results.load` checks all of it and raises `ResultsFormatError` naming the file and
the defect.
"""

from __future__ import annotations

import json
import os
import tempfile
import zipfile
import zlib
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from .outfolder import umask_mode

__all__ = ["FORMAT", "FORMAT_VERSION", "Results", "ResultsFormatError", "jsonable",
           "read_archive", "write_archive"]

FORMAT = "smcosim-results"
FORMAT_VERSION = 1


class ResultsFormatError(ValueError):
    """A results file that is not a complete, consistent file of this format version; the
    message names the file and what is wrong."""


class Results:
    """Logged signals of a run.

    Each signal was logged at its block's rate: sample ``j`` is at tick ``j * stride`` of the
    base tick, so time vectors are exact multiples of the base period. A run started from a
    snapshot at tick ``k0`` (``metadata["start_tick"]``) logged from its first firing at or
    after ``k0``: sample ``j`` is at tick ``(ceil(k0 / stride) + j) * stride``.

    Parameters
    ----------
    signals : dict[str, ndarray]
        ``"block.port"`` -> array of shape (samples, *port shape).
    strides : dict[str, int]
        Ticks between samples of each signal.
    base : Fraction
        Base tick, s.
    metadata : dict
        JSON-able description of the run (periods, integrator, versions, ...).
    aliases : dict[str, str], optional
        Other names of logged signals: a sub-diagram's exposed output (``"pca.p_star"``) ->
        the leaf output it is (``"pca.add.y"``).

    Examples
    --------
    >>> res["plant.x"]            # doctest: +SKIP
    >>> res.time("plant.x")       # doctest: +SKIP
    """

    def __init__(
        self,
        signals: dict[str, np.ndarray],
        strides: dict[str, int],
        base: Fraction,
        metadata: dict[str, Any] | None = None,
        *,
        aliases: dict[str, str] | None = None,
    ) -> None:
        self._signals = signals
        self._strides = strides
        self.base = Fraction(base)
        self.metadata: dict[str, Any] = dict(metadata or {})
        self.summary: dict[str, Any] = {}
        self._aliases = {a: n for a, n in (aliases or {}).items() if n in signals}

    @property
    def names(self) -> list[str]:
        """Names of the logged signals (leaf ``"block.port"`` names, sorted)."""
        return sorted(self._signals)

    @property
    def aliases(self) -> dict[str, str]:
        """Exposed names of logged signals -> their leaf names (``{"pca.p_star":
        "pca.add.y"}``); every method accepts either."""
        return dict(self._aliases)

    def leaf(self, name: str) -> str:
        """The leaf name of signal ``name`` (a leaf or an exposed name); KeyError naming the
        logged signals."""
        if name in self._signals:
            return name
        if name in self._aliases:
            return self._aliases[name]
        raise KeyError(f"no logged signal {name!r}; logged: {self.names}"
                       + (f"; exposed names: {sorted(self._aliases)}" if self._aliases else ""))

    def __contains__(self, name: str) -> bool:
        return name in self._signals or name in self._aliases

    def __getitem__(self, name: str) -> np.ndarray:
        return self._signals[self.leaf(name)]

    def time(self, name: str) -> np.ndarray:
        """Sample times (s) of signal ``name``."""
        leaf = self.leaf(name)
        n, stride = len(self._signals[leaf]), self._strides[leaf]
        first = -(-int(self.metadata.get("start_tick", 0)) // stride)
        ticks = (first + np.arange(n, dtype=np.int64)) * stride
        return ticks * self.base.numerator / self.base.denominator

    def stride(self, name: str) -> int:
        """Base ticks between two samples of ``name``."""
        return self._strides[self.leaf(name)]

    def at(self, name: str, t: float) -> np.ndarray:
        """The held value of ``name`` at time ``t`` (last sample at or before t); a ``t`` that
        is not a finite number (NaN, inf, a bool, a string) is refused (`ValueError`)."""
        if isinstance(t, (bool, np.bool_)) or not isinstance(t, (int, float, np.number)) \
                or not np.isfinite(t):
            raise ValueError(f"Results.at({name!r}, {t!r}): t must be a finite time, s")
        tt = self.time(name)
        i = int(np.searchsorted(tt, t + 1e-12, side="right")) - 1
        if i < 0:
            raise ValueError(f"{name!r} has no sample at or before t={t}")
        return self[name][i]

    # -- persistence ------------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Save to ``.npz`` (signals; a JSON header with the format version, the schema of
        every signal, strides, base tick, aliases, metadata and summary).

        The file is written under a temporary name beside ``path`` and renamed into place
        (`os.replace`), so an interrupted save never leaves a partial file at ``path``.
        Returns the path written (``.npz`` appended when missing).
        """
        arrays = {f"sig:{k}": v for k, v in self._signals.items()}
        head = {
            "format": FORMAT,
            "version": FORMAT_VERSION,
            "signals": {k: {"shape": list(v.shape), "dtype": v.dtype.str}
                        for k, v in self._signals.items()},
            "strides": self._strides,
            "base": [self.base.numerator, self.base.denominator],
            "aliases": self._aliases,
            "metadata": self.metadata,
            "summary": self.summary,
        }
        return write_archive(path, json.dumps(head, default=jsonable), arrays)

    @classmethod
    def load(cls, path: str | Path) -> Results:
        """Load results written by `save`.

        Raises
        ------
        FileNotFoundError
            No such file.
        ResultsFormatError
            Not a complete results file of this format version (truncated, corrupted,
            another version, a signal missing or inconsistent with the header): the message
            names the file and the defect.
        """
        path = Path(path)
        text, arrays = read_archive(path, ResultsFormatError, "results")
        head = _parse_head(path, text)
        signals = {k[4:]: v for k, v in sorted(arrays.items()) if k.startswith("sig:")}
        files = set(arrays) | {"__head__"}
        _check_schema(path, head, signals, files)
        res = cls(signals, head["strides"], Fraction(*head["base"]), head["metadata"],
                  aliases=head["aliases"])
        res.summary = head["summary"]
        return res

    # -- browsing (diagrams.results_view, diagrams.results_plot) ----------------------------
    @property
    def units(self) -> dict[str, str]:
        """Unit of each logged signal that has one (from its port), by leaf name."""
        return dict(self.metadata.get("units") or {})

    @property
    def limits(self) -> dict[str, dict[str, Any]]:
        """Limits known for signals (``{name: {"lower": x, "upper": y}}``, a limit a number,
        one per component, or a signal's name), drawn by `plot`: ``metadata["limits"]``."""
        return dict(self.metadata.get("limits") or {})

    def to_dataframe(self, names: list[str] | None = None) -> Any:
        """Signals of one rate as a pandas DataFrame, one row per sample, units in
        ``df.attrs["units"]`` (`diagrams.results_view.to_dataframe`)."""
        from .results_view import to_dataframe

        return to_dataframe(self, names)

    def plot(self, *names: str, ax: Any = None, limits: dict[str, Any] | None = None,
             **kwargs: Any) -> Any:
        """A Figure with one axis per signal and its limits (on ``ax``: all on it, returns
        ``ax``); `diagrams.results_plot.plot`."""
        from .results_plot import plot

        return plot(self, *names, ax=ax, limits=limits, **kwargs)

    def __repr__(self) -> str:
        from .results_view import table_text

        return table_text(self)

    def _repr_html_(self) -> str:
        from .results_view import table_html

        return table_html(self)


def write_archive(path: str | Path, head: str, arrays: dict[str, np.ndarray]) -> Path:
    """Write ``arrays`` and the JSON header ``head`` (``__head__``) as one ``.npz`` (results,
    snapshots): under a temporary name beside ``path``, renamed into place (`os.replace`), so
    an interrupted save never leaves a partial file. Returns the path written (``.npz``
    appended when missing)."""
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_name(path.name + ".npz")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            np.savez_compressed(f, __head__=np.array(head), **arrays)
        os.chmod(tmp, umask_mode(0o666))  # mkstemp's 0o600 is not what the user set
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def read_archive(path: Path, error: type[ValueError], kind: str
                 ) -> tuple[str, dict[str, np.ndarray]]:
    """The header text and the other arrays of an ``.npz`` that `write_archive` wrote.

    Raises
    ------
    FileNotFoundError
        No such file.
    error
        Naming the file: no header, or an archive that cannot be read (truncated,
        corrupted); ``kind`` names what the file should be (``"results"``).
    """
    if not path.is_file():
        raise FileNotFoundError(f"no {kind} file {str(path)!r}")
    with open(path, "rb") as f:
        magic = f.read(4)
    if magic != b"PK\x03\x04":  # np.load would take a text file for a pickle
        raise error(f"{path}: unreadable: not a {kind} file (an .npz zip archive): it starts "
                    f"with {magic!r}" if magic else f"{path}: unreadable: an empty file")
    try:
        with np.load(path, allow_pickle=False) as z:
            if "__head__" not in z.files:
                raise error(f"{path}: no header (__head__): not a {kind} file, or an "
                            "incomplete one")
            return str(z["__head__"]), {k: z[k] for k in z.files if k != "__head__"}
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError, KeyError) as exc:
        if isinstance(exc, error):
            raise
        if "pickle" in str(exc):  # never advise unpickling a file one did not make
            raise error(f"{path}: holds pickled (object) data, which {kind} files never do; "
                        "not loaded") from None
        raise error(f"{path}: unreadable ({type(exc).__name__}: {exc}); truncated or "
                    "corrupted") from exc


def jsonable(o: Any) -> Any:
    """Convert NumPy arrays and scalars and `Fraction`s for ``json.dump(default=...)``."""
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer, np.bool_)):
        return o.item()
    if isinstance(o, Fraction):
        return str(o)
    raise TypeError(f"not JSON-able: {type(o).__name__}")


def read_archive_head(path: Path, text: str, error: type[ValueError], fmt: str, version: int,
                      not_this: str, fields: tuple[tuple[str, type], ...]) -> dict[str, Any]:
    """The JSON header of a `read_archive` file, checked: its ``format`` is ``fmt`` (else
    ``not_this`` says what the file is not), its ``version`` is ``version``, each of
    ``fields`` (name, type) is there with its type, and ``base`` is [numerator, denominator]
    > 0. Every defect is an ``error`` naming the file."""
    try:
        head = json.loads(text)
    except json.JSONDecodeError as exc:
        raise error(f"{path}: the header is not JSON ({exc})") from None
    if not isinstance(head, dict) or head.get("format") != fmt:
        raise error(f"{path}: the header does not say format {fmt!r}: {not_this}")
    if head.get("version") != version:
        raise error(f"{path}: format version {head.get('version')!r}; this smcosim reads "
                    f"version {version}")
    for key, kind in fields:
        if not isinstance(head.get(key), kind):
            raise error(f"{path}: header field {key!r} missing or not a {kind.__name__}")
    b = head["base"]
    if not (len(b) == 2 and all(type(v) is int and v > 0 for v in b)):
        raise error(f"{path}: base tick {b!r} is not [numerator, denominator] > 0")
    return head


def _parse_head(path: Path, text: str) -> dict[str, Any]:
    """The header's JSON, with its format, version and fields checked."""
    return read_archive_head(
        path, text, ResultsFormatError, FORMAT, FORMAT_VERSION,
        "not a results file, or one written before format versions",
        (("signals", dict), ("strides", dict), ("base", list), ("aliases", dict),
         ("metadata", dict), ("summary", dict)))


def _check_schema(path: Path, head: dict[str, Any], signals: dict[str, np.ndarray],
                  files: set[str]) -> None:
    """Every signal of the header present with its shape and dtype, and its samples fitting
    in the run's ticks at its stride; nothing else in the file."""
    schema, strides = head["signals"], head["strides"]
    extra = sorted(files - {"__head__"} - {f"sig:{k}" for k in schema})
    if extra:
        raise ResultsFormatError(f"{path}: arrays not in the header: {extra}")
    if set(strides) != set(schema):
        raise ResultsFormatError(f"{path}: strides given for {sorted(strides)}, signals are "
                                 f"{sorted(schema)}")
    ticks = head["metadata"].get("ticks")
    for name, spec in schema.items():
        if name not in signals:
            raise ResultsFormatError(f"{path}: signal {name!r} is in the header but missing")
        v, s = signals[name], strides[name]
        if list(v.shape) != spec.get("shape") or v.dtype.str != spec.get("dtype"):
            raise ResultsFormatError(
                f"{path}: signal {name!r} has shape {v.shape} and dtype {v.dtype.str}, the "
                f"header says {tuple(spec.get('shape') or ())} and {spec.get('dtype')}")
        if not (type(s) is int and s > 0):
            raise ResultsFormatError(f"{path}: signal {name!r} has stride {s!r}")
        if isinstance(ticks, int) and len(v) and (len(v) - 1) * s > ticks:
            raise ResultsFormatError(
                f"{path}: signal {name!r} has {len(v)} samples every {s} ticks, more than "
                f"the run's {ticks} ticks hold (wrong stride?)")
    for alias, leaf in head["aliases"].items():
        if leaf not in schema:
            raise ResultsFormatError(f"{path}: alias {alias!r} names {leaf!r}, not a signal")
