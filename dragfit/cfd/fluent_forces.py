"""The Fluent force report (Reports > Forces, printed or written): one steady snapshot per zone.

Sections ``Forces - Direction Vector (1 0 0)`` (one component per section) or a vector table
of ``(x y z)`` triplets, and ``Moments - Moment Center (..) Moment Axis (0 0 1)``; a header
``Zone Pressure Viscous Total ...`` (forces, then coefficients of the same names), one row per
zone, a dashed rule and a ``Net`` row. Columns are read by header name, never by position.
The report has no time: it is one sample at t = 0 (a converged steady or MRF solution).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from dragfit.atomic import atomic_write
from dragfit.cfd._text import read_text_bytes
from dragfit.cfd.raw import RawForces, make_table
from dragfit.errors import FormatError

NAME = "fluent-forces"
SUFFIXES = (".frp", ".txt")
_SECTION = re.compile(r"^\s*(Forces|Moments)\s*(-.*)?$")  # not the units line "Forces [N]  Coefficients"
_VECTOR = re.compile(r"\(\s*([-+0-9.eEdD]+)\s+([-+0-9.eEdD]+)\s+([-+0-9.eEdD]+)\s*\)")
_PARTS = {"pressure": "_pressure", "viscous": "_viscous", "total": ""}
_AXES = {(1.0, 0.0, 0.0): "x", (0.0, 1.0, 0.0): "y", (0.0, 0.0, 1.0): "z"}


def sniff(head: bytes) -> bool:
    """Return True if the text has a force-report section heading and a ``Zone`` header."""
    text = head.decode("utf-8", "replace")
    return bool(re.search(r"^\s*(Forces|Moments)\s*(-.*)?$", text, re.M)) and bool(re.search(r"^\s*Zone\s", text, re.M))


def _axis(text: str, path: Path, line: int) -> str | None:
    """Return x/y/z of the section's direction vector or moment axis; None for a vector table."""
    vectors = _VECTOR.findall(text)
    if not vectors:
        return None
    vec = tuple(float(v) for v in vectors[-1])  # Moments: the axis is the last vector of the heading
    norm = float(np.linalg.norm(vec))
    key = tuple(round(v / norm, 12) for v in vec) if norm else vec
    if key not in _AXES:
        raise FormatError(f"{path}: line {line}: direction {vec}; expected a coordinate axis (1 0 0), (0 1 0) or "
                          "(0 0 1) so that the column is one force component")
    return _AXES[key]


def _header_columns(line: str, path: Path, lineno: int) -> dict[str, int]:
    """Return ``{part: field index}`` of the first Pressure/Viscous/Total columns (forces, not coefficients)."""
    names = line.split()[1:]
    found: dict[str, int] = {}
    for i, name in enumerate(names):
        low = name.lower()
        for part in _PARTS:
            if low.startswith(part) and "coef" not in low and part not in found:
                found[part] = i
    if "total" not in found and not {"pressure", "viscous"} <= set(found):
        raise FormatError(f"{path}: line {lineno}: header {names}; expected columns named Pressure, Viscous, Total")
    return found


def read(path) -> RawForces:
    """Return the report's columns (zone, force[_part]/moment[_part], component) at t = 0."""
    path = Path(path)
    digests: dict = {}
    lines = read_text_bytes(path, digests).decode("utf-8", "replace").split("\n")
    columns: dict[tuple[str, str, str], np.ndarray] = {}
    kind = axis = header = None
    for lineno, line in enumerate(lines, 1):
        section = _SECTION.match(line)
        stripped = line.strip()
        if section and not stripped.startswith("Zone"):
            kind, axis, header = section[1][:-1].lower(), _axis(section[2] or "", path, lineno), None
        elif stripped.split()[:1] == ["Zone"] and kind:
            header = _header_columns(stripped, path, lineno)
        elif header is not None and stripped and not set(stripped) <= set("- "):
            _row(stripped, kind, axis, header, columns, path, lineno)
        elif header is not None and not stripped:
            header = None
    if not columns:
        raise FormatError(f"{path}: no force rows; expected 'Forces - Direction Vector (1 0 0)', a 'Zone Pressure "
                          "Viscous Total' header and a row per zone")
    return RawForces(table=make_table([0.0], columns, source=path), files=[path], format=NAME, solver="Fluent",
                     digests=digests)


def _row(text, kind, axis, header, columns, path, lineno) -> None:
    zone, rest = (text.split(None, 1) + [""])[:2]
    if axis is None:
        vectors = _VECTOR.findall(rest)
        fields = [[_num(v, path, lineno) for v in vec] for vec in vectors]
        comps = "xyz"
    else:
        fields = [[_num(v, path, lineno)] for v in rest.split()]
        comps = axis
    for part, index in header.items():
        if index >= len(fields):
            raise FormatError(f"{path}: line {lineno}: zone {zone!r} has {len(fields)} values; expected a "
                              f"{part} column at position {index + 1}")
        for c, value in zip(comps, fields[index]):
            key = (zone, kind + _PARTS[part], c)
            if key in columns:
                raise FormatError(f"{path}: line {lineno}: zone {zone!r} {kind} {part} {c} given twice")
            columns[key] = np.array([value])


def _num(text: str, path: Path, lineno: int) -> float:
    try:
        value = float(text.replace("d", "e").replace("D", "e"))
    except ValueError:
        raise FormatError(f"{path}: line {lineno}: {text!r} is not a number") from None
    if not np.isfinite(value):
        raise FormatError(f"{path}: line {lineno}: {text!r}: expected a finite number")
    return value


def write(path, forces_by_zone: dict, *, pressure_by_zone: dict | None = None, number_format=repr) -> Path:
    """Write a force report with one Direction Vector section per axis; return the path.

    forces_by_zone : {zone: (3,) float} total force [N]; ``pressure_by_zone`` the pressure part
    (default: all pressure). A ``Net`` row sums the zones, as Fluent writes it.
    """
    zones = {z: np.asarray(f, dtype=float).reshape(3) for z, f in forces_by_zone.items()}
    pressure = {z: np.asarray((pressure_by_zone or {}).get(z, f), dtype=float).reshape(3) for z, f in zones.items()}
    def fmt(value) -> str:
        return number_format(float(value))

    with atomic_write(path) as out:
        for j, vec in enumerate(("(1 0 0)", "(0 1 0)", "(0 0 1)")):
            out.write(f"\n                     Forces - Direction Vector {vec}\n")
            out.write("                     Forces [N]                                   Coefficients\n")
            out.write("Zone                 Pressure     Viscous      Total        Pressure     Viscous      Total\n")
            for z, f in zones.items():
                p, v = pressure[z][j], f[j] - pressure[z][j]
                out.write(f"{z:<20} {fmt(p)} {fmt(v)} {fmt(f[j])} {fmt(p * 2)} {fmt(v * 2)} {fmt(f[j] * 2)}\n")
            net = [sum(pressure[z][j] for z in zones), sum(zones[z][j] - pressure[z][j] for z in zones)]
            out.write("-" * 20 + " " + " ".join(["-" * 12] * 6) + "\n")
            out.write(f"{'Net':<20} {fmt(net[0])} {fmt(net[1])} {fmt(net[0] + net[1])} 0 0 0\n")
    return Path(path)
