"""Build a robot-plant FMU (FMI 2.0, model exchange + co-simulation) from a CasADi model.

The plant is the robot's forward dynamics ``q̈ = fd(q, q̇, τ)`` (the "robot" box of Fig. 1 of
the paper: the joint torques τ from the joint controllers drive the rigid-body dynamics, whose
state q, q̇ the sensor samples every T_R). The build, run on the user's machine:

1. CasADi generates the C code of the Function ``fd(q, qd, tau) -> qdd`` (no Jacobian, so it
   compiles in about a second);
2. a small header (`SMC_N`, the GUID, the start values) is written beside it;
3. the project-owned FMI 2.0 wrapper ``fmus/c/smc_fmi2_plant.c`` (model exchange, and
   co-simulation with fixed internal RK4 sub-steps) is compiled with the system C compiler
   (``-O2 -fPIC -shared``) against the FMI 2.0 headers that fmpy ships, into
   ``<modelIdentifier>.so``;
4. ``modelDescription.xml`` is generated from the model's variables and everything is zipped
   as ``binaries/linux64/<modelIdentifier>.so`` + ``modelDescription.xml``.

The FMU's variables (structured names, i = 1..n): outputs ``q[i]``, ``qd[i]`` (the continuous
states), inputs ``tau[i]``, locals ``der(q[i])``, ``der(qd[i])``, parameters ``q0[i]``,
``qd0[i]`` (start values of the states) and the Integer parameter ``substeps`` (RK4 sub-steps
per co-simulation step).

Command line: ``smcosim build-fmu --out PATH`` (`fmus.build_command.main_build_fmu`).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import uuid
import zipfile
from collections.abc import Sequence
from pathlib import Path

import casadi as ca
import numpy as np

from blocks.robot import SerialChain

from .errors import FMUBuildError
from .friction import chain_dynamics
from .plant_md import REVOLUTE_UNITS, plant_model_description

__all__ = [
    "build_chain_fmu",
    "build_plant_fmu",
    "plant_model_description",
    "fmpy_include_dir",
    "WRAPPER_SOURCE",
]

#: The project's FMI 2.0 wrapper (C source compiled into every plant FMU).
WRAPPER_SOURCE = Path(__file__).with_name("c") / "smc_fmi2_plant.c"
#: The FMI 2.0 co-simulation wrapper of an exported diagram (`diagrams.export`).
EXPORT_SOURCE = WRAPPER_SOURCE.with_name("smc_fmi2_export.c")
#: The headers every FMI 2.0 wrapper of the project includes (``fmus/c``).
SHARED_SOURCES = (WRAPPER_SOURCE.with_name("smc_fmi2_types.h"),
                  WRAPPER_SOURCE.with_name("smc_fmi2_shared.h"))


def wrapper_text(source: Path = WRAPPER_SOURCE) -> str:
    """A wrapper's C source with the shared headers it includes (what a build's fingerprint and
    cache key hash)."""
    return "".join(p.read_text() for p in (source, *SHARED_SOURCES))

#: Flags of the wrapper's compilation (part of the plant FMU's cache key).
FMU_CFLAGS = ("-O2", "-fPIC", "-shared", "-fvisibility=hidden", "-std=c99")

#: Namespace of the deterministic GUIDs (a GUID is a fingerprint of the built model).
_GUID_NAMESPACE = uuid.UUID("9c1d6f1e-6a52-4c1b-9a57-5f0e2b7d4a11")

def fmpy_include_dir() -> Path:
    """The folder of FMI headers shipped with fmpy (``fmpy/c-code``).

    Raises
    ------
    FMUBuildError
        If fmpy is not installed or ships no ``fmi2Functions.h``.
    """
    try:
        import fmpy
    except ImportError as exc:  # pragma: no cover - fmpy is a dependency
        raise FMUBuildError("fmpy is not installed; it ships the FMI headers") from exc
    inc = Path(fmpy.__file__).parent / "c-code"
    if not (inc / "fmi2Functions.h").is_file():
        raise FMUBuildError(f"no fmi2Functions.h in {inc}: this fmpy ships no FMI 2.0 headers")
    return inc


def _check_fd(fd: ca.Function, n: int | None) -> int:
    """Check ``fd``'s signature (q, qd, tau) -> qdd, all n x 1; return n."""
    if not isinstance(fd, ca.Function):
        raise TypeError(f"fd must be a casadi.Function, got {type(fd).__name__}")
    if fd.n_in() != 3 or fd.n_out() < 1:
        raise ValueError(
            f"fd {fd.name()!r} must map (q, qd, tau) -> qdd; it has {fd.n_in()} inputs and "
            f"{fd.n_out()} outputs"
        )
    sizes = [(fd.size1_in(i), fd.size2_in(i)) for i in range(3)] + [(fd.size1_out(0),
                                                                      fd.size2_out(0))]
    nn = sizes[0][0] if n is None else int(n)
    if nn < 1 or any(s != (nn, 1) for s in sizes):
        raise ValueError(
            f"fd {fd.name()!r}: q, qd, tau and qdd must all be {nn} x 1 column vectors, got "
            f"{sizes}"
        )
    return nn


def _renamed(fd: ca.Function) -> ca.Function:
    """``fd`` as a single-output Function named ``smc_fd`` (the symbol the wrapper calls)."""
    if fd.is_a("SXFunction"):
        ins = fd.sx_in()
    else:
        ins = fd.mx_in()
    out = fd.call(ins)[0]
    return ca.Function("smc_fd", ins, [out], ["q", "qd", "tau"], ["qdd"])


def _c_array(values: np.ndarray) -> str:
    return "{" + ", ".join(repr(float(v)) for v in values) + "}"


def _model_header(n: int, guid: str, q0: np.ndarray, qd0: np.ndarray, substeps: int) -> str:
    return (
        "/* generated by smcosim fmus.build: sizes, GUID and start values of this model */\n"
        "#ifndef SMC_MODEL_H\n#define SMC_MODEL_H\n"
        f"#define SMC_N {n}\n"
        f'#define SMC_GUID "{guid}"\n'
        f"#define SMC_SUBSTEPS_DEFAULT {substeps}\n"
        f"static const double smc_q0_default[SMC_N] = {_c_array(q0)};\n"
        f"static const double smc_qd0_default[SMC_N] = {_c_array(qd0)};\n"
        "#endif\n"
    )


def fd_c_source(fd: ca.Function) -> str:
    """The C that CasADi generates for ``fd`` (renamed ``smc_fd``): what the FMU compiles,
    and part of its cache key (`fmus.plant`)."""
    with tempfile.TemporaryDirectory(prefix="smcosim_fd_c_") as tmp:
        cg = ca.CodeGenerator("smc_fd.c", {"with_header": False})
        cg.add(_renamed(fd))
        cg.generate(tmp + os.sep)
        return (Path(tmp) / "smc_fd.c").read_text()


def compiler_path(cc: str | None) -> str:
    """The C compiler a build uses: ``cc``, else ``$CC``, gcc, cc."""
    cand = cc or os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")
    if not cand or not shutil.which(cand):
        raise FMUBuildError(
            f"no C compiler found (tried {cc or os.environ.get('CC') or 'gcc, cc'}); install "
            "gcc (e.g. apt-get install gcc) or pass cc=..."
        )
    return cand


def build_plant_fmu(
    out_path: str | os.PathLike,
    fd: ca.Function,
    n: int | None = None,
    *,
    model_identifier: str = "smcosim_plant",
    model_name: str | None = None,
    description: str = "",
    q0: Sequence[float] | None = None,
    qd0: Sequence[float] | None = None,
    substeps: int = 1,
    units: dict[str, str] | None = None,
    step_size: float = 0.0005,
    stop_time: float = 1.0,
    cc: str | None = None,
    keep_build_dir: str | os.PathLike | None = None,
) -> Path:
    """Build an FMI 2.0 plant FMU (model exchange + co-simulation) of ``qdd = fd(q, qd, tau)``.

    Parameters
    ----------
    out_path : path
        The ``.fmu`` file to write (parent folders are created), or an existing folder.
    fd : casadi.Function
        Forward dynamics with inputs (q, qd, tau) and first output qdd, all n x 1.
    n : int, optional
        Number of joints; read from ``fd`` when omitted (checked when given).
    model_identifier : str
        C identifier: the shared library's name and the modelIdentifier.
    q0, qd0 : sequence of float, optional
        Default start values of the states (parameters ``q0[i]``, ``qd0[i]``); zeros.
    substeps : int
        Default RK4 sub-steps per co-simulation step (parameter ``substeps``).
    units : dict, optional
        Units of ``q``, ``qd``, ``qdd``, ``tau`` (e.g. `REVOLUTE_UNITS`); none by default.
    step_size, stop_time : float
        The DefaultExperiment written in the model description.
    cc : str, optional
        C compiler; ``$CC``, then gcc, then cc.
    keep_build_dir : path, optional
        Copy the generated C, header and shared library there (for inspection).

    Returns
    -------
    Path
        The file written: ``out_path``, or ``out_path/<model_identifier>.fmu`` when
        ``out_path`` is an existing folder.

    Raises
    ------
    FMUBuildError
        Not on 64-bit Linux, no compiler, or the compilation failed (compiler output included).
    """
    if not (sys.platform.startswith("linux") and sys.maxsize > 2**32):
        raise FMUBuildError(
            f"building plant FMUs is supported on 64-bit Linux only (binaries/linux64), not on "
            f"{sys.platform}"
        )
    if not model_identifier.isidentifier() or not model_identifier.isascii():
        raise ValueError(f"model_identifier {model_identifier!r} must be a C identifier")
    nn = _check_fd(fd, n)
    substeps = int(substeps)
    if substeps < 1:
        raise ValueError(f"substeps must be >= 1, got {substeps}")
    q0a = np.zeros(nn) if q0 is None else np.asarray(q0, dtype=float).reshape(-1)
    qd0a = np.zeros(nn) if qd0 is None else np.asarray(qd0, dtype=float).reshape(-1)
    if q0a.shape != (nn,) or qd0a.shape != (nn,):
        raise ValueError(f"q0 and qd0 must have {nn} values, got {q0a.size} and {qd0a.size}")
    if not (np.all(np.isfinite(q0a)) and np.all(np.isfinite(qd0a))):
        raise ValueError("q0 and qd0 must be finite")
    inc = fmpy_include_dir()
    compiler = compiler_path(cc)
    out = fmu_path(out_path, model_identifier)

    with tempfile.TemporaryDirectory(prefix="smcosim_fmu_build_") as tmp:
        bdir = Path(tmp)
        fd_src = fd_c_source(fd)
        (bdir / "smc_fd.c").write_text(fd_src)
        wrapper = wrapper_text()
        fingerprint = hashlib.sha256()
        for part in (fd_src, wrapper, model_identifier, str(nn), repr(q0a.tolist()),
                     repr(qd0a.tolist()), str(substeps), repr(sorted((units or {}).items()))):
            fingerprint.update(part.encode())
        guid = "{" + str(uuid.uuid5(_GUID_NAMESPACE, fingerprint.hexdigest())) + "}"
        (bdir / "smc_model.h").write_text(_model_header(nn, guid, q0a, qd0a, substeps))
        shutil.copy(WRAPPER_SOURCE, bdir / WRAPPER_SOURCE.name)
        lib = bdir / f"{model_identifier}.so"
        for src in SHARED_SOURCES:
            shutil.copy(src, bdir / src.name)
        compile_library(compiler, inc, bdir, WRAPPER_SOURCE.name, lib)
        xml = plant_model_description(
            nn, guid, model_identifier, model_name=model_name, description=description,
            q0=q0a, qd0=qd0a, substeps=substeps, units=units, step_size=step_size,
            stop_time=stop_time,
        )
        tmp_fmu = bdir / "out.fmu"
        write_fmu_archive(tmp_fmu, xml, lib, model_identifier)
        if keep_build_dir is not None:
            keep = Path(keep_build_dir)
            keep.mkdir(parents=True, exist_ok=True)
            for f in bdir.iterdir():
                if f.name != "out.fmu":
                    shutil.copy(f, keep / f.name)
            (keep / "modelDescription.xml").write_text(xml)
        shutil.move(str(tmp_fmu), out)
    return out


#: The time stamped on every entry of an FMU the project writes (zip's earliest), so that
#: building the same model twice gives the same bytes.
ZIP_TIME = (1980, 1, 1, 0, 0, 0)


def write_fmu_archive(path: Path, xml: str, lib: Path, model_identifier: str) -> None:
    """Write the FMU archive ``path``: ``modelDescription.xml`` and the linux64 binary
    ``lib``, deflated, with fixed entry times (`ZIP_TIME`)."""
    with zipfile.ZipFile(path, "w") as zf:
        for name, data in (("modelDescription.xml", xml.encode()),
                           (f"binaries/linux64/{model_identifier}.so", lib.read_bytes())):
            info = zipfile.ZipInfo(name, date_time=ZIP_TIME)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            zf.writestr(info, data)


def compile_library(compiler: str, inc: Path, bdir: Path, source: str, lib: Path) -> None:
    """Compile the wrapper ``bdir/source`` (and what it includes from ``bdir``) into ``lib``.

    Raises
    ------
    FMUBuildError
        With the command and the compiler's output, when it fails.
    """
    cmd = [compiler, *FMU_CFLAGS, f"-I{inc}", f"-I{bdir}", str(bdir / source), "-o", str(lib),
           "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0 or not lib.is_file():
        raise FMUBuildError(f"compiling {lib.name} failed ({' '.join(cmd)}):\n"
                            f"{proc.stdout}{proc.stderr}")


def fmu_path(out_path: str | os.PathLike, model_identifier: str) -> Path:
    """The file to write: ``out_path``, or ``out_path/<model_identifier>.fmu`` for a folder."""
    if str(out_path).strip() == "":
        raise FMUBuildError("the output path is empty; give a .fmu file or a folder")
    out = Path(out_path)
    if out.is_dir():
        out = out / f"{model_identifier}.fmu"
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise FMUBuildError(f"cannot create the folder of {str(out)!r}: "
                            f"{exc.strerror or exc}") from exc
    return out


def build_chain_fmu(
    out_path: str | os.PathLike,
    chain: SerialChain,
    *,
    model_identifier: str | None = None,
    q0: Sequence[float] | None = None,
    qd0: Sequence[float] | None = None,
    substeps: int = 1,
    friction: bool | None = None,
    motor_inertia: bool | None = None,
    coulomb_smoothing: float | None = None,
    cc: str | None = None,
    keep_build_dir: str | os.PathLike | None = None,
) -> Path:
    """Build the plant FMU of a `SerialChain`'s forward dynamics (see the module docstring).

    Parameters
    ----------
    out_path : path
        The ``.fmu`` file to write, or an existing folder.
    chain : blocks.robot.SerialChain
        The robot; its ``forward_dynamics_function`` (eq (6)'s rigid-body model solved for
        q̈) is compiled into the FMU.
    model_identifier : str, optional
        Default ``"smcosim_<chain.name>"``.
    friction, motor_inertia : bool, optional
        Override the chain's dynamics flags.
    coulomb_smoothing : float, optional
        ε > 0 (rad/s): build the smooth-friction model of `fmus.friction` with this ε;
        None (default): the chain's own law (smooth with ``chain.coulomb_smoothing``, or the
        exact step if that is None).
    q0, qd0, substeps, cc, keep_build_dir
        As for `build_plant_fmu`.

    Returns
    -------
    Path
        The file written: ``out_path``, or ``out_path/<model_identifier>.fmu`` when
        ``out_path`` is an existing folder.
    """
    if not isinstance(chain, SerialChain):
        raise FMUBuildError(f"build_chain_fmu: 'chain' must be a SerialChain, got "
                            f"{type(chain).__name__}")
    fd = chain_dynamics(chain, friction, motor_inertia, coulomb_smoothing)
    revolute = not any(link.prismatic for link in chain.links)
    return build_plant_fmu(
        out_path, fd, chain.n, model_identifier=model_identifier or f"smcosim_{chain.name}",
        model_name=chain.name,
        description=f"{chain.name} rigid-body forward dynamics (smcosim CasADi model of a "
                    "standard-DH SerialChain), states q, qd, input tau",
        q0=q0, qd0=qd0, substeps=substeps, units=REVOLUTE_UNITS if revolute else None, cc=cc,
        keep_build_dir=keep_build_dir,
    )
