"""The two-arm rig (dragfit.cfd.tethered_rig): the conventions derived from the paper, the
symmetry plane, the case it writes and the command line's checks."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from dragfit.cfd import motion as mo
from dragfit.cfd import openfoam_case as oc
from dragfit.cfd import tethered_rig as tr
from dragfit.cli import main
from dragfit.errors import InputError
from dragfit.geometry import ArmParameters, build_arm
from dragfit.identify import rotation_about_z
from tests.roundoff import ulps

PLAIN = ArmParameters(n_sucker_pairs=0)
D, L = PLAIN.D, PLAIN.L


def body_frame(points, psi, A):
    """Points (n, 3) of the CFD frame in the body's (X forward, Y from the pivot away from the plane)."""
    forward, lateral = tr.body_axes(psi, A)
    return np.column_stack([points @ forward, points @ lateral, points[:, 2]])


@pytest.mark.parametrize("psi_deg, A_deg", [(30, 10), (20, 20), (55, 10), (35, 20)])
def test_the_cfd_arm_is_the_left_arm_at_phi_psi_plus_A_minus_theta(psi_deg, A_deg):
    # phi_1 = psi + A - theta: the CFD arm (+x at theta = 0, turned by theta about +z) is, in the
    # body's frame, the left arm (-cos phi, sin phi): derived from the frames, checked over the stroke
    psi, A = math.radians(psi_deg), math.radians(A_deg)
    forward, lateral = tr.body_axes(psi, A)
    # -cos sin + sin cos: zero to the round-off of two products of unit magnitude (tests/roundoff.py)
    assert forward @ lateral == pytest.approx(0, abs=ulps(4))
    assert np.cross(forward, lateral) == pytest.approx([0, 0, 1])  # no reflection: a rotation of the CFD frame
    for theta in np.linspace(0, 2 * A, 7):
        arm = rotation_about_z(np.array([theta]))[0] @ [1.0, 0, 0]
        phi = psi + A - theta
        # a rotation matrix of theta times (1, 0, 0), dotted with the axes: cos and sin of three angles and
        # a few products and sums of unit magnitude (tests/roundoff.py)
        assert [arm @ forward, arm @ lateral] == pytest.approx([-math.cos(phi), math.sin(phi)], abs=ulps(16))


@pytest.mark.parametrize("psi_deg, A_deg", [(30, 10), (20, 20), (20, 10), (55, 10)])
def test_the_arm_never_reaches_the_symmetry_plane_over_its_stroke(psi_deg, A_deg):
    # the offset opens outward: over theta in [0, 2A] every point of the arm's surface stays on
    # the arm's side of the plane Y = -spacing/2 (its mirror image, the other arm, on the other)
    psi, A = math.radians(psi_deg), math.radians(A_deg)

    def gap(arm):
        return min(body_frame(arm.mesh.vertices @ rotation_about_z(np.array([theta]))[0].T, psi, A)[:, 1].min()
                   for theta in np.linspace(0, 2 * A, 9)) + tr.PAPER_SPACING / 2

    # plain arm: the base cap's rim is the closest point, s/2 - (D/2) cos(phi_min), 2.5 mm at phi = 0
    assert gap(build_arm("straight", PLAIN)) == pytest.approx(tr.PAPER_SPACING / 2 - D / 2 * math.cos(psi - A),
                                                              abs=2e-4)
    # the suckers (on the side that leads inward) come closer: 0.45 mm at phi = 0, never through
    assert gap(build_arm("straight", ArmParameters())) > 4e-4


def law1_pair_force(psi_deg, A_deg, reverse=False):
    """The pair's cycle-mean axial force under law (1) (a uniform lambda_N) on eq. (3)'s stroke. [N]

    reverse: the fast stroke outward instead (eq. (3) read literally with the offsets opening outward).
    """
    s = mo.Sculling(A_deg, 1.0, cycles=1)
    t = np.linspace(0, s.period, 200_001)
    theta, omega, _ = s.state(t)
    if reverse:
        theta, omega = 2 * s.amplitude - theta, -omega
    r = np.linspace(0.01, L, 50)[None, :]
    # normal n = +y of the arm (the side leading in a +z turn): v_N = omega r, F_N = -lambda v_N |v_N|
    F_N = -0.1 * (omega[:, None] * r) * np.abs(omega[:, None] * r)
    local = np.stack([np.zeros_like(F_N), F_N], axis=-1).sum(axis=1)  # (time, 2) in the arm's frame
    c, sn = np.cos(theta), np.sin(theta)
    cfd = np.column_stack([c * local[:, 0] - sn * local[:, 1], sn * local[:, 0] + c * local[:, 1]])
    mean = np.trapezoid(cfd, t, axis=0) / s.period
    return float(tr.pair_axial_force(mean, math.radians(psi_deg), s.amplitude))


@pytest.mark.parametrize("psi_deg, A_deg", [(20, 10), (30, 10), (55, 10), (30, 20)])
def test_the_inward_power_stroke_pushes_the_pair_forward(psi_deg, A_deg):
    # the paper's text: "inwards during the power stroke"; its drag points forward. The other
    # reading of eq. (3), the fast stroke outward, pushes the pair backward by the same amount
    forward, backward = law1_pair_force(psi_deg, A_deg), law1_pair_force(psi_deg, A_deg, reverse=True)
    assert forward > 0
    assert backward == pytest.approx(-forward, rel=1e-6)
    # the closed form of the pair's tethered thrust without ramps (dragfit.validate.findings.TETHER,
    # tests/sim/test_tethered.py), K = sum lambda r^2 over the 50 strips above
    K = 0.1 * (np.linspace(0.01, L, 50) ** 2).sum()
    A = math.radians(A_deg)
    closed = 60 * K * math.sin(math.radians(psi_deg)) * math.sin(A) / (7 * A)
    # the ramps (5 % of the power stroke) raise the power stroke's plateau rate by 5.3 % and its
    # impulse with it: the mean comes out 5-8 % above the closed form, never below it
    assert 1.0 < forward / closed < 1.08


def test_the_premove_table_visits_both_extremes_on_its_knots():
    times, angle = mo.read_motion_table(tr.premove_table(20.0))
    steps = tr.PREMOVE_STEPS
    np.testing.assert_allclose(np.diff(times), 1 / steps, rtol=1e-12)
    at = dict(zip(np.round(times, 9), np.degrees(angle)))
    assert at[0.0] == pytest.approx(0) and at[1.0] == pytest.approx(20) and at[2.0] == pytest.approx(0)
    settle = [float(s) for s in tr.settle_times()]
    assert at[3.0] == pytest.approx(-20) and all(at[s] == pytest.approx(-20) for s in settle)  # held at theta = 0
    assert times[-1] > settle[-1]  # the last write time lies inside the table
    assert np.degrees(np.abs(np.diff(angle))).max() <= 20 / steps + 1e-9  # 2.5 deg a step at most


@pytest.mark.parametrize("psi, A, spacing, tank, message", [
    (10, 20, 0.025, None, "would cross"),
    (80, 20, 0.025, None, "at most 90"),
    (30, 10, 0.015, None, "into each other"),
    (30, 10, 0.025, (0.2, 0.5, 0.5), "does not hold"),
    (30, 10, 0.025, (0.4, 0.5, -1), "positive"),
])
def test_a_rig_that_cannot_move_is_refused(psi, A, spacing, tank, message):
    with pytest.raises(InputError, match=message):
        tr.check_rig(tr.TwoArmRig(psi, spacing, tank), math.radians(A), D, L)


@pytest.fixture(scope="module")
def rig_case(tmp_path_factory):
    spec = oc.make_spec("straight", None, params=PLAIN, resolution="smoke", motion=mo.Sculling(10, 1.0, 2),
                        rig=tr.TwoArmRig(30.0), n_ranks=1)
    return spec, oc.write_case(spec, tmp_path_factory.mktemp("rig") / "case")


def test_the_block_has_its_symmetry_face_on_the_plane_and_holds_the_arm(rig_case):
    spec, case = rig_case
    A, psi = spec.motion.amplitude, math.radians(30)
    text = (case / "system/blockMeshDict").read_text()
    corners = np.array([[float(v) for v in row.split()] for row in re.findall(r"^\s+\(([-0-9.e ]+)\)$", text, re.M)][:8])
    local = body_frame(corners, psi, A)
    assert local[[0, 1, 5, 4], 1] == pytest.approx(-tr.PAPER_SPACING / 2, abs=1e-9)  # face (0 1 5 4)
    assert re.search(r"symmetry\s*\{\s*type symmetryPlane;\s*faces\s*\(\s*\(0 1 5 4\)\s*\);", text)
    arm = build_arm("straight", PLAIN)
    for theta in (0.0, A, 2 * A):
        pts = body_frame(arm.mesh.vertices @ rotation_about_z(np.array([theta]))[0].T, psi, A)
        # 15 D of water beyond the arm along X and Y (10 D in z), as the isolated arm's domain
        assert (pts.max(axis=0) < local.max(axis=0) - 9 * D).all()
        assert pts[:, 0].min() > local[:, 0].min() + 9 * D and pts[:, 2].min() > local[:, 2].min() + 9 * D
        assert pts[:, 1].min() > -tr.PAPER_SPACING / 2


def test_the_rig_case_morphs_from_mid_stroke(rig_case):
    spec, case = rig_case
    A = spec.motion.amplitude_deg
    # the STL is the arm turned to mid-stroke, theta = A
    stl = np.array(re.findall(r"vertex (\S+) (\S+) (\S+)", (case / "constant/triSurface/arm.stl").read_text()), float)
    arm = build_arm("straight", PLAIN)
    turned = arm.mesh.triangles.reshape(-1, 3) @ rotation_about_z(np.array([math.radians(A)]))[0].T
    def rows(a):  # the STL lists the faces region by region: compare the vertex sets
        a = np.round(a, 8)
        return a[np.lexsort(a.T[::-1])]

    np.testing.assert_allclose(rows(stl), rows(turned), atol=2e-8)
    # the arm's table turns it from there: theta(t) - A, so the solver starts at theta = 0
    times, rotation = mo.read_motion_table((case / oc.MOTION_TABLE).read_text())
    np.testing.assert_allclose(np.degrees(rotation), np.degrees(spec.motion.state(times)[0]) - A, atol=1e-12)
    dynamic = (case / "constant/dynamicMeshDict").read_text()
    assert "displacementLaplacian" in dynamic and "quadratic inverseDistance" in dynamic
    pd = (case / "0.orig/pointDisplacement").read_text()
    assert pd.count("solidBodyMotionDisplacement") == len(arm.patch_names)
    for field in ("U", "p", "pointDisplacement"):
        assert re.search(r"symmetry\s*\{\s*type\s+symmetryPlane;", (case / "0.orig" / field).read_text())
    allrun = (case / "Allrun").read_text()
    assert allrun.index("checkMesh > log.checkMesh") < allrun.index("moveDynamicMesh") < allrun.index("pimpleFoam >")
    assert "0/polyMesh/points" in allrun and "points0" not in allrun  # the arm's reference stays in constant/
    # no prism layers on the base cap (its rim inverted on the morphing mesh), 3 on every segment
    snappy = (case / "system/snappyHexMeshDict").read_text()
    assert re.search(r"base\s*\{\s*nSurfaceLayers\s+0;", snappy)
    assert len(re.findall(r"seg\d\d\s*\{\s*nSurfaceLayers\s+3;", snappy)) == 10


def test_the_manifest_records_the_rig(rig_case):
    spec, case = rig_case
    record = oc.read_manifest(case)["rig"]
    assert record["arms"] == 2 and record["offset_deg"] == 30.0 and record["spacing_m"] == tr.PAPER_SPACING
    assert record["tank_m"] is None and record["mesh_angle_deg"] == pytest.approx(10.0)
    forward, lateral = tr.body_axes(math.radians(30), math.radians(10))
    assert record["symmetry_plane"]["normal"] == pytest.approx(lateral.tolist())
    assert record["forward"] == pytest.approx(forward.tolist())


def test_a_tank_puts_no_slip_walls_around_the_pair(tmp_path):
    spec = oc.make_spec("straight", None, params=PLAIN, resolution="smoke", motion=mo.Sculling(10, 1.0, 2),
                        rig=tr.TwoArmRig(30.0, tank_m=tr.PAPER_TANK), n_ranks=1)
    case = oc.write_case(spec, tmp_path / "tank")
    block = (case / "system/blockMeshDict").read_text()
    assert re.search(r"tank\s*\{\s*type wall;", block) and "farfield" not in block
    u = (case / "0.orig/U").read_text()
    assert re.search(r"tank\s*\{\s*type\s+fixedValue;\s*value\s+uniform \(0 0 0\);", u)
    corners = np.array([[float(v) for v in row.split()] for row in re.findall(r"^\s+\(([-0-9.e ]+)\)$", block, re.M)][:8])
    local = body_frame(corners, math.radians(30), spec.motion.amplitude)
    extent = local.max(axis=0) - local.min(axis=0)
    assert extent == pytest.approx([0.40, 0.25, 0.50])  # half the width: the symmetry plane at mid-tank


@pytest.mark.parametrize("argv, message", [
    (["--arms", "3"], "--arms: expected 1 or 2"),
    (["--arms", "2"], "--offset: missing"),
    (["--offset", "30"], "--offset: applies to --arms 2"),
    (["--arms", "2", "--offset", "30", "--tank", "0.4x0.5"], "--tank: expected LxWxH"),
    (["--arms", "2", "--offset", "5"], "would cross"),
])
def test_the_command_line_checks_the_rig(tmp_path, capsys, argv, message):
    code = main(["cfd", "setup", "straight", "--motion", "sculling", "--amplitude", "10", "--omega", "1",
                 "--out", str(tmp_path / "c"), *argv])
    assert code == 2 and message in capsys.readouterr().err
    assert not (tmp_path / "c").exists()


def test_the_rig_needs_the_sculling_motion(tmp_path, capsys):
    code = main(["cfd", "setup", "straight", "--omega", "1", "--arms", "2", "--offset", "30",
                 "--out", str(tmp_path / "c")])
    assert code == 2 and "--motion sculling" in capsys.readouterr().err
