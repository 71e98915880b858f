"""Surface fields on the arm's wall faces, integrated over dragfit's segments.

A solver run needs only one wall patch: the pressure and wall shear stress on every wall face,
over time, are integrated here over dragfit's own segmentation, so re-cutting the arm into
another number of segments needs no new run (``dragfit ingest CASE --surfaces [--segments N]``).

Two layouts, each read into one :class:`~dragfit.cfd.raw.SurfaceFrame` per time (face
centroids, face-area vectors pointing out of the fluid, i.e. into the arm, pressure, wall shear
stress): OpenFOAM v1912's ``surfaces`` output (:mod:`dragfit.cfd.surface_vtk`) and Fluent's ASCII
surface export (:mod:`dragfit.cfd.surface_fluent`).

Forces on the arm, per face f of area vector A_f (into the arm, |A_f| its area):

    pressure  F_p = sum_f rho_p p_f A_f                      (= -p n dA, n the arm's outward normal)
    viscous   F_v = sum_f rho_v s tau_f |A_f|

with rho_p = rho_v = rho for OpenFOAM's kinematic fields (1 for Fluent's, already in Pa) and
s the layout's sign of the shear: OpenFOAM's ``wallShearStress`` is -(S_f/|S_f|) . R_eff, the
stress on the fluid, so s = -1 (checked against the ``forces`` objects of a real run); Fluent's
wall shear is taken as the stress on the wall, s = +1 (not checked on a file Fluent wrote). The
``forces`` function objects of the same run integrate the same face values (the patch faces
themselves, ``interpolate false``), which tests/openfoam checks to round-off.

Faces go to segments by their centroid's closest point on the centreline (the arm frame: the
inertial centroids are rotated back by theta = omega t first). The assignment is made when a
reader gives centroids: for OpenFOAM once, and again only if the connectivity changes; for
Fluent at every file (each gives its centroids). The base cap is in no segment.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from dragfit.cfd import surface_fluent, surface_vtk
from dragfit.cfd.raw import RawForces, SurfaceFrame, make_table
from dragfit.errors import FormatError, InputError, ParameterError
from dragfit.geometry.arm import patch_name
from dragfit.geometry.centreline import centreline
from dragfit.geometry.imported import arclength, base_cap, import_arm, project, read_segmented_stl
from dragfit.geometry.manifest import IMPORTED, geometry_record, parse_geometry_record

OPENFOAM = surface_vtk.NAME
FLUENT = surface_fluent.NAME
#: Sign s of the wall shear stress in F_v = sum rho s tau |A| (module docstring).
SHEAR_SIGN = {OPENFOAM: -1.0, FLUENT: 1.0}


def rotate_z(points, angle: float) -> np.ndarray:
    """Return ``points`` (k, 3) [m] rotated by ``angle`` [rad] about +z."""
    c, s = math.cos(angle), math.sin(angle)
    return points @ np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def segment_matrix(centres_arm, areas_arm, line, n_segments: int):
    """Return the (n_segments, F) 0/1 sparse matrix of face membership by centreline projection.

    centres_arm, areas_arm : (F, 3) float  face centroids [m] and area vectors (into the arm)
        [m^2] in the arm frame (theta = 0)
    line : (m, 3) float  the centreline in the arm frame, base to tip [m]

    The base cap (:func:`dragfit.geometry.imported.base_cap`) is in no segment, as the ``base``
    patch maps to none.
    """
    s = project(line, centres_arm)
    L = arclength(line)[-1]
    label = np.clip(np.floor(s / (L / n_segments)).astype(int), 0, n_segments - 1)
    inward = areas_arm / np.linalg.norm(areas_arm, axis=1, keepdims=True)
    faces = np.flatnonzero(~base_cap(centres_arm, -inward, line, L / n_segments))
    return sp.csr_matrix((np.ones(faces.size), (label[faces], faces)), shape=(n_segments, len(label)))


def arm_centreline(record: dict, n_points: int = 2001) -> np.ndarray:
    """Return the centreline (m, 3) [m] of a geometry record, arm frame: an imported arm's own, or
    the parametric arm's sampled at ``n_points`` equal arclength steps."""
    if record.get("configuration") == IMPORTED:
        return np.asarray(record["centreline_m"], dtype=float)
    _, params, bend = parse_geometry_record(record)
    return centreline(np.linspace(0.0, params.L, n_points), bend, params.L)[0]


def resegment(record: dict, n_segments: int, surface_stl=None) -> dict:
    """Return the geometry record of the same arm cut into ``n_segments`` segments.

    An imported arm is segmented again from the case's surface (``surface_stl``, the
    multi-solid STL in ``constant/triSurface``), already in the CFD frame.
    """
    if int(n_segments) != n_segments or n_segments < 1:
        raise ParameterError("n_segments", f"expected a whole number >= 1, got {n_segments!r}")
    if record.get("configuration") != IMPORTED:
        configuration, params, bend = parse_geometry_record(record)
        return geometry_record(configuration, params.replace(n_segments=int(n_segments)), bend)
    if surface_stl is None or not Path(surface_stl).is_file():
        raise ParameterError("n_segments", f"the imported arm's surface {surface_stl or ''} is missing; expected "
                             "the case's constant/triSurface/arm.stl or the STL beside the geometry manifest")
    n_old = int(record["parameters"]["n_segments"])
    names = {patch_name(i, n_old): i for i in range(1, n_old + 1)} | {"base": 0}
    mesh, _ = read_segmented_stl(surface_stl, names)
    line = np.asarray(record["centreline_m"], dtype=float)
    arm = import_arm(mesh, line, int(n_segments), name=record.get("name", IMPORTED), normal=(0.0, 1.0, 0.0),
                     source=record.get("source"))
    return arm.geometry()


def check_orientation(frame: SurfaceFrame) -> None:
    """Raise unless the area vectors of a closed surface point into the arm (out of the fluid).

    On a closed surface sum A = 0 and sum c . A / 3 is minus the enclosed volume when the vectors
    point inward; an open surface (a wall zone without its base) cannot be checked this way.
    """
    total = float(np.linalg.norm(frame.areas, axis=1).sum())
    if np.linalg.norm(frame.areas.sum(axis=0)) > 1e-6 * total:
        return
    if np.einsum("fd,fd->", frame.centres, frame.areas) > 0:
        raise FormatError(f"surfaces at t = {frame.time:g} s: the face-area vectors point out of the arm, into the "
                          "fluid; expected them out of the fluid domain (the solvers' convention for walls)")


def integrate_frames(frames, line, n_segments: int, omega: float, frame: str, *, rho_pressure: float,
                     rho_shear: float, shear_sign: float):
    """Return ``(time (n_t,), F_p (n_t, n, 3), F_v (n_t, n, 3))``: per-segment forces on the arm. [s], [N]

    frames : iterable of :class:`SurfaceFrame`
    line : (m, 3) float  centreline, arm frame [m]; omega [rad/s] and frame (``inertial`` or
        ``rotating``) say how to bring the centroids to the arm frame for the segment assignment.
    rho_pressure, rho_shear : factors on p and tau (rho [kg/m^3] for kinematic fields, else 1)
    shear_sign : s of the module docstring
    """
    times, f_p, f_v = [], [], []
    member = None
    for fr in frames:
        if fr.centres is not None:  # a new set of faces (the first, or another connectivity)
            check_orientation(fr)
            theta = omega * fr.time if frame == "inertial" else 0.0
            member = segment_matrix(rotate_z(fr.centres, -theta), rotate_z(fr.areas, -theta), line, n_segments)
        times.append(fr.time)
        f_p.append(member @ (fr.pressure[:, None] * fr.areas) * rho_pressure)
        f_v.append(member @ (fr.shear * np.linalg.norm(fr.areas, axis=1)[:, None]) * (rho_shear * shear_sign))
    if not times:
        raise FormatError("surfaces: no time samples")
    return np.asarray(times), np.asarray(f_p), np.asarray(f_v)


def surface_forces(layout: str, source, line, n_segments: int, omega: float, frame: str,
                   rho: float | None) -> RawForces:
    """Return :class:`RawForces` with columns ``segNN`` x (force_pressure, force_viscous) x (x, y, z). [N]

    layout : :data:`OPENFOAM` (``source`` the surfaces output folder; kinematic, times ``rho``)
        or :data:`FLUENT` (``source`` a list of export files; in Pa).
    """
    if layout == OPENFOAM:
        files = [p for _, p in surface_vtk.surface_files(source)]
        frames, scale = surface_vtk.frames(source), float(rho)
    elif layout == FLUENT:
        files = sorted((Path(p) for p in source), key=surface_fluent.flow_time)
        frames, scale = surface_fluent.frames(files), 1.0
    else:
        raise InputError(f"surfaces layout {layout!r}: expected {OPENFOAM} or {FLUENT}")
    time, f_p, f_v = integrate_frames(frames, line, n_segments, omega, frame, rho_pressure=scale,
                                      rho_shear=scale, shear_sign=SHEAR_SIGN[layout])
    keys, columns = [], []
    for i in range(n_segments):
        for quantity, arr in (("force_pressure", f_p), ("force_viscous", f_v)):
            for k, c in enumerate("xyz"):
                keys.append((patch_name(i + 1, n_segments), quantity, c))
                columns.append(arr[:, i, k])
    table = make_table(time, np.column_stack(columns), keys, source=f"{files[0].parent} (surface files)")
    solver = "OpenFOAM surfaces" if layout == OPENFOAM else "Fluent ASCII surface export"
    return RawForces(table, files, layout, solver)
