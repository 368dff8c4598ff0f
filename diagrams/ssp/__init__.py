"""SSP 1.0 (System Structure and Parameterization) packages: the loop of FMUs handed to any
co-simulation tool, and an SSP made elsewhere run here (docs/fmu.md, "SSP packages").

- `diagrams.ssp.ssd`: the ``SystemStructure.ssd`` / ``.ssv`` XML, written and read.
- `diagrams.ssp.package`: `export_ssp` (FMUs + SSD + SSV in a ZIP), `read_ssp`, `from_ssp`
  (a `Diagram` of `fmus.FMUBlock`s wired as the SSD says).
- `diagrams.ssp.cli`: ``smcosim export-ssp`` (`main_export_ssp`).
"""

from .package import export_ssp, from_ssp, read_ssp
from .ssd import SSPError, SystemSpec

__all__ = ["SSPError", "SystemSpec", "export_ssp", "from_ssp", "read_ssp"]
