"""Writers of a segmented arm for CFD mesh tools, and its manifest (docs/cli.md ``dragfit mesh``).

- ASCII multi-solid STL, one solid per region (``seg01``..``segNN``, ``base``): the form that
  snappyHexMesh and Fluent Meshing read as separate regions.
- meshio formats: VTU with a ``segment`` cell field, Gmsh 2.2 with one physical group per region.
- Wavefront OBJ with one group per region.
- The manifest JSON (every parameter and the segment table) and the segments CSV.

Every file is written atomically (temporary file, then rename).

Byte-stable on any CPU: STL facet normals are computed in floating point, and their components
that are zero in exact arithmetic come out as round-off (``1.8e-15`` on one machine,
``2.0e-15`` on another, from the vector units of the CPU), so the STL writes normals rounded to
``NORMAL_DECIMALS`` decimals (an angle of 1e-6 rad, far below any mesher's tolerance), with
``-0`` written as ``0``. Vertices keep 10 significant digits: they are the geometry.
"""

from __future__ import annotations

import hashlib
import json
import re
from pathlib import Path

import meshio
import numpy as np

from dragfit import __version__
from dragfit.atomic import all_or_nothing, atomic_path, atomic_write
from dragfit.errors import ParameterError
from dragfit.geometry.arm import SegmentedArm

#: Extra formats of ``dragfit mesh --format``; STL, JSON and CSV are always written.
FORMATS = ("stl", "vtu", "msh", "obj")

#: Decimals of an STL facet normal's components [-]: unit vectors, so an absolute precision.
NORMAL_DECIMALS = 6

_NORMAL_LINE = re.compile(r"^(\s*facet normal)\s+(\S+)\s+(\S+)\s+(\S+)\s*$")


def stable_normals(normals) -> np.ndarray:
    """Return unit normals rounded to ``NORMAL_DECIMALS`` decimals, ``-0`` as ``0``.

    normals : (n, 3) float
        Unit vectors. [-]

    The same bytes on any CPU for normals that differ by round-off (the module docstring).
    """
    return np.round(np.asarray(normals, dtype=float), NORMAL_DECIMALS) + 0.0  # + 0.0 turns -0.0 into 0.0


def write_stl(arm: SegmentedArm, path) -> Path:
    """Write the arm as an ASCII multi-solid STL, one solid per region; return the path."""
    with atomic_write(path) as handle:
        for name, label in arm.patch_labels().items():
            faces = np.flatnonzero(arm.face_segment == label)
            handle.write(_stl_solid(name, stable_normals(arm.mesh.face_normals[faces]), arm.mesh.triangles[faces]))
    return Path(path)


def stl_digest(path) -> str:
    """Return the SHA-256 of an ASCII STL's geometry: its bytes with every facet normal left out.

    A facet normal is a function of the facet's vertices (the right-hand rule), so the vertex
    lines and the solids carry the whole geometry, byte for byte; the normals' round-off (the
    module docstring) does not enter. An STL that an older writer wrote with round-off in its
    normals (``1.823770534e-15``) and today's STL of the same geometry have the same digest.
    """
    digest = hashlib.sha256()
    with open(path, encoding="utf-8", newline="") as handle:
        for line in handle:
            if m := _NORMAL_LINE.match(line):
                line = m.group(1) + "\n"
            digest.update(line.encode())
    return digest.hexdigest()


def _stl_solid(name: str, normals, triangles) -> str:
    # one vectorised format per facet keeps 10^5 faces well under a second
    rows = np.concatenate([normals[:, None, :], triangles], axis=1).reshape(len(normals), 12)
    facet = (" facet normal {:.%de} {:.%de} {:.%de}\n  outer loop\n" % ((NORMAL_DECIMALS,) * 3)
             + "   vertex {:.9e} {:.9e} {:.9e}\n" * 3 + "  endloop\n endfacet\n")
    body = "".join(facet.format(*row) for row in rows.tolist())
    return f"solid {name}\n{body}endsolid {name}\n"


def write_meshio(arm: SegmentedArm, path, file_format: str) -> Path:
    """Write the arm through meshio: ``vtu`` (segment cell field) or ``msh`` (Gmsh 2.2 physical groups)."""
    labels = arm.face_segment.astype(np.int32)
    if file_format == "vtu":
        mesh = meshio.Mesh(arm.mesh.vertices, [("triangle", arm.mesh.faces)],
                           cell_data={"segment": [labels]})
        kwargs = {"file_format": "vtu"}
    elif file_format == "msh":
        # Gmsh tags must be positive: segment i keeps tag i, the base cap takes n + 1
        tags = np.where(labels == 0, arm.params.n_segments + 1, labels).astype(np.int32)
        field_data = {name: np.array([arm.params.n_segments + 1 if label == 0 else label, 2])
                      for name, label in arm.patch_labels().items()}
        mesh = meshio.Mesh(arm.mesh.vertices, [("triangle", arm.mesh.faces)],
                           cell_data={"gmsh:physical": [tags], "gmsh:geometrical": [tags]},
                           field_data=field_data)
        kwargs = {"file_format": "gmsh22", "binary": False}
    else:
        raise ParameterError("file_format", f"expected one of {', '.join(FORMATS)}, got {file_format!r}")
    with atomic_path(path) as tmp:
        meshio.write(tmp, mesh, **kwargs)
    return Path(path)


def write_obj(arm: SegmentedArm, path) -> Path:
    """Write the arm as Wavefront OBJ with one group (``g``) per region; return the path."""
    with atomic_write(path) as handle:
        handle.write(f"# dragfit {__version__} {arm.name} arm, metres\n")
        handle.write("".join("v {:.9e} {:.9e} {:.9e}\n".format(*v) for v in arm.mesh.vertices.tolist()))
        for name, label in arm.patch_labels().items():
            faces = arm.mesh.faces[arm.face_segment == label] + 1
            handle.write(f"g {name}\n" + "".join("f {} {} {}\n".format(*f) for f in faces.tolist()))
    return Path(path)


def write_segments_csv(arm: SegmentedArm, path) -> Path:
    """Write the per-segment table as CSV, units in the column names; return the path."""
    with atomic_write(path) as handle:
        arm.segments.to_csv(handle, index=False, float_format="%.12g")
    return Path(path)


def manifest(arm: SegmentedArm, files: dict | None = None) -> dict:
    """Return the manifest: the geometry record, mesh summary, segment table and files."""
    record = arm.geometry()
    record.update({
        "dragfit_version": __version__,
        "mesh": {"n_faces": int(len(arm.mesh.faces)), "n_vertices": int(len(arm.mesh.vertices)),
                 "volume_m3": float(arm.mesh.volume), "area_m2": float(arm.mesh.area),
                 "regions": arm.patch_names},
        "segments": json.loads(arm.segments.to_json(orient="records", double_precision=15)),
        "files": files or {},
    })
    return record


def write_manifest(arm: SegmentedArm, path, files: dict | None = None) -> Path:
    """Write :func:`manifest` as JSON; return the path."""
    with atomic_write(path) as handle:
        json.dump(manifest(arm, files), handle, indent=2)
        handle.write("\n")
    return Path(path)


def export_arm(arm: SegmentedArm, out_dir, formats=("stl",)) -> dict[str, Path]:
    """Write the arm's files into ``out_dir``; return ``{kind: path}``.

    Always the STL, the segments CSV and the manifest JSON (docs/cli.md); ``formats`` adds any of
    ``vtu``, ``msh``, ``obj``.
    """
    paths = arm_files(arm.name, out_dir, formats)
    with all_or_nothing():  # a failure in the last file leaves the folder as it was
        written = {"stl": write_stl(arm, paths["stl"])}
        for fmt in formats:
            if fmt in ("vtu", "msh"):
                written[fmt] = write_meshio(arm, paths[fmt], fmt)
            elif fmt == "obj":
                written[fmt] = write_obj(arm, paths["obj"])
        written["csv"] = write_segments_csv(arm, paths["csv"])
        written["json"] = write_manifest(arm, paths["json"], {kind: p.name for kind, p in written.items()})
    return written


def arm_files(name: str, out_dir, formats=("stl",)) -> dict[str, Path]:
    """Return ``{kind: path}`` of the files :func:`export_arm` writes for the arm ``name`` into ``out_dir``."""
    unknown = [f for f in formats if f not in FORMATS]
    if unknown:
        raise ParameterError("formats", f"unknown {', '.join(unknown)}; expected any of {', '.join(FORMATS)}")
    stem = Path(out_dir) / name
    return {"stl": stem.with_suffix(".stl"), **{fmt: stem.with_suffix(f".{fmt}") for fmt in formats if fmt != "stl"},
            "csv": stem.parent / f"{name}.segments.csv", "json": stem.with_suffix(".json")}
