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

Command line: ``smcosim build-fmu --out PATH`` (see `main_build_fmu`).
"""

from __future__ import annotations

import argparse
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import uuid
import zipfile
from collections.abc import Sequence
from datetime import UTC, datetime
from pathlib import Path
from xml.etree import ElementTree as ET

import casadi as ca
import numpy as np

from .errors import FMUBuildError

__all__ = [
    "build_puma_fmu",
    "build_plant_fmu",
    "main_build_fmu",
    "plant_model_description",
    "puma_forward_dynamics",
    "fmpy_include_dir",
    "WRAPPER_SOURCE",
]

#: The project's FMI 2.0 wrapper (C source compiled into every plant FMU).
WRAPPER_SOURCE = Path(__file__).with_name("c") / "smc_fmi2_plant.c"

#: Namespace of the deterministic GUIDs (a GUID is a fingerprint of the built model).
_GUID_NAMESPACE = uuid.UUID("9c1d6f1e-6a52-4c1b-9a57-5f0e2b7d4a11")

_GENERATION_TOOL = "smcosim fmus.build"

#: Units of the PUMA's joint variables (all joints revolute).
REVOLUTE_UNITS = {"q": "rad", "qd": "rad/s", "qdd": "rad/s2", "tau": "N.m"}

_BASE_UNITS = {  # SI base-unit exponents of the units used above
    "rad": {"rad": "1"},
    "rad/s": {"rad": "1", "s": "-1"},
    "rad/s2": {"rad": "1", "s": "-2"},
    "N.m": {"kg": "1", "m": "2", "s": "-2"},
    "m": {"m": "1"},
    "m/s": {"m": "1", "s": "-1"},
    "m/s2": {"m": "1", "s": "-2"},
    "N": {"kg": "1", "m": "1", "s": "-2"},
}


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


def puma_forward_dynamics(
    *, friction: bool | None = None, motor_inertia: bool | None = None
) -> ca.Function:
    """The project's PUMA-560 forward dynamics ``fd(q, qd, tau) -> qdd`` (blocks.robot).

    Parameters
    ----------
    friction, motor_inertia : bool, optional
        Override the model's defaults (viscous + Coulomb friction, motor inertia G² Jm).

    Raises
    ------
    FMUBuildError
        If ``blocks.robot.puma560`` is not available.
    """
    try:
        from blocks.robot.puma560 import puma560
    except ImportError as exc:
        raise FMUBuildError(
            "blocks.robot.puma560 is not available; pass fd=<casadi Function (q, qd, tau) -> qdd>"
        ) from exc
    return puma560().forward_dynamics_function(friction=friction, motor_inertia=motor_inertia)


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


def plant_model_description(
    n: int,
    guid: str,
    model_identifier: str,
    *,
    model_name: str | None = None,
    description: str = "",
    q0: Sequence[float] | None = None,
    qd0: Sequence[float] | None = None,
    substeps: int = 1,
    units: dict[str, str] | None = None,
    step_size: float = 0.0005,
    stop_time: float = 1.0,
) -> str:
    """The ``modelDescription.xml`` of a plant FMU built by `build_plant_fmu`.

    The value-reference layout is the one the C wrapper implements (see its header comment):
    blocks of n Reals for q, qd, tau, der(q), der(qd), q0, qd0, then the Integer substeps.

    Returns
    -------
    str
        The XML document (UTF-8 declaration included).
    """
    q0 = np.zeros(n) if q0 is None else np.asarray(q0, dtype=float).reshape(n)
    qd0 = np.zeros(n) if qd0 is None else np.asarray(qd0, dtype=float).reshape(n)
    units = dict(units or {})
    root = ET.Element(
        "fmiModelDescription",
        {
            "fmiVersion": "2.0",
            "modelName": model_name or model_identifier,
            "guid": guid,
            "description": description,
            "generationTool": _GENERATION_TOOL,
            "generationDateAndTime": datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
            "variableNamingConvention": "structured",
            "numberOfEventIndicators": "0",
        },
    )
    ET.SubElement(
        root,
        "ModelExchange",
        {
            "modelIdentifier": model_identifier,
            "completedIntegratorStepNotNeeded": "true",
            "canGetAndSetFMUstate": "true",
        },
    )
    ET.SubElement(
        root,
        "CoSimulation",
        {
            "modelIdentifier": model_identifier,
            "canHandleVariableCommunicationStepSize": "true",
            "canGetAndSetFMUstate": "true",
        },
    )
    used = sorted({u for u in units.values() if u})
    if used:
        ud = ET.SubElement(root, "UnitDefinitions")
        for u in used:
            el = ET.SubElement(ud, "Unit", {"name": u})
            ET.SubElement(el, "BaseUnit", _BASE_UNITS.get(u, {}))
    cats = ET.SubElement(root, "LogCategories")
    ET.SubElement(cats, "Category", {"name": "logStatusError", "description": "errors"})
    ET.SubElement(cats, "Category", {"name": "logAll", "description": "all messages"})
    ET.SubElement(
        root,
        "DefaultExperiment",
        {"startTime": "0", "stopTime": repr(float(stop_time)), "stepSize": repr(float(step_size))},
    )

    mv = ET.SubElement(root, "ModelVariables")
    idx = {}  # (group, i) -> 1-based index in ModelVariables

    def var(group: str, i: int, name: str, attrs: dict, real: dict, desc: str) -> None:
        vr = len(idx)
        el = ET.SubElement(
            mv, "ScalarVariable", {"name": name, "valueReference": str(vr), **attrs,
                                   "description": desc}
        )
        ET.SubElement(el, "Real", real)
        idx[(group, i)] = vr + 1

    def unit(key: str) -> dict:
        return {"unit": units[key]} if units.get(key) else {}

    for i in range(n):
        var("q", i, f"q[{i + 1}]", {"causality": "output", "variability": "continuous",
                                    "initial": "calculated"}, unit("q"),
            f"joint {i + 1} position (state)")
    for i in range(n):
        var("qd", i, f"qd[{i + 1}]", {"causality": "output", "variability": "continuous",
                                      "initial": "calculated"}, unit("qd"),
            f"joint {i + 1} velocity (state)")
    for i in range(n):
        var("tau", i, f"tau[{i + 1}]", {"causality": "input", "variability": "continuous"},
            {"start": "0", **unit("tau")}, f"joint {i + 1} torque/force")
    for i in range(n):
        var("der_q", i, f"der(q[{i + 1}])", {"causality": "local", "variability": "continuous",
                                             "initial": "calculated"},
            {"derivative": str(idx[("q", i)]), **unit("qd")}, f"d/dt q[{i + 1}]")
    for i in range(n):
        var("der_qd", i, f"der(qd[{i + 1}])", {"causality": "local",
                                               "variability": "continuous",
                                               "initial": "calculated"},
            {"derivative": str(idx[("qd", i)]), **unit("qdd")},
            f"joint {i + 1} acceleration from the forward dynamics")
    for i in range(n):
        var("q0", i, f"q0[{i + 1}]", {"causality": "parameter", "variability": "fixed",
                                      "initial": "exact"},
            {"start": repr(float(q0[i])), **unit("q")}, f"start value of q[{i + 1}]")
    for i in range(n):
        var("qd0", i, f"qd0[{i + 1}]", {"causality": "parameter", "variability": "fixed",
                                        "initial": "exact"},
            {"start": repr(float(qd0[i])), **unit("qd")}, f"start value of qd[{i + 1}]")
    sub = ET.SubElement(
        mv,
        "ScalarVariable",
        {"name": "substeps", "valueReference": str(7 * n), "causality": "parameter",
         "variability": "fixed", "initial": "exact",
         "description": "RK4 sub-steps per co-simulation step"},
    )
    ET.SubElement(sub, "Integer", {"start": str(int(substeps)), "min": "1"})

    def ids(*keys: tuple[str, int]) -> str:
        return " ".join(str(idx[k]) for k in keys)

    all_x_u = [(g, j) for g in ("q", "qd", "tau") for j in range(n)]
    ms = ET.SubElement(root, "ModelStructure")
    outs = ET.SubElement(ms, "Outputs")
    for g in ("q", "qd"):
        for i in range(n):  # an output that is a state depends on that state only
            ET.SubElement(outs, "Unknown", {"index": str(idx[(g, i)]),
                                            "dependencies": ids((g, i))})
    ders = ET.SubElement(ms, "Derivatives")
    for i in range(n):
        ET.SubElement(ders, "Unknown", {"index": str(idx[("der_q", i)]),
                                        "dependencies": ids(("qd", i))})
    for i in range(n):
        ET.SubElement(ders, "Unknown", {"index": str(idx[("der_qd", i)]),
                                        "dependencies": ids(*all_x_u)})
    init = ET.SubElement(ms, "InitialUnknowns")
    all_p_u = [(g, j) for g in ("tau", "q0", "qd0") for j in range(n)]
    for g, dep in (("q", "q0"), ("qd", "qd0"), ("der_q", "qd0")):
        for i in range(n):
            ET.SubElement(init, "Unknown", {"index": str(idx[(g, i)]),
                                            "dependencies": ids((dep, i))})
    for i in range(n):
        ET.SubElement(init, "Unknown", {"index": str(idx[("der_qd", i)]),
                                        "dependencies": ids(*sorted(all_p_u,
                                                                    key=lambda k: idx[k]))})
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode")


def _compiler(cc: str | None) -> str:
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
        The ``.fmu`` file to write (parent folders are created).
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
        ``out_path``.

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
    compiler = _compiler(cc)
    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)

    with tempfile.TemporaryDirectory(prefix="smcosim_fmu_build_") as tmp:
        bdir = Path(tmp)
        cg = ca.CodeGenerator("smc_fd.c", {"with_header": False})
        cg.add(_renamed(fd))
        cg.generate(str(bdir) + os.sep)
        fd_src = (bdir / "smc_fd.c").read_text()
        wrapper = WRAPPER_SOURCE.read_text()
        fingerprint = hashlib.sha256()
        for part in (fd_src, wrapper, model_identifier, str(nn), repr(q0a.tolist()),
                     repr(qd0a.tolist()), str(substeps), repr(sorted((units or {}).items()))):
            fingerprint.update(part.encode())
        guid = "{" + str(uuid.uuid5(_GUID_NAMESPACE, fingerprint.hexdigest())) + "}"
        (bdir / "smc_model.h").write_text(_model_header(nn, guid, q0a, qd0a, substeps))
        shutil.copy(WRAPPER_SOURCE, bdir / WRAPPER_SOURCE.name)
        lib = bdir / f"{model_identifier}.so"
        cmd = [compiler, "-O2", "-fPIC", "-shared", "-fvisibility=hidden", "-std=c99",
               f"-I{inc}", f"-I{bdir}", str(bdir / WRAPPER_SOURCE.name), "-o", str(lib), "-lm"]
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if proc.returncode != 0 or not lib.is_file():
            raise FMUBuildError(
                f"compiling {model_identifier}.so failed ({' '.join(cmd)}):\n"
                f"{proc.stdout}{proc.stderr}"
            )
        xml = plant_model_description(
            nn, guid, model_identifier, model_name=model_name, description=description,
            q0=q0a, qd0=qd0a, substeps=substeps, units=units, step_size=step_size,
            stop_time=stop_time,
        )
        tmp_fmu = bdir / "out.fmu"
        with zipfile.ZipFile(tmp_fmu, "w", compression=zipfile.ZIP_DEFLATED) as zf:
            zf.writestr("modelDescription.xml", xml)
            zf.write(lib, f"binaries/linux64/{model_identifier}.so")
        if keep_build_dir is not None:
            keep = Path(keep_build_dir)
            keep.mkdir(parents=True, exist_ok=True)
            for f in bdir.iterdir():
                if f.name != "out.fmu":
                    shutil.copy(f, keep / f.name)
            (keep / "modelDescription.xml").write_text(xml)
        shutil.move(str(tmp_fmu), out)
    return out


def build_puma_fmu(
    out_path: str | os.PathLike,
    fd: ca.Function | None = None,
    n: int | None = None,
    *,
    model_identifier: str = "smcosim_puma560",
    q0: Sequence[float] | None = None,
    qd0: Sequence[float] | None = None,
    substeps: int = 1,
    friction: bool | None = None,
    motor_inertia: bool | None = None,
    cc: str | None = None,
    keep_build_dir: str | os.PathLike | None = None,
) -> Path:
    """Build the PUMA-560 plant FMU from the project's CasADi model (see the module docstring).

    Parameters
    ----------
    out_path : path
        The ``.fmu`` file to write.
    fd : casadi.Function, optional
        Forward dynamics (q, qd, tau) -> qdd; default `puma_forward_dynamics` (blocks.robot).
    friction, motor_inertia : bool, optional
        Passed to `puma_forward_dynamics` (ignored when ``fd`` is given).
    n, model_identifier, q0, qd0, substeps, cc, keep_build_dir
        As for `build_plant_fmu`.

    Returns
    -------
    Path
        ``out_path``.
    """
    if fd is None:
        fd = puma_forward_dynamics(friction=friction, motor_inertia=motor_inertia)
    return build_plant_fmu(
        out_path, fd, n, model_identifier=model_identifier, model_name="PUMA560",
        description="PUMA-560 rigid-body forward dynamics (smcosim CasADi model; Robotics "
                    "Toolbox puma560 parameters), states q, qd, input tau",
        q0=q0, qd0=qd0, substeps=substeps, units=REVOLUTE_UNITS, cc=cc,
        keep_build_dir=keep_build_dir,
    )


def _floats(text: str) -> list[float]:
    return [float(v) for v in text.replace(",", " ").split()]


def main_build_fmu(argv: Sequence[str] | None = None) -> int:
    """Command line ``smcosim build-fmu --out PATH``: build the PUMA-560 plant FMU.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments after the command name; ``sys.argv[1:]`` when None.

    Returns
    -------
    int
        Exit status (0 on success, 1 when the build failed).
    """
    p = argparse.ArgumentParser(
        prog="smcosim build-fmu",
        description="Build the PUMA-560 plant FMU (FMI 2.0 model exchange + co-simulation) "
                    "from the project's CasADi model with the system C compiler.",
    )
    p.add_argument("--out", required=True, help="the .fmu file to write")
    p.add_argument("--model-identifier", default="smcosim_puma560")
    p.add_argument("--substeps", type=int, default=1,
                   help="default RK4 sub-steps per co-simulation step (FMU parameter)")
    p.add_argument("--q0", type=_floats, default=None, help="default q0, e.g. '0,1.57,-1.57'")
    p.add_argument("--qd0", type=_floats, default=None, help="default qd0")
    p.add_argument("--no-friction", action="store_true",
                   help="leave out viscous and Coulomb joint friction")
    p.add_argument("--no-motor-inertia", action="store_true",
                   help="leave out the motors' reflected inertia")
    p.add_argument("--cc", default=None, help="C compiler (default $CC, gcc, cc)")
    p.add_argument("--keep-build-dir", default=None,
                   help="copy the generated C sources and the shared library there")
    args = p.parse_args(argv)
    try:
        out = build_puma_fmu(
            args.out, model_identifier=args.model_identifier, q0=args.q0, qd0=args.qd0,
            substeps=args.substeps, friction=False if args.no_friction else None,
            motor_inertia=False if args.no_motor_inertia else None, cc=args.cc,
            keep_build_dir=args.keep_build_dir,
        )
    except (FMUBuildError, ValueError) as exc:
        sys.stderr.write(f"smcosim build-fmu: {exc}\n")
        return 1
    sys.stdout.write(f"wrote {out}\n")
    return 0
