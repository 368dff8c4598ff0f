"""Result folders written all at once: the ``--out`` of ``smcosim run``.

`StagedFolder(out)` checks ``out`` before any time is spent (not empty, not an existing file,
its parent creatable and writable; an existing ``out`` neither a mount point nor read-only,
since it must be moved aside) by creating a fresh staging folder beside it
(``.NAME.XXXX.tmp``, with the mode a new folder gets under the umask). Everything is written
there; `commit` renames it into place (the old ``out``, if any, is first moved aside and
deleted after the rename), `discard` removes it. So ``out`` always holds either the old
complete result or the new complete one (for the instant between the two renames it is
absent), never a mix; a commit that fails puts the old ``out`` back and leaves no hidden
folder.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import warnings
from pathlib import Path

__all__ = ["OutputFolderError", "StagedFolder", "partial_folder", "umask_mode"]


class OutputFolderError(ValueError):
    """An output folder that cannot be written; the message names it and says why."""


def umask_mode(mode: int) -> int:
    """``mode`` less the process's umask: what ``open``/``mkdir`` would give a new file (0o666)
    or folder (0o777); `tempfile` creates them 0o600/0o700 whatever the umask."""
    try:
        with open("/proc/self/status") as status:
            mask = next(int(line.split()[1], 8) for line in status if line.startswith("Umask:"))
    except (OSError, StopIteration, ValueError):
        mask = os.umask(0o022)  # no /proc: read it by setting it (and put it back)
        os.umask(mask)
    return mode & ~mask


def partial_folder(out: Path) -> Path:
    """Where an interrupted or failed run keeps what it computed: ``OUT.partial`` beside it."""
    return out.with_name(out.name + ".partial")


class StagedFolder:
    """A staging folder beside ``out``, renamed into place by `commit`.

    Parameters
    ----------
    out : str or path
        The result folder.

    Raises
    ------
    OutputFolderError
        ``out`` is empty, an existing file, or its parent cannot be created or written.
    """

    def __init__(self, out: str | os.PathLike) -> None:
        if str(out).strip() == "":
            raise OutputFolderError("--out must name a folder, got ''")
        self.out = Path(out)
        if self.out.exists() and not self.out.is_dir():
            raise OutputFolderError(f"--out {str(self.out)!r} is an existing file, not a folder")
        if self.out.is_dir() and os.path.ismount(self.out):
            raise OutputFolderError(f"--out {str(self.out)!r} is a mount point: it cannot be "
                                    "replaced by the new results; give a folder inside it")
        if self.out.is_dir() and not os.access(self.out, os.W_OK):
            raise OutputFolderError(f"--out {str(self.out)!r} is not writable: it cannot be "
                                    "moved aside for the new results")
        parent = self.out.absolute().parent
        try:
            parent.mkdir(parents=True, exist_ok=True)
            self.path = Path(tempfile.mkdtemp(prefix=f".{self.out.name}.", suffix=".tmp",
                                              dir=parent))
        except OSError as exc:
            raise OutputFolderError(f"--out {str(self.out)!r}: cannot write in {str(parent)!r} "
                                    f"({exc.strerror or exc})") from exc
        os.chmod(self.path, umask_mode(0o777))

    def commit(self) -> Path:
        """Rename the staging folder to ``out`` (replacing an old one); return ``out``."""
        old = None
        try:
            if self.out.exists():
                old = Path(tempfile.mkdtemp(prefix=f".{self.out.name}.", suffix=".old",
                                            dir=self.path.parent))
                os.replace(self.out, old / self.out.name)
            os.replace(self.path, self.out)
        except OSError as exc:
            if old is not None and (old / self.out.name).exists() and not self.out.exists():
                os.replace(old / self.out.name, self.out)  # the old result back in place
            raise OutputFolderError(f"--out {str(self.out)!r}: cannot be replaced "
                                    f"({exc.strerror or exc}); left as it was, "
                                    f"{self._keep_as_partial()}") from exc
        finally:
            if old is not None:
                _remove(old)
        return self.out

    def _keep_as_partial(self) -> str:
        """Move the staged results to ``OUT.partial`` (replacing an old one); say where."""
        partial = partial_folder(self.out)
        try:
            if partial.exists():
                shutil.rmtree(partial)
            os.replace(self.path, partial)
        except OSError as exc:
            self.discard()
            return f"the new results could not be kept ({exc.strerror or exc})"
        return f"the new results are in {str(partial)!r}"

    def discard(self) -> None:
        """Remove the staging folder (``out`` is left as it was)."""
        _remove(self.path)


def _remove(folder: Path) -> None:
    """Delete a folder of ours; if that fails, say so (a warning) and leave it."""
    try:
        shutil.rmtree(folder)
    except OSError as exc:
        warnings.warn(f"could not remove {str(folder)!r}: {exc}", RuntimeWarning, stacklevel=3)
