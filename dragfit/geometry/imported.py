"""A user's arm from CAD: a closed surface and its centreline, cut into dragfit's segments.

``dragfit mesh import SURFACE --centreline LINE.csv --segments N`` (docs/cli.md). The surface is any
closed triangle mesh that trimesh (STL, OBJ, PLY, OFF, GLB) or meshio (VTU, VTK, Gmsh, ...) reads;
the centreline is a CSV with columns ``x_m,y_m,z_m`` from base to tip, or, with ``--axis straight``,
the surface's principal axis from its wider end to the other.

Checked on entry: the surface is watertight and one body, its size is plausible in metres, and
the centreline lies inside it. The arm is then moved into the CFD frame of docs/model.md section 2
(base centre at the origin, base tangent along +x, the bend, or the ``normal`` hint, toward +y,
rotation about +z) and cut into N segments of equal centreline arclength; every face goes to the
segment of its centroid's closest point on the centreline (the base cap, facing -x at the base,
gets its own region). Per segment: l_i = L / N, d_i the area-equivalent diameter
sqrt(4 A / pi) of the cross-section at the segment centre (sliced normal to the centreline),
c_i = (l_i D) / (d_i L) with D the base diameter (the section at the base) and L the centreline
length, centre, tangent and in-plane normal at mid-arclength, and wetted area.

The result is a :class:`ImportedArm`, which the writers of :mod:`dragfit.geometry.export` take
like a :class:`~dragfit.geometry.arm.SegmentedArm`, so ``mesh import`` writes what ``mesh`` writes.
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

import meshio
import numpy as np
import pandas as pd
import trimesh

from dragfit.atomic import sha256_file
from dragfit.errors import FormatError, InputError, ParameterError
from dragfit.inputs import read_bytes, read_json, regular_size
from dragfit.limits import check
from dragfit.geometry.arm import BASE, SegmentedArm, patch_name
from dragfit.geometry.centreline import in_plane_normals
from dragfit.geometry.manifest import IMPORTED as CONFIGURATION, ROTATION_AXIS, SCHEMA
from dragfit.geometry.parameters import ArmParameters, Bend
from dragfit.geometry.segments import COLUMNS, aspect_factor, table_of

CENTRELINE_COLUMNS = ("x_m", "y_m", "z_m")
#: Plausible arm sizes: the longest bounding-box side of the surface. [m]
SIZE_RANGE_M = (1e-3, 10.0)
#: Suffixes trimesh reads natively; every other suffix goes through meshio.
TRIMESH_SUFFIXES = (".stl", ".obj", ".ply", ".off", ".glb", ".gltf")
#: Centreline points tested for lying inside the surface, between 1 % and 99 % of its length.
N_INSIDE_PROBES = 101


@dataclass(frozen=True)
class ImportedArm(SegmentedArm):
    """A user's arm in the CFD frame, segmented by dragfit (see the module docstring).

    params : ArmParameters
        The equivalent plain frustum (base diameter D, length L, tip ratio d_n / D, N segments):
        it sizes the CFD domain and mesh; the arm's own shape is ``mesh`` and ``segments``.
    centreline : (m, 3) float
        The centreline in the CFD frame, base to tip. [m]
    source : dict
        Where the arm came from: files with SHA-256, axis, scale and the transform applied.
    """

    centreline: np.ndarray = None
    source: dict = None

    @property
    def patch_names(self) -> list[str]:
        """Return ``seg01``..``segNN``, then ``base`` if the surface has a flat base cap."""
        names = super().patch_names
        return names if np.any(self.face_segment == BASE) else names[:-1]

    @property
    def name(self) -> str:
        """Return the arm's name, the stem of its files (the surface file's by default)."""
        return self.source["name"]

    def geometry(self) -> dict:
        """Return the geometry record: the dragfit.geometry/1 fields plus the segment table."""
        return imported_record(self.name, self.params, self.segments, self.centreline, self.source)


def imported_record(name: str, params: ArmParameters, segments: pd.DataFrame, centreline, source: dict) -> dict:
    """Return the geometry record of an imported arm (schema dragfit.geometry/1, configuration imported)."""
    return {
        "schema": SCHEMA, "configuration": CONFIGURATION, "name": name,
        "parameters": params.to_dict(), "bend": dataclasses.asdict(Bend()),
        "rotation_axis": ROTATION_AXIS,
        "frame": "base centre at the origin, base tangent along +x, rotation about +z, bend toward +y",
        "segments": json.loads(segments.to_json(orient="records", double_precision=15)),
        "centreline_m": np.asarray(centreline, dtype=float).round(15).tolist(),
        "source": source,
    }


# --- reading and checking ------------------------------------------------------------------

def read_surface(path, scale: float = 1.0) -> trimesh.Trimesh:
    """Return the triangle surface in ``path``, coordinates multiplied by ``scale``. [m]"""
    path = Path(path)
    check("file_bytes", regular_size(path, "a closed surface (STL, OBJ, PLY, VTU, ...)", InputError), str(path))
    try:
        if path.suffix.lower() in TRIMESH_SUFFIXES:
            mesh = trimesh.load(path, force="mesh", process=True)
        else:
            mesh = _meshio_surface(meshio.read(path))
    except InputError:
        raise
    except Exception as exc:  # the readers raise many types; the message names the file either way
        raise InputError(f"{path}: not a readable surface ({type(exc).__name__}: {exc})") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise InputError(f"{path}: holds no triangles; expected a closed triangle surface")
    mesh.apply_scale(float(scale))
    # weld vertices closer than 1e-7 of the size: CAD exports and multi-solid STLs repeat shared
    # vertices with round-off differences that would leave the surface open
    extent = float(np.ptp(mesh.vertices, axis=0).max())
    if extent > 0:
        mesh.merge_vertices(digits_vertex=int(-math.floor(math.log10(1e-7 * extent))))
    return mesh


def _meshio_surface(m: meshio.Mesh) -> trimesh.Trimesh:
    faces = []
    for block in m.cells:
        if block.type == "triangle":
            faces.append(block.data)
        elif block.type == "quad":
            faces.append(block.data[:, [0, 1, 2]])
            faces.append(block.data[:, [0, 2, 3]])
    if not faces:
        raise InputError(f"no triangle or quad cells (found {', '.join(b.type for b in m.cells) or 'none'})")
    return trimesh.Trimesh(m.points[:, :3], np.concatenate(faces), process=True)


def check_surface(mesh: trimesh.Trimesh, source: str) -> trimesh.Trimesh:
    """Return ``mesh`` (outward normals) if it is one closed body of plausible size in metres."""
    if not mesh.is_watertight:
        raise InputError(f"{source}: the surface is open (not watertight: some edges have one face); "
                         "expected a closed surface enclosing the arm")
    bodies = mesh.body_count
    if bodies != 1:
        raise InputError(f"{source}: the surface has {bodies} separate bodies; expected one closed arm")
    if not mesh.is_winding_consistent:
        raise InputError(f"{source}: the face orientations are inconsistent; expected a consistently wound surface")
    size = float(np.ptp(mesh.vertices, axis=0).max())
    lo, hi = SIZE_RANGE_M
    if not lo <= size <= hi:
        hint = " (in mm? use scale 0.001)" if size > hi else " (use scale to convert to m)"
        raise InputError(f"{source}: the surface is {size:.6g} long; expected an arm of {lo:g} to {hi:g} m{hint}",
                         options=("scale",))
    if mesh.volume < 0:
        mesh.invert()
    return mesh


def read_centreline(path) -> np.ndarray:
    """Return the centreline points (m, 3) [m] of a CSV with columns ``x_m,y_m,z_m``, base to tip."""
    path = Path(path)
    data = read_bytes(path, "a CSV with columns x_m,y_m,z_m", error=InputError)
    try:
        table = pd.read_csv(io.BytesIO(data))
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not a CSV ({exc}); expected columns x_m,y_m,z_m") from None
    missing = [c for c in CENTRELINE_COLUMNS if c not in table.columns]
    if missing:
        raise InputError(f"{path}: columns {missing} missing (found {list(table.columns)}); expected x_m,y_m,z_m")
    try:
        points = table[list(CENTRELINE_COLUMNS)].to_numpy(dtype=float)
    except ValueError:
        raise InputError(f"{path}: non-numeric entries in x_m,y_m,z_m; expected coordinates in m") from None
    bad = np.flatnonzero(~np.isfinite(points).all(axis=1))
    if bad.size:
        raise InputError(f"{path}: line {bad[0] + 2}: coordinate not finite; expected numbers in m")
    return check_centreline(points, str(path))


#: The most an imported centreline may turn from base to tip [rad], a parametric bend's limit (270 deg):
#: beyond it the line loops, and its arclength is no arm's length.
MAX_TOTAL_TURN = 1.5 * math.pi


def check_centreline(points, source: str) -> np.ndarray:
    """Return ``points`` (m, 3) [m] with repeated points removed; at least two distinct points.

    Refused (InputError naming ``source``): more points than the limit ``centreline_points`` (3
    million once took minutes per face), a step that turns back on the one before (by 90 deg or
    more: a zigzag or a reversal, whose arclength counts the arm twice), and a total turn beyond
    :data:`MAX_TOTAL_TURN` (a loop).
    """
    points = np.asarray(points, dtype=float)
    check("centreline_points", len(points), f"{source}: the centreline")
    step = np.linalg.norm(np.diff(points, axis=0), axis=1)
    points = points[np.concatenate([[True], step > 0])]
    if len(points) < 2:
        raise InputError(f"{source}: the centreline has fewer than two distinct points; expected base to tip")
    steps = np.diff(points, axis=0)
    units = steps / np.linalg.norm(steps, axis=1, keepdims=True)
    cosines = np.clip(np.einsum("ka,ka->k", units[:-1], units[1:]), -1.0, 1.0)
    back = np.flatnonzero(cosines <= 0.0)
    if back.size:
        k = int(back[0]) + 1
        raise InputError(f"{source}: the centreline turns back by {math.degrees(math.acos(cosines[k - 1])):.0f} deg "
                         f"at point {k + 1} ({np.array2string(points[k], precision=4)} m); expected a line that "
                         "advances from base to tip (no zigzag, no reversal)")
    total = float(np.sum(np.arccos(cosines)))
    if total > MAX_TOTAL_TURN:
        raise InputError(f"{source}: the centreline turns by {math.degrees(total):.0f} deg in all; expected at most "
                         f"{math.degrees(MAX_TOTAL_TURN):.0f} deg from base to tip (a loop or a zigzag is no arm's centreline)")
    return points


def check_inside(mesh: trimesh.Trimesh, line, source: str) -> None:
    """Raise unless the centreline between 1 % and 99 % of its length lies inside the closed ``mesh``."""
    s = arclength(line)
    probes, _ = point_at(line, np.linspace(0.01, 0.99, N_INSIDE_PROBES) * s[-1])
    outside = np.flatnonzero(winding_number(mesh, probes) < 0.5)
    if outside.size:
        k = outside[0]
        raise InputError(f"{source}: the centreline leaves the body at {100 * (0.01 + 0.98 * k / (N_INSIDE_PROBES - 1)):.0f} % "
                         f"of its length (point {np.array2string(probes[k], precision=4)} m is outside the surface); "
                         "expected a centreline inside the arm, in the surface's frame and units")


def winding_number(mesh: trimesh.Trimesh, points) -> np.ndarray:
    """Return the generalised winding number (k,) of the closed ``mesh`` at ``points`` (k, 3): 1 inside, 0 outside.

    The sum of the triangles' signed solid angles over 4 pi (Van Oosterom and Strackee, 1983):
    exact for any closed, consistently wound surface, and independent of ray-casting libraries.
    """
    tri = mesh.triangles  # (F, 3, 3)
    out = np.empty(len(points))
    for k, p in enumerate(np.asarray(points, dtype=float)):
        a, b, c = (tri[:, i] - p for i in range(3))
        la, lb, lc = (np.linalg.norm(v, axis=1) for v in (a, b, c))
        num = np.einsum("ij,ij->i", a, np.cross(b, c))
        den = la * lb * lc + np.einsum("ij,ij->i", a, b) * lc + np.einsum("ij,ij->i", b, c) * la \
            + np.einsum("ij,ij->i", c, a) * lb
        out[k] = 2.0 * np.arctan2(num, den).sum() / (4.0 * math.pi)
    return out


# --- the centreline -------------------------------------------------------------------------

def arclength(line) -> np.ndarray:
    """Return the arclength (m,) [m] at every point of the polyline ``line`` (m, 3)."""
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(line, axis=0), axis=1))])


def point_at(line, s):
    """Return positions (k, 3) [m] and unit tangents (k, 3) of the polyline at arclengths ``s`` (k,) [m]."""
    cum = arclength(line)
    s = np.clip(np.asanyarray(s, dtype=float), 0.0, cum[-1])
    i = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(line) - 2)
    step = line[i + 1] - line[i]
    frac = ((s - cum[i]) / (cum[i + 1] - cum[i]))[:, None]
    return line[i] + frac * step, step / np.linalg.norm(step, axis=1, keepdims=True)


def project(line, points, chunk: int = 4_000_000) -> np.ndarray:
    """Return the arclength (k,) [m] of each point's closest point on the polyline ``line``.

    Exact (closest point over every polyline piece), in chunks of ``chunk`` point-piece pairs.
    """
    a, b = line[:-1], line[1:]
    ab = b - a
    length = np.linalg.norm(ab, axis=1)
    cum = arclength(line)[:-1]
    points = np.asarray(points, dtype=float)
    out = np.empty(len(points))
    rows = max(1, chunk // len(ab))
    for start in range(0, len(points), rows):
        p = points[start:start + rows, None, :]
        t = np.clip(np.einsum("kjd,jd->kj", p - a, ab) / length**2, 0.0, 1.0)
        dist = np.linalg.norm(a + t[..., None] * ab - p, axis=2)
        j = np.argmin(dist, axis=1)
        out[start:start + rows] = cum[j] + t[np.arange(len(j)), j] * length[j]
    return out


def principal_axis_line(mesh: trimesh.Trimesh, base_at=None) -> np.ndarray:
    """Return the straight centreline (2, 3) [m] along the surface's principal axis.

    The axis is that of the smallest principal moment of inertia through the centroid, from
    the end of the surface's extent nearer ``base_at`` (a point [m]) or, by default, from
    the wider end (larger mean distance of the vertices near it from the axis).
    """
    centre = mesh.center_mass
    axis = mesh.principal_inertia_vectors[np.argmin(mesh.principal_inertia_components)]
    rel = mesh.vertices - centre
    x = rel @ axis
    ends = [centre + x.min() * axis, centre + x.max() * axis]
    if base_at is None:
        band = 0.1 * np.ptp(x)
        radius = np.linalg.norm(rel - np.outer(x, axis), axis=1)
        wide_low = radius[x <= x.min() + band].mean() >= radius[x >= x.max() - band].mean()
        base_first = bool(wide_low)
    else:
        base_at = np.asarray(base_at, dtype=float)
        base_first = np.linalg.norm(ends[0] - base_at) <= np.linalg.norm(ends[1] - base_at)
    return np.array(ends if base_first else ends[::-1])


def cfd_transform(line, normal=None) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(origin (3,), R (3, 3))`` taking input coordinates to the CFD frame, x' = R (x - origin).

    Origin: the centreline's first point. Rows of R: e_x the base tangent; e_y the ``normal``
    hint (input frame) or, by default, the direction in which the centreline bends away from
    e_x (any perpendicular for a straight line), made perpendicular to e_x; e_z = e_x x e_y.
    """
    cum = arclength(line)
    ex = (line[1] - line[0]) / np.linalg.norm(line[1] - line[0])
    if normal is not None:
        hint = np.asarray(normal, dtype=float)
    else:
        off = line - line[0] - np.outer((line - line[0]) @ ex, ex)
        far = np.argmax(np.linalg.norm(off, axis=1))
        hint = off[far] if np.linalg.norm(off[far]) > 1e-6 * cum[-1] else np.eye(3)[np.argmin(np.abs(ex))]
    ey = hint - (hint @ ex) * ex
    if np.linalg.norm(ey) < 1e-9:
        raise ParameterError("normal", f" {hint.tolist()}: parallel to the base tangent; expected a direction across "
                             "the arm")
    ey /= np.linalg.norm(ey)
    return line[0].copy(), np.array([ex, ey, np.cross(ex, ey)])


# --- segmentation ---------------------------------------------------------------------------

def face_labels(mesh: trimesh.Trimesh, line, n_segments: int) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(labels, s)``: segment 1..N of every face (0 for the base cap) and its arclength [m].

    A face belongs to the equal-arclength bin of its centroid's closest centreline point; the
    base cap (:func:`base_cap`) is label 0.
    """
    s = project(line, mesh.triangles_center)
    L = arclength(line)[-1]
    labels = np.clip(np.floor(s / (L / n_segments)).astype(int) + 1, 1, n_segments)
    labels[base_cap(mesh.triangles_center, mesh.face_normals, line, L / n_segments)] = BASE
    return labels, s


def base_cap(centres, outward, line, l: float) -> np.ndarray:
    """Return the mask (F,) of the base cap's faces: facing -t at the base (outward normal within
    8 deg of it) and no further along t than 1 % of a segment length ``l`` [m].

    centres, outward : (F, 3) float  face centroids [m] and outward unit normals [-]
    """
    t0 = (line[1] - line[0]) / np.linalg.norm(line[1] - line[0])
    return (outward @ -t0 > math.cos(math.radians(8))) & ((centres - line[0]) @ t0 <= 0.01 * l)


def section_area(mesh: trimesh.Trimesh, faces, origin, normal) -> float:
    """Return the area [m^2] enclosed where the plane (origin, normal) cuts the given faces.

    The cut segments are oriented by their faces' outward normals (counter-clockwise about
    ``normal``), so the shoelace sum counts every loop with its own sign and no loop assembly
    is needed.
    """
    sub = mesh.submesh([faces], append=True, repair=False)
    lines, index = trimesh.intersections.mesh_plane(sub, normal, origin, return_faces=True)
    if len(lines) == 0:
        return 0.0
    a, b = lines[:, 0], lines[:, 1]
    outward = sub.face_normals[index]
    flip = np.einsum("ij,ij->i", np.cross(b - a, normal), outward) < 0
    a, b = np.where(flip[:, None], b, a), np.where(flip[:, None], a, b)
    return 0.5 * float(np.einsum("ij,j->i", np.cross(a - origin, b - a), normal).sum())


def equivalent_diameter(mesh, labels, s, line, s_cut, window: float) -> float:
    """Return sqrt(4 A / pi) [m] of the cross-section normal to the centreline at arclength ``s_cut``.

    Only the side faces whose arclength is within ``window`` [m] of the cut take part, so a
    bent arm's other parts that the plane also crosses do not count.
    """
    origin, tangent = point_at(line, [s_cut])
    near = np.flatnonzero((labels != BASE) & (np.abs(s - s_cut) <= window))
    area = section_area(mesh, near, origin[0], tangent[0])
    if area <= 0:
        raise InputError(f"centreline: no cross-section of the surface at arclength {s_cut:.6g} m; "
                         "expected the centreline inside the arm")
    return math.sqrt(4.0 * area / math.pi)


def base_diameter(mesh, labels, s, line, l: float) -> float:
    """Return D [m]: sqrt(4 A / pi) of the base cap, or of the section at 1 % of a segment without a cap.

    The cap is the exact base section; a slice at the base itself would graze the cap's edge.
    """
    cap = float(mesh.area_faces[labels == BASE].sum())
    if cap > 0:
        return math.sqrt(4.0 * cap / math.pi)
    return equivalent_diameter(mesh, labels, s, line, 0.01 * l, l)


def import_arm(mesh: trimesh.Trimesh, line, n_segments: int, *, name: str = CONFIGURATION,
               normal=None, source: dict | None = None) -> ImportedArm:
    """Return the segmented :class:`ImportedArm` of a checked surface and centreline (input frame). [m]"""
    if int(n_segments) != n_segments or not 1 <= n_segments <= 999:
        raise ParameterError("n_segments", f"expected a whole number of segments in 1..999, got {n_segments!r}")
    n_segments = int(n_segments)
    check_inside(mesh, line, name)
    origin, R = cfd_transform(line, normal)
    mesh = mesh.copy()
    mesh.vertices = (mesh.vertices - origin) @ R.T
    line = (line - origin) @ R.T
    labels, s = face_labels(mesh, line, n_segments)
    L = arclength(line)[-1]
    l = L / n_segments
    s_mid = (np.arange(n_segments) + 0.5) * l
    d = np.array([equivalent_diameter(mesh, labels, s, line, si, l) for si in s_mid])
    D = base_diameter(mesh, labels, s, line, l)
    centres, tangents = point_at(line, s_mid)
    normals = in_plane_normals(tangents)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    areas = np.bincount(labels, weights=mesh.area_faces, minlength=n_segments + 1)[1:]
    lengths = np.full(n_segments, l)
    table = table_of(lengths, d, aspect_factor(lengths, d, D, L), areas, centres, tangents, normals)
    params = ArmParameters(D=D, tip_ratio=min(1.0, d[-1] / D), length_ratio=L / D, n_segments=n_segments,
                           n_sucker_pairs=0)
    source = dict(source or {}, name=name, transform={"origin_m": origin.tolist(), "axes": R.tolist()},
                  base_diameter_m=D, length_m=L)
    return ImportedArm(CONFIGURATION, params, Bend(), mesh, labels, table, line, source)


def import_files(surface, centreline=None, n_segments: int = 10, *, axis: str = "centreline", base_at=None,
                 normal=None, scale: float = 1.0, name: str | None = None) -> ImportedArm:
    """Return the :class:`ImportedArm` of a surface file and a centreline CSV (or ``axis="straight"``)."""
    if axis not in ("centreline", "straight"):
        raise ParameterError("axis", f"expected centreline or straight, got {axis!r}")
    if not (math.isfinite(scale) and scale > 0):
        raise ParameterError("scale", f"expected a positive factor to metres, got {scale!r}")
    surface = Path(surface)
    mesh = check_surface(read_surface(surface, scale), str(surface))
    source = {"surface": {"path": surface.name, "sha256": sha256_file(surface)}, "axis": axis, "scale": scale}
    if axis == "straight":
        if centreline is not None:
            raise ParameterError("centreline", "not with axis straight (the axis is the surface's principal axis)",
                                 ("axis",))
        line = principal_axis_line(mesh, base_at)
    else:
        if centreline is None:
            raise ParameterError("centreline", "missing; expected a CSV with x_m,y_m,z_m from base to tip, "
                                 "or axis straight", ("axis",))
        line = read_centreline(centreline) * scale
        source["centreline"] = {"path": Path(centreline).name, "sha256": sha256_file(centreline)}
    return import_arm(mesh, line, n_segments, name=name or arm_name(surface), normal=normal, source=source)


def arm_name(surface) -> str:
    """Return the name of the arm imported from the file ``surface``: its stem, without dots (the
    writers add suffixes), which names the files ``mesh import`` writes."""
    return re.sub(r"[^A-Za-z0-9_-]", "_", Path(surface).stem)


# --- reading back what ``mesh import`` wrote ------------------------------------------------

_SOLID = re.compile(r"^solid\s+(\S+)\s*$(.*?)^endsolid", re.M | re.S)
_VERTEX = re.compile(r"vertex\s+(\S+)\s+(\S+)\s+(\S+)")


def read_segmented_stl(path, labels: dict[str, int]) -> tuple[trimesh.Trimesh, np.ndarray]:
    """Return the surface and face labels of a multi-solid ASCII STL written by :func:`write_stl`.

    labels : ``{solid name: face label}``; a solid not in it is an error naming the file.
    """
    path = Path(path)
    text = read_bytes(path, "the arm's multi-solid ASCII STL", error=InputError).decode("ascii", "replace")
    triangles, face_label = [], []
    for match in _SOLID.finditer(text):
        name = match.group(1)
        if name not in labels:
            raise InputError(f"{path}: solid {name!r} is not a region of the arm; expected {', '.join(labels)}")
        xyz = np.array(_VERTEX.findall(match.group(2)), dtype=float).reshape(-1, 3, 3)
        triangles.append(xyz)
        face_label.append(np.full(len(xyz), labels[name]))
    if not triangles:
        raise InputError(f"{path}: no 'solid NAME ... endsolid' blocks; expected the arm's multi-solid ASCII STL")
    tri = np.concatenate(triangles)
    mesh = trimesh.Trimesh(**trimesh.triangles.to_kwargs(tri), process=False)
    mesh.merge_vertices()
    return mesh, np.concatenate(face_label)


def read_arm_folder(folder) -> ImportedArm:
    """Return the :class:`ImportedArm` written into ``folder`` by ``dragfit mesh import``."""
    folder = Path(folder)
    found = []
    for path in sorted(folder.glob("*.json")):
        try:
            record = read_json(path, "a manifest of 'dragfit mesh import'")
        except FormatError:  # another JSON file beside the arm's
            continue
        if isinstance(record, dict) and record.get("configuration") == CONFIGURATION:
            found.append((path, record))
    if len(found) != 1:
        raise InputError(f"{folder}: {'no' if not found else len(found)} manifests of an imported arm "
                         "(JSON with configuration 'imported'); expected one folder written by 'dragfit mesh import'")
    path, record = found[0]
    try:
        params = ArmParameters(**record["parameters"])
        segments = pd.DataFrame(record["segments"])[list(COLUMNS)]
        line = np.asarray(record["centreline_m"], dtype=float)
        source = record["source"]
        stl = folder / record["files"]["stl"]
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"{path}: not a manifest of 'dragfit mesh import' ({type(exc).__name__}: {exc})") from None
    names = [patch_name(i, params.n_segments) for i in range(1, params.n_segments + 1)]
    mesh, labels = read_segmented_stl(stl, {**dict(zip(names, range(1, params.n_segments + 1))), "base": BASE})
    return ImportedArm(CONFIGURATION, params, Bend(), mesh, labels, segments, line, source)
