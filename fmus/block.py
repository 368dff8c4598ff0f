"""`FMUBlock`: an FMU (FMI 2.0 or 3.0) as a block of the diagram.

The block replaces any block of the diagram by an FMU with the same ports, e.g. the native
robot plant (the "robot" box of Fig. 1: joint torques τ in, joint positions and speeds q, q̇
out) by an FMU exported from Modelica, Simulink or any FMI tool, or by the project's own
PUMA-560 FMU (`fmus.build`).

Two ways to run an FMU:

Co-simulation (``mode="cs"``, ``period`` required)
    A discrete block. At each firing t = kT: ``output`` returns the FMU outputs at t (no
    direct feedthrough: they were computed by the previous step), then ``update`` sets the
    inputs and calls ``doStep(t, T)`` once; the inputs are held over the step (zero-order
    hold), and the FMU integrates internally with its own solver. The block's discrete state
    is the vector of FMU outputs at the current communication point.
Model exchange (``mode="me"``)
    A continuous block whose state is the FMU's continuous-state vector, integrated by the
    simulator: ``derivative(t, x, u)`` sets time, states and inputs and returns the FMU's
    state derivatives; ``output(t, x, u)`` returns the outputs. Each output's feedthrough is
    read from ``ModelStructure/Outputs`` (an output that depends on no input, such as a
    plant's states, is not feedthrough; no dependency information means feedthrough).
    Outputs that are states are read from x without calling the FMU. FMUs with event
    indicators or time events are refused (run them as co-simulation).

The FMU is instantiated and initialised in ``initial_state()`` (so resetting a diagram
re-initialises it), and terminated and freed in ``finalize()``, which the simulator calls
when a run ends, successfully or not; the temporary extraction folder is removed then. The
block is also a context manager (``with FMUBlock(...) as b:``) and has `close`.
"""

from __future__ import annotations

import weakref
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from blocks.core import Block, Input, Output, PeriodError

from .archive import extract_fmu, inspect_fmu, remove_extracted
from .errors import (
    FMUCausalityError,
    FMUError,
    FMUInterfaceError,
    FMUUnsupportedError,
    FMUValueError,
)
from .instance import FMUInstance, ValueRefs
from .variables import PortBinding, bindings, resolve, variable_size

__all__ = ["FMUBlock", "FMUCoSimulationBlock", "FMUModelExchangeBlock"]

_REAL_TYPES = ("Real", "Float64")
_INT_TYPES = ("Integer", "Enumeration", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32",
              "Int64", "UInt64")


def _initial(var: Any) -> str | None:
    """The variable's ``initial`` attribute with the FMI default filled in."""
    if var.initial:
        return var.initial
    if var.causality in ("parameter", "structuralParameter"):
        return "exact"
    if var.causality in ("output", "local"):
        return "approx" if var.start is not None else "calculated"
    return None


def _settable_start(var: Any) -> bool:
    """Can the variable's start value be set before initialisation?"""
    if var.variability == "constant":
        return False
    return var.causality == "input" or _initial(var) in ("exact", "approx")


def _port_doc(b: PortBinding) -> tuple[str, str]:
    names = [v.name for v in b.variables]
    doc = ", ".join(names) if len(names) <= 4 else f"{names[0]} ... {names[-1]}"
    units = {getattr(v, "unit", None) or (v.declaredType.unit if v.declaredType else None)
             for v in b.variables}
    unit = units.pop() if len(units) == 1 else ""
    return f"FMU variables {doc}", unit or ""


class FMUBlock(Block):
    """An FMU (FMI 2.0 / 3.0) as a block; see the module docstring.

    ``FMUBlock(..., mode="cs")`` makes an `FMUCoSimulationBlock`, ``mode="me"`` an
    `FMUModelExchangeBlock` (both are `FMUBlock` instances).

    Parameters
    ----------
    path : str or Path
        The ``.fmu`` file (or an extracted FMU folder, used in place).
    inputs, outputs : None, str, list or dict
        Ports. ``None``: every FMU input (resp. output), grouped by array base name
        (``tau[1]..tau[6]`` -> port ``tau`` of shape 6). A dict maps port names to specs; a
        list gives specs whose port names are derived (``"tau[{i}]"`` -> ``tau``). A spec is a
        variable name, an array base name, a ``{i}`` pattern, a glob, a regex (``"re:..."`` or
        compiled) or a list of names (see `fmus.variables`). A port's shape is its number of
        scalar variables. Input ports need FMU variables of causality ``input``; output ports
        variables of causality ``output`` (or ``local``).
    mode : {"cs", "me"}
        Co-simulation (discrete, one ``doStep`` per firing) or model exchange (continuous).
    period : float, str or Fraction
        Co-simulation only (required): the communication step T in seconds.
    parameters : dict, optional
        Variable name / base name / pattern -> value (scalar, broadcast, or one value per
        matched scalar); each must be a parameter. Set before initialisation.
    start : dict, optional
        Start values of variables that have a settable start (inputs, states and other
        variables with ``initial`` exact/approx).
    feedthrough : bool or dict, optional
        Model exchange: override the feedthrough read from the model description, for every
        output port (bool) or per port name (dict).
    validate : bool
        Validate ``modelDescription.xml`` against the FMI schema when reading it.
    debug_logging : bool
        Ask the FMU to log everything (``loggingOn``); messages are kept for error reports.
    start_time : float
        Time at which the FMU is initialised (the simulation's start, 0 by default).

    Raises
    ------
    FMUError
        Its subclasses, at construction, for every problem found in the file or the arguments
        (see `fmus.errors`).
    """

    _mode: str = ""

    def __new__(cls, path: Any = None, *args: Any, mode: str = "cs", **kwargs: Any):
        if cls is FMUBlock:
            key = str(mode).lower()
            if key not in _MODES:
                raise FMUInterfaceError(
                    f"FMUBlock({str(path)!r}): mode must be 'cs' (co-simulation) or 'me' "
                    f"(model exchange), got {mode!r}"
                )
            cls = _MODES[key]
        return super().__new__(cls)

    def __init__(
        self,
        path: str | Path,
        inputs: Any = None,
        outputs: Any = None,
        mode: str = "cs",
        period: Any = None,
        parameters: Mapping[str, Any] | None = None,
        start: Mapping[str, Any] | None = None,
        *,
        feedthrough: bool | Mapping[str, bool] | None = None,
        validate: bool = True,
        debug_logging: bool = False,
        start_time: float = 0.0,
    ) -> None:
        self._ctor = dict(path=path, inputs=inputs, outputs=outputs, mode=mode, period=period,
                          parameters=parameters, start=start, feedthrough=feedthrough,
                          validate=validate, debug_logging=debug_logging,
                          start_time=start_time)
        self._inst: FMUInstance | None = None
        self._dir: str | None = None
        self._dir_cleanup: Any = None
        if str(mode).lower() != self._mode:
            raise FMUInterfaceError(
                f"{type(self).__name__}({str(path)!r}) runs mode {self._mode!r}, got "
                f"mode={mode!r}"
            )
        p = Path(path)
        where = str(p)
        if self._mode == "cs":
            if period is None:
                raise PeriodError(
                    f"FMUBlock({where!r}): co-simulation needs a period (the communication step "
                    "in seconds, one doStep per firing)"
                )
        elif period is not None:
            raise FMUInterfaceError(
                f"FMUBlock({where!r}): model exchange is continuous (the simulator integrates "
                "the FMU's derivatives); drop period=, or use mode='cs'"
            )
        super().__init__(period=period)
        self.fmu_path = str(p)
        self.mode = self._mode
        self.start_time = float(start_time)
        self._debug = bool(debug_logging)
        info = inspect_fmu(p, self._mode, validate=validate)
        self._info = info
        md = self._md = info.md
        self.fmi_version = md.fmiVersion
        self.model_name = md.modelName or ""
        self._label = f"FMU {p.name}"
        by_name = {v.name: v for v in md.modelVariables}
        self._by_name = by_name

        in_vars = [v for v in md.modelVariables if v.causality == "input"]
        out_vars = [v for v in md.modelVariables if v.causality == "output"]
        self._in_bind = bindings(inputs, by_name, in_vars, f"{where}: inputs")
        self._out_bind = bindings(outputs, by_name, out_vars, f"{where}: outputs")
        self._check_ports(where)

        self._set_items = self._values(parameters, "parameter", where) + \
            self._values(start, "start value", where)

        self._in_refs = ValueRefs([v.valueReference for b in self._in_bind for v in b.variables],
                                  sum(b.size for b in self._in_bind))
        self._in_slices = _slices(self._in_bind)
        self._out_slices = _slices(self._out_bind)
        self._n_in = self._in_refs.n_values
        self._mode_setup(where, feedthrough)
        ft = self._feedthrough_flags()
        ins = []
        for b in self._in_bind:
            doc, unit = _port_doc(b)
            ins.append(Input(b.size, doc=doc, unit=unit, name=b.name))
        outs = []
        for b, f in zip(self._out_bind, ft, strict=True):
            doc, unit = _port_doc(b)
            outs.append(Output(b.size, feedthrough=bool(f), doc=doc, unit=unit, name=b.name))
        self.inputs = tuple(ins)
        self.outputs = tuple(outs)

    # -- construction helpers -----------------------------------------------------------------
    def _check_ports(self, where: str) -> None:
        seen: dict[str, str] = {}
        for b in self._in_bind:
            for v in b.variables:
                if v.causality != "input":
                    raise FMUCausalityError(
                        f"{where}: input port {b.name!r} is bound to {v.name!r}, which has "
                        f"causality {v.causality!r}; an input port needs FMU variables of "
                        "causality 'input'"
                    )
                if v.name in seen:
                    raise FMUValueError(
                        f"{where}: FMU input {v.name!r} is bound to two input ports "
                        f"({seen[v.name]!r} and {b.name!r})"
                    )
                seen[v.name] = b.name
        for b in self._out_bind:
            for v in b.variables:
                if v.causality not in ("output", "local"):
                    raise FMUCausalityError(
                        f"{where}: output port {b.name!r} is bound to {v.name!r}, which has "
                        f"causality {v.causality!r}; an output port needs FMU variables of "
                        "causality 'output' (or 'local')"
                    )
        for kind, binds in (("input", self._in_bind), ("output", self._out_bind)):
            for b in binds:
                for v in b.variables:
                    if v.type not in _REAL_TYPES:
                        raise FMUUnsupportedError(
                            f"{where}: {kind} port {b.name!r}: variable {v.name!r} is of type "
                            f"{v.type}; ports carry real numbers (Real / Float64) only"
                        )

    def _values(self, values: Mapping[str, Any] | None, what: str, where: str) -> list:
        """[(variable, list of values)] for ``parameters=`` or ``start=``."""
        items: list = []
        if not values:
            return items
        if not isinstance(values, Mapping):
            raise FMUValueError(f"{where}: {what}s must be a dict name -> value")
        for key, val in values.items():
            vs = resolve(key, self._by_name, f"{where}: {what} {key!r}")
            for v in vs:
                if what == "parameter":
                    ok = v.causality == "parameter" and v.variability != "constant"
                    need = "a parameter (causality 'parameter', not constant)"
                else:
                    ok = _settable_start(v)
                    need = ("a variable whose start can be set (an input, or initial "
                            "'exact'/'approx')")
                if not ok:
                    raise FMUCausalityError(
                        f"{where}: {what} {key!r}: {v.name!r} (causality {v.causality!r}, "
                        f"variability {v.variability!r}, initial {_initial(v)!r}) is not {need}"
                    )
            sizes = [variable_size(v, where) for v in vs]
            total = sum(sizes)
            if vs[0].type == "String":
                flat = [val] if isinstance(val, str) else list(val)
            else:
                flat = list(np.asarray(val).reshape(-1).tolist())
            if len(flat) == 1 and total > 1:
                flat = flat * total
            if len(flat) != total:
                raise FMUValueError(
                    f"{where}: {what} {key!r} matches {total} scalar value(s) "
                    f"({vs[0].name}{' ...' if len(vs) > 1 else ''}) but {len(flat)} were given"
                )
            k = 0
            for v, s in zip(vs, sizes, strict=True):
                chunk = flat[k:k + s]
                k += s
                items.append((v, [_convert(v, c, f"{where}: {what} {key!r}") for c in chunk]))
        return items

    def _mode_setup(self, where: str, feedthrough: Any) -> None:
        """Mode-specific checks and buffers (subclasses)."""

    def _feedthrough_flags(self) -> list[bool]:
        return [False] * len(self._out_bind)

    # -- lifecycle ----------------------------------------------------------------------------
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
        inst = FMUInstance(self._md, self._dir, self._mode, label, self._debug)
        self._inst = inst
        inst.set_values(self._set_items, "value")
        inst.initialize(self.start_time)
        return inst

    def initial_state(self) -> np.ndarray:
        """Instantiate and initialise the FMU; return the block's initial state."""
        try:
            inst = self._start_instance()
            return self._initial_state(inst)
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

    def __enter__(self) -> FMUBlock:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def __deepcopy__(self, memo: dict) -> FMUBlock:
        new = type(self)(**self._ctor)
        new.name = self.name
        return new

    @property
    def running(self) -> bool:
        """True while an FMU instance is live (between initial_state and finalize)."""
        return self._inst is not None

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

    def _set_inputs(self, inst: FMUInstance, u: Any, t: float) -> None:
        buf = self._in_refs.buf
        for sl, ui in zip(self._in_slices, u, strict=True):
            buf[sl] = ui
        inst.set_real(self._in_refs, t, self._inputs_now)

    def _inputs_now(self) -> dict[str, np.ndarray]:
        buf = self._in_refs.buf
        return {b.name: buf[sl].copy() for b, sl in zip(self._in_bind, self._in_slices,
                                                         strict=True)}

    def _pack(self, parts: list[np.ndarray]) -> Any:
        return parts[0] if len(parts) == 1 else tuple(parts)


class FMUCoSimulationBlock(FMUBlock):
    """A co-simulation FMU as a discrete block (`FMUBlock` with ``mode="cs"``)."""

    _mode = "cs"

    def _mode_setup(self, where: str, feedthrough: Any) -> None:
        if feedthrough:
            raise FMUInterfaceError(
                f"{where}: co-simulation outputs are never feedthrough (they come from the "
                "previous doStep); feedthrough= applies to model exchange only"
            )
        self._h = float(self.period)
        self._out_refs = ValueRefs(
            [v.valueReference for b in self._out_bind for v in b.variables],
            sum(b.size for b in self._out_bind),
        )
        self._n_out = self._out_refs.n_values

    def _initial_state(self, inst: FMUInstance) -> np.ndarray:
        if self._n_out == 0:
            return np.zeros(0)
        return inst.get_real(self._out_refs, self.start_time).copy()

    def output(self, t: float, x: np.ndarray, u: list[np.ndarray]) -> Any:
        """The FMU outputs at the current communication point (held in the state x)."""
        xs = np.asarray(x, dtype=float)
        return self._pack([xs[sl].copy() for sl in self._out_slices])

    def update(self, t: float, x: np.ndarray, u: list[np.ndarray]) -> np.ndarray:
        """Set the inputs, ``doStep(t, period)``; return the outputs at ``t + period``."""
        inst = self._need()
        h = self._h
        if abs(t - inst.time) > 1e-6 * h + 1e-12 * abs(t):
            raise inst.error(
                "doStep", t,
                f"co-simulation block fired at t = {t:.9g} s but the FMU is at "
                f"t = {inst.time:.9g} s (one doStep of {h:g} s per firing; an FMU cannot go "
                "back in time: reset the diagram to start again)",
            )
        if self._n_in:
            self._set_inputs(inst, u, t)
        inst.do_step(t, h, self._inputs_now)
        if self._n_out == 0:
            return np.zeros(0)
        return inst.get_real(self._out_refs, t + h, self._inputs_now).copy()


class FMUModelExchangeBlock(FMUBlock):
    """A model-exchange FMU as a continuous block (`FMUBlock` with ``mode="me"``)."""

    _mode = "me"

    def _mode_setup(self, where: str, feedthrough: Any) -> None:
        md = self._md
        n_ind = max(int(md.numberOfEventIndicators or 0), len(md.eventIndicators or []))
        if n_ind:
            raise FMUUnsupportedError(
                f"{where}: the FMU has {n_ind} event indicator(s); model exchange with state "
                "events is not supported (run it as co-simulation: mode='cs', period=...)"
            )
        # the continuous states, in the FMU's order
        self._state_index: dict[int, tuple[int, int]] = {}
        k = 0
        for d in md.derivatives:
            sv = d.variable.derivative
            if sv is None:
                raise FMUUnsupportedError(f"{where}: derivative {d.variable.name!r} names no "
                                          "state")
            s = variable_size(sv, where)
            self._state_index[sv.valueReference] = (k, s)
            k += s
        self.nx = k
        self._xbuf = np.zeros(max(1, k))
        self._dx = np.zeros(max(1, k))
        from ctypes import POINTER, c_double

        self._xptr = self._xbuf.ctypes.data_as(POINTER(c_double))
        self._dxptr = self._dx.ctypes.data_as(POINTER(c_double))

        # ModelStructure/Outputs: vr -> dependencies (None = not given = depends on all)
        out_deps = {u.variable.valueReference: u.dependencies for u in md.outputs
                    if u.variable is not None}
        self._ft: list[bool] = []
        self._port_kind: list[tuple[str, Any]] = []  # ("x", index array) or ("fmu", slice)
        fmu_vars = []
        for b in self._out_bind:
            if all(v.valueReference in self._state_index and v.type in _REAL_TYPES
                   for v in b.variables):
                idx = np.concatenate([np.arange(*_span(self._state_index[v.valueReference]))
                                      for v in b.variables]).astype(int)
                self._port_kind.append(("x", idx))
                self._ft.append(False)
                continue
            ft = False
            for v in b.variables:
                if v.valueReference in self._state_index:
                    continue
                dep = out_deps.get(v.valueReference)
                if dep is None:  # no dependency information (or a local): conservative
                    ft = True
                elif any(getattr(dv, "causality", None) == "input" for dv in dep):
                    ft = True
            start = sum(variable_size(v, where) for v in fmu_vars)
            fmu_vars.extend(b.variables)
            self._port_kind.append(("fmu", slice(start, start + b.size)))
            self._ft.append(ft)
        if feedthrough is not None:
            names = [b.name for b in self._out_bind]
            if isinstance(feedthrough, Mapping):
                for k2, val in feedthrough.items():
                    if k2 not in names:
                        raise FMUValueError(f"{where}: feedthrough given for {k2!r}, which is "
                                            f"not an output port; output ports: {names}")
                    self._ft[names.index(k2)] = bool(val)
            else:
                self._ft = [bool(feedthrough)] * len(names)
        self._out_refs = ValueRefs([v.valueReference for v in fmu_vars],
                                   sum(variable_size(v, where) for v in fmu_vars))
        self._out_from_fmu = bool(fmu_vars)
        self._out_sets_inputs = any(
            f and kind == "fmu" for f, (kind, _) in zip(self._ft, self._port_kind, strict=True)
        ) and self._n_in > 0

    def _feedthrough_flags(self) -> list[bool]:
        return list(self._ft)

    def _initial_state(self, inst: FMUInstance) -> np.ndarray:
        return inst.get_states(self.nx)

    def derivative(self, t: float, x: np.ndarray, u: list[np.ndarray]) -> np.ndarray:
        """The FMU's state derivatives at (t, x) with inputs u."""
        inst = self._need()
        nx = self.nx
        inst.set_time(t)
        if nx:
            self._xbuf[:nx] = x
            inst.set_states(self._xptr, nx, t)
        if self._n_in:
            self._set_inputs(inst, u, t)
        if not nx:
            return np.zeros(0)
        inst.get_derivatives(self._dxptr, nx, t, self._inputs_now)
        return self._dx[:nx].copy()

    def output(self, t: float, x: np.ndarray, u: list[np.ndarray]) -> Any:
        """The FMU outputs at (t, x); inputs are set only when an output is feedthrough."""
        vals = None
        if self._out_from_fmu:
            inst = self._need()
            inst.set_time(t)
            if self.nx:
                self._xbuf[:self.nx] = x
                inst.set_states(self._xptr, self.nx, t)
            if self._out_sets_inputs:
                self._set_inputs(inst, u, t)
            vals = inst.get_real(self._out_refs, t, self._inputs_now)
        xs = np.asarray(x, dtype=float)
        parts = []
        for kind, where in self._port_kind:
            parts.append(xs[where] if kind == "x" else vals[where].copy())
        return self._pack(parts)


_MODES = {"cs": FMUCoSimulationBlock, "me": FMUModelExchangeBlock}


def _span(ks: tuple[int, int]) -> tuple[int, int]:
    return ks[0], ks[0] + ks[1]


def _slices(binds: list[PortBinding]) -> list[slice]:
    out, k = [], 0
    for b in binds:
        out.append(slice(k, k + b.size))
        k += b.size
    return out


def _convert(var: Any, value: Any, where: str) -> Any:
    t = var.type
    try:
        if t in ("Real", "Float64", "Float32"):
            return float(value)
        if t in _INT_TYPES:
            if isinstance(value, bool) or float(value) != int(value):
                raise ValueError
            return int(value)
        if t == "Boolean":
            if value not in (True, False, 0, 1):
                raise ValueError
            return bool(value)
        if t == "String":
            return str(value)
    except (TypeError, ValueError):
        raise FMUValueError(f"{where}: {value!r} is not a valid {t} value for {var.name!r}") \
            from None
    raise FMUUnsupportedError(f"{where}: variables of type {t} ({var.name!r}) cannot be set")
