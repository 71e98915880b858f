"""Arm geometry: parameters, the suckered frustum, bending, segments and export (MODEL.md 1).

>>> from dragfit.geometry import build_arm
>>> arm = build_arm("concave")
>>> arm.segments[["index", "l_m", "d_m", "c"]]  # doctest: +SKIP
"""

from dragfit.geometry.arm import BASE, SegmentedArm, build_arm, frustum_mesh, patch_name, sucker_layout
from dragfit.geometry.centreline import bend_points, centreline, in_plane_normals
from dragfit.geometry.manifest import (ROTATION_AXIS, geometry_from_attrs, geometry_record, geometry_to_attrs,
                                       parse_geometry_record, read_geometry)
from dragfit.geometry.parameters import CONFIGURATIONS, DEFAULT_BENDS, ArmParameters, Bend, parse_overrides
from dragfit.geometry.segments import COLUMNS as SEGMENT_COLUMNS, aspect_factor, segment_frames, segment_table

__all__ = [
    "BASE", "SegmentedArm", "build_arm", "frustum_mesh", "patch_name", "sucker_layout",
    "bend_points", "centreline", "in_plane_normals",
    "ROTATION_AXIS", "geometry_from_attrs", "geometry_record", "geometry_to_attrs",
    "parse_geometry_record", "read_geometry",
    "CONFIGURATIONS", "DEFAULT_BENDS", "ArmParameters", "Bend", "parse_overrides",
    "SEGMENT_COLUMNS", "aspect_factor", "segment_frames", "segment_table",
]
