"""The per-segment table of an arm (docs/model.md section 1, Fig. 3b).

Segments are equal arclength bins of the centreline, 1 (base) to n (tip). Centre, tangent
and normal are those of the centreline at each segment's mid-arclength; they need no mesh.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from dragfit.geometry.centreline import centreline, in_plane_normals
from dragfit.geometry.parameters import ArmParameters, Bend

#: Columns of the segment table, units in the names.
COLUMNS = ("index", "l_m", "d_m", "c", "area_m2", "centre_x_m", "centre_y_m", "centre_z_m",
           "tangent_x", "tangent_y", "tangent_z", "normal_x", "normal_y", "normal_z")


def segment_frames(params: ArmParameters, bend: Bend):
    """Return the centre, unit tangent and unit normal of every segment.

    Returns
    -------
    centres : (n, 3) float
        Centreline point at mid-arclength of each segment, CFD frame. [m]
    tangents : (n, 3) float
        Unit tangent there, base to tip. [-]
    normals : (n, 3) float
        Unit normal e_z x t in the rotation plane (toward the motion of the CFD case). [-]
    """
    s_mid = (np.arange(params.n_segments) + 0.5) * params.segment_length
    centres, tangents = centreline(s_mid, bend, params.L)
    return centres, tangents, in_plane_normals(tangents)


def aspect_factor(l, d, D: float, L: float):
    """Return c_i = (l_i D) / (d_i L), the segment's inverse aspect ratio relative to the arm's. [-]

    l, d : (n,) float
        Segment lengths and centre diameters. [m]
    D, L : float
        Base diameter and length of the arm. [m]
    """
    return (np.asanyarray(l) * D) / (np.asanyarray(d) * L)


def segment_table(params: ArmParameters, bend: Bend, areas=None) -> pd.DataFrame:
    """Return the per-segment table with the columns of :data:`COLUMNS`.

    areas : (n,) float, optional
        Wetted area of each segment, from the mesh. [m^2] NaN when omitted.
    """
    n = params.n_segments
    l = np.full(n, params.segment_length)
    d = params.diameter((np.arange(n) + 0.5) * params.segment_length)
    areas = np.full(n, np.nan) if areas is None else np.asarray(areas, dtype=float)
    return table_of(l, d, aspect_factor(l, d, params.D, params.L), areas, *segment_frames(params, bend))


def table_of(l, d, c, areas, centres, tangents, normals) -> pd.DataFrame:
    """Return the segment table (:data:`COLUMNS`) of per-segment arrays, segments 1..n.

    l, d, c, areas : (n,) float  [m], [m], [-], [m^2]
    centres, tangents, normals : (n, 3) float  [m], [-], [-]
    """
    table = pd.DataFrame({"index": np.arange(1, len(l) + 1), "l_m": l, "d_m": d, "c": c, "area_m2": areas})
    for name, values in (("centre", centres), ("tangent", tangents), ("normal", normals)):
        suffix = "_m" if name == "centre" else ""
        for k, axis in enumerate("xyz"):
            table[f"{name}_{axis}{suffix}"] = values[:, k]
    return table[list(COLUMNS)]
