"""`FMUBlockBase`: what both kinds of FMU block share (reading the FMU, ports, settings,
lifecycle); the blocks are `fmus.cosim.FMUCoSimulationBlock` and
`fmus.modelex.FMUModelExchangeBlock`, made by the factory `fmus.block.FMUBlock`."""

from __future__ import annotations

import warnings
import weakref
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from blocks.core import Block, Input, Output

from .archive import extract_fmu, inspect_fmu, remove_extracted
from .errors import FMUCausalityError, FMUError, FMUValueError
from .instance import FMUInstance
from .ports import PortIO, check_port_type
from .settings import resolve_settings, structural_sizes
from .variables import PortBinding, bindings

__all__ = ["FMUBlockBase"]


def _port_doc(b: PortBinding) -> tuple[str, str]:
    names = [v.name for v in b.variables]
    doc = ", ".join(names) if len(names) <= 4 else f"{names[0]} ... {names[-1]}"
    units = {getattr(v, "unit", None) or (v.declaredType.unit if v.declaredType else None)
             for v in b.variables}
    unit = units.pop() if len(units) == 1 else ""
    return f"FMU variables {doc}", unit or ""


class FMUBlockBase(Block):
    """What both kinds of FMU block share: reading the FMU, ports, settings, lifecycle.

    Made by `FMUBlock`; the parameters are documented there.
    """

    mode: str = ""

    def __init__(self, path: str | Path, inputs: Any = None, outputs: Any = None, *,
                 period: Any = None, parameters: Mapping[str, Any] | None = None,
                 start: Mapping[str, Any] | None = None,
                 feedthrough: bool | Mapping[str, bool] | None = None, validate: bool = True,
                 debug_logging: bool = False, start_time: float = 0.0) -> None:
        self._ctor = dict(path=path, inputs=inputs, outputs=outputs, period=period,
                          parameters=parameters, start=start, feedthrough=feedthrough,
                          validate=validate, debug_logging=debug_logging,
                          start_time=start_time)
        self._inst: FMUInstance | None = None
        self._dir: str | None = None
        self._dir_cleanup: Any = None
        p = Path(path)
        where = str(p)
        self._check_timing(where, period)
        super().__init__(period=period)
        self.fmu_path = where
        self.start_time = float(start_time)
        self._debug = bool(debug_logging)
        info = self._info = inspect_fmu(p, self.mode, validate=validate)
        md = self._md = info.md
        self.fmi_version = md.fmiVersion
        self.model_name = md.modelName or ""
        self._label = f"FMU {p.name}"
        iface = md.coSimulation if self.mode == "cs" else md.modelExchange
        self.can_get_and_set_fmu_state = bool(getattr(iface, "canGetAndSetFMUstate", False))
        self.can_serialize_fmu_state = bool(getattr(iface, "canSerializeFMUstate", False))
        by_name = self._by_name = {v.name: v for v in md.modelVariables}
        self._sizes = structural_sizes(md, parameters, by_name, where)
        self._in_bind = self._bind(inputs, "input", where)
        self._out_bind = self._bind(outputs, "output", where)
        self._check_ports(where)
        items = resolve_settings(parameters, "parameter", by_name, where, self._sizes)
        self._struct_items = [it for it in items if it[0].causality == "structuralParameter"]
        self._set_items = [it for it in items if it[0].causality != "structuralParameter"] + \
            resolve_settings(start, "start value", by_name, where, self._sizes)
        self._in_io = self._io(self._in_bind, where)
        self._n_in = self._in_io.n
        self._u = np.zeros(self._n_in)
        self._in_slices = _slices(self._in_bind)
        self._mode_setup(where, feedthrough)
        self._u = self._input_target().view  # inputs gathered where the FMU call reads them
        ins = [Input(b.size, doc=_port_doc(b)[0], unit=_port_doc(b)[1], name=b.name)
               for b in self._in_bind]
        outs = [Output(b.size, feedthrough=bool(f), doc=_port_doc(b)[0], unit=_port_doc(b)[1],
                       name=b.name)
                for b, f in zip(self._out_bind, self._feedthrough_flags(), strict=True)]
        self.inputs = tuple(ins)
        self.outputs = tuple(outs)

    # -- construction helpers -----------------------------------------------------------------
    def _check_timing(self, where: str, period: Any) -> None:
        """Mode-specific checks of ``period`` (subclasses)."""

    def _bind(self, spec: Any, kind: str, where: str) -> list[PortBinding]:
        """Port bindings; by default every numeric variable of causality ``kind``."""
        md = self._md
        default = [v for v in md.modelVariables if v.causality == kind]
        skipped = [v.name for v in default if v.type in ("String", "Binary", "Clock")]
        if spec is None and skipped:
            warnings.warn(f"{self.fmu_path}: {kind}s {skipped} are strings, binaries or "
                          "clocks, which cannot be ports; left out of the default ports",
                          stacklevel=4)
        default = [v for v in default if v.name not in skipped]
        return bindings(spec, self._by_name, default, f"{where}: {kind}s", self._sizes)

    def _check_ports(self, where: str) -> None:
        seen: dict[str, str] = {}
        for kind, binds, ok in (("input", self._in_bind, ("input",)),
                                ("output", self._out_bind, ("output", "local"))):
            for b in binds:
                for v in b.variables:
                    if v.causality not in ok:
                        need = "'input'" if kind == "input" else "'output' (or 'local')"
                        raise FMUCausalityError(
                            f"{where}: {kind} port {b.name!r} is bound to {v.name!r}, which has "
                            f"causality {v.causality!r}; an {kind} port needs FMU variables "
                            f"of causality {need}"
                        )
                    if kind == "input":
                        if v.name in seen:
                            raise FMUValueError(
                                f"{where}: FMU input {v.name!r} is bound to two input ports "
                                f"({seen[v.name]!r} and {b.name!r})"
                            )
                        seen[v.name] = b.name
                    check_port_type(v, kind, b.name, where)

    def _io(self, binds: list[PortBinding], where: str, keep: Any = None) -> PortIO:
        """A `PortIO` over the bound variables (those ``keep(var)`` accepts)."""
        from .variables import variable_size

        items, k = [], 0
        for b in binds:
            for v in b.variables:
                s = variable_size(v, where, self._sizes)
                if keep is None or keep(v):
                    items.append((b.name, v, s, k))
                k += s
        return PortIO(items, k, f"{self.name} ({self._label})" if self.name != type(self).__name__
                      else where)

    def _mode_setup(self, where: str, feedthrough: Any) -> None:
        """Mode-specific checks and buffers (subclasses)."""

    def _input_target(self) -> PortIO:
        """The `PortIO` whose buffer the inputs are gathered into."""
        return self._in_io

    def _feedthrough_flags(self) -> list[bool]:
        return [False] * len(self._out_bind)

    # -- lifecycle ----------------------------------------------------------------------------
    def _new_instance(self, label: str) -> FMUInstance:  # pragma: no cover - abstract
        raise NotImplementedError

    def _start_instance(self) -> FMUInstance:
        if self._inst is not None:  # a reset without finalize: start afresh
            self._inst.close()
            self._inst = None
        if self._dir is None:
            self._dir, is_tmp = extract_fmu(self._info)
            if is_tmp:
                self._dir_cleanup = weakref.finalize(self, remove_extracted, self._dir)
        label = f"{self.name} ({self._label})" if self.name != type(self).__name__ \
            else self._label
        inst = self._inst = self._new_instance(label)
        inst.set_structural(self._struct_items)
        inst.set_values(self._set_items, "value")
        return inst

    def initial_state(self) -> np.ndarray:
        """Instantiate and initialise the FMU; return the block's initial state."""
        try:
            return self._initial_state(self._start_instance())
        except BaseException:
            self.close()
            raise

    def _initial_state(self, inst: FMUInstance) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def finalize(self, x: Any = None) -> None:
        """Terminate and free the FMU instance; delete the temporary extraction folder."""
        self.close()

    def close(self) -> None:
        """Free the FMU instance (if any) and the extraction folder; safe to call twice."""
        inst, self._inst = self._inst, None
        try:
            if inst is not None:
                inst.close()
        finally:
            if self._dir_cleanup is not None:
                self._dir_cleanup()
                self._dir_cleanup = None
            self._dir = None

    def __enter__(self) -> FMUBlockBase:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def __deepcopy__(self, memo: dict) -> FMUBlockBase:
        new = type(self)(**self._ctor)
        new.name = self.name
        return new

    #: the block's own attributes a run depends on, saved in a snapshot (subclasses)
    _run_attributes: tuple[str, ...] = ()

    @property
    def snapshot_unsupported(self) -> str | None:
        """Why the FMU's state cannot be saved in a snapshot (None when it can)."""
        if self.can_get_and_set_fmu_state and self.can_serialize_fmu_state:
            return None
        return (f"{self.name} ({self._label}): the FMU cannot save its state (its model "
                "description does not declare canGetAndSetFMUstate and canSerializeFMUstate)")

    def snapshot_state(self) -> dict[str, Any]:
        """The FMU's state (``fmi2GetFMUstate`` + ``fmi2SerializeFMUstate``) and the block's
        own run attributes, for a snapshot (`diagrams.snapshot`).

        Raises
        ------
        FMUError
            The FMU cannot save its state (its model description does not declare
            ``canGetAndSetFMUstate`` and ``canSerializeFMUstate``), or it is not running.
        """
        if self.snapshot_unsupported is not None:
            raise FMUError(self.snapshot_unsupported)
        inst = self._need()
        return {"fmu": inst.save_state(inst.time), "time": inst.time,
                "event_mode": getattr(inst, "in_event_mode", None),
                "own": {a: getattr(self, a) for a in self._run_attributes}}

    def restore_snapshot_state(self, saved: dict[str, Any]) -> None:
        """Set the FMU's state and the block's run attributes from `snapshot_state`."""
        inst = self._need()
        inst.load_state(saved["fmu"], saved["time"])
        inst.time = saved["time"]
        if saved["event_mode"] is not None:
            inst.in_event_mode = saved["event_mode"]  # type: ignore[attr-defined]
        for a, v in saved["own"].items():
            setattr(self, a, v)

    @property
    def running(self) -> bool:
        """True while an FMU instance is live (between initial_state and finalize)."""
        return self._inst is not None

    def unconnected_input(self, port: str) -> np.ndarray | None:
        """The start values of input ``port``'s variables (``start=`` overrides first): what
        an FMI master feeds an unconnected input (`diagrams.wiring`); None if one has none."""
        given = {id(v): vals for v, vals in self._set_items}
        b = next(b for b in self._in_bind if b.name == port)
        out: list[float] = []
        for v in b.variables:
            vals = given.get(id(v))
            if vals is None:
                if v.start is None:
                    return None
                words = str(v.start).split()
                vals = [{"true": 1.0, "false": 0.0}.get(w, None) for w in words]
                vals = [float(w) if x is None else x for w, x in zip(words, vals, strict=True)]
            out += [float(x) for x in vals]
        return np.array(out * (b.size // len(out)) if len(out) < b.size else out)

    def variable_ports(self, kind: str) -> dict[str, tuple[str, int]]:
        """FMU variable name -> (port, element index) of every ``kind`` ("input" or
        "output") port's variables (how an SSP's scalar connections reach the ports)."""
        binds = {"input": self._in_bind, "output": self._out_bind}[kind]
        return {v.name: (b.name, i) for b in binds for i, v in enumerate(b.variables)}

    @property
    def log(self) -> list[str]:
        """The live instance's log messages (empty when none)."""
        return list(self._inst.log) if self._inst is not None else []

    def _need(self) -> FMUInstance:
        inst = self._inst
        if inst is None:
            raise FMUError(
                f"{self.name} ({self._label}): the FMU is not instantiated; initial_state() "
                "starts it (the simulator calls it at the start of a run)"
            )
        return inst

    def _gather(self, u: Any) -> np.ndarray:
        """The input ports as one float vector (the block's own buffer)."""
        buf = self._u
        for sl, ui in zip(self._in_slices, u, strict=True):
            buf[sl] = ui
        return buf

    def _inputs_now(self) -> dict[str, np.ndarray]:
        return {b.name: self._u[sl].copy() for b, sl in zip(self._in_bind, self._in_slices,
                                                             strict=True)}

    def _pack(self, parts: list[np.ndarray]) -> Any:
        return parts[0] if len(parts) == 1 else tuple(parts)


def _slices(binds: list[PortBinding]) -> list[slice]:
    out, k = [], 0
    for b in binds:
        out.append(slice(k, k + b.size))
        k += b.size
    return out
