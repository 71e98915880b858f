"""Kinematics of prescribed motions: a sculling or oscillating case through the real OpenFOAM files and
its manifest, ingested, and each segment's velocity and acceleration against a second method.

Second method: the segment centres r(t) = R(theta(t)) r0 differentiated numerically (central
differences) and projected on the rotated frames, against the closed forms of
dragfit.identify.kinematics (omega e_z x r, omega_dot e_z x r - omega^2 r).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from dragfit.cfd import ingest
from dragfit.cfd.motion import Oscillation, Sculling, to_record
from dragfit.errors import InputError
from dragfit.geometry import DEFAULT_BENDS, ArmParameters, segment_frames
from dragfit.identify import case_kinematics, identify, rotated_frames, synthetic_case
from dragfit.validate.compare import compare_case
from tests.motion_cases import write_motion_case
from tests.roundoff import ulps

MOTIONS = {"sculling": Sculling(20.0, 1.0, cycles=2), "oscillation": Oscillation(20.0, 0.5, cycles=1)}


@pytest.mark.parametrize("kind", MOTIONS)
def test_velocity_and_acceleration_are_the_derivatives_of_the_motion(kind, tmp_path):
    motion = MOTIONS[kind]
    ds = ingest([write_motion_case(tmp_path / kind, motion, configuration="concave")])
    assert json.loads(ds.attrs["motion"]) == to_record(motion)
    kin = case_kinematics(ds)
    t = kin["time"].values
    centres, tangents, normals = segment_frames(ArmParameters(), DEFAULT_BENDS["concave"])
    h = 1e-5  # [s] central-difference step
    r_minus, r_0, r_plus = (rotated_frames(motion.state(t + dt)[0], centres, tangents, normals)[0] for dt in (-h, 0, h))
    _, t_now, n_now = rotated_frames(motion.state(t)[0], centres, tangents, normals)
    v = (r_plus - r_minus) / (2 * h)
    a = (r_plus - 2 * r_0 + r_minus) / h ** 2
    # the rate has kinks at the ramp ends (omega_dot jumps): away from them, where omega_dot is the
    # about the same at t - h and t + h, the differences are exact up to h^2 |theta'''| r and the
    # round-off 1e-16 |r| / h^2 (tolerances 1e-7 m/s, 2e-4 m/s^2)
    jump = np.abs(np.diff(motion.state(np.stack([t - h, t + h]))[2], axis=0))[0]
    smooth = jump < 1e-3 * motion.peak_acceleration
    np.testing.assert_allclose(kin["velocity_N"].values[smooth], np.einsum("kia,kia->ki", v, n_now)[smooth], atol=1e-7)
    np.testing.assert_allclose(kin["velocity_T"].values[smooth], np.einsum("kia,kia->ki", v, t_now)[smooth], atol=1e-7)
    np.testing.assert_allclose(kin["accel_N"].values[smooth], np.einsum("kia,kia->ki", a, n_now)[smooth], atol=2e-4)
    np.testing.assert_allclose(kin["accel_T"].values[smooth], np.einsum("kia,kia->ki", a, t_now)[smooth], atol=2e-4)
    assert smooth.mean() > 0.9
    np.testing.assert_array_equal(kin["omega"].values, motion.state(t)[1])


def test_impulsive_cases_keep_their_constant_velocities():
    # constant omega: the time-resolved velocities are the constant v_N, v_T (to rounding), the
    # acceleration is the centripetal -omega^2 r . n; v_N, v_T are computed exactly as before
    ds = synthetic_case(np.ones(10), np.ones(10), "convex", 2.0)
    kin = case_kinematics(ds)
    centres, tangents, normals = segment_frames(ArmParameters(), DEFAULT_BENDS["convex"])
    # the time-resolved path turns the frames by theta(t) (cos, sin: a few ulps) before projecting: a
    # dozen roundings of speeds up to omega L and accelerations up to omega^2 L (tests/roundoff.py)
    L = ArmParameters().L
    np.testing.assert_allclose(kin["velocity_N"].values, np.broadcast_to(kin["v_N"].values, kin["velocity_N"].shape),
                               rtol=0, atol=ulps(16, 2.0 * L))
    np.testing.assert_allclose(kin["accel_N"].values[0], -4.0 * np.einsum("ia,ia->i", centres, normals),
                               rtol=0, atol=ulps(16, 4.0 * L))
    assert np.all(kin["omega_dot"].values == 0) and kin.attrs["motion_kind"] == "impulsive"


def test_theta_that_is_not_the_motions_is_rejected(tmp_path):
    ds = ingest([write_motion_case(tmp_path / "scull", MOTIONS["sculling"], n_time=201)])
    ds["theta"] = ds["theta"] * 1.01
    with pytest.raises(InputError, match="the sculling motion"):
        case_kinematics(ds)


def test_quasi_steady_tools_refuse_a_prescribed_motion(tmp_path):
    # lambda = F / v^2 with a constant v is meaningless on a sculling case: one clear error, not numbers
    ds = ingest([write_motion_case(tmp_path / "scull", MOTIONS["sculling"], n_time=201)])
    with pytest.raises(InputError, match="cases scull all have a prescribed motion; law"):
        identify([ds])
    with pytest.raises(InputError, match="a sculling motion; the validation of law"):
        compare_case(ds, np.ones(10), np.ones(10), 0.2)


def test_ingest_refuses_omega_for_a_prescribed_motion(tmp_path):
    case = write_motion_case(tmp_path / "osc", MOTIONS["oscillation"], n_time=51)
    with pytest.raises(InputError, match="omega: the case manifest .* prescribes a oscillation motion"):
        ingest([case], omega=1.0)


def test_a_towed_case_adds_the_stream_to_every_segments_velocity_exactly(tmp_path):
    # the towed case through its real files and manifest: law (1) on the kinematics against the
    # closed form of the straight arm (t_i = e_x, n_i = e_y at theta = 0, centre x_i e_x), where the
    # arm frame sees the stream as R(-theta) u_inf:
    #   v_N = omega x_i - (-sin(theta) u_x + cos(theta) u_y),  v_T = -(cos(theta) u_x + sin(theta) u_y)
    # (the arm's own velocity omega e_z x r is along n only). Both are the same sums of a few
    # products: rtol 1e-12 covers their rounding on any CPU, and 16 roundings of terms under 1 m/s
    # (0.1 N for the forces) the values near 0.
    from dragfit.cfd.towing import Tow
    from dragfit.laws import FluidModel, QuadraticDrag

    motion = Sculling(20.0, 1.0, cycles=2)
    tow = Tow(0.1, 30.0)
    ds = ingest([write_motion_case(tmp_path / "towed", motion, tow=tow)])
    kin = case_kinematics(ds)
    assert json.loads(kin.attrs["tow"]) == tow.record(motion.amplitude) and kin.attrs["tow_speed_m_s"] == 0.1
    theta, rate, _ = motion.state(kin["time"].values)
    ux, uy, _ = tow.stream(motion.amplitude)
    x = kin["centre_x"].values
    v_N = rate[:, None] * x[None] - (-np.sin(theta) * ux + np.cos(theta) * uy)[:, None]
    v_T = -(np.cos(theta) * ux + np.sin(theta) * uy)[:, None] * np.ones_like(x)[None]
    np.testing.assert_allclose(kin["velocity_N"].values, v_N, rtol=1e-12, atol=ulps(16, 1.0))
    np.testing.assert_allclose(kin["velocity_T"].values, v_T, rtol=1e-12, atol=ulps(16, 1.0))
    lam_N, lam_T = np.linspace(0.5, 0.1, 10), np.linspace(0.05, 0.01, 10)
    F_N, F_T = FluidModel("law1", (QuadraticDrag(lam_N, lam_T),)).forces(kin)
    np.testing.assert_allclose(F_N, -lam_N * v_N * np.abs(v_N), rtol=1e-12, atol=ulps(16, 0.1))
    np.testing.assert_allclose(F_T, -lam_T * v_T * np.abs(v_T), rtol=1e-12, atol=ulps(16, 0.1))
    # the rate of v_N in the segment frame, against central differences of the closed form
    # (error h^2 |v'''| ~ 1e-10 m/s^2 away from the ramps' kinks; 1e-6 m/s^2 covers it)
    h = 1e-6
    t = kin["time"].values
    def closed(tt):
        th, om, _ = motion.state(tt)
        return om[:, None] * x[None] - (-np.sin(th) * ux + np.cos(th) * uy)[:, None]
    numeric = (closed(t + h) - closed(t - h)) / (2 * h)
    jump = np.abs(np.diff(motion.state(np.stack([t - h, t + h]))[2], axis=0))[0]
    smooth = (jump < 1e-3 * motion.peak_acceleration) & (t > h)
    np.testing.assert_allclose(kin["dvdt_N"].values[smooth], numeric[smooth], atol=1e-6)
    # the tethered case of the same motion: the same without the stream terms
    still = case_kinematics(ingest([write_motion_case(tmp_path / "still", motion)]))
    np.testing.assert_allclose(still["velocity_N"].values, rate[:, None] * x[None], rtol=1e-12, atol=ulps(16, 1.0))
    assert "tow" not in still.attrs


def test_a_towed_dataset_with_a_broken_stream_is_refused(tmp_path):
    from dragfit.cfd.towing import Tow

    motion = Sculling(20.0, 1.0, cycles=2)
    ds = ingest([write_motion_case(tmp_path / "towed", motion, tow=Tow(0.1, 30.0))])
    record = json.loads(ds.attrs["tow"])
    for broken in ({**record, "stream_m_s": [0.1, float("nan"), 0]}, {**record, "speed_m_s": 0.2},
                   {"speed_m_s": 0.1}, {**record, "stream_m_s": [0.1, 0.0, 0.01]}):
        ds.attrs["tow"] = json.dumps(broken)
        with pytest.raises(InputError, match="attribute 'tow'"):
            case_kinematics(ds)
