"""OpenFOAM v1912 ``surfaces`` output: legacy ASCII VTK POLYDATA of the arm's wall faces, per time.

``postProcessing/armSurfaces/<time>/arm.vtk`` (:mod:`dragfit.cfd.surface_output`): POINTS,
POLYGONS and CELL_DATA arrays ``p`` [m^2/s^2] and ``wallShearStress`` [m^2/s^2], both kinematic
(incompressible solver), 10 significant digits. Face-area vectors come from the polygons (sum of
p_k x p_k+1 / 2), centroids as OpenFOAM's (area-weighted centroids of the fan of triangles around
the vertex mean). The polygons keep the patch's orientation, out of the fluid domain (into the
arm). meshio 5 does not read POLYDATA, hence this reader.
"""

from __future__ import annotations

import io
import re
from pathlib import Path

import numpy as np
import pandas as pd

from dragfit.cfd.raw import SurfaceFrame
from dragfit.errors import FormatError
from dragfit.inputs import read_bytes

NAME = "openfoam-surface"


class _Polygons:
    """Connectivity of the faces, grouped by vertex count (parsed once, reused while the text is the same)."""

    def __init__(self, block: bytes, n_faces: int, source: str):
        numbers = _numbers(block, source, "POLYGONS", dtype=np.int64)
        if n_faces < 1:
            raise FormatError(f"{source}: POLYGONS 0: no faces; expected the arm's wall faces")
        starts = np.empty(n_faces, dtype=np.int64)
        pos = 0
        # each record is "k i_0 .. i_k-1": walk the counts (n_faces steps, once per run)
        for f in range(n_faces):
            if pos >= numbers.size:
                break
            starts[f] = pos
            pos += int(numbers[pos]) + 1
        if pos != numbers.size or f != n_faces - 1:
            raise FormatError(f"{source}: POLYGONS holds {numbers.size} numbers; the {n_faces} face counts "
                              "need another number")
        sizes = numbers[starts]
        self.groups = []  # (face indices, (F_k, k) vertex indices) per vertex count k
        for k in np.unique(sizes):
            faces = np.flatnonzero(sizes == k)
            self.groups.append((faces, numbers[starts[faces, None] + 1 + np.arange(k)]))
        self.block = block
        self.n_faces = n_faces

    def areas(self, points):
        """Return the area vectors (F, 3) [m^2]: sum of p_i x p_i+1 / 2 (exact for any polygon, planar or not)."""
        areas = np.empty((self.n_faces, 3))
        for faces, conn in self.groups:
            P = points[conn]
            areas[faces] = 0.5 * _cross(P, np.roll(P, -1, axis=1)).sum(axis=1)
        return areas

    def geometry(self, points):
        """Return centroids (F, 3) [m] and area vectors (F, 3) [m^2] of the polygons on ``points``.

        OpenFOAM's face geometry: the fan of triangles (vertex mean, p_i, p_i+1), its summed area
        vector, and the area-weighted mean of its triangle centroids.
        """
        centres, areas = np.empty((self.n_faces, 3)), np.empty((self.n_faces, 3))
        for faces, conn in self.groups:
            P = points[conn]                         # (F_k, k, 3)
            Q = np.roll(P, -1, axis=1)
            mean = P.mean(axis=1, keepdims=True)
            tri = 0.5 * _cross(P - mean, Q - mean)
            weight = np.linalg.norm(tri, axis=2)
            total = weight.sum(axis=1)
            areas[faces] = tri.sum(axis=1)
            centroid = np.einsum("fk,fkd->fd", weight, (mean + P + Q) / 3.0)
            centres[faces] = centroid / np.where(total > 0, total, 1.0)[:, None]
        return centres, areas


def _numbers(block: bytes, source: str, what: str, dtype=float) -> np.ndarray:
    try:
        return np.array(block.split(), dtype=dtype)
    except ValueError:
        raise FormatError(f"{source}: {what}: non-numeric entries; expected numbers") from None


def _floats(block: bytes, count: int, source: str, what: str) -> np.ndarray:
    """Return the ``count`` numbers of a block of rows of whitespace-separated floats.

    pandas' C tokenizer reads such rows at about twice the speed of ``bytes.split`` and numpy.
    """
    first = block.lstrip(b"\n").split(b"\n", 1)[0]
    width = max(1, len(first.split()))
    try:
        table = pd.read_csv(io.BytesIO(block), sep=" ", header=None, names=range(width), engine="c",
                            dtype=float, skip_blank_lines=True)
    except (ValueError, pd.errors.ParserError):
        raise FormatError(f"{source}: {what}: non-numeric entries or rows longer than the first; "
                          "expected numbers") from None
    values = table.to_numpy().ravel()
    found = int(np.count_nonzero(~np.isnan(values)))
    if found != count or np.isnan(values[:count]).any():
        raise FormatError(f"{source}: {what}: {found} numbers; expected {count}")
    return values[:count]


def _cross(a, b):
    """Return a x b over the last axis (explicit: np.cross is several times slower here)."""
    return np.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1], a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)


def _section(data: bytes, keyword: bytes, source: str) -> tuple[int, int, int]:
    """Return (start of the line, end of the line, count) of the line ``KEYWORD count ...``."""
    at = data.find(b"\n" + keyword + b" ")
    if at < 0:
        raise FormatError(f"{source}: section {keyword.decode()} missing; expected POINTS, POLYGONS and CELL_DATA")
    end = data.find(b"\n", at + 1)
    try:
        return at + 1, end, int(data[at + 1:end].split()[1])
    except (IndexError, ValueError):
        raise FormatError(f"{source}: line {data[at + 1:end][:40]!r}: expected '{keyword.decode()} <count> ...'") from None


def read_vtk_polydata(path, fields=("p", "wallShearStress"), polygons: _Polygons | None = None):
    """Return ``({field: array}, points, polygons)`` of one legacy ASCII VTK POLYDATA file.

    fields : CELL_DATA FIELD arrays to return, (F,) for one component, (F, k) for k.
    polygons : the connectivity of the previous file, reused when this file's is identical.
    """
    source = str(path)
    data = read_bytes(path, "a legacy VTK surface file")
    if not data.startswith(b"# vtk DataFile") or b"DATASET POLYDATA" not in data[:400]:
        raise FormatError(f"{source}: not a legacy VTK POLYDATA file; expected OpenFOAM's surfaces output "
                          "(surfaceFormat vtk, legacy true, format ascii)")
    if b"\nASCII" not in data[:400]:
        raise FormatError(f"{source}: binary legacy VTK; expected format ascii, as the surface output of dragfit cfd "
                          "setup writes it")
    p0, p1, n_points = _section(data, b"POINTS", source)
    f0, f1, n_faces = _section(data, b"POLYGONS", source)
    c0, c1, _ = _section(data, b"CELL_DATA", source)
    points = _floats(data[p1:f0], 3 * n_points, source, "POINTS")
    block = data[f1:c0]
    if polygons is None or polygons.n_faces != n_faces or polygons.block != block:
        polygons = _Polygons(block, n_faces, source)
    values = _cell_fields(data[c1:], n_faces, source)
    missing = [f for f in fields if f not in values]
    if missing:
        raise FormatError(f"{source}: CELL_DATA lacks {missing} (found {sorted(values)}); expected {list(fields)}")
    return {f: values[f] for f in fields}, points.reshape(n_points, 3), polygons


def _cell_fields(text: bytes, n_faces: int, source: str) -> dict:
    """Return the arrays of ``FIELD FieldData m`` then m times (``name ncomp ntuples type``, values)."""
    head = text.lstrip().split(b"\n", 1)
    words = head[0].split()
    if len(words) != 3 or words[0] != b"FIELD":
        raise FormatError(f"{source}: CELL_DATA: expected 'FIELD FieldData <count>' arrays")
    rest, out = head[1] if len(head) > 1 else b"", {}
    for _ in range(int(words[2])):
        line, _, rest = rest.lstrip(b"\n").partition(b"\n")
        try:
            name, ncomp, ntuples, _kind = line.split()
            ncomp, ntuples = int(ncomp), int(ntuples)
        except ValueError:
            raise FormatError(f"{source}: CELL_DATA: header {line[:40]!r}; expected 'name ncomp ntuples type'") from None
        if ntuples != n_faces:
            raise FormatError(f"{source}: field {name.decode()}: {ntuples} tuples; expected one per face ({n_faces})")
        # the block ends at the next header line, the first line starting with a letter
        end = _block_end(rest)
        arr = _floats(rest[:end], ncomp * ntuples, source, f"field {name.decode()}")
        out[name.decode()] = arr if ncomp == 1 else arr.reshape(n_faces, ncomp)
        rest = rest[end:]
    return out


_LINE_OF_LETTERS = re.compile(rb"\n[A-Za-z_]")  # a line that starts with a letter: the next array's header


def _block_end(text: bytes) -> int:
    match = _LINE_OF_LETTERS.search(text)
    return match.start() + 1 if match else len(text)


def surface_files(folder) -> list[tuple[float, Path]]:
    """Return ``[(time [s], file)]`` of ``folder/<time>/<surface>.vtk``, in time order."""
    folder = Path(folder)
    found = []
    for sub in folder.iterdir() if folder.is_dir() else []:
        try:
            t = float(sub.name)
        except ValueError:
            continue
        files = sorted(sub.glob("*.vtk"))
        if len(files) != 1:
            raise FormatError(f"{sub}: {len(files)} .vtk files; expected one surface per time")
        found.append((t, files[0]))
    if not found:
        raise FormatError(f"{folder}: no <time>/<surface>.vtk; expected the surface output of a case that "
                          "'dragfit cfd setup' wrote with it (docs/cfd.md), after a run")
    return sorted(found)


def frames(folder):
    """Yield a :class:`SurfaceFrame` per time of an OpenFOAM ``surfaces`` output folder (kinematic fields).

    Centroids are computed for the first file and whenever the connectivity changes (the segment
    assignment needs them then only); other frames carry ``centres = None``.
    """
    polygons = None
    for t, path in surface_files(folder):
        previous = polygons
        values, points, polygons = read_vtk_polydata(path, polygons=polygons)
        if polygons is previous:
            centres, areas = None, polygons.areas(points)
        else:
            centres, areas = polygons.geometry(points)
        yield SurfaceFrame(t, centres, areas, values["p"], values["wallShearStress"])
