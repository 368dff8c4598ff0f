"""Export a diagram with exposed ports as an FMI 2.0 co-simulation FMU (docs/fmu.md,
"Exporting an FMU").

`export_fmu(diagram, path, step=...)`:

1. wraps the diagram and fuses its schedule exactly as the compiled mode does
   (`diagrams.export.trace`, `diagrams.compiled.fuse`): one CasADi function per tick pattern,
   the multirate schedule kept on the diagram's base tick;
2. generates their C, the tables the wrapper needs and ``modelDescription.xml`` (inputs,
   outputs, tunable parameters; `fmus.export_md`);
3. compiles the project's FMI 2.0 co-simulation wrapper ``fmus/c/smc_fmi2_export.c`` (which
   shares its model-independent parts with the plant wrapper, ``fmus/c/smc_fmi2_shared.h``)
   with the system C compiler, zips ``binaries/linux64/<id>.so`` + ``modelDescription.xml``
   into the cache (`blocks.cache.fetch`: keyed on everything the FMU depends on, verified
   before use, written atomically), and copies it to ``path``.

Inputs are held over a communication step; the outputs at a communication point are the
diagram's at that point, computed with the inputs of the previous point (no direct
feedthrough). Command line: ``smcosim export-fmu`` (`main_export_fmu`).
"""

from __future__ import annotations

import argparse
import importlib
import os
import shutil
import sys
import tempfile
import uuid
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from blocks.cache import fetch, key_of
from blocks.compiled import cache_dir
from fmus.build import (
    EXPORT_SOURCE,
    FMU_CFLAGS,
    SHARED_SOURCES,
    compile_library,
    compiler_path,
    fmpy_include_dir,
    fmu_path,
    wrapper_text,
    write_fmu_archive,
)
from fmus.errors import FMUBuildError, FMUExportError
from fmus.export_md import export_model_description, export_tables

from ..diagram import Diagram
from .trace import Traced, base_of, trace_export, variable_names
from .units import scalar_units

__all__ = ["export_fmu", "main_export_fmu"]

_GUID_NAMESPACE = uuid.UUID("3b0f2c55-1f7e-4f0e-8d4c-2a9a6c1e7d21")


def _names(tr: Traced) -> dict[str, list[str]]:
    return {"y": [v for n, s in tr.outputs.items() for v in variable_names(n, s)],
            "u": [v for n, s in tr.inputs.items() for v in variable_names(n, s)],
            "p": [v for n, s in tr.parameters.items() for v in variable_names(n, s)]}


def _ticks_c_source(tr: Traced) -> str:
    """The C CasADi generates for the tick functions (``smc_tick<p>``)."""
    with tempfile.TemporaryDirectory(prefix="smcosim_export_c_") as tmp:
        cg = ca.CodeGenerator("smc_ticks.c", {"with_header": False})
        for fn in tr.functions:
            cg.add(fn)
        cg.generate(tmp + os.sep)
        return (Path(tmp) / "smc_ticks.c").read_text()


class _Sources:
    """Everything the FMU is built from, its GUID and its cache key."""

    def __init__(self, tr: Traced, model_identifier: str, description: str, step: float,
                 cc: str | None, feedthrough: bool = False,
                 status: Mapping[str, Mapping[int, str]] | None = None,
                 units: Mapping[str, list[str]] | None = None) -> None:
        self.names = _names(tr)
        self.ticks_c = _ticks_c_source(tr)
        self.compiler = compiler_path(cc)
        self.inc = fmpy_include_dir()
        self.model_identifier = model_identifier
        p_start = [float(v) for v in tr.parameter_start]
        fingerprint = key_of(self.ticks_c, repr(self.names), repr(tr.input_start.tolist()),
                             repr(p_start),
                             repr(tr.s0.tolist()), repr(tr.pattern_of_tick),
                             repr(tr.input_offsets), str(tr.base), model_identifier,
                             wrapper_text(EXPORT_SOURCE), str(feedthrough),
                             repr(sorted((n, sorted(c.items()))
                                         for n, c in (status or {}).items())),
                             length=40)
        self.guid = "{" + str(uuid.uuid5(_GUID_NAMESPACE, fingerprint)) + "}"
        self.tables = export_tables(tr, self.guid, self.names, p_start, feedthrough, status)
        self.xml = export_model_description(
            model_identifier, self.guid, self.names, tr.input_start, p_start, step=step,
            base=float(tr.base), description=description, feedthrough=feedthrough,
            units=units)
        from fmus.plant import compiler_identity

        cc_path, cc_version = compiler_identity(self.compiler)
        self.key = key_of(self.ticks_c, self.tables, self.xml, wrapper_text(EXPORT_SOURCE),
                          (self.inc / "fmi2Functions.h").read_bytes(), ca.__version__,
                          cc_path, cc_version, " ".join(FMU_CFLAGS))
        self.meta = {"model_identifier": model_identifier, "casadi": ca.__version__,
                     "cc": cc_path, "cflags": " ".join(FMU_CFLAGS)}

    def write(self, bdir: Path) -> Path:
        """The C sources and headers in ``bdir``; returns the compiled library."""
        (bdir / "smc_ticks.c").write_text(self.ticks_c)
        (bdir / "smc_export_model.h").write_text(self.tables)
        for src in (EXPORT_SOURCE, *SHARED_SOURCES):
            shutil.copy(src, bdir / src.name)
        lib = bdir / f"{self.model_identifier}.so"
        compile_library(self.compiler, self.inc, bdir, EXPORT_SOURCE.name, lib)
        return lib

    def build_into(self, part: Path, keep: Path | None = None) -> None:
        """Build the FMU into the file ``part`` (the cache's builder)."""
        with tempfile.TemporaryDirectory(prefix="smcosim_export_") as tmp:
            bdir = Path(tmp)
            lib = self.write(bdir)
            write_fmu_archive(part, self.xml, lib, self.model_identifier)
            if keep is not None:
                keep.mkdir(parents=True, exist_ok=True)
                for f in bdir.iterdir():
                    shutil.copy(f, keep / f.name)
                (keep / "modelDescription.xml").write_text(self.xml)


def export_fmu(diagram: Diagram, path: str | os.PathLike, *, step: Any, dt: Any = None,
               input_start: dict[str, Any] | None = None, tunable: Sequence[str] = (),
               model_identifier: str | None = None,
               description: str = "", cc: str | None = None,
               keep_build_dir: str | os.PathLike | None = None,
               feedthrough: bool = False,
               status: Mapping[str, Mapping[int, str]] | None = None,
               units: Mapping[str, str | Sequence[str]] | None = None) -> Path:
    """Export ``diagram`` (its exposed inputs and outputs) as an FMI 2.0 co-simulation FMU.

    Parameters
    ----------
    diagram : Diagram
        Every block must have a symbolic form (as for `diagrams.compiled.CompiledSimulator`);
        at least one exposed output.
    path : path
        The ``.fmu`` file to write, or an existing folder (``<model_identifier>.fmu`` in it).
    step : period
        The communication step (the DefaultExperiment's stepSize), a whole multiple of the
        diagram's base tick; ``doStep`` accepts any whole multiple.
    dt : period, optional
        The base tick of a diagram without discrete blocks (default: ``step``).
    input_start : dict, optional
        Exposed input name -> start value (scalar or one per element; default 0): the input
        before the master sets it, and what blocks whose initial state derives from their
        first inputs (`blocks.core.Block.symbolic_state_at`) start from.
    tunable : sequence of str
        ``"<block path>.<attribute>"`` names in ``diagram`` of attributes its blocks declare
        tunable (`blocks.core.Block.tunable`, e.g. ``"pca.law.amplitude"``): FMU parameters of
        variability ``tunable`` (``pca.law.amplitude``, or ``name[i]`` for an array), their
        start values the attributes' values now; a master may set them between steps.
    model_identifier : str, optional
        A C identifier; default ``"smcosim_<diagram name>"``.
    description, cc, keep_build_dir
        The model description's text, the C compiler, and a folder that gets the generated
        C and the library.
    feedthrough : bool
        False (default): the outputs at a communication point come from earlier inputs (no
        direct feedthrough; a Jacobi master runs the diagram with its inputs one base tick
        late). True: they are the outputs of the tick at that point computed with the inputs
        set there (``ModelStructure`` lists every input as a dependency), so a master that
        sets the inputs before reading the outputs (`fmus.FMUBlock` with
        ``feedthrough=True``) runs the diagram exactly (docs/compiled.md).
    status : mapping, optional
        Exposed scalar output name -> {code: meaning}: status outputs (codes 0, 1, ...; 0 is
        "nothing to report"), e.g. those of `diagrams.export.status.add_bound_status`. Each
        change of a code to a non-zero value at a communication point is logged through the
        FMI logger as a warning (category ``logStatusWarning``) naming the output, the time
        and the meaning; the step goes on.
    units : mapping, optional
        Exposed port name -> its unit (``"rad/s"``), or one per scalar: for the ports whose
        inner port declares none (`diagrams.export.units`; declared units are read from the
        port declarations). Each variable of ``modelDescription.xml`` gets its unit.

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    FMUExportError
        No exposed output; a step that is not a whole multiple of the base tick (naming
        both); a bad start value (naming the input); a status output that is not an exposed
        scalar output, or codes that are not whole numbers >= 0.
    blocks.core.NotTraceableError
        A block without a symbolic form (named).
    FMUBuildError
        Not 64-bit Linux, no C compiler, or the compilation failed (its output included).
    """
    if not (sys.platform.startswith("linux") and sys.maxsize > 2**32):
        raise FMUBuildError(f"exporting FMUs is supported on 64-bit Linux only, not on "
                            f"{sys.platform}")
    if not isinstance(diagram, Diagram):
        raise FMUExportError(f"export_fmu: expected a Diagram, got {type(diagram).__name__}")
    mid = model_identifier or f"smcosim_{diagram.name}"
    if not (mid.isidentifier() and mid.isascii()):
        raise FMUExportError(f"export_fmu: model_identifier {mid!r} must be a C identifier")
    tr = trace_export(diagram, step, dt, input_start, tuple(tunable))
    status = _checked_status(tr, status, diagram.name)
    src = _Sources(tr, mid, description or f"smcosim diagram {diagram.name!r}",
                   float(tr.base * tr.step_ticks), cc, bool(feedthrough), status,
                   _units(diagram, tr, units))
    keep = Path(keep_build_dir) if keep_build_dir is not None else None
    cached = fetch(cache_dir() / f"export_{mid}_{src.key}.fmu",
                   lambda part: src.build_into(part, keep), src.meta,
                   what=f"exported FMU of {diagram.name!r}")
    if keep is not None and not (keep / EXPORT_SOURCE.name).exists():
        with tempfile.TemporaryDirectory() as tmp:  # cached: build the sources once more
            src.build_into(Path(tmp) / "unused.fmu", keep)
    return _copy_out(cached, path, mid)


def _checked_status(tr: Traced, status: Mapping[str, Mapping[int, str]] | None,
                    name: str) -> dict[str, dict[int, str]]:
    """``status`` checked against the traced outputs (see `export_fmu`)."""
    out = {}
    for port, codes in dict(status or {}).items():
        if tr.outputs.get(port) not in ((), (1,)):
            raise FMUExportError(f"export_fmu({name!r}): status output {port!r} is not an "
                                 f"exposed scalar output; outputs: {list(tr.outputs)}")
        codes = dict(codes)
        if not all(isinstance(c, int) and not isinstance(c, bool) and c >= 0 for c in codes):
            raise FMUExportError(f"export_fmu({name!r}): the codes of status output {port!r} "
                                 f"must be whole numbers >= 0, got {sorted(codes, key=str)}")
        out[port] = {c: str(t) for c, t in codes.items()}
    return out


def _units(diagram: Diagram, tr: Traced, units: Mapping[str, Any] | None
           ) -> dict[str, list[str]]:
    """One FMI unit per output and input scalar (`diagrams.export.units.scalar_units`)."""
    unknown = sorted(set(units or {}) - set(tr.outputs) - set(tr.inputs))
    if unknown:
        raise FMUExportError(f"export_fmu({diagram.name!r}): units names {unknown}, which are "
                             f"not exposed ports; ports: {list(tr.outputs) + list(tr.inputs)}")
    size = {n: int(np.prod(s)) if s else 1 for n, s in {**tr.outputs, **tr.inputs}.items()}
    return {"y": scalar_units(diagram, "output", {n: size[n] for n in tr.outputs}, units),
            "u": scalar_units(diagram, "input", {n: size[n] for n in tr.inputs}, units)}


def _copy_out(cached: Path, path: str | os.PathLike, mid: str) -> Path:
    """Copy the cached FMU to ``path`` (a file, or a folder) by an atomic rename."""
    out = fmu_path(path, mid)
    fd, tmp = tempfile.mkstemp(dir=out.parent, prefix=f".{out.name}.", suffix=".part")
    os.close(fd)
    try:
        shutil.copyfile(cached, tmp)
        os.replace(tmp, out)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise FMUExportError(f"export_fmu: cannot write {str(out)!r}: "
                             f"{exc.strerror or exc}") from exc
    return out


def _load_diagram(spec: str) -> tuple[Diagram, dict[str, Any], tuple[str, ...], dict, dict]:
    """``module:attribute`` -> (Diagram, input start values, tunable names, status outputs,
    units); the attribute is a Diagram, or a callable returning a Diagram, ``(Diagram,
    input_start)``, ``(Diagram, input_start, tunable)``, ``(..., tunable, status)`` or
    ``(..., status, units)`` (e.g. a `diagrams.fig1.export.ControllerExport`)."""
    mod_name, _, attr = spec.partition(":")
    if not attr:
        raise FMUExportError(f"--diagram {spec!r}: expected MODULE:ATTRIBUTE "
                             "(e.g. diagrams.cases.section7.export:controller)")
    try:
        obj = getattr(importlib.import_module(mod_name), attr)
    except (ImportError, AttributeError) as exc:
        raise FMUExportError(f"--diagram {spec!r}: {exc}") from exc
    got = obj() if callable(obj) and not isinstance(obj, Diagram) else obj
    d, start, tunable, status, units = ((*got, {}, (), {}, {})[:5] if isinstance(got, tuple)
                                        else (got, {}, (), {}, {}))
    if not isinstance(d, Diagram):
        raise FMUExportError(f"--diagram {spec!r} gave {type(d).__name__}, not a Diagram")
    return d, dict(start), tuple(tunable), dict(status), dict(units)


def main_export_fmu(argv: Sequence[str] | None, default_diagram: str) -> int:
    """Command line ``smcosim export-fmu --out PATH [--diagram MODULE:ATTR] [--step S]``.

    Returns
    -------
    int
        Exit status: 0 written, 2 refused (bad arguments, a diagram that does not export).
    """
    p = argparse.ArgumentParser(
        prog="smcosim export-fmu",
        description="Export a diagram with exposed inputs and outputs as an FMI 2.0 "
                    "co-simulation FMU (generated C, compiled with the system C compiler).")
    p.add_argument("--out", required=True, help="the .fmu file to write (or a folder)")
    p.add_argument("--diagram", default=default_diagram,
                   help=f"MODULE:ATTRIBUTE giving the diagram (default {default_diagram})")
    p.add_argument("--step", default=None,
                   help="communication step in s (default: the diagram's base tick)")
    p.add_argument("--tunable", action="append", default=None, metavar="BLOCK.ATTR",
                   help="expose this block attribute as a tunable FMU parameter (repeatable; "
                        "default: what the --diagram callable names)")
    p.add_argument("--model-identifier", default=None)
    p.add_argument("--cc", default=None, help="C compiler (default $CC, gcc, cc)")
    p.add_argument("--keep-build-dir", default=None, help="copy the generated C there")
    p.add_argument("--dt", default=None,
                   help="base tick in s of a diagram with no discrete block (default: --step)")
    p.add_argument("--feedthrough", action="store_true",
                   help="outputs at a communication point computed from the inputs set there "
                        "(export_fmu(feedthrough=True))")
    args = p.parse_args(argv)
    d, start, tunable, status, units = _load_diagram(args.diagram)
    step = args.step if args.step is not None else base_of(d, args.dt)
    out = export_fmu(d, args.out, step=step, dt=args.dt, input_start=start,
                     tunable=tunable if args.tunable is None else args.tunable,
                     model_identifier=args.model_identifier, cc=args.cc,
                     keep_build_dir=args.keep_build_dir, feedthrough=args.feedthrough,
                     status=status, units=units)
    sys.stdout.write(f"wrote {out}\n")
    return 0

