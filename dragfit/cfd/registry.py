"""The one registry of force-export layouts: pick a reader by name, by header sniffing, or by suffix.

Detection reads the header, never the column count; the suffix only breaks a tie. An unknown
layout is rejected with the list of the known ones.
"""

from __future__ import annotations

from pathlib import Path

from dragfit.cfd import csv_forces, fluent_forces, fluent_report, fluent_xy, openfoam_forces
from dragfit.cfd._text import read_head
from dragfit.errors import FormatError, ParameterError

#: reader modules by layout name, in the order sniffing tries them
READERS = {m.NAME: m for m in (fluent_xy, fluent_report, openfoam_forces, fluent_forces, csv_forces)}
FORMATS = ("auto", *READERS)


def known() -> str:
    """Return the known layouts as one line for error messages."""
    return ("fluent-report (Fluent .out report / force-monitor history), fluent-xy (Fluent XY plot), "
            "fluent-forces (Fluent force report table), openfoam (forces function object: force.dat, "
            "forces.dat, forceBin.dat, a case or postProcessing folder), csv (time, then per-segment columns)")


def detect(path) -> str:
    """Return the layout name of a file or folder from its header (folders: OpenFOAM)."""
    path = Path(path)
    if path.is_dir():
        if openfoam_forces.find_objects(path):
            return openfoam_forces.NAME
        raise FormatError(f"{path}: folder without OpenFOAM force files (postProcessing/<object>/<time>/force.dat); "
                          f"known layouts: {known()}")
    head = read_head(path)
    for name, module in READERS.items():
        if module.sniff(head):
            return name
    first = head.split(b"\n", 1)[0][:60].decode("utf-8", "replace")
    raise FormatError(f"{path}: not a force file (unknown force-file layout, first line {first!r}); "
                      f"known layouts: {known()}")


def reader(name: str):
    """Return the reader module of a layout name."""
    if name not in READERS:
        raise ParameterError("fmt", f" {name!r}: unknown layout; expected auto or one of: {known()}")
    return READERS[name]
