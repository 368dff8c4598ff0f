"""Exceptions of the `fmus` package.

Every problem that can be found before a run (by reading the FMU file and its
``modelDescription.xml``) is raised when an `~fmus.block.FMUBlock` is constructed, each as its
own subclass of `FMUError` (itself a `ValueError`), with a message naming the file and, where
there is one, the variable. Failures reported by the FMU during a run raise `FMUStatusError`,
which carries the FMU's log messages, the time and the inputs.
"""

from __future__ import annotations

__all__ = [
    "FMUError",
    "FMUExportError",
    "FMUFileNotFoundError",
    "FMUArchiveError",
    "FMUModelDescriptionError",
    "FMUVersionError",
    "FMUPlatformError",
    "FMUBinaryError",
    "FMUInterfaceError",
    "FMUVariableError",
    "FMUCausalityError",
    "FMUValueError",
    "FMUUnsupportedError",
    "FMUStatusError",
    "FMUBuildError",
    "FMULogWarning",
]


class FMUError(ValueError):
    """Base class of every FMU problem raised by `fmus`."""


class FMUFileNotFoundError(FMUError, FileNotFoundError):
    """The FMU file (or extracted folder) does not exist."""


class FMUArchiveError(FMUError):
    """The file is not a ZIP archive, so not an FMU."""


class FMUModelDescriptionError(FMUError):
    """``modelDescription.xml`` is missing, unreadable or invalid."""


class FMUVersionError(FMUError):
    """The FMI version is not 2.0 or 3.0."""


class FMUPlatformError(FMUError):
    """The FMU has no binary for this platform (or no binary named after its modelIdentifier)."""


class FMUBinaryError(FMUError):
    """The FMU's shared library is damaged (not an ELF file, truncated): refused before it is
    loaded, since loading it could crash the process."""


class FMUInterfaceError(FMUError):
    """The requested interface is not provided: e.g. a co-simulation-only FMU asked to run as
    model exchange, or the other way round."""


class FMUVariableError(FMUError):
    """A variable name or pattern that matches no variable of the FMU (close matches listed)."""


class FMUCausalityError(FMUError):
    """A variable bound with the wrong causality: an input port on an FMU output, an output port
    on an FMU input, a ``parameters`` entry that is not a parameter, a start value that cannot
    be set."""


class FMUValueError(FMUError):
    """A parameter or start value of the wrong size or type for its variables."""


class FMUUnsupportedError(FMUError):
    """An FMU feature this block does not handle (String / Binary ports, scheduled execution,
    a discrete input whose change re-initialises states...)."""


class FMUStatusError(FMUError, RuntimeError):
    """The FMU returned an error status during a run.

    Attributes
    ----------
    function : str
        The FMI function that failed.
    status : str
        The status returned (``"error"``, ``"fatal"``, ``"discard"``...).
    time : float or None
        Simulation time of the failing call.
    inputs : dict
        Input port name -> values set for the call.
    log : list of str
        The FMU's log messages (most recent last).
    """

    def __init__(
        self,
        message: str,
        *,
        function: str = "",
        status: str = "",
        time: float | None = None,
        inputs: dict | None = None,
        log: list[str] | None = None,
    ) -> None:
        super().__init__(message)
        self.function = function
        self.status = status
        self.time = time
        self.inputs = dict(inputs or {})
        self.log = list(log or [])


class FMUBuildError(FMUError, RuntimeError):
    """Building an FMU failed (code generation, compiler, platform)."""


class FMUExportError(FMUBuildError):
    """A diagram cannot be exported as an FMU as asked (no exposed output, a communication
    step that is not a whole multiple of the base tick, a bad start value or parameter)."""


class FMULogWarning(UserWarning):
    """A message the FMU logged with status *warning* while its call returned OK (e.g. the
    change of a status output of an exported controller: docs/fmu.md)."""
