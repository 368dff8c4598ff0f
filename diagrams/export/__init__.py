"""Exporting a diagram with exposed ports as an FMI 2.0 co-simulation FMU (docs/compiled.md,
"Exporting an FMU"): `export_fmu`, and ``smcosim export-fmu`` (`main_export_fmu`).

- `diagrams.export.trace`: the diagram's schedule fused (as the compiled mode fuses it) into
  one CasADi function per tick pattern, with its exposed inputs fed by held values.
- `diagrams.export.fmu`: the generated C, the tables and ``modelDescription.xml``
  (`fmus.export_md`), compiled around the project's FMI wrapper (``fmus/c``), cached.
"""

from .fmu import export_fmu, main_export_fmu

__all__ = ["export_fmu", "main_export_fmu"]
