"""The arm's centreline and the bending of the straight arm onto it (docs/model.md section 1).

The straight arm lies along +x from the base centre at the origin, so a point's x coordinate
is its arclength along the centreline. Bending maps the centreline onto a planar curve in the
x-y plane of the same arclength (straight up to the bend start, then a circular arc), and
carries every point's (y, z) offset along with the local frame (n, e_z): arclength is
preserved exactly, as in the paper's morphing of the straight arm (Section III).
"""

from __future__ import annotations

import numpy as np

from dragfit.geometry.parameters import Bend


def curvature(bend: Bend, L: float) -> float:
    """Return the curvature of the bent part of the centreline. [1/m] (signed, + toward +y)"""
    return bend.angle / ((1.0 - bend.start) * L)


def centreline(s, bend: Bend, L: float):
    """Return positions and unit tangents of the centreline at arclengths ``s``.

    s : (k,) float
        Arclength from the base centre. [m]
    bend : Bend
        The bend (angle [rad], start [fraction of L]).
    L : float
        Arm length. [m]

    Returns
    -------
    points : (k, 3) float
        Centreline positions in the CFD frame. [m]
    tangents : (k, 3) float
        Unit tangents, base to tip. [-]
    """
    s = np.asanyarray(s, dtype=float).reshape(-1)
    kappa = curvature(bend, L)
    s0 = bend.start * L
    u = np.clip(s - s0, 0.0, None)  # arclength into the bent part
    a = kappa * u + 0.0  # tangent angle; + 0.0 turns -0.0 into 0.0 for tidy tables
    straight = np.minimum(s, s0)
    if kappa == 0.0:
        px, py = s, np.zeros_like(s)
    else:
        px = straight + np.sin(a) / kappa
        py = (1.0 - np.cos(a)) / kappa
    points = np.column_stack([px, py, np.zeros_like(s)]) + 0.0
    tangents = np.column_stack([np.cos(a), np.sin(a), np.zeros_like(s)])
    return points, tangents


def in_plane_normals(tangents):
    """Return n = e_z x t, the unit normals in the rotation plane. [-]

    tangents : (k, 3) float
        Unit tangents in the x-y plane.

    For the CFD case's rotation about +z, n points in the direction of motion (docs/model.md 1).
    """
    t = np.asanyarray(tangents, dtype=float)
    return np.column_stack([0.0 - t[:, 1], t[:, 0], np.zeros(len(t))])


def bend_points(points, bend: Bend, L: float):
    """Return the straight-arm ``points`` carried onto the bent centreline. [m]

    points : (k, 3) float
        Points of the straight arm (x = arclength from the base). [m]

    Each point becomes c(x) + y n(x) + z e_z, with c, n the bent centreline and its normal.
    """
    points = np.asanyarray(points, dtype=float)
    if bend.angle == 0.0:
        return points.copy()
    c, t = centreline(points[:, 0], bend, L)
    n = in_plane_normals(t)
    return c + points[:, 1:2] * n + points[:, 2:3] * np.array([0.0, 0.0, 1.0])
