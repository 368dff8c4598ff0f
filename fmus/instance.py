"""One live FMU instance driven through fmpy's low-level classes (FMI 2.0 and 3.0).

`FMUInstance` hides the differences between FMI 2 and FMI 3 behind a few calls: set start
values and parameters, initialise, set/get real values, ``doStep`` (co-simulation), and
``setTime`` / ``setContinuousStates`` / ``getDerivatives`` (model exchange). The hot calls
go straight to the shared library's function pointers (the ones fmpy loaded and typed),
with preallocated ctypes arrays (docs/performance.md gives the cost); every status above
*warning* raises `FMUStatusError` carrying the FMU's own log messages (collected by a logger
callback given at instantiation).
"""

from __future__ import annotations

import ctypes
import warnings
import weakref
from collections import deque
from collections.abc import Sequence
from ctypes import POINTER, byref, c_double, pointer
from typing import Any

import numpy as np

from .errors import FMULogWarning, FMUStatusError, FMUUnsupportedError
from .value_refs import ValueRefs

__all__ = ["FMUInstance", "STATUS_LABELS"]

STATUS_LABELS = ("ok", "warning", "discard", "error", "fatal", "pending")

_DOUBLE_P = POINTER(c_double)
#: Live FMI 2 instances by instance name (`FMUInstance._log2`).
_BY_NAME: weakref.WeakValueDictionary[str, FMUInstance] = weakref.WeakValueDictionary()


def _label(status: int) -> str:
    return STATUS_LABELS[status] if 0 <= status < len(STATUS_LABELS) else f"status {status}"


def _text(b: Any) -> str:
    if b is None:
        return ""
    if isinstance(b, bytes):
        return b.decode("utf-8", errors="replace")
    return str(b)


class FMUInstance:
    """A live FMU instance (created by `~fmus.block.FMUBlock.initial_state`).

    Parameters
    ----------
    md : fmpy.model_description.ModelDescription
        The FMU's model description.
    unzipdir : str
        Folder where the FMU is extracted.
    kind : {"cs", "me"}
        Co-simulation or model exchange.
    label : str
        Names the FMU in messages (block name and file).
    debug_logging : bool
        Ask the FMU to log everything (``loggingOn``).
    """

    def __init__(self, md: Any, unzipdir: str, kind: str, label: str,
                 debug_logging: bool = False) -> None:
        self.md = md
        self.kind = kind
        self.label = label
        self.fmi3 = md.fmiMajorVersion == 3
        self.log: deque[str] = deque(maxlen=200)
        self.debug_logging = bool(debug_logging)
        self.status_ok = True
        self.fatal = False
        self._warned = False
        self._pending: list[str] = []
        self.fmu: Any = None
        self.time = 0.0
        iface = md.coSimulation if kind == "cs" else md.modelExchange
        args = dict(guid=md.guid, unzipDirectory=unzipdir,
                    modelIdentifier=iface.modelIdentifier, instanceName=label[:60] or "fmu")
        try:
            if self.fmi3:
                from fmpy import fmi3

                self._logcb = self._log3
                cls = fmi3.FMU3Slave if kind == "cs" else fmi3.FMU3Model
                self.fmu = cls(**args)
                if kind == "cs":
                    self.fmu.instantiate(loggingOn=debug_logging, logMessage=self._logcb,
                                         eventModeUsed=False, earlyReturnAllowed=False)
                else:
                    self.fmu.instantiate(loggingOn=debug_logging, logMessage=self._logcb)
            else:
                from fmpy import calloc, fmi2, free

                cb = fmi2.fmi2CallbackFunctions()
                cb.logger = fmi2.fmi2CallbackLoggerTYPE(self._log2)
                cb.allocateMemory = fmi2.fmi2CallbackAllocateMemoryTYPE(calloc)
                cb.freeMemory = fmi2.fmi2CallbackFreeMemoryTYPE(free)
                try:
                    from fmpy.logging import addLoggerProxy

                    addLoggerProxy(byref(cb))  # formats the variadic message in C
                except Exception as exc:  # pragma: no cover - proxy shipped with fmpy
                    warnings.warn(f"FMU log messages will be unformatted: fmpy's logger "
                                  f"proxy failed ({exc})", RuntimeWarning, stacklevel=2)
                self._callbacks = cb
                cls = fmi2.FMU2Slave if kind == "cs" else fmi2.FMU2Model
                self.fmu = cls(**args)
                _BY_NAME[args["instanceName"]] = self
                self.fmu.instantiate(callbacks=cb, loggingOn=debug_logging)
        except FMUStatusError:
            raise
        except Exception as exc:
            self.status_ok = False
            self._release_library()
            raise self.error("instantiate", None, f"could not instantiate the FMU: {exc}") from exc
        self._bind()

    # -- logging and status ------------------------------------------------------------------
    def _log2(self, env, instance_name, status, category, message) -> None:
        # fmpy's logger proxy keeps one callback for every FMI 2 instance (the last one
        # given), so a message is routed by the instance name the FMU passes with it
        target = _BY_NAME.get(_text(instance_name), self)
        target._logged(status, category, message)

    def _log3(self, env, status, category, message) -> None:
        self._logged(status, category, message)

    def _logged(self, status: int, category: Any, message: Any) -> None:
        """Keep the message; one logged with status *warning* is issued as an
        `FMULogWarning` after the call (a callback must not raise)."""
        line = f"[{_label(status).upper()}] {_text(category)}: {_text(message)}"
        self.log.append(line)
        if status == 1:
            self._pending.append(line)

    def flush_warnings(self) -> None:
        """Issue the warnings the FMU logged during the last calls (`FMULogWarning`)."""
        pending, self._pending = self._pending, []
        for line in pending:
            warnings.warn(f"{self.label}: {line}", FMULogWarning, stacklevel=4)

    def error(self, function: str, time: float | None, what: str,
              inputs: dict | None = None, status: str = "") -> FMUStatusError:
        """An `FMUStatusError` with the log, time and inputs in its message."""
        parts = [f"{self.label}: {what}"]
        if time is not None:
            parts.append(f"at t = {time:.9g} s")
        msg = " ".join(parts)
        if inputs:
            msg += "\n  inputs: " + ", ".join(
                f"{k} = {np.array2string(np.asarray(v), precision=6)}" for k, v in inputs.items()
            )
        log = list(self.log)
        if log:
            msg += "\n  FMU log (most recent last):\n    " + "\n    ".join(log[-20:])
        elif self.debug_logging:
            msg += "\n  (the FMU logged nothing, although debug_logging=True asked it to)"
        else:
            msg += ("\n  (the FMU logged nothing; FMUBlock(..., debug_logging=True) asks it to "
                    "log)")
        return FMUStatusError(msg, function=function, status=status, time=time, inputs=inputs,
                              log=log)

    def check(self, status: int, function: str, time: float | None,
              inputs: dict | None = None) -> None:
        """Raise `FMUStatusError` for a status above warning (warn once for a warning); issue
        the warnings the FMU logged (`flush_warnings`)."""
        if self._pending:
            self.flush_warnings()
        if status == 0:
            return
        if status == 1:
            if not self._warned:
                self._warned = True
                last = self.log[-1] if self.log else "(no message)"
                warnings.warn(f"{self.label}: {function} returned a warning: {last}",
                              stacklevel=3)
            return
        self.status_ok = False
        self.fatal = self.fatal or status == 4
        raise self.error(function, time, f"{function} returned {_label(status)}", inputs,
                         _label(status))

    def _call(self, function: str, thunk: Any, time: float | None = None) -> Any:
        """Run an fmpy convenience call, turning its exceptions into FMUStatusError."""
        from fmpy.fmi1 import FMICallException

        try:
            return thunk()
        except FMICallException as exc:
            self.status_ok = False
            self.fatal = self.fatal or exc.status == 4
            raise self.error(function, time, f"{function} returned {_label(exc.status)}",
                             status=_label(exc.status)) from exc

    # -- raw function pointers ----------------------------------------------------------------
    def _bind(self) -> None:
        dll = self.fmu.dll
        self._c = self.fmu.component
        if self.fmi3:
            self._get = dll.fmi3GetFloat64
            self._set = dll.fmi3SetFloat64
            if self.kind == "cs":
                self._do_step = dll.fmi3DoStep
                self._flags = [ctypes.c_bool() for _ in range(3)] + [c_double()]
                self._flag_ptrs = [pointer(f) for f in self._flags]
        else:
            self._get = dll.fmi2GetReal
            self._set = dll.fmi2SetReal
            if self.kind == "cs":
                self._do_step = dll.fmi2DoStep

    # -- set-up -------------------------------------------------------------------------------
    def set_values(self, items: Sequence[tuple[Any, list]], what: str) -> None:
        """Set start values / parameters: ``items`` = [(variable, values list), ...]."""
        f = self.fmu
        for var, values in items:
            t = var.type
            vr = [var.valueReference]
            if self.fmi3:
                setter = {
                    "Float64": f.setFloat64, "Float32": f.setFloat32, "Int8": f.setInt8,
                    "UInt8": f.setUInt8, "Int16": f.setInt16, "UInt16": f.setUInt16,
                    "Int32": f.setInt32, "UInt32": f.setUInt32, "Int64": f.setInt64,
                    "UInt64": f.setUInt64, "Enumeration": f.setInt64, "Boolean": f.setBoolean,
                    "String": f.setString,
                }.get(t)
            else:
                setter = {"Real": f.setReal, "Integer": f.setInteger,
                          "Enumeration": f.setInteger, "Boolean": f.setBoolean,
                          "String": f.setString}.get(t)
            if setter is None:
                raise FMUUnsupportedError(
                    f"{self.label}: cannot set {what} {var.name!r} of type {t}"
                )
            self._call(f"set {what} {var.name}", lambda s=setter, v=values, r=vr: s(r, v), 0.0)

    def set_structural(self, items: Sequence[tuple[Any, list]]) -> None:
        """FMI 3: set structural parameters in configuration mode (before the others)."""
        if not items:
            return
        f = self.fmu
        self._call("fmi3EnterConfigurationMode", f.enterConfigurationMode, 0.0)
        self.set_values(items, "structural parameter")
        self._call("fmi3ExitConfigurationMode", f.exitConfigurationMode, 0.0)

    def initialize(self, start_time: float = 0.0) -> None:
        """Enter and exit initialisation mode (model exchange: see `FMUModelInstance`)."""
        f = self.fmu
        if self.fmi3:
            self._call("fmi3EnterInitializationMode",
                       lambda: f.enterInitializationMode(startTime=start_time), start_time)
            self._call("fmi3ExitInitializationMode", f.exitInitializationMode, start_time)
        else:
            self._call("fmi2SetupExperiment", lambda: f.setupExperiment(startTime=start_time),
                       start_time)
            self._call("fmi2EnterInitializationMode", f.enterInitializationMode, start_time)
            self._call("fmi2ExitInitializationMode", f.exitInitializationMode, start_time)
        self.time = float(start_time)

    # -- typed values (every scalar type but String / Binary; slower than the real path) -------
    def get_typed(self, vtype: str, vrs: list[int], n: int, t: float) -> list:
        """Values of variables of FMI type ``vtype`` (``n`` values in all)."""
        f = self.fmu
        if self.fmi3:
            name = "Int64" if vtype == "Enumeration" else vtype
            return self._call(f"fmi3Get{name}",
                              lambda: getattr(f, f"get{name}")(vrs, nValues=n), t)
        name = "Integer" if vtype == "Enumeration" else vtype
        return self._call(f"fmi2Get{name}", lambda: getattr(f, f"get{name}")(vrs), t)

    def set_typed(self, vtype: str, vrs: list[int], values: list, t: float) -> None:
        """Set variables of FMI type ``vtype`` (values already converted)."""
        f = self.fmu
        if self.fmi3:
            name = "Int64" if vtype == "Enumeration" else vtype
        else:
            name = "Integer" if vtype == "Enumeration" else vtype
        pre = "fmi3" if self.fmi3 else "fmi2"
        self._call(f"{pre}Set{name}", lambda: getattr(f, f"set{name}")(vrs, values), t)

    # -- hot calls ----------------------------------------------------------------------------
    def _transfer(self, call: Any, verb: str, refs: ValueRefs, time: float,
                  inputs_for_error: Any) -> None:
        """One fmi2{verb}Real / fmi3{verb}Float64 ``call`` on ``refs``, its status checked."""
        if self.fmi3:
            st = call(self._c, refs.c_vrs, refs.nvr, refs.ptr, refs.n_values)
        else:
            st = call(self._c, refs.c_vrs, refs.nvr, refs.ptr)
        if st or self._pending:
            self.check(st, f"fmi3{verb}Float64" if self.fmi3 else f"fmi2{verb}Real", time,
                       inputs_for_error() if callable(inputs_for_error) else None)

    def set_real(self, refs: ValueRefs, time: float, inputs_for_error: Any = None) -> None:
        """Set ``refs.buf`` into the FMU (one call)."""
        self._transfer(self._set, "Set", refs, time, inputs_for_error)

    def get_real(self, refs: ValueRefs, time: float, inputs_for_error: Any = None) -> np.ndarray:
        """Read the FMU values of ``refs`` into ``refs.buf`` (one call) and return it."""
        self._transfer(self._get, "Get", refs, time, inputs_for_error)
        return refs.buf

    def do_step(self, t: float, h: float, inputs_for_error: Any = None) -> float | None:
        """One co-simulation step from ``t`` over ``h``.

        Returns
        -------
        float or None
            None normally; when the FMU set ``terminateSimulation``, the last time up to
            which its results are valid (FMI 3 ``lastSuccessfulTime``, FMI 2
            ``fmi2LastSuccessfulTime`` after ``fmi2Discard``).
        """
        ins = inputs_for_error
        if self.fmi3:
            p = self._flag_ptrs
            st = self._do_step(self._c, t, h, True, p[0], p[1], p[2], p[3])
            if st or self._pending:
                self.check(st, "fmi3DoStep", t, ins() if callable(ins) else None)
            self.time = t + h
            if self._flags[1].value:
                return float(self._flags[3].value)
            return None
        st = self._do_step(self._c, t, h, 1)
        if st == 2 and self._terminated2():  # fmi2Discard: did it end the simulation?
            last = self._call("fmi2GetRealStatus",
                              lambda: self.fmu.getRealStatus(2), t)  # fmi2LastSuccessfulTime
            self.time = float(last)
            return float(last)
        if st or self._pending:
            self.check(st, "fmi2DoStep", t, ins() if callable(ins) else None)
        self.time = t + h
        return None

    def _terminated2(self) -> bool:
        try:
            return bool(self.fmu.getBooleanStatus(3))  # fmi2Terminated
        except Exception:  # an FMU that has no status functions: a plain discard
            return False

    # -- tear-down ----------------------------------------------------------------------------
    def save_state(self, t: float) -> bytes:
        """The FMU's whole state as bytes (``fmi2GetFMUstate``, ``fmi2SerializeFMUstate``)."""
        if self.fmi3:
            raise self.error("getFMUState", t, "saving the state of an FMI 3.0 FMU is not "
                             "supported")
        f = self.fmu
        state = self._call("fmi2GetFMUstate", f.getFMUstate, t)
        try:
            return bytes(self._call("fmi2SerializeFMUstate",
                                    lambda: f.serializeFMUstate(state), t))
        finally:
            f.freeFMUstate(state)

    def load_state(self, data: bytes, t: float) -> None:
        """Set the state `save_state` returned (``fmi2DeSerializeFMUstate``,
        ``fmi2SetFMUstate``)."""
        if self.fmi3:
            raise self.error("setFMUState", t, "setting the state of an FMI 3.0 FMU is not "
                             "supported")
        f = self.fmu
        state = self._call("fmi2DeSerializeFMUstate", lambda: f.deSerializeFMUstate(data), t)
        try:
            self._call("fmi2SetFMUstate", lambda: f.setFMUstate(state), t)
        finally:
            f.freeFMUstate(state)

    def _release_library(self) -> None:
        f = self.fmu
        if f is not None and getattr(f, "dll", None) is not None:
            try:
                f.freeLibrary()
            except Exception as exc:  # pragma: no cover
                warnings.warn(f"could not unload the FMU's shared library: {exc}",
                              RuntimeWarning, stacklevel=2)

    def close(self) -> None:
        """Terminate (when healthy) and free the instance and its library; idempotent."""
        f, self.fmu = self.fmu, None
        if f is None:
            return
        try:
            if self.status_ok and f.component:
                try:
                    f.terminate()
                except Exception as exc:
                    warnings.warn(f"{self.label}: terminate failed: {exc}", stacklevel=2)
            if not self.fatal and f.component:
                f.freeInstance()  # also unloads the library
            elif not self.fatal:
                f.freeLibrary()
            # after fmiFatal nothing may be called: instance and library are left alone
        finally:
            self._callbacks = None
