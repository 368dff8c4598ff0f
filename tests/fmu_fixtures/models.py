"""Hand-written test FMUs with events and typed variables, for FMI 2.0 and FMI 3.0.

Each model is one C file in ``c/`` (``ball``, ``stair``, ``stop``, ``types``, ``dinput``,
``arr3``, and ``feedthrough``, ``statespace`` with the variables of the Reference-FMUs
models of these names) over a generic FMI layer (``c/fixture_fmi2.c``,
``c/fixture_fmi3.c``, both model exchange and co-simulation, the latter with an internal RK4
and event location); the ``modelDescription.xml`` of each version is generated here from
one variable table, so the two versions describe the same model. `event_fmu(name, fmi,
dest)` builds one.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from xml.etree import ElementTree as ET

from . import CSRC, compile_fmu

__all__ = ["event_fmu", "MODELS"]


@dataclass
class Var:
    """One variable: FMI 2 type ``t2`` (Real, Integer, Boolean) and FMI 3 type ``t3``."""

    name: str
    vr: int
    t2: str
    causality: str
    variability: str = "continuous"
    initial: str | None = None
    start: str | None = None
    derivative: int | None = None  # vr of the state
    t3: str | None = None
    dims: int | None = None  # vr of the structural parameter sizing it (FMI 3)
    deps: list[int] | None = None  # vrs an output depends on (None: not given)

    @property
    def type3(self) -> str:
        return self.t3 or {"Real": "Float64", "Integer": "Int32"}.get(self.t2, self.t2)


@dataclass
class Model:
    token: str
    description: str
    variables: list[Var]
    states: list[int] = field(default_factory=list)  # vrs of the states
    indicators: list[int] = field(default_factory=list)  # FMI 3: vrs of the indicators
    fmi: tuple[str, ...] = ("2", "3")


def _par(name: str, vr: int, t: str, start: str, **kw) -> Var:
    return Var(name, vr, t, "parameter", "fixed", "exact", start, **kw)


MODELS: dict[str, Model] = {
    "ball": Model("{ball-0000-smcosim-test}", "bouncing ball", [
        Var("h", 0, "Real", "output", deps=[0]), Var("v", 1, "Real", "output", deps=[1]),
        Var("der(h)", 2, "Real", "local", derivative=0),
        Var("der(v)", 3, "Real", "local", derivative=1),
        _par("g", 4, "Real", "9.81"), _par("e", 5, "Real", "0.7"),
        _par("h0", 6, "Real", "1"), _par("v0", 7, "Real", "0"),
        Var("z", 8, "Real", "local"),
    ], states=[0, 1], indicators=[8]),
    "stair": Model("{stair-0000-smcosim-test}", "stair counter (time events)", [
        Var("counter", 0, "Integer", "output", "discrete", deps=[]),
        _par("period", 1, "Real", "1"),
    ]),
    "stop": Model("{stop-0000-smcosim-test}", "terminates at t_stop", [
        Var("x", 0, "Real", "output", deps=[0]), Var("der(x)", 1, "Real", "local", derivative=0),
        _par("t_stop", 2, "Real", "0.55"),
    ], states=[0]),
    "types": Model("{types-0000-smcosim-test}", "every scalar type", [
        Var("b_in", 0, "Boolean", "input", "discrete", start="false"),
        Var("i_in", 1, "Integer", "input", "discrete", start="0"),
        Var("f_in", 2, "Real", "input", start="0", t3="Float32"),
        Var("b_out", 3, "Boolean", "output", "discrete", deps=[0]),
        Var("i_out", 4, "Integer", "output", "discrete", deps=[1]),
        Var("f_out", 5, "Real", "output", t3="Float32", deps=[2]),
        Var("x", 6, "Real", "output", deps=[6]),
        Var("der(x)", 7, "Real", "local", derivative=6),
        Var("u8", 8, "Integer", "output", "discrete", t3="UInt8", deps=[1]),
        Var("big", 9, "Integer", "output", "discrete", t3="Int64", deps=[1]),
        _par("shift", 10, "Integer", "40"),
    ], states=[6]),
    "dinput": Model("{dinput-0000-smcosim-test}", "lag with a discrete input", [
        Var("r", 0, "Real", "input", "discrete", start="0"),
        Var("x", 1, "Real", "output", deps=[1]), Var("der(x)", 2, "Real", "local", derivative=1),
    ], states=[1]),
    "arr3": Model("{arr3-0000-smcosim-test}", "arrays sized by a structural parameter", [
        Var("n", 0, "Integer", "structuralParameter", "fixed", "exact", "3", t3="UInt64"),
        Var("u", 1, "Real", "input", start="0", dims=0),
        Var("y", 2, "Real", "output", dims=0, deps=[2]),
        Var("der(y)", 3, "Real", "local", derivative=2, dims=0),
        _par("k", 4, "Real", "2"),
    ], states=[2], fmi=("3",)),
    # the numeric variables of the Reference-FMUs Feedthrough and StateSpace models
    "feedthrough": Model("{feedthrough-0000-smcosim-test}", "outputs = inputs", [
        _par("Float64_fixed_parameter", 0, "Real", "0"),
        Var("Float64_tunable_parameter", 1, "Real", "parameter", "tunable", "exact", "0"),
        Var("Float64_continuous_input", 2, "Real", "input", start="0"),
        Var("Float64_continuous_output", 3, "Real", "output", deps=[2]),
        Var("Float64_discrete_input", 4, "Real", "input", "discrete", start="0"),
        Var("Float64_discrete_output", 5, "Real", "output", "discrete", deps=[4]),
        Var("Int32_input", 6, "Integer", "input", "discrete", start="0"),
        Var("Int32_output", 7, "Integer", "output", "discrete", deps=[6]),
        Var("Boolean_input", 8, "Boolean", "input", "discrete", start="false"),
        Var("Boolean_output", 9, "Boolean", "output", "discrete", deps=[8]),
    ]),
    "statespace": Model("{statespace-0000-smcosim-test}", "x' = A x + B u, y = C x + D u", [
        *(Var(f"u[{i + 1}]", i, "Real", "input", start=str(i + 1.0)) for i in range(3)),
        *(Var(f"y[{i + 1}]", 3 + i, "Real", "output", deps=[6 + i]) for i in range(3)),
        *(Var(f"x[{i + 1}]", 6 + i, "Real", "local", start="0", initial="exact")
          for i in range(3)),
        *(Var(f"der(x[{i + 1}])", 9 + i, "Real", "local", derivative=6 + i) for i in range(3)),
    ], states=[6, 7, 8], fmi=("2",)),
}

# FMI 2 leaves out what FMI 2 cannot say: UInt8 / Int64 are Integer there (same values)
_FMI2_SKIP = {"types": {9}}  # big = i_in * 2^40 does not fit a 32-bit Integer


def _fmi2_xml(name: str, m: Model) -> str:
    skip = _FMI2_SKIP.get(name, set())
    vs = [v for v in m.variables if v.vr not in skip]
    index = {v.vr: i + 1 for i, v in enumerate(vs)}
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": name, "guid": m.token, "description": m.description,
        "generationTool": "smcosim tests", "variableNamingConvention": "structured",
        "numberOfEventIndicators": str(len(m.indicators))})
    ET.SubElement(root, "ModelExchange", {"modelIdentifier": name,
                                          "completedIntegratorStepNotNeeded": "true"})
    ET.SubElement(root, "CoSimulation", {"modelIdentifier": name,
                                         "canHandleVariableCommunicationStepSize": "true"})
    mv = ET.SubElement(root, "ModelVariables")
    for v in vs:
        attrs = {"name": v.name, "valueReference": str(v.vr), "causality": v.causality,
                 "variability": v.variability}
        if v.causality == "structuralParameter":
            attrs["causality"] = "parameter"
        if v.initial or v.causality in ("output", "local") and v.start is None:
            attrs["initial"] = v.initial or "calculated"
        sv = ET.SubElement(mv, "ScalarVariable", attrs)
        t = {}
        if v.start is not None:
            t["start"] = v.start
        if v.derivative is not None:
            t["derivative"] = str(index[v.derivative])
        ET.SubElement(sv, v.t2, t)
    ms = ET.SubElement(root, "ModelStructure")
    outs = ET.SubElement(ms, "Outputs")
    for v in vs:
        if v.causality == "output":
            a = {"index": str(index[v.vr])}
            if v.deps is not None:
                a["dependencies"] = " ".join(str(index[d]) for d in v.deps)
            ET.SubElement(outs, "Unknown", a)
    if any(v.derivative is not None for v in vs):
        ders = ET.SubElement(ms, "Derivatives")
        for v in vs:
            if v.derivative is not None:
                ET.SubElement(ders, "Unknown", {"index": str(index[v.vr])})
    init = ET.SubElement(ms, "InitialUnknowns")
    for v in vs:
        if v.causality == "output" or v.derivative is not None:
            ET.SubElement(init, "Unknown", {"index": str(index[v.vr])})
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode")


def _fmi3_xml(name: str, m: Model) -> str:
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "3.0", "modelName": name, "instantiationToken": m.token,
        "description": m.description, "generationTool": "smcosim tests",
        "variableNamingConvention": "structured"})
    ET.SubElement(root, "ModelExchange", {"modelIdentifier": name,
                                          "needsCompletedIntegratorStep": "false"})
    ET.SubElement(root, "CoSimulation", {"modelIdentifier": name,
                                         "canHandleVariableCommunicationStepSize": "true"})
    mv = ET.SubElement(root, "ModelVariables")
    ET.SubElement(mv, "Float64", {"name": "time", "valueReference": "999",
                                  "causality": "independent", "variability": "continuous"})
    for v in m.variables:
        attrs = {"name": v.name, "valueReference": str(v.vr), "causality": v.causality,
                 "variability": v.variability}
        if v.initial or v.causality in ("output", "local") and v.start is None:
            attrs["initial"] = v.initial or "calculated"
        if v.start is not None:
            attrs["start"] = "false" if v.start == "false" else v.start
        if v.derivative is not None:
            attrs["derivative"] = str(v.derivative)
        el = ET.SubElement(mv, v.type3, attrs)
        if v.dims is not None:
            ET.SubElement(el, "Dimension", {"valueReference": str(v.dims)})
    ms = ET.SubElement(root, "ModelStructure")
    for v in m.variables:
        if v.causality == "output":
            a = {"valueReference": str(v.vr)}
            if v.deps is not None:
                a["dependencies"] = " ".join(str(d) for d in v.deps)
            ET.SubElement(ms, "Output", a)
    for v in m.variables:
        if v.derivative is not None:
            ET.SubElement(ms, "ContinuousStateDerivative", {"valueReference": str(v.vr)})
    for v in m.variables:
        if v.causality == "output" or v.derivative is not None:
            ET.SubElement(ms, "InitialUnknown", {"valueReference": str(v.vr)})
    for vr in m.indicators:
        ET.SubElement(ms, "EventIndicator", {"valueReference": str(vr)})
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode")


def event_fmu(name: str, fmi: str, dest: Path) -> Path:
    """Build model ``name`` as an FMI ``fmi`` ("2" or "3") FMU into ``dest/<name><fmi>.fmu``."""
    m = MODELS[name]
    if fmi not in m.fmi:
        raise ValueError(f"{name} exists for FMI {m.fmi} only")
    text = "\n".join((CSRC / f).read_text() for f in
                     (f"{name}.c", "fixture_fmi3.c" if fmi == "3" else "fixture_fmi2.c"))
    macro_made = re.findall(r"GETSET3\((\w+),", text)  # functions a macro defines
    text += "".join(f" fmi3Get{n}() {{ fmi3Set{n}() {{" for n in macro_made)
    xml = _fmi3_xml(name, m) if fmi == "3" else _fmi2_xml(name, m)
    dest.mkdir(parents=True, exist_ok=True)
    return compile_fmu(name, fmi, text, [CSRC / f"{name}.c"], xml, dest / f"{name}{fmi}_build",
                       dest / f"{name}{fmi}.fmu", ("-DFMI3",) if fmi == "3" else ())
