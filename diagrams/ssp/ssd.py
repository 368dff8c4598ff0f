"""The SSP 1.0 files of a package: ``SystemStructure.ssd`` and ``.ssv`` parameter sets, written
and read (docs/fmu.md, "SSP packages").

`SystemSpec` holds what the project writes into an SSD and reads back from any SSD: the
FMU components (name, ``resources/<file>.fmu``, their connectors with kind and unit, the
parameter values bound to them), the scalar connections, the units, and the master's hints:
the fixed step (``DefaultExperiment`` annotation ``com.opensimulationplatform``:
``osp:FixedStepAlgorithm baseStepSize``, which libcosim reads, and each component's
``osp:StepSizeHint``) and the stop time. The XML uses the SSP namespaces with their
conventional prefixes (``ssd:``, ``ssc:``, ``ssv:``), which some readers (libcosim) require.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from xml.etree import ElementTree as ET

__all__ = ["Component", "Connection", "NS", "SSPError", "SystemSpec", "parse_ssd", "ssd_xml",
           "ssv_xml"]

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
}
_OSP = "com.opensimulationplatform"
_TOOL = "smcosim diagrams.ssp"
#: SI base-unit exponents of the units the project's FMUs use (``ssc:BaseUnit``).
_BASE = {"rad": {"rad": "1"}, "rad/s": {"rad": "1", "s": "-1"},
         "rad/s2": {"rad": "1", "s": "-2"}, "m": {"m": "1"}, "m/s": {"m": "1", "s": "-1"},
         "m/s2": {"m": "1", "s": "-2"}, "N.m": {"kg": "1", "m": "2", "s": "-2"},
         "N": {"kg": "1", "m": "1", "s": "-2"}, "1": {}, "s": {"s": "1"}}

for _prefix, _uri in NS.items():
    ET.register_namespace(_prefix, _uri)


class SSPError(ValueError):
    """A malformed SSP package or SSD (the message names the file and the element)."""


@dataclass
class Component:
    """An FMU component: its name, its source in the package, its connectors
    (name -> (kind, unit)) and the parameter values bound to it (name -> value)."""

    name: str
    source: str
    connectors: dict[str, tuple[str, str]] = field(default_factory=dict)
    parameters: dict[str, float] = field(default_factory=dict)
    step_hint: float | None = None


@dataclass(frozen=True)
class Connection:
    """A scalar connection ``start_element.start_connector -> end_element.end_connector``."""

    start_element: str
    start_connector: str
    end_element: str
    end_connector: str


@dataclass
class SystemSpec:
    """What an SSD says: the system's name, components, connections and the master's hints."""

    name: str
    components: list[Component] = field(default_factory=list)
    connections: list[Connection] = field(default_factory=list)
    step: float | None = None
    stop_time: float | None = None
    description: str = ""

    def component(self, name: str) -> Component:
        for c in self.components:
            if c.name == name:
                return c
        raise SSPError(f"SSD system {self.name!r} has no component {name!r}; components: "
                       f"{[c.name for c in self.components]}")


def _q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def _osp_annotations(parent: ET.Element, build: str, attrs: dict[str, str]) -> None:
    anns = ET.SubElement(parent, _q("ssd", "Annotations"))
    ann = ET.SubElement(anns, _q("ssc", "Annotation"), {"type": _OSP})
    if build == "algorithm":
        alg = ET.SubElement(ann, _q("osp", "Algorithm"))
        ET.SubElement(alg, _q("osp", "FixedStepAlgorithm"), attrs)
    else:
        ET.SubElement(ann, _q("osp", "StepSizeHint"), attrs)


def ssd_xml(spec: SystemSpec, ssv_of: dict[str, str]) -> str:
    """``SystemStructure.ssd`` of ``spec``; ``ssv_of``: component name -> its ``.ssv`` path
    in the package (bound with ``ssd:ParameterBinding source=...``)."""
    root = ET.Element(_q("ssd", "SystemStructureDescription"),
                      {"version": "1.0", "name": spec.name, "generationTool": _TOOL})
    system = ET.SubElement(root, _q("ssd", "System"),
                           {"name": spec.name, **({"description": spec.description}
                                                  if spec.description else {})})
    elements = ET.SubElement(system, _q("ssd", "Elements"))
    for c in spec.components:
        comp = ET.SubElement(elements, _q("ssd", "Component"), {
            "name": c.name, "source": c.source, "type": "application/x-fmu-sharedlibrary"})
        if c.connectors:
            cons = ET.SubElement(comp, _q("ssd", "Connectors"))
            for name, (kind, unit) in c.connectors.items():
                con = ET.SubElement(cons, _q("ssd", "Connector"), {"name": name, "kind": kind})
                ET.SubElement(con, _q("ssc", "Real"), {"unit": unit} if unit else {})
        if c.name in ssv_of:
            binds = ET.SubElement(comp, _q("ssd", "ParameterBindings"))
            ET.SubElement(binds, _q("ssd", "ParameterBinding"), {"source": ssv_of[c.name]})
        if c.step_hint is not None:
            _osp_annotations(comp, "hint", {"value": repr(float(c.step_hint))})
    if spec.connections:
        conns = ET.SubElement(system, _q("ssd", "Connections"))
        for k in spec.connections:
            ET.SubElement(conns, _q("ssd", "Connection"), {
                "startElement": k.start_element, "startConnector": k.start_connector,
                "endElement": k.end_element, "endConnector": k.end_connector})
    units = sorted({u for c in spec.components for _, u in c.connectors.values() if u})
    if units:
        ud = ET.SubElement(root, _q("ssd", "Units"))
        for u in units:
            ET.SubElement(ET.SubElement(ud, _q("ssc", "Unit"), {"name": u}),
                          _q("ssc", "BaseUnit"), _BASE.get(u, {}))
    if spec.step is not None or spec.stop_time is not None:
        exp = ET.SubElement(root, _q("ssd", "DefaultExperiment"), {
            "startTime": "0", **({"stopTime": repr(float(spec.stop_time))}
                                 if spec.stop_time is not None else {})})
        if spec.step is not None:
            _osp_annotations(exp, "algorithm", {"baseStepSize": repr(float(spec.step))})
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode")


def ssv_xml(name: str, values: dict[str, float]) -> str:
    """An ``.ssv`` parameter set: each value a ``ssv:Real``."""
    root = ET.Element(_q("ssv", "ParameterSet"), {"version": "1.0", "name": name})
    params = ET.SubElement(root, _q("ssv", "Parameters"))
    for n, v in values.items():
        p = ET.SubElement(params, _q("ssv", "Parameter"), {"name": n})
        ET.SubElement(p, _q("ssv", "Real"), {"value": repr(float(v))})
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode")


def _float(el: ET.Element, attr: str, where: str) -> float:
    try:
        return float(el.attrib[attr])
    except (KeyError, ValueError) as exc:
        raise SSPError(f"{where}: {el.tag.rpartition('}')[2]} needs a number {attr!r}, got "
                       f"{el.attrib.get(attr)!r}") from exc


def _parse_ssv(text: bytes | str, where: str) -> dict[str, float]:
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise SSPError(f"{where}: not XML ({exc})") from exc
    values = {}
    for p in root.iterfind("ssv:Parameters/ssv:Parameter", NS):
        real = p.find("ssv:Real", NS)
        if real is None:
            raise SSPError(f"{where}: parameter {p.get('name')!r} is not a Real (the project's "
                           "FMU ports are Real)")
        values[p.attrib["name"]] = _float(real, "value", where)
    return values


def parse_ssd(text: bytes | str, read: object, where: str = "SystemStructure.ssd"
              ) -> SystemSpec:
    """The `SystemSpec` of an SSD; ``read(path) -> bytes`` reads a file of the package (the
    ``.ssv`` files a parameter binding names)."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise SSPError(f"{where}: not XML ({exc})") from exc
    if root.tag != _q("ssd", "SystemStructureDescription"):
        raise SSPError(f"{where}: the root is {root.tag!r}, not ssd:SystemStructureDescription")
    system = root.find("ssd:System", NS)
    if system is None:
        raise SSPError(f"{where}: no ssd:System")
    spec = SystemSpec(system.get("name", ""), description=system.get("description", ""))
    for el in system.iterfind("ssd:Elements/*", NS):
        if el.tag != _q("ssd", "Component"):
            raise SSPError(f"{where}: element {el.get('name')!r} is a "
                           f"{el.tag.rpartition('}')[2]}; only FMU components are read")
        comp = Component(el.attrib["name"], el.attrib["source"])
        for con in el.iterfind("ssd:Connectors/ssd:Connector", NS):
            real = con.find("ssc:Real", NS)
            comp.connectors[con.attrib["name"]] = (con.attrib["kind"],
                                                   "" if real is None else real.get("unit", ""))
        for b in el.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", NS):
            if b.find("ssd:ParameterMapping", NS) is not None or b.get("prefix"):
                raise SSPError(f"{where}: component {comp.name!r}: parameter mappings and "
                               "prefixes are not read; bind the FMU's parameters by name")
            if b.get("source"):
                comp.parameters.update(_parse_ssv(read(b.attrib["source"]), b.attrib["source"]))
            for inline in b.iterfind("ssd:ParameterValues/ssv:ParameterSet", NS):
                comp.parameters.update(_parse_ssv(ET.tostring(inline), where))
        hint = el.find(f"ssd:Annotations/ssc:Annotation[@type='{_OSP}']/osp:StepSizeHint", NS)
        if hint is not None:
            comp.step_hint = _float(hint, "value", where)
        spec.components.append(comp)
    for c in system.iterfind("ssd:Connections/ssd:Connection", NS):
        spec.connections.append(Connection(c.attrib["startElement"], c.attrib["startConnector"],
                                           c.attrib["endElement"], c.attrib["endConnector"]))
    exp = root.find("ssd:DefaultExperiment", NS)
    if exp is not None:
        if exp.get("stopTime") is not None:
            spec.stop_time = _float(exp, "stopTime", where)
        fixed = exp.find(f"ssd:Annotations/ssc:Annotation[@type='{_OSP}']/osp:Algorithm/"
                         "osp:FixedStepAlgorithm", NS)
        if fixed is not None:
            spec.step = _float(fixed, "baseStepSize", where)
    return spec
