"""Checking an FMU file before anything runs, and extracting it for a run.

`inspect_fmu` reads the archive (or an extracted FMU folder) without extracting it and
raises a specific `~fmus.errors.FMUError` for each thing that would make a run fail:
missing file, not a ZIP, no ``modelDescription.xml``, an FMI version other than 2.0 / 3.0,
an invalid model description, the requested interface (co-simulation / model exchange)
missing, no binary for this platform.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from xml.etree import ElementTree as ET

from .errors import (
    FMUArchiveError,
    FMUFileNotFoundError,
    FMUInterfaceError,
    FMUModelDescriptionError,
    FMUPlatformError,
    FMUVersionError,
)

__all__ = ["FMUInfo", "inspect_fmu", "extract_fmu", "remove_extracted", "binary_path"]


@dataclass
class FMUInfo:
    """What `inspect_fmu` found.

    Attributes
    ----------
    path : Path
        The FMU file or folder.
    is_dir : bool
        True for an already extracted FMU folder (used in place, never deleted).
    md : fmpy.model_description.ModelDescription
        The model description.
    model_identifier : str
        Of the requested interface.
    """

    path: Path
    is_dir: bool
    md: Any
    model_identifier: str


def binary_path(fmi_major: int, model_identifier: str) -> str:
    """Archive path of this platform's shared library for an FMI 2 or 3 FMU."""
    import fmpy

    folder = fmpy.platform_tuple if fmi_major == 3 else fmpy.platform
    return f"binaries/{folder}/{model_identifier}{fmpy.sharedLibraryExtension}"


def _names(path: Path, is_dir: bool) -> list[str]:
    if is_dir:
        return [
            os.path.relpath(os.path.join(d, f), path).replace(os.sep, "/")
            for d, _, files in os.walk(path) for f in files
        ]
    with zipfile.ZipFile(path) as zf:
        return zf.namelist()


def _read_md_bytes(path: Path, is_dir: bool) -> bytes:
    if is_dir:
        return (path / "modelDescription.xml").read_bytes()
    with zipfile.ZipFile(path) as zf:
        return zf.read("modelDescription.xml")


def inspect_fmu(path: str | os.PathLike, mode: str, validate: bool = True) -> FMUInfo:
    """Check an FMU for a run in ``mode`` (``"cs"`` or ``"me"``) and read its description.

    Raises
    ------
    FMUFileNotFoundError, FMUArchiveError, FMUModelDescriptionError, FMUVersionError,
    FMUInterfaceError, FMUPlatformError
        See `fmus.errors`; each message names the file.
    """
    p = Path(path)
    if not p.exists():
        raise FMUFileNotFoundError(f"FMU file {str(p)!r} does not exist")
    is_dir = p.is_dir()
    if not is_dir and not zipfile.is_zipfile(p):
        raise FMUArchiveError(f"{p}: not a ZIP archive, so not an FMU")
    try:
        names = _names(p, is_dir)
    except zipfile.BadZipFile as exc:
        raise FMUArchiveError(f"{p}: damaged ZIP archive ({exc})") from exc
    if "modelDescription.xml" not in names:
        raise FMUModelDescriptionError(
            f"{p}: no modelDescription.xml at the top level of the archive"
        )
    try:
        root = ET.fromstring(_read_md_bytes(p, is_dir))
    except ET.ParseError as exc:
        raise FMUModelDescriptionError(f"{p}: modelDescription.xml is not valid XML ({exc})") \
            from exc
    version = root.get("fmiVersion")
    if version is None:
        raise FMUModelDescriptionError(f"{p}: modelDescription.xml has no fmiVersion attribute")
    major = version.split(".")[0]
    if major not in ("2", "3"):
        raise FMUVersionError(
            f"{p}: FMI version {version} is not supported (FMI 2.0 and 3.0 are)"
        )
    import fmpy
    from fmpy.model_description import ValidationError

    try:
        md = fmpy.read_model_description(str(p), validate=validate)
    except ValidationError as exc:
        problems = "\n  ".join(exc.problems)
        raise FMUModelDescriptionError(f"{p}: invalid modelDescription.xml:\n  {problems}") \
            from exc
    except Exception as exc:
        raise FMUModelDescriptionError(f"{p}: cannot read modelDescription.xml: {exc}") from exc
    kinds = [k for k, iface in (("co-simulation", md.coSimulation),
                                ("model exchange", md.modelExchange)) if iface is not None]
    want = "co-simulation" if mode == "cs" else "model exchange"
    iface = md.coSimulation if mode == "cs" else md.modelExchange
    if iface is None:
        other = "mode='me'" if mode == "cs" else "mode='cs' with a period"
        provides = " and ".join(kinds) if kinds else "no interface usable here"
        raise FMUInterfaceError(
            f"{p}: the FMU provides {provides} only, not {want}; use {other}"
        )
    mid = iface.modelIdentifier
    want_bin = binary_path(md.fmiMajorVersion, mid)
    if want_bin not in names:
        found = sorted(n for n in names if n.startswith("binaries/") and not n.endswith("/"))
        has_src = any(n.startswith("sources/") and n.endswith(".c") for n in names)
        hint = f"; binaries in the archive: {', '.join(found)}" if found else \
            "; the archive has no binaries"
        if has_src:
            hint += " (it has C sources: fmpy.util.compile_platform_binary can build one)"
        raise FMUPlatformError(
            f"{p}: no binary for this platform: expected {want_bin}{hint}"
        )
    return FMUInfo(path=p, is_dir=is_dir, md=md, model_identifier=mid)


def extract_fmu(info: FMUInfo) -> tuple[str, bool]:
    """Extract the FMU to a new temporary folder; returns (folder, is_temporary)."""
    if info.is_dir:
        return str(info.path), False
    import fmpy

    tmp = tempfile.mkdtemp(prefix="smcosim_fmu_")
    try:
        fmpy.extract(str(info.path), unzipdir=tmp)
    except Exception as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        raise FMUArchiveError(f"{info.path}: extraction failed: {exc}") from exc
    return tmp, True


def remove_extracted(folder: str | None) -> None:
    """Delete a temporary extraction folder (ignores a folder already gone)."""
    if folder:
        shutil.rmtree(folder, ignore_errors=True)
