"""The ``modelDescription.xml`` of a plant FMU built by `fmus.build` (FMI 2.0).

The value-reference layout is the one the C wrapper ``fmus/c/smc_fmi2_plant.c`` implements
(see its header comment): blocks of n Reals for q, qd, tau, der(q), der(qd), q0, qd0, then the
Integer ``substeps``.
"""

from __future__ import annotations

from datetime import UTC, datetime
from xml.etree import ElementTree as ET

import numpy as np

__all__ = ["plant_model_description", "REVOLUTE_UNITS"]

_GENERATION_TOOL = "smcosim fmus.build"

#: Units of the joint variables of an all-revolute chain.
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
    "1": {},
}



def plant_model_description(
    n: int,
    guid: str,
    model_identifier: str,
    *,
    model_name: str | None,
    description: str,
    q0: np.ndarray,
    qd0: np.ndarray,
    substeps: int,
    units: dict[str, str] | None,
    step_size: float,
    stop_time: float,
) -> str:
    """The ``modelDescription.xml`` of a plant FMU built by `build_plant_fmu`.

    The value-reference layout is the one the C wrapper implements (see its header comment):
    blocks of n Reals for q, qd, tau, der(q), der(qd), q0, qd0, then the Integer substeps.
    The keyword arguments are `build_plant_fmu`'s (its defaults, its checks: ``q0`` and
    ``qd0`` are n finite values each).

    Returns
    -------
    str
        The XML document (UTF-8 declaration included).
    """
    q0, qd0 = (np.asarray(v, dtype=float).reshape(n) for v in (q0, qd0))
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
            "canSerializeFMUstate": "true",
        },
    )
    ET.SubElement(
        root,
        "CoSimulation",
        {
            "modelIdentifier": model_identifier,
            "canHandleVariableCommunicationStepSize": "true",
            "canGetAndSetFMUstate": "true",
            "canSerializeFMUstate": "true",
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
