"""Fluent's ASCII export of a wall zone at cell centres, one file per time step.

File > Export > Solution Data, ASCII, from automatic export with the flow time appended to the
name (``arm-0.012500``): one header line of comma-separated names, then one comma-separated row
per face; columns ``x-coordinate, y-coordinate, z-coordinate`` (face centroid) [m],
``x-face-area, y-face-area, z-face-area`` [m^2] (out of the fluid domain, Fluent's convention
for boundary faces), ``pressure`` [Pa] and ``x-wall-shear, y-wall-shear, z-wall-shear`` [Pa]
(taken as the stress the fluid exerts on the wall; checked on a hand-built fixture in this
layout, not on a file Fluent wrote).
"""

from __future__ import annotations

import io
import re
from pathlib import Path

import numpy as np
import pandas as pd

from dragfit.cfd.raw import SurfaceFrame
from dragfit.errors import FormatError, InputError
from dragfit.inputs import read_bytes

NAME = "fluent-surface"
#: Fluent export columns read, by role.
COLUMNS = {"centre": ("x-coordinate", "y-coordinate", "z-coordinate"),
           "area": ("x-face-area", "y-face-area", "z-face-area"),
           "pressure": ("pressure",),
           "shear": ("x-wall-shear", "y-wall-shear", "z-wall-shear")}
_FLOW_TIME = re.compile(r"-(\d+(?:\.\d*)?(?:[eE][-+]?\d+)?)(?:\.[A-Za-z]+)?$")


def flow_time(path) -> float:
    """Return the flow time [s] appended to a Fluent export's name (``arm-0.0125``, ``arm-0.0125.asc``)."""
    match = _FLOW_TIME.search(Path(path).name)
    if not match:
        raise InputError(f"{path}: no flow time at the end of the name; expected automatic export with "
                         "'Append File Name with flow-time' (e.g. arm-0.012500)")
    return float(match.group(1))


def read(path) -> SurfaceFrame:
    """Return the :class:`SurfaceFrame` of one Fluent ASCII surface export (module docstring)."""
    path = Path(path)
    data = read_bytes(path, "a Fluent ASCII surface export")
    try:
        table = pd.read_csv(io.BytesIO(data), skipinitialspace=True)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise FormatError(f"{path}: not a Fluent ASCII export ({exc})") from None
    table.columns = [c.strip() for c in table.columns]
    need = [c for cols in COLUMNS.values() for c in cols]
    missing = [c for c in need if c not in table.columns]
    if missing:
        raise FormatError(f"{path}: columns {missing} missing (found {list(table.columns)}); expected "
                          f"{', '.join(need)}")
    try:
        cols = {role: table[list(names)].to_numpy(dtype=float) for role, names in COLUMNS.items()}
    except ValueError:
        raise FormatError(f"{path}: non-numeric entries in {', '.join(need)}") from None
    bad = np.flatnonzero(~np.isfinite(np.column_stack(list(cols.values()))).all(axis=1))
    if bad.size:
        raise FormatError(f"{path}: line {bad[0] + 2}: value not finite; expected numbers")
    return SurfaceFrame(flow_time(path), cols["centre"], cols["area"], cols["pressure"][:, 0], cols["shear"])


def frames(paths):
    """Yield the :class:`SurfaceFrame` of Fluent exports in time order."""
    for path in sorted(paths, key=flow_time):
        yield read(path)
