"""Segment labels, the per-segment table and the bent centrelines (issue 2, docs/model.md 1)."""

import math

import numpy as np
import pytest
import scipy.sparse
import scipy.sparse.csgraph

from dragfit.errors import InputError
from dragfit.geometry import BASE, DEFAULT_BENDS, ArmParameters, Bend, build_arm, centreline
from dragfit.geometry.arm import straight_arm_mesh
from tests.roundoff import ulps

CONFIGS = ["straight", "concave", "convex"]


@pytest.fixture(scope="module", params=CONFIGS)
def arm(request):
    return build_arm(request.param)


def test_every_face_labelled_and_every_segment_present(arm):
    n = arm.params.n_segments
    assert arm.face_segment.shape == (len(arm.mesh.faces),)
    assert set(np.unique(arm.face_segment)) == set(range(0, n + 1))


def test_labels_are_contiguous_along_the_arm(arm):
    # Topological check, independent of how labels were assigned: faces that share an edge differ
    # by at most one segment, the base cap touches only segment 1, and every segment's faces form
    # one connected patch (no islands of one segment inside another).
    labels = arm.face_segment
    pairs = arm.mesh.face_adjacency
    la, lb = labels[pairs[:, 0]], labels[pairs[:, 1]]
    assert np.all(np.abs(la - lb) <= 1)
    touching_base = np.concatenate([lb[la == BASE], la[lb == BASE]])
    assert set(touching_base) <= {BASE, 1}
    for label in range(0, arm.params.n_segments + 1):
        faces = np.flatnonzero(labels == label)
        index = {f: k for k, f in enumerate(faces)}
        inside = (labels[pairs[:, 0]] == label) & (labels[pairs[:, 1]] == label)
        rows = [index[f] for f in pairs[inside, 0]]
        cols = [index[f] for f in pairs[inside, 1]]
        graph = scipy.sparse.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(len(faces),) * 2)
        n_parts, _ = scipy.sparse.csgraph.connected_components(graph, directed=False)
        assert n_parts == 1, f"segment {label} is in {n_parts} pieces"


def test_labels_follow_the_straight_arclength():
    # On the straight arm x is the arclength: every face centroid must lie inside its segment's
    # arclength bin [(i-1) l, i l] (exactly, up to round-off 1e-12 m), and the base cap on x = 0.
    p = ArmParameters()
    arm = build_arm("straight", p)
    x = arm.mesh.triangles_center[:, 0]
    seg = arm.face_segment
    body = seg > 0
    assert np.all(x[body] >= (seg[body] - 1) * p.segment_length - 1e-12)
    assert np.all(x[body] <= seg[body] * p.segment_length + 1e-12)
    assert np.allclose(x[seg == BASE], 0.0, atol=1e-12)


def test_segment_table_formulas(arm):
    # d_i is the frustum diameter at mid-segment, D (1 - 0.9 (i - 1/2) / n) for tip ratio 0.1, and
    # c_i = (l_i D) / (d_i L) (Section IV-B); equal lengths L / n summing to L. Exact formulas, so
    # only round-off (1e-12 relative).
    p, t = arm.params, arm.segments
    i = np.arange(1, p.n_segments + 1)
    d = p.D * (1 - 0.9 * (i - 0.5) / p.n_segments)
    assert list(t["index"]) == list(i)
    np.testing.assert_allclose(t["l_m"], p.L / p.n_segments, rtol=1e-12)
    assert t["l_m"].sum() == pytest.approx(p.L, rel=1e-12)
    np.testing.assert_allclose(t["d_m"], d, rtol=1e-12)
    np.testing.assert_allclose(t["c"], (p.L / p.n_segments) * p.D / (d * p.L), rtol=1e-12)
    # the worked numbers of docs/coefficients.md's example row (segment 1, 4 significant digits)
    assert t["d_m"].iloc[0] == pytest.approx(0.0191, abs=5e-5)
    assert t["c"].iloc[0] == pytest.approx(0.1047, abs=5e-5)
    # wetted areas partition the mesh surface
    assert t["area_m2"].sum() + arm.mesh.area_faces[arm.face_segment == BASE].sum() == pytest.approx(arm.mesh.area, rel=1e-12)


def test_frames_unit_orthogonal_and_in_plane(arm):
    # Unit tangent and normal, orthogonal, both in the rotation plane (z = 0), and n = e_z x t so
    # that n points along the motion of a rotation about +z (docs/model.md 1, 2); round-off tolerance.
    t = arm.segments[["tangent_x", "tangent_y", "tangent_z"]].to_numpy()
    n = arm.segments[["normal_x", "normal_y", "normal_z"]].to_numpy()
    np.testing.assert_allclose(np.linalg.norm(t, axis=1), 1, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1, atol=1e-12)
    np.testing.assert_allclose(np.sum(t * n, axis=1), 0, atol=1e-12)
    np.testing.assert_allclose(np.cross(t, n)[:, 2], 1, atol=1e-12)
    assert np.allclose(t[:, 2], 0) and np.allclose(n[:, 2], 0)
    c = arm.segments[["centre_x_m", "centre_y_m", "centre_z_m"]].to_numpy()
    velocity_direction = np.cross([0, 0, 1.0], c)  # omega x r for a rotation about +z
    assert np.all(np.sum(velocity_direction * n, axis=1) > 0)


def test_straight_frames():
    t = build_arm("straight").segments
    # unit vectors from a normalised difference: a few roundings of 1 (tests/roundoff.py)
    np.testing.assert_allclose(t[["tangent_x", "tangent_y"]].to_numpy(), [[1, 0]] * 10, atol=ulps(4))
    np.testing.assert_allclose(t[["normal_x", "normal_y"]].to_numpy(), [[0, 1]] * 10, atol=ulps(4))
    np.testing.assert_allclose(t["centre_x_m"], (np.arange(10) + 0.5) * 0.02, rtol=1e-12)


@pytest.mark.parametrize("configuration", ["concave", "convex"])
def test_bent_centreline_length_preserved(configuration):
    # Arclength is preserved: the polyline through 2e5 samples of the bent centreline has length
    # L to 1e-9 relative (the chord error of an arc is (kappa h)^2 / 24 ~ 1e-13 here).
    p = ArmParameters()
    s = np.linspace(0, p.L, 200_001)
    pts, _ = centreline(s, DEFAULT_BENDS[configuration], p.L)
    length = np.linalg.norm(np.diff(pts, axis=0), axis=1).sum()
    assert length == pytest.approx(p.L, rel=1e-9)


def _cap_normal(mesh, faces):
    n = mesh.face_normals[faces]
    assert np.allclose(n, n[0], atol=1e-9)  # the cap stays planar under the bend
    return n[0]


@pytest.mark.parametrize("configuration, expected_deg", [("concave", 90.0), ("convex", -60.0)])
def test_total_bend_measured_on_the_mesh(configuration, expected_deg):
    # Measured on the surface, not read from the parameters: the tip cap's faces are found on the
    # straight arm (normal +x at x = L), and their normal in the bent mesh gives the turn of the
    # tip against the base cap, whose normal stays -x. Concave: 90 +- 1 deg (issue 2).
    p = ArmParameters()
    straight = straight_arm_mesh(p)
    tip = np.flatnonzero((straight.face_normals[:, 0] > 0.999999) &
                         np.isclose(straight.triangles_center[:, 0], p.L, atol=1e-12))
    assert len(tip) == p.n_circumferential
    bent = build_arm(configuration, p).mesh
    n_tip = _cap_normal(bent, tip)
    n_base = _cap_normal(bent, np.flatnonzero(build_arm(configuration, p).face_segment == BASE))
    np.testing.assert_allclose(n_base, [-1, 0, 0], atol=1e-12)
    turn = math.degrees(math.atan2(n_tip[1], n_tip[0]))
    assert turn == pytest.approx(expected_deg, abs=1.0)


def test_concave_cups_toward_motion_and_convex_tip_away():
    # docs/model.md 1: the concave arm bends toward +y (the direction of motion), the convex tip away.
    assert build_arm("concave").segments["centre_y_m"].iloc[-1] > 0.05
    assert build_arm("convex").segments["centre_y_m"].iloc[-1] < 0
    # the straight part's centres lie on y = 0 to the round-off of coordinates up to L (tests/roundoff.py)
    assert np.allclose(build_arm("convex").segments["centre_y_m"].iloc[:7], 0, atol=ulps(8, ArmParameters().L))


@pytest.mark.parametrize("changes, field", [
    ({"D": -0.01}, "D"),
    ({"n_segments": 0}, "n_segments"),
    ({"sucker_diameter_ratio": 1.5}, "sucker_diameter_ratio"),
    ({"n_sucker_pairs": 200}, "n_sucker_pairs"),
    ({"tip_ratio": 0.0}, "tip_ratio"),
    ({"D": float("nan")}, "D"),
    ({"sucker_start": 0.9, "sucker_end": 0.1}, "sucker_start"),
])
def test_bad_parameters_name_the_field(changes, field):
    with pytest.raises(InputError, match=field):
        ArmParameters(**changes)


def test_bad_bends():
    with pytest.raises(InputError, match="bend_start"):
        Bend(angle=1.0, start=1.0)
    with pytest.raises(InputError, match="bend_angle"):
        build_arm("straight", bend=Bend(angle=0.5))
    with pytest.raises(InputError, match="too tight"):
        # a cylinder bent 180 deg over its last 5 %: bend radius 3.2 mm < its 10 mm radius
        build_arm("concave", ArmParameters(tip_ratio=1.0, n_sucker_pairs=0), Bend(angle=math.pi, start=0.95))


@pytest.mark.parametrize("n_segments", [1, 4, 12])
def test_other_segment_counts(n_segments):
    arm = build_arm("concave", ArmParameters(n_segments=n_segments))
    assert arm.mesh.is_volume
    assert len(arm.segments) == n_segments
    assert set(np.unique(arm.face_segment)) == set(range(n_segments + 1))


@pytest.mark.parametrize("configuration, angle_deg", [("convex", 45.0), ("convex", 0.0), ("concave", -45.0),
                                                      ("concave", 0.0)])
def test_a_bend_on_the_other_side_than_its_name_is_refused(configuration, angle_deg):
    # docs/model.md section 1: + turns toward the motion (concave), - away (convex); a convex arm at +45 deg
    # bent toward the motion and was written as "convex" in every file after it
    side = "toward" if configuration == "concave" else "away from"
    with pytest.raises(InputError, match=rf"bend_angle: a {configuration} arm bends {side} the motion.*got "
                                         rf"{angle_deg:g} deg"):
        build_arm(configuration, bend=Bend(math.radians(angle_deg), 0.7))
    # the same bend under the other name is built, on the side its sign says
    other = {"convex": "concave", "concave": "convex"}[configuration]
    if angle_deg:
        tip_y = build_arm(other, bend=Bend(math.radians(angle_deg), 0.7)).segments["centre_y_m"].iloc[-1]
        assert np.sign(tip_y) == np.sign(angle_deg)
