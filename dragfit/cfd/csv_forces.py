"""A plain CSV layout for anything else: a time column [s], then one column per zone and component.

Header names follow the mapping rules (``seg01_x``, ``fx-seg01``, ``segment_3_pressure_y``);
the first column is the time (``time``, ``t``, ``time_s``, ``flow-time``). Forces in N.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from dragfit.atomic import atomic_write
from dragfit.cfd._text import check_increasing, parse_numeric_block, read_text_bytes
from dragfit.cfd.raw import RawForces, make_table
from dragfit.errors import FormatError

NAME = "csv"
SUFFIXES = (".csv",)
TIME_NAMES = ("time", "t", "time_s", "time [s]", "flow-time", "flow_time", "flow time")


def sniff(head: bytes) -> bool:
    """Return True if the first line is a comma-separated header starting with a time column."""
    first = head.lstrip(b"\xef\xbb\xbf").split(b"\n", 1)[0].decode("utf-8", "replace")
    return "," in first and first.split(",")[0].strip().strip('"').lower() in TIME_NAMES


def read(path) -> RawForces:
    """Return the columns of a CSV force file; time strictly increasing."""
    path = Path(path)
    digests: dict = {}
    data = read_text_bytes(path, digests).lstrip(b"\xef\xbb\xbf")
    head, _, body = data.partition(b"\n")
    names = [n.strip() for n in next(csv.reader(io.StringIO(head.decode("utf-8", "replace"))))]
    if not names or names[0].lower() not in TIME_NAMES:
        raise FormatError(f"{path}: line 1: first column {names[0] if names else ''!r}; expected a time column "
                          f"named one of {list(TIME_NAMES)}")
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise FormatError(f"{path}: line 1: duplicate column names {duplicates}; expected unique names")
    if len(names) < 2:
        raise FormatError(f"{path}: line 1: only a time column; expected per-segment force columns after it")
    values = parse_numeric_block(body, len(names), path, 2, sep=",")
    if not len(values):
        raise FormatError(f"{path}: header but no data rows; expected rows of {len(names)} numbers")
    time = values[:, 0]
    check_increasing(time, path, 2)
    return RawForces(table=make_table(time, {(n, "", ""): values[:, j + 1] for j, n in enumerate(names[1:])},
                                      source=path),
                     files=[path], format=NAME, solver="unknown (CSV)", digests=digests)


def write(path, time, forces_by_zone: dict, *, name: str = "{zone}_{c}", number_format=repr) -> Path:
    """Write a CSV force file; return the path.

    time : (n_time,) float [s]; forces_by_zone : {zone: (n_time, 3) float} [N]; columns
    ``name.format(zone=..., c=x|y|z)`` (``seg01_x``).
    """
    time = np.asarray(time, dtype=float)
    cols, series = ["time"], [time]
    for zone, arr in forces_by_zone.items():
        arr = np.asarray(arr, dtype=float).reshape(len(time), 3)
        for j, c in enumerate("xyz"):
            cols.append(name.format(zone=zone, c=c))
            series.append(arr[:, j])
    with atomic_write(path) as out:
        out.write(",".join(cols) + "\n")
        for i in range(len(time)):
            out.write(",".join(number_format(float(s[i])) for s in series) + "\n")
    return Path(path)
