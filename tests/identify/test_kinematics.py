"""Rotation kinematics (docs/model.md section 3): velocities, frames and the forces in them.

References: the analytic straight-arm values v_N = omega x_c, v_T = 0 (docs/model.md 3; the paper's
v_N = omega z_c, Section IV-A), rigid-body rotation (|v| = |omega| |r|, v perpendicular to r), the
circular-arc chord angle, and a second way of projecting the forces (rotated frames instead of
rotated forces).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from dragfit.errors import InputError
from dragfit.geometry import DEFAULT_BENDS, ArmParameters, segment_frames
from dragfit.identify import case_kinematics, rotated_frames, segment_velocities, synthetic_case, tangential_segments
from dragfit.identify.kinematics import rotation_velocity
from tests.roundoff import ulps


def test_straight_arm_velocities_are_omega_times_distance():
    # docs/model.md 3: v_N,i = omega z_c,i and v_T,i = 0 for the straight arm; exact up to rounding
    params = ArmParameters()
    centres, tangents, normals = segment_frames(params, DEFAULT_BENDS["straight"])
    v_N, v_T = segment_velocities(1.7, centres, tangents, normals)
    np.testing.assert_allclose(v_N, 1.7 * (np.arange(10) + 0.5) * 0.02, rtol=1e-12)
    # v . t with v perpendicular to t: zero to the round-off of speeds up to omega L (tests/roundoff.py)
    np.testing.assert_allclose(v_T, 0.0, atol=ulps(8, 1.7 * params.L))


@pytest.mark.parametrize("configuration", ["straight", "concave", "convex"])
def test_velocities_are_a_rigid_rotation(configuration):
    # rigid rotation about +z: |v| = |omega| |r| and v . r = 0; v_N^2 + v_T^2 = |v|^2 since (t, n)
    # is an orthonormal basis of the rotation plane. Float rounding only (1e-12).
    centres, tangents, normals = segment_frames(ArmParameters(), DEFAULT_BENDS[configuration])
    omega = -2.0
    v = rotation_velocity(omega, centres)
    np.testing.assert_allclose(np.linalg.norm(v, axis=1), abs(omega) * np.linalg.norm(centres, axis=1), rtol=1e-12)
    # zero to the round-off of products up to |omega| L^2 (tests/roundoff.py)
    np.testing.assert_allclose(np.einsum("ia,ia->i", v, centres), 0.0, atol=ulps(8, 2.0 * ArmParameters().L ** 2))
    v_N, v_T = segment_velocities(omega, centres, tangents, normals)
    np.testing.assert_allclose(np.hypot(v_N, v_T), np.linalg.norm(v, axis=1), rtol=1e-12)


def test_concave_tangential_fraction_is_the_half_angle_of_the_arc():
    # The concave arm is a circular arc from the base (90 deg over L): the chord to the point at
    # arclength s makes half the tangent angle a(s) = (pi/2) s / L with the tangent, so
    # |v_T| / |v| = sin(a / 2). Threshold 0.3 then selects segments 5-10 (sin(a/2) = 0.35 at 5,
    # 0.27 at 4), computed here from the formula, not from the code under test.
    ds = synthetic_case(np.ones(10), np.ones(10), "concave", 1.0)
    kin = case_kinematics(ds)
    s = (np.arange(10) + 0.5) * 0.02
    np.testing.assert_allclose(np.abs(kin["v_T"].values) / kin["speed"].values, np.sin(np.pi / 4 * s / 0.2),
                               rtol=1e-9)
    assert tangential_segments(kin, 0.3).tolist() == [5, 6, 7, 8, 9, 10]


def test_forces_projected_on_rotated_frames_equal_forces_rotated_into_the_arm():
    # Two ways to the segment-frame forces: rotate the inertial forces by -theta (to_arm_frame),
    # or project them onto the frames rotated by +theta. Rounding only (1e-12 of the force scale).
    rng = np.random.default_rng(3)
    ds = synthetic_case(np.ones(10), np.ones(10), "convex", 1.3)
    ds["force"].values[:] = rng.standard_normal(ds["force"].shape)
    kin = case_kinematics(ds)
    centres, tangents, normals = segment_frames(ArmParameters(), DEFAULT_BENDS["convex"])
    _, t, n = rotated_frames(ds["theta"].values, centres, tangents, normals)
    F = ds["force"].values
    np.testing.assert_allclose(kin["F_N"].values, np.einsum("kia,kia->ki", F, n), atol=1e-12)
    np.testing.assert_allclose(kin["F_T"].values, np.einsum("kia,kia->ki", F, t), atol=1e-12)


def test_geometry_comes_from_the_dataset_not_from_constants():
    # A thicker, 8-segment arm: c_i = (l D)/(d L) = 1 / (n (1 - 0.9 (i - 1/2)/n)) for the default taper
    params = ArmParameters(D=0.03, n_segments=8, n_sucker_pairs=0)
    ds = synthetic_case(np.ones(8), np.ones(8), "straight", 1.0, params=params)
    kin = case_kinematics(ds)
    assert kin.sizes["segment"] == 8 and kin.attrs["D_m"] == 0.03
    np.testing.assert_allclose(kin["c"].values, 1.0 / (8 * (1.0 - 0.9 * (np.arange(8) + 0.5) / 8)), rtol=1e-12)
    np.testing.assert_allclose(kin["v_N"].values, (np.arange(8) + 0.5) * 0.3 / 8, rtol=1e-12)


def test_theta_that_is_not_omega_t_is_rejected():
    ds = synthetic_case(np.ones(10), np.ones(10), "straight", 1.0)
    ds["theta"] = ds["theta"] * 1.1
    with pytest.raises(InputError, match="theta"):
        case_kinematics(ds)


def test_zero_omega_is_rejected():
    ds = synthetic_case(np.ones(10), np.ones(10), "straight", 1.0)
    ds.attrs["omega_rad_s"] = 0.0
    with pytest.raises(InputError, match="omega_rad_s"):
        case_kinematics(ds)


def test_another_rotation_axis_is_rejected():
    ds = synthetic_case(np.ones(10), np.ones(10), "straight", 1.0)
    record = json.loads(ds.attrs["arm_geometry"])
    record["rotation_axis"] = {"origin_m": [0, 0, 0], "direction": [0, 1, 0]}
    ds.attrs["arm_geometry"] = json.dumps(record)
    with pytest.raises(InputError, match="rotation_axis"):
        case_kinematics(ds)


def test_segment_count_must_match_the_geometry():
    ds = synthetic_case(np.ones(10), np.ones(10), "straight", 1.0).isel(segment=slice(0, 9))
    with pytest.raises(InputError, match="9 entries.*10 segments"):
        case_kinematics(ds)


def test_paper_segments_of_the_convex_arm_turn():
    # Sanity of the convex bend (60 deg over the last 30 %): segments 1-7 straight, 8-10 turning,
    # as the paper's convex arm has tangential velocity at segments 8-10 (Section IV-B)
    kin = case_kinematics(synthetic_case(np.ones(10), np.ones(10), "convex", 1.0))
    assert tangential_segments(kin, 0.0).tolist() == [8, 9, 10]
    # zero to the round-off of speeds up to omega L = 0.2 m/s (tests/roundoff.py)
    assert math.isclose(float(kin["v_T"].sel(segment=7)), 0.0, abs_tol=ulps(8, ArmParameters().L))
