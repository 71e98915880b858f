"""The octopus-like arm as a closed surface: frustum, staggered suckers, bending, segment labels.

A straight frustum (Section III: base D, tip 0.1 D, length 10 D) is united with 19 pairs of
cylindrical suckers by manifold3d through trimesh, every face is labelled with the segment
it belongs to by the arclength of its centroid, and the vertices are bent onto the
configuration's centreline (:mod:`dragfit.geometry.centreline`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
import trimesh

from dragfit.errors import InputError
from dragfit.geometry.centreline import bend_points, curvature
from dragfit.geometry.manifest import geometry_record
from dragfit.geometry.parameters import CONFIGURATIONS, DEFAULT_BENDS, ArmParameters, Bend
from dragfit.geometry.segments import segment_table

#: Label of the base cap in :attr:`SegmentedArm.face_segment`; segments are 1..n.
BASE = 0


@dataclass(frozen=True)
class SegmentedArm:
    """A watertight arm surface in the CFD frame with a segment label per face.

    mesh : trimesh.Trimesh
        The closed surface (a volume), base centre at the origin, arm along +x before bending. [m]
    face_segment : (n_faces,) int
        Segment label per face: 1..n along the arm, 0 for the base cap.
    segments : pandas.DataFrame
        The per-segment table of :func:`dragfit.geometry.segments.segment_table`.
    """

    configuration: str
    params: ArmParameters
    bend: Bend
    mesh: trimesh.Trimesh
    face_segment: np.ndarray
    segments: pd.DataFrame

    @property
    def name(self) -> str:
        """Return the arm's name, the stem of its files: the configuration."""
        return self.configuration

    def geometry(self) -> dict:
        """Return the arm's geometry record (:func:`dragfit.geometry.manifest.geometry_record`)."""
        return geometry_record(self.configuration, self.params, self.bend)

    @property
    def patch_names(self) -> list[str]:
        """Return the region names, ``seg01``..``segNN`` then ``base``."""
        return [patch_name(i, self.params.n_segments) for i in range(1, self.params.n_segments + 1)] + ["base"]

    def patch_labels(self) -> dict[str, int]:
        """Return ``{region name: face label}`` in the order of :attr:`patch_names`."""
        labels = list(range(1, self.params.n_segments + 1)) + [BASE]
        return dict(zip(self.patch_names, labels))


def patch_name(index: int, n_segments: int) -> str:
    """Return the region name of segment ``index`` (1-based): ``seg01`` for n <= 99."""
    return f"seg{index:0{max(2, len(str(n_segments)))}d}"


def build_arm(configuration: str = "straight", params: ArmParameters | None = None,
              bend: Bend | None = None) -> SegmentedArm:
    """Return the segmented arm of a configuration (``straight``, ``concave``, ``convex``).

    params : ArmParameters, optional
        Geometry; the defaults of docs/model.md section 1 when omitted.
    bend : Bend, optional
        The centreline bend; the configuration's :data:`DEFAULT_BENDS` entry when omitted.
        The straight configuration takes no bend.
    """
    if configuration not in CONFIGURATIONS:
        raise InputError(f"configuration: expected one of {', '.join(CONFIGURATIONS)}, got {configuration!r}")
    params = params or ArmParameters()
    bend = DEFAULT_BENDS[configuration] if bend is None else bend
    if configuration == "straight" and bend.angle != 0.0:
        raise InputError("bend_angle: the straight configuration has no bend; use concave or convex")
    _check_bend_side(configuration, bend)
    straight = straight_arm_mesh(params)
    _check_no_fold(straight.vertices, params, bend, configuration)
    labels = label_faces(straight, params)
    mesh = trimesh.Trimesh(bend_points(straight.vertices, bend, params.L), straight.faces, process=False)
    areas = np.bincount(labels, weights=mesh.area_faces, minlength=params.n_segments + 1)
    table = segment_table(params, bend, areas[1:])
    return SegmentedArm(configuration, params, bend, mesh, labels, table)


def _check_bend_side(configuration: str, bend: Bend) -> None:
    """Raise unless the bend turns the way its configuration's name says (docs/model.md section 1).

    A positive angle turns the tip toward +y, the oral side that leads the motion: the concave arm,
    cupped into the flow. A negative angle turns it away: the convex arm. A convex arm with a
    positive angle would be a concave one labelled convex in every file written after it.
    """
    if configuration == "concave" and bend.angle <= 0.0:
        raise InputError(f"bend_angle: a concave arm bends toward the motion (+y, the sucker side): expected an "
                         f"angle > 0 (default 90 deg), got {math.degrees(bend.angle):.4g} deg; a bend away from "
                         "the motion is the convex configuration")
    if configuration == "convex" and bend.angle >= 0.0:
        raise InputError(f"bend_angle: a convex arm bends away from the motion (-y): expected an angle < 0 "
                         f"(default -60 deg), got {math.degrees(bend.angle):.4g} deg; a bend toward the motion "
                         f"is the concave configuration (with bend_start {bend.start:g} for the same bent part)")


def _check_no_fold(points, params: ArmParameters, bend: Bend, configuration: str) -> None:
    """Raise if the bend is tighter than the arm is thick: a point at offset y on the inner side
    of a bend of curvature kappa maps through a factor (1 - kappa y), which folds at kappa y >= 1
    (refused from 0.9: a margin for the faceted surface between vertices)."""
    kappa = curvature(bend, params.L)
    bent = points[:, 0] > bend.start * params.L
    if kappa != 0.0 and bent.any() and np.max(kappa * points[bent, 1]) >= 0.9:
        raise InputError(f"bend_angle: the {configuration} bend of {math.degrees(bend.angle):.4g} deg "
                         f"from {bend.start:g} L has a radius {abs(1 / kappa):.3g} m, too tight for the arm's "
                         f"thickness there (it would fold the surface); use a gentler bend")


def straight_arm_mesh(params: ArmParameters) -> trimesh.Trimesh:
    """Return the straight arm: the frustum united with its suckers (manifold3d). [m]"""
    body = frustum_mesh(params)
    suckers = sucker_cylinders(params)
    if not suckers:
        return body
    arm = union([body, *suckers])
    if not arm.is_volume:
        raise InputError("sucker parameters: the union of the frustum and the suckers is not a closed volume")
    return arm


def union(meshes) -> trimesh.Trimesh:
    """Return the boolean union of closed trimesh meshes, computed by manifold3d in float64.

    trimesh's ``boolean.union(engine="manifold")`` rounds vertices to float32 (errors of
    ~3e-9 m on a 0.2 m arm, enough to move faces across a segment boundary); manifold3d's
    ``Mesh64`` keeps double precision.
    """
    import manifold3d

    solids = [manifold3d.Manifold(mesh=manifold3d.Mesh64(
        vert_properties=np.ascontiguousarray(m.vertices, dtype=np.float64),
        tri_verts=np.ascontiguousarray(m.faces, dtype=np.uint64))) for m in meshes]
    result = manifold3d.Manifold.batch_boolean(solids, manifold3d.OpType.Add)
    if result.status() != manifold3d.Error.NoError:
        raise InputError(f"arm parameters: the sucker union failed in manifold3d ({result.status()})")
    out = result.to_mesh64()
    return trimesh.Trimesh(np.asarray(out.vert_properties)[:, :3], np.asarray(out.tri_verts, dtype=np.int64),
                           process=False)


def frustum_mesh(params: ArmParameters) -> trimesh.Trimesh:
    """Return the closed polygonal frustum along +x from the origin. [m]

    Rings lie at every multiple of l_i / n_axial_per_segment, so segment boundaries are
    ring edges; the cross-section is a regular polygon inscribed in the circle of the
    local diameter, with a vertex on the oral (+y) direction.
    """
    n_c = params.n_circumferential
    n_rings = params.n_segments * params.n_axial_per_segment + 1
    x = np.linspace(0.0, params.L, n_rings)
    r = params.diameter(x) / 2.0
    phi = math.pi / 2 + 2 * math.pi * np.arange(n_c) / n_c
    ring = np.column_stack([np.zeros(n_c), np.cos(phi), np.sin(phi)])
    vertices = (ring[None, :, :] * r[:, None, None])
    vertices[:, :, 0] = x[:, None]
    vertices = np.vstack([vertices.reshape(-1, 3), [[0.0, 0.0, 0.0], [params.L, 0.0, 0.0]]])
    base_centre, tip_centre = len(vertices) - 2, len(vertices) - 1

    k = np.arange(n_rings - 1)[:, None] * n_c
    j = np.arange(n_c)[None, :]
    a, b = k + j, k + (j + 1) % n_c
    c, d = a + n_c, b + n_c
    side = np.concatenate([np.stack([a, b, c], -1), np.stack([b, d, c], -1)], axis=1).reshape(-1, 3)
    jj = np.arange(n_c)
    base = np.column_stack([np.full(n_c, base_centre), (jj + 1) % n_c, jj])
    last = (n_rings - 1) * n_c
    tip = np.column_stack([np.full(n_c, tip_centre), last + jj, last + (jj + 1) % n_c])
    mesh = trimesh.Trimesh(vertices, np.vstack([side, base, tip]), process=False)
    if mesh.volume < 0:
        mesh.invert()
    return mesh


def sucker_layout(params: ArmParameters) -> pd.DataFrame:
    """Return one row per sucker: arclength s [m], row angle [rad], radius [m], protrusion [m].

    Pairs are evenly spaced from ``sucker_start`` to ``sucker_end`` (fractions of L); the two
    rows sit at +-sucker_row_angle about the oral direction, offset axially by
    +-sucker_stagger/2 of the pair pitch (staggered). Sizes scale with the local diameter.
    """
    n = params.n_sucker_pairs
    if n == 0:
        return pd.DataFrame(columns=["s_m", "row_angle_rad", "radius_m", "protrusion_m"])
    centres = params.L * np.linspace(params.sucker_start, params.sucker_end, n)
    pitch = params.L * (params.sucker_end - params.sucker_start) / max(n - 1, 1)
    shift = params.sucker_stagger * pitch / 2.0
    s = np.concatenate([centres - shift, centres + shift])
    angle = np.concatenate([np.full(n, params.sucker_row_angle), np.full(n, -params.sucker_row_angle)])
    d_local = params.diameter(s)
    return pd.DataFrame({"s_m": s, "row_angle_rad": angle,
                         "radius_m": params.sucker_diameter_ratio * d_local / 2.0,
                         "protrusion_m": params.sucker_protrusion_ratio * d_local})


def sucker_cylinders(params: ArmParameters) -> list[trimesh.Trimesh]:
    """Return the sucker cylinders, each reaching from inside the arm to its protrusion. [m]"""
    cylinders = []
    for row in sucker_layout(params).itertuples(index=False):
        r_axis = params.diameter(row.s_m) / 2.0
        r_min = params.diameter(row.s_m + row.radius_m) / 2.0  # thinnest arm under the footprint
        if r_min <= row.radius_m:
            raise InputError(f"sucker_diameter_ratio: a sucker at s = {row.s_m:.4g} m is wider than the arm there")
        inner = 0.5 * math.sqrt(r_min**2 - row.radius_m**2)  # well inside the arm surface
        outer = r_axis + row.protrusion_m
        axis = np.array([0.0, math.cos(row.row_angle_rad), math.sin(row.row_angle_rad)])
        segment = np.array([row.s_m, 0.0, 0.0]) + np.outer([inner, outer], axis)
        cylinders.append(trimesh.creation.cylinder(radius=row.radius_m, segment=segment,
                                                   sections=params.n_sucker_sides))
    return cylinders


def label_faces(mesh: trimesh.Trimesh, params: ArmParameters) -> np.ndarray:
    """Return each face's segment label from the arclength of its centroid (straight arm).

    mesh : trimesh.Trimesh
        The straight arm, x = arclength. [m]

    Returns (n_faces,) int: 1..n by equal arclength bins, base to tip; 0 (:data:`BASE`) for
    the faces of the base cap (on the plane x = 0, facing -x).
    """
    x = mesh.triangles_center[:, 0]
    labels = np.clip(np.floor(x / params.segment_length).astype(int) + 1, 1, params.n_segments)
    on_base = (np.abs(mesh.vertices[mesh.faces][:, :, 0]).max(axis=1) <= 1e-9 * params.L) & \
              (mesh.face_normals[:, 0] < -0.999)
    labels[on_base] = BASE
    return labels
