"""Fluent XY plot files (``.xy``): one block per curve, ``((xy/key/label "name")``, x<TAB>y rows, ``)``.

For force monitors the x column is the flow time [s] and each curve one zone and component
(``fx-seg01``). Blocks may differ in length and be unsorted; points are sorted by x, curves
aligned on the union of their x values (missing points are NaN, rejected later for mapped
curves).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd

from dragfit.atomic import atomic_write
from dragfit.cfd._text import line_of, parse_numeric_block, read_text_bytes
from dragfit.cfd.raw import RawForces, make_table
from dragfit.errors import FormatError

NAME = "fluent-xy"
SUFFIXES = (".xy",)
_BLOCK = re.compile(rb'^\(\(xy/key/label\s+"([^"]*)"\)?[ \t]*$', re.M)


def sniff(head: bytes) -> bool:
    """Return True if the file starts like a Fluent XY plot file."""
    start = head.lstrip(b"\xef\xbb\xbf \t\n")
    return start.startswith((b"(title", b"(labels", b"((xy/key/label"))


def read(path) -> RawForces:
    """Return one column per curve, indexed by the sorted union of the curves' x values [s]."""
    path = Path(path)
    digests: dict = {}
    data = read_text_bytes(path, digests)
    starts = list(_BLOCK.finditer(data))
    if not starts:
        raise FormatError(f"{path}: no ((xy/key/label \"...\") block; expected Fluent XY curves")
    curves: dict[str, pd.Series] = {}
    for match in starts:
        label = match[1].decode("utf-8", "replace")
        begin = match.end() + 1
        close = re.compile(rb"^\)[ \t]*$", re.M).search(data, begin)
        if close is None:
            raise FormatError(f"{path}: line {line_of(data, match.start())}: curve {label!r} not closed by ')'; "
                              "expected a ')' line after its points (truncated file?)")
        if label in curves:
            raise FormatError(f"{path}: line {line_of(data, match.start())}: curve {label!r} appears twice; "
                              "expected unique curve labels")
        values = parse_numeric_block(data[begin:close.start()], 2, path, line_of(data, begin), "values (x, y)")
        if not len(values):
            raise FormatError(f"{path}: line {line_of(data, match.start())}: curve {label!r} has no points")
        series = pd.Series(values[:, 1], index=values[:, 0]).sort_index(kind="stable")
        if series.index.has_duplicates:
            raise FormatError(f"{path}: curve {label!r}: x value {float(series.index[series.index.duplicated()][0])!r} "
                              "appears twice; expected one point per time")
        curves[label] = series
    union = pd.concat(curves.values(), axis=1, join="outer", sort=True)  # the union of the curves' x values
    table = make_table(union.index, union.to_numpy(), [(label, "", "") for label in curves], source=path)
    return RawForces(table=table, files=[path], format=NAME, solver="Fluent", digests=digests)


def write(path, time, forces_by_zone: dict, *, name: str = "f{c}-{zone}", title: str = "Force",
          number_format=repr) -> Path:
    """Write an XY file with one curve per zone and component; return the path.

    time : (n_time,) float [s]; forces_by_zone : {zone: (n_time, 3) float} [N].
    """
    time = np.asarray(time, dtype=float)
    with atomic_write(path) as out:
        out.write(f'(title "{title}")\n(labels "Flow Time" "{title}")\n')
        for zone, arr in forces_by_zone.items():
            arr = np.asarray(arr, dtype=float).reshape(len(time), 3)
            for j, c in enumerate("xyz"):
                out.write(f'\n((xy/key/label "{name.format(c=c, zone=zone)}")\n')
                out.writelines(f"{number_format(float(t))}\t{number_format(float(v))}\n"
                               for t, v in zip(time, arr[:, j]))
                out.write(")\n")
    return Path(path)
