"""Prescribed motions (dragfit.cfd.motion): the formulas of the issue, the written OpenFOAM table,
the manifest record, the case writer's time steps and the command line's checks."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from dragfit.cfd import motion as mo
from dragfit.cfd import openfoam_case as oc
from dragfit.cli import main
from dragfit.errors import InputError
from dragfit.geometry import ArmParameters, build_arm
from tests.roundoff import ulps

PLAIN = ArmParameters(n_sucker_pairs=0)
MOTIONS = [mo.Sculling(20, 1.0, 3), mo.Sculling(10, 1.0, 2), mo.Sculling(3, 2.0, 1, ramp_s=0.002),
           mo.Oscillation(20, 0.5, 2), mo.Oscillation(5, 3.0, 1)]
IDS = ["scull-A20", "scull-A10", "scull-A3-ramp", "osc-20deg", "osc-5deg"]


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """Return {motion id: (spec, case folder)}: each motion's smoke case, written once."""
    root = tmp_path_factory.mktemp("motions")
    specs = {i: oc.make_spec("straight", None, params=PLAIN, resolution="smoke", motion=m) for i, m in zip(IDS, MOTIONS)}
    return {i: (spec, oc.write_case(spec, root / i)) for i, spec in specs.items()}


def dense(motion, n=200_001):
    t = np.linspace(0.0, motion.end_time, n)
    return t, *motion.state(t)


@pytest.mark.parametrize("A_deg, omega", [(20, 1.0), (10, 1.0), (10, 6.0), (3, 0.5)])
def test_sculling_is_the_issues_stroke(A_deg, omega):
    # the issue's eq. (3) in the CFD frame: at rest at theta = 0, power stroke 0 -> 2A in T/7 at
    # (about) 6 omega about +z, recovery back to 0 in 6T/7 at (about) omega, T = 7A/(3 omega).
    # Exact (to round-off) at the stroke ends, because the ramps keep each stroke's excursion.
    s = mo.Sculling(A_deg, omega, cycles=2)
    A = math.radians(A_deg)
    T = 7 * A / (3 * omega)
    # 7A/(3 omega) here and 2A(r + 1)/(r omega) in the code: a few roundings each (tests/roundoff.py)
    assert s.period == pytest.approx(T, rel=ulps(8))
    ends = np.array([0, T / 7, T, T + T / 7, 2 * T])
    theta, rate, _ = s.state(ends)
    # rate (tau - ramp) is 2A after a few roundings; the end phases (sums of T/7, a mod) err by ulps of T
    # where the rate is zero, so theta by their square: 16 roundings of 2A (tests/roundoff.py)
    tol = ulps(16, 2 * A)
    np.testing.assert_allclose(theta, [0, 2 * A, 0, 2 * A, 0], rtol=0, atol=tol)
    np.testing.assert_allclose(rate, 0, atol=1e-9)  # every stroke starts and ends at rest
    t, theta, rate, accel = dense(s)
    assert theta.max() <= 2 * A + tol and theta.min() >= -tol  # the excursion is exactly 0..2A
    # plateau rates: 6 omega and omega scaled by 1 / (1 - 7 ramp / T) and 1 / (1 - 7 ramp / (6 T))
    r = s.ramp_s
    assert r == pytest.approx(mo.DEFAULT_RAMP_FRACTION * T / 7, rel=ulps(8))  # T and a product, another order
    assert rate.max() == pytest.approx(6 * omega / (1 - 7 * r / T), rel=1e-12)
    assert rate.min() == pytest.approx(-omega / (1 - 7 * r / (6 * T)), rel=1e-12)
    assert rate.max() / (6 * omega) - 1 == pytest.approx(0.0526, abs=1e-4)  # the documented 5.3 %


@pytest.mark.parametrize("motion", MOTIONS, ids=IDS)
def test_rate_and_acceleration_are_the_derivatives_of_theta(motion):
    # second method: theta rebuilt by integrating omega (trapezoid rule, error ~ dt^2 max|omega''|,
    # 0 for the piecewise-linear rate) and omega by integrating omega_dot, against the closed forms
    t, theta, rate, accel = dense(motion)
    dt = t[1] - t[0]
    theta_int = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * dt)])
    rate_int = rate[0] + np.concatenate([[0.0], np.cumsum(0.5 * (accel[1:] + accel[:-1]) * dt)])
    scale = motion.peak_rate * motion.end_time
    np.testing.assert_allclose(theta_int, theta, atol=1e-7 * scale)
    # omega_dot jumps at the ramp ends: the trapezoid rule errs by <= dt * jump / 2 per jump
    np.testing.assert_allclose(rate_int, rate, atol=4 * motion.cycles * dt * motion.peak_acceleration + 1e-9)


def test_oscillation_and_impulsive_closed_forms():
    o = mo.Oscillation(20, 0.5, 2)
    t = np.linspace(0, o.end_time, 101)
    theta, rate, accel = o.state(t)
    k = 2 * math.pi * 0.5
    # the code's formula, written again: sin good to a few ulps, the products in another order, on
    # magnitudes up to Theta (theta) and k^2 Theta (accel) (tests/roundoff.py)
    Theta = math.radians(20)
    np.testing.assert_allclose(theta, Theta * np.sin(k * t), rtol=0, atol=ulps(4, Theta))
    np.testing.assert_allclose(accel, -k * k * theta, rtol=0, atol=ulps(8, k * k * Theta))
    assert o.end_time == 4.0 and o.peak_rate == pytest.approx(k * Theta, rel=ulps(4))
    theta, rate, accel = mo.Impulsive(2.0).state(t)
    np.testing.assert_array_equal(theta, 2.0 * t)
    assert np.all(rate == 2.0) and np.all(accel == 0.0)


def test_interpolation_reproduces_openfoams_spline_on_quadratics():
    # independent check of interpolate_table: a Catmull-Rom spline on uniform knots is exact for
    # quadratics on its interior intervals (its central-difference slopes are then exact)
    knots = np.linspace(-1.0, 3.0, 41)
    t = np.linspace(knots[1], knots[-2], 1001)
    np.testing.assert_allclose(mo.interpolate_table(t, knots, 2 * knots ** 2 - knots + 1), 2 * t ** 2 - t + 1,
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(mo.interpolate_table(knots, knots, np.sin(knots)), np.sin(knots),
                               rtol=0, atol=ulps(32, 12))  # it passes through the knots: at mu = 1 the other
    # knots' terms cancel to round-off: some 32 roundings of the bracket's sums, up to 12 |y| <= 12
    # (tests/roundoff.py)


@pytest.mark.parametrize("motion, name", list(zip(MOTIONS, IDS)), ids=IDS)  # a list: pytest deprecates an iterator
def test_written_table_reproduces_the_motion(motion, name, written):
    # the table the case writer really writes (constant/motion.dat), read back: at its samples it
    # is the formula to the 15 digits written; between them both OpenFOAM v1912's Catmull-Rom
    # spline and linear interpolation stay within the stated bound h^2 max|theta''| / 8, which
    # the spacing keeps under TABLE_TOLERANCE (1e-5 rad)
    case = written[name][1]
    times, theta = mo.read_motion_table((case / oc.MOTION_TABLE).read_text())
    spacing = np.diff(times)
    np.testing.assert_allclose(spacing, spacing[0], rtol=1e-9)  # uniform: what the spline assumes
    assert times[0] < 0 and times[-1] > motion.end_time  # covers every time the solver asks for
    np.testing.assert_allclose(theta, motion.state(times)[0], rtol=0, atol=1e-12)
    bound = mo.interpolation_bound(motion, spacing[0])
    assert bound <= mo.TABLE_TOLERANCE
    t = np.linspace(0, motion.end_time, 400_001)
    exact = motion.state(t)[0]
    assert np.abs(mo.interpolate_table(t, times, theta) - exact).max() <= bound
    assert np.abs(np.interp(t, times, theta) - exact).max() <= bound * (1 + 1e-6)


@pytest.mark.parametrize("motion, name", list(zip(MOTIONS, IDS)), ids=IDS)  # a list: pytest deprecates an iterator
def test_case_times_respect_the_peak_speed(motion, name, written):
    # end time = cycles * T (sculling), cycles / f (oscillation); maxDeltaT lets the tip move at most
    # maxCo finest cells per step at the peak tip speed (the power stroke's >= 6 omega), and
    # resolves each ramp by >= 4 steps
    spec, case = written[name]
    assert spec.end_time == motion.cycles * motion.period  # exact: the motion's own product
    text = (case / "system/controlDict").read_text()
    entry = {k: float(v) for k, v in (ln.rstrip(";").split() for ln in text.splitlines()
                                      if ln.split()[:1] in (["endTime"], ["deltaT"], ["maxDeltaT"], ["maxCo"]))}
    assert entry["endTime"] == pytest.approx(spec.end_time, rel=1e-8)
    finest = spec.mesh.background_D * PLAIN.D / 2 ** max(spec.mesh.tip_level, spec.mesh.surface_level)
    tip = PLAIN.L * motion.peak_rate
    assert entry["maxDeltaT"] * tip / finest <= entry["maxCo"] * (1 + 1e-5)
    if isinstance(motion, mo.Sculling):
        assert motion.peak_rate >= 6 * motion.omega_rad_s and entry["maxDeltaT"] <= motion.ramp_s / 4 * (1 + 1e-5)
    manifest = json.loads((case / "dragfit-case.json").read_text())
    assert manifest["motion"] == mo.to_record(motion) and manifest["end_time_s"] == spec.end_time
    assert mo.from_record(manifest) == motion
    assert "tabulated6DoFMotion" in (case / "constant/dynamicMeshDict").read_text()


@pytest.mark.parametrize("name", IDS)
def test_a_prescribed_case_is_reproduced_from_its_manifest(name, written, tmp_path):
    # reproducibility, as tests/openfoam/test_bundled_data.py does for the bundled cases: make_spec
    # with the manifest's omega_rad_s, motion object and end time writes the same files byte for byte
    _, case = written[name]
    manifest = json.loads((case / "dragfit-case.json").read_text())
    spec = oc.make_spec("straight", manifest["omega_rad_s"], params=PLAIN, resolution=manifest["resolution"],
                        motion=manifest["motion"], sweep=manifest["end_time_s"] * manifest["omega_rad_s"],
                        name=manifest["case"])
    fresh = oc.write_case(spec, tmp_path / "fresh")
    for rel in ("system/controlDict", "constant/dynamicMeshDict", oc.MOTION_TABLE, "dragfit-case.json"):
        assert (fresh / rel).read_text() == (case / rel).read_text(), rel
    with pytest.raises(InputError, match="carries its own rate"):
        oc.make_spec("straight", 2 * manifest["omega_rad_s"], params=PLAIN, motion=manifest["motion"])


def test_records_round_trip_and_legacy_manifests_read_as_impulsive():
    for motion in [*MOTIONS, mo.Impulsive(1.0), mo.Impulsive(2.0, "mrf")]:
        assert mo.from_record({"motion": json.loads(json.dumps(mo.to_record(motion)))}) == motion
    assert mo.from_record({"motion": "mesh-rotation", "omega_rad_s": 2.0}) == mo.Impulsive(2.0, "rotation")
    assert mo.from_record({"motion": "mrf", "omega_rad_s": 1.0}) == mo.Impulsive(1.0, "mrf")
    # the impulsive default keeps the legacy manifest, so the bundled cases reproduce byte for byte
    spec = oc.make_spec("straight", 1.0, params=PLAIN, resolution="smoke")
    assert oc.case_manifest(spec, build_arm("straight", PLAIN))["motion"] == "mesh-rotation"


@pytest.mark.parametrize("record, message", [
    ({"motion": "spin", "omega_rad_s": 1.0}, "field 'motion': 'spin'"),
    ({"motion": {"kind": "wobble"}}, "kind 'wobble'"),
    ({"motion": {"kind": "sculling", "amplitude_deg": 20, "omega_rad_s": 1, "cycles": 2}}, "'ramp_s'"),
    ({"motion": {"kind": "oscillation", "amplitude_deg": 20, "frequency_hz": 0.5, "cycles": 2, "x": 1}},
     "unknown entries ['x']"),
    ({"motion": {"kind": "oscillation", "amplitude_deg": 20, "frequency_hz": -1, "cycles": 2}}, "frequency_hz"),
])
def test_bad_records_name_the_field(record, message):
    with pytest.raises(InputError, match=message.replace("[", r"\[").replace("]", r"\]").replace("(", r"\(")):
        mo.from_record(record, "case.json")


BAD_CLI = [
    (["--motion", "oscillation", "--omega", "1", "--amplitude", "3", "--frequency", "1"],
     "--omega: applies to --motion impulsive or sculling, not oscillation"),
    (["--motion", "sculling", "--omega", "1"], "--amplitude: missing"),
    (["--motion", "impulsive", "--omega", "1", "--cycles", "2"], "--cycles: applies to --motion sculling or oscillation"),
    (["--motion", "sculling", "--omega", "1", "--amplitude", "3", "--ramp", "1"], "--ramp: expected at most"),
    (["--motion", "sculling", "--omega", "1", "--amplitude", "3", "--mrf"], "--mrf: applies to --motion impulsive"),
    (["--motion", "sculling", "--omega", "1", "--amplitude", "3", "--sweep", "30"], "--sweep: applies to"),
    (["--motion", "sculling", "--omega", "1", "--amplitude", "3", "--cycles", "1.5"], "--cycles: expected a whole"),
    (["--motion", "sculling", "--omega", "-1", "--amplitude", "3"], "--omega: expected a positive"),
    (["--motion", "oscillation", "--amplitude", "120", "--frequency", "1"], "--amplitude: expected Theta in"),
    (["--motion", "oscillation", "--amplitude", "3", "--frequency", "x"], "--frequency: expected a number"),
    (["--motion", "impulsive"], "--omega: missing"),
]


@pytest.mark.parametrize("args, message", BAD_CLI, ids=[m.split(":")[0] + str(i) for i, (_, m) in enumerate(BAD_CLI)])
def test_setup_refuses_bad_motion_options_in_one_line(args, message, tmp_path, capsys):
    out = tmp_path / "case"
    assert main(["cfd", "setup", "straight", "--out", str(out), "--resolution", "smoke", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("dragfit: error: ") and message in err[0], err
    assert not out.exists()
