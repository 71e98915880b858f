"""The intermediate every reader returns: per-zone force columns over time, before mapping.

A reader translates a file's layout into :class:`RawForces` and stops there; which zone is
which segment, and which column is which force component, is decided once, in
:mod:`dragfit.cfd.mapping`, for every format alike. The surface-field readers return a
:class:`SurfaceFrame` per time instead, which :mod:`dragfit.cfd.surface_fields` integrates into
:class:`RawForces`.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd

from dragfit.errors import FormatError

#: Quantities a column can carry; parts are summed into ``force``/``moment`` where no total is given.
QUANTITIES = ("force", "force_pressure", "force_viscous", "force_porous",
              "moment", "moment_pressure", "moment_viscous", "moment_porous")
COMPONENTS = ("x", "y", "z")
LEVELS = ("zone", "quantity", "component")


@dataclasses.dataclass
class RawForces:
    """Columns of one input read as written: ``table`` indexed by time [s].

    ``table.columns`` is a MultiIndex (zone, quantity, component). ``quantity`` and
    ``component`` are ``""`` when the layout does not say (a Fluent scalar report such as
    ``fx-seg01``); the mapping then reads them from the name. ``density_kg_m3`` is set only
    when the files state it; ``digests`` holds the sha256 (``_text.Digest``) of the files the reader hashed.
    """

    table: pd.DataFrame
    files: list[Path]
    format: str
    solver: str
    density_kg_m3: float | None = None
    digests: dict[Path, object] = dataclasses.field(default_factory=dict)  # Path -> Digest
    notes: list[str] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class SurfaceFrame:
    """The wall faces at one time, as every surface-field reader returns them (``dragfit.cfd.surface_*``).

    time : float  [s]
    centres : (F, 3) float or None  face centroids [m]; None when the faces are those of the
        previous frame (same connectivity), whose segment assignment then holds
    areas : (F, 3) float  face-area vectors, out of the fluid (into the arm) [m^2]
    pressure : (F,) float  [Pa], or [m^2/s^2] kinematic
    shear : (F, 3) float  wall shear stress as the solver writes it [Pa], or [m^2/s^2] kinematic
    """

    time: float
    centres: np.ndarray
    areas: np.ndarray
    pressure: np.ndarray
    shear: np.ndarray


# --- OpenFOAM legacy VTK POLYDATA ------------------------------------------------------------

def check_time_axis(time, source) -> np.ndarray:
    """Return ``time`` (n_time,) float [s] if it is the time axis of a force series, else raise FormatError.

    The one check every reader's series passes (:func:`make_table`), whatever its format: at
    least one sample, every time finite and >= 0 (a flow time), strictly increasing (no sample
    repeated, none out of order: a reader that merges restarts or sorts a format's points does so
    before, and says which sample won). The message names ``source`` and the first bad sample.
    """
    time = np.asarray(time, dtype=float).reshape(-1)
    if time.size == 0:
        raise FormatError(f"{source}: no time samples; expected a force history")
    bad = np.flatnonzero(~np.isfinite(time))
    if bad.size:
        raise FormatError(f"{source}: sample {bad[0] + 1}: time {time[bad[0]]!r}; expected a finite flow time [s]")
    bad = np.flatnonzero(time < 0)
    if bad.size:
        raise FormatError(f"{source}: sample {bad[0] + 1}: time {time[bad[0]]!r} s; expected a flow time >= 0")
    back = np.flatnonzero(np.diff(time) <= 0)
    if back.size:
        k = int(back[0])
        what = "repeats" if time[k + 1] == time[k] else "comes before"
        raise FormatError(f"{source}: sample {k + 2}: time {time[k + 1]!r} s {what} the one before ({time[k]!r} s); "
                          "expected strictly increasing times")
    return time


def make_table(time, columns, keys: list[tuple[str, str, str]] | None = None, source="input") -> pd.DataFrame:
    """Return the standard table: index ``time`` [s], MultiIndex columns (zone, quantity, component).

    time : (n_time,) float
        Sample times [s], checked by :func:`check_time_axis` (``source`` names the input in its message).
    columns : {(zone, quantity, component): (n_time,) float}, or (n_time, n_column) float with ``keys``
        The columns, in the order given. A 2-D array becomes the table without a copy.
    """
    index = pd.Index(check_time_axis(time, source), name="time")
    if keys is None:
        keys = list(columns)
        columns = np.column_stack([np.asarray(columns[k], dtype=float) for k in keys]) if keys else \
            np.empty((len(index), 0))
    names = pd.MultiIndex.from_tuples(keys, names=LEVELS) if keys else pd.MultiIndex.from_tuples([], names=LEVELS)
    return pd.DataFrame(np.asarray(columns, dtype=float), index=index, columns=names, copy=False)


def merge_tables(raws: list[RawForces]) -> pd.DataFrame:
    """Return the outer join on time of the inputs' tables; a column given twice is an error.

    Missing samples become NaN here; the dataset builder rejects them in mapped columns.
    """
    seen: dict[tuple, Path] = {}
    for raw in raws:
        for key in raw.table.columns:
            if key in seen:
                raise FormatError(f"{raw.files[0]}: column {_label(key)!r} also comes from {seen[key]}; "
                                  "expected each zone's force in one input only")
            seen[key] = raw.files[0]
    tables = [raw.table for raw in raws if raw.table.shape[1]]
    if not tables:
        raise FormatError(f"{raws[0].files[0] if raws and raws[0].files else 'input'}: no force columns found")
    merged = pd.concat(tables, axis=1, join="outer", sort=True)
    return merged


def _label(key: tuple) -> str:
    return "/".join(part for part in key if part)
