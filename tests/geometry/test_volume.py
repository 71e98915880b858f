"""Volumes of the arm surfaces against independent closed forms (issue 2)."""

import math

import numpy as np
import pytest

from dragfit.geometry import ArmParameters, build_arm, frustum_mesh, sucker_layout
from dragfit.geometry.arm import sucker_cylinders


def polygon_area(circumradius, n):
    """Area of the regular n-gon inscribed in a circle. [m^2]"""
    return 0.5 * n * circumradius**2 * math.sin(2 * math.pi / n)


@pytest.mark.parametrize("n_c", [16, 48, 96])
def test_plain_frustum_volume(n_c):
    # A frustum of similar regular polygons is a pyramid frustum: V = L/3 (A1 + sqrt(A1 A2) + A2)
    # holds exactly, so only round-off separates it from the mesh volume (1e-12 relative).
    p = ArmParameters(n_sucker_pairs=0, n_circumferential=n_c)
    mesh = frustum_mesh(p)
    a1, a2 = polygon_area(p.D / 2, n_c), polygon_area(p.D * p.tip_ratio / 2, n_c)
    exact_polygonal = p.L / 3 * (a1 + math.sqrt(a1 * a2) + a2)
    assert mesh.is_volume
    assert mesh.volume == pytest.approx(exact_polygonal, rel=1e-12)
    # Against the round frustum pi L (R^2 + R r + r^2) / 3 the inscribed polygon loses exactly the
    # fraction 1 - n sin(2 pi / n) / (2 pi): the tessellation error bound of this resolution.
    R, r = p.D / 2, p.D * p.tip_ratio / 2
    round_frustum = math.pi * p.L * (R**2 + R * r + r**2) / 3
    bound = 1 - n_c * math.sin(2 * math.pi / n_c) / (2 * math.pi)
    assert 0 < (round_frustum - mesh.volume) / round_frustum <= bound + 1e-12


def _footprint(cylinder, axis, centre):
    """Polygon of a sucker's cross-section in an orthonormal (e1, e2) basis of its plane. [m]"""
    e1 = np.array([1.0, 0.0, 0.0])  # the arm axis, perpendicular to every sucker axis
    e2 = np.cross(axis, e1)
    rel = cylinder.vertices - centre
    radial = rel - np.outer(rel @ axis, axis)
    rim = rel[np.linalg.norm(radial, axis=1) > 1e-12]
    pts = np.unique(np.round(np.column_stack([rim @ e1, rim @ e2]), 15), axis=0)
    return pts[np.argsort(np.arctan2(pts[:, 1], pts[:, 0]))], e1, e2


def _protrusion_volume(p, row, cylinder, nodes=24):
    """Volume of one sucker outside the round frustum, by Gauss quadrature over its polygon. [m^3]

    At a footprint point (u along the arm, w across) the cylinder reaches `outer` along its axis
    while the round arm surface lies at sqrt(r(s + u)^2 - w^2): the protruding length is the
    difference. The polygon is split into triangles from its centre, each integrated with a
    Duffy-mapped tensor Gauss rule (the integrand is smooth, so 24^2 nodes are converged to
    round-off).
    """
    axis = np.array([0.0, math.cos(row.row_angle_rad), math.sin(row.row_angle_rad)])
    centre = np.array([row.s_m, 0.0, 0.0])
    poly, _, _ = _footprint(cylinder, axis, centre)
    outer = p.diameter(row.s_m) / 2 + row.protrusion_m
    x, wgt = np.polynomial.legendre.leggauss(nodes)
    x, wgt = (x + 1) / 2, wgt / 2
    a, b = np.meshgrid(x, x, indexing="ij")
    wa, wb = np.meshgrid(wgt, wgt, indexing="ij")
    total = 0.0
    for k in range(len(poly)):
        p1, p2 = poly[k], poly[(k + 1) % len(poly)]
        # Duffy map of the unit square onto the triangle (0, p1, p2); Jacobian a * |det|
        pts = a[..., None] * ((1 - b)[..., None] * p1 + b[..., None] * p2)
        jac = a * abs(p1[0] * p2[1] - p1[1] * p2[0])
        u, w = pts[..., 0], pts[..., 1]
        surface = np.sqrt((p.diameter(row.s_m + u) / 2) ** 2 - w**2)
        total += np.sum(wa * wb * jac * (outer - surface))
    return total, 0.5 * abs(np.sum(poly[:, 0] * np.roll(poly[:, 1], -1) - poly[:, 1] * np.roll(poly[:, 0], -1)))


def test_suckered_arm_volume_is_frustum_plus_suckers():
    # Independent of manifold3d: the polygonal frustum's exact volume plus each sucker's volume
    # outside the round arm surface (quadrature above). The arm surface is the inscribed polygon,
    # which lies inside the circle by at most the sagitta r (1 - cos(pi / n_c)); under each
    # footprint that adds between 0 and area * sagitta of sucker volume: that is the tolerance.
    p = ArmParameters()
    arm = build_arm("straight", p)
    layout = sucker_layout(p)
    cylinders = sucker_cylinders(p)
    protrusions, slack = 0.0, 0.0
    for row, cyl in zip(layout.itertuples(index=False), cylinders):
        volume, area = _protrusion_volume(p, row, cyl)
        protrusions += volume
        slack += area * (p.diameter(row.s_m) / 2) * (1 - math.cos(math.pi / p.n_circumferential))
    base = frustum_mesh(p.replace(n_sucker_pairs=0)).volume
    excess = arm.mesh.volume - (base + protrusions)
    assert arm.mesh.is_volume
    assert len(layout) == 2 * 19  # Section III: 19 pairs
    assert -1e-12 <= excess <= slack * (1 + 1e-6), (excess, slack)
    # and the suckers matter: they add about 4 % to the volume at the default sizes
    assert protrusions / base == pytest.approx(0.042, abs=0.01)


@pytest.mark.parametrize("configuration", ["straight", "concave", "convex"])
def test_arms_are_clean_volumes(configuration):
    # is_volume: watertight, consistently wound, positive volume; no face of zero area
    # (relative to the smallest feature, a sucker at the tip: 1e-14 m^2 is far below it).
    arm = build_arm(configuration)
    assert arm.mesh.is_volume
    assert arm.mesh.area_faces.min() > 1e-14
    # Bending moves points along the local normal of a curve whose radius (>= 5.7 cm) is far
    # larger than the arm's half-thickness, so the volume barely changes (Pappus: the centroid
    # offset of the cross-section is small); 1 % is a loose consistency check.
    assert arm.mesh.volume == pytest.approx(build_arm("straight").mesh.volume, rel=0.01)
