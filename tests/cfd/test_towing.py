"""The towed case (dragfit.cfd.towing, docs/cfd.md "Towed cases"): the stream, the domain, the case it
writes and the command line's checks."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from dragfit.cfd import motion as mo
from dragfit.cfd import openfoam_case as oc
from dragfit.cfd import tethered_rig as tr
from dragfit.cfd import towing as tw
from dragfit.cli import main
from dragfit.errors import InputError
from dragfit.geometry import ArmParameters, build_arm
from dragfit.validate.sculling import axial_thrust
from tests.roundoff import ulps

PLAIN = ArmParameters(n_sucker_pairs=0)
D = PLAIN.D


@pytest.mark.parametrize("psi_deg, A_deg", [(30, 20), (30, 10), (0, 15), (80, 10)])
def test_the_stream_runs_backward_along_the_axis_the_thrust_is_measured_on(psi_deg, A_deg):
    # independent of the towing module: validate.sculling's thrust(psi) is the cycle-mean force
    # projected on the body's forward axis, so e_fwd . F must equal it for any F; the stream is
    # -U e_fwd: the water passes the swimmer backward
    psi, A = math.radians(psi_deg), math.radians(A_deg)
    tow = tw.Tow(0.1, psi_deg)
    forces = np.random.default_rng(3).normal(size=(5, 2))
    e = tow.forward_axis(A)
    for F in forces:
        # two products and a sum of terms up to |F|_1, cos and sin a few ulps each (tests/roundoff.py)
        assert e[:2] @ F == pytest.approx(axial_thrust(F, A, [psi])[0], rel=0, abs=ulps(8, np.abs(F).sum()))
    np.testing.assert_array_equal(tow.stream(A), -0.1 * e)  # exact: the same product (+ 0.0 changes no value)
    assert np.linalg.norm(e) == pytest.approx(1.0, rel=ulps(4)) and e[2] == 0  # cos^2 + sin^2 and a sqrt
    # the rig's body axes are the same forward axis (tethered_rig.body_axes): cos and sin of psi + A,
    # maybe summed in another order (tests/roundoff.py)
    np.testing.assert_allclose(e, tr.body_axes(psi, A)[0], rtol=0, atol=ulps(4))


def test_the_record_round_trips_and_writes_no_negative_zero():
    tow = tw.Tow(0.05, 90.0)
    record = tow.record(math.radians(0.0))
    assert tw.tow_from_record(record) == tow and tw.tow_from_record(None) is None
    assert "-0.0" not in json.dumps(record)  # the stream's z and the axis' exact zeros are written as 0.0


@pytest.mark.parametrize("speed, offset, message", [
    (-0.1, 30, "towing speed >= 0"), (float("nan"), 30, "finite"), (float("inf"), 30, "finite"),
    (0.1, float("nan"), "finite"), (0.1, 400, "psi in"), (True, 30, "finite number"),
])
def test_a_bad_tow_is_refused(speed, offset, message):
    with pytest.raises(InputError, match=message):
        tw.Tow(speed, offset)


def test_the_domain_keeps_twenty_diameters_downstream_over_the_stroke():
    # for every direction the stream takes in the turning mesh, every point of the arm has
    # DOWNSTREAM_D of water along the stream and UPSTREAM_D against it, in the grown box
    lo, hi = oc.Domain().bounds(D)
    arm = np.array([[0.0, -0.5 * D, 0], [10 * D, -0.5 * D, 0], [0, 0.5 * D, 0], [10 * D, 0.5 * D, 0]])
    for psi_deg, A_deg in ((30, 20), (80, 10), (-60, 20), (170, 10)):
        u = tw.stroke_directions(tw.Tow(0.1, psi_deg), math.radians(A_deg), turns_with_arm=True)
        new_lo, new_hi = tw.towed_bounds(lo, hi, arm, u, D)
        assert (new_lo <= lo).all() and (new_hi >= hi).all()
        for p in arm:
            for d in u:
                for point in (p + tw.DOWNSTREAM_D * D * d, p - tw.UPSTREAM_D * D * d):
                    assert (point >= new_lo - 1e-12).all() and (point <= new_hi + 1e-12).all()
        # faces move to whole half diameters (a readable blockMeshDict)
        for value in np.concatenate([new_lo, new_hi]):
            assert value / (0.5 * D) == pytest.approx(round(value / (0.5 * D)), abs=1e-9)
    # the paper's gait: the stream at 10-50 deg in the mesh, the tethered box already has room
    u = tw.stroke_directions(tw.Tow(0.1, 30.0), math.radians(20.0), turns_with_arm=True)
    new_lo, new_hi = tw.towed_bounds(lo, hi, arm, u, D)
    np.testing.assert_array_equal(new_lo, lo)
    np.testing.assert_array_equal(new_hi, hi)
    # an offset of 80 deg streams along +y: the box grows there
    u = tw.stroke_directions(tw.Tow(0.1, 80.0), math.radians(10.0), turns_with_arm=True)
    assert tw.towed_bounds(lo, hi, arm, u, D)[1][1] > hi[1]


@pytest.fixture(scope="module")
def towed_case(tmp_path_factory):
    spec = oc.make_spec("straight", None, params=PLAIN, resolution="smoke", motion=mo.Sculling(20, 1.0, 2),
                        tow=tw.Tow(0.1, 30.0))
    return spec, oc.write_case(spec, tmp_path_factory.mktemp("towed") / "case")


def field_entry(text: str, patch: str) -> str:
    return re.search(patch + r"\s*\{(.*?)\}", text, re.S).group(1)


def test_the_far_field_is_a_free_stream_and_the_water_starts_as_the_stream(towed_case):
    spec, case = towed_case
    stream = spec.tow.stream(spec.motion.amplitude)
    U, p = (case / "0.orig/U").read_text(), (case / "0.orig/p").read_text()
    written = "uniform (" + " ".join(f"{v:.9g}" for v in stream) + ")"
    assert re.search(r"internalField\s+" + re.escape(written) + ";", U)
    far = field_entry(U, "farfield")
    assert "freestreamVelocity" in far and f"freestreamValue {written};" in " ".join(far.split())
    assert "freestreamPressure" in field_entry(p, "farfield") and "freestreamValue uniform 0" in " ".join(
        field_entry(p, "farfield").split())
    for n in build_arm("straight", PLAIN).patch_names:  # the arm's walls still move with the mesh
        assert "movingWallVelocity" in field_entry(U, n)


def test_a_tow_of_zero_keeps_the_tethered_far_field(tmp_path):
    # still water: v1912's freestreamVelocity divides by the local speed (a floating-point exception
    # at the first step, measured), so U = 0 writes the tethered case's far field; the manifest
    # still records the tow (its forward axis) and the checkpoints
    motion = mo.Sculling(20, 1.0, 2)
    towed = oc.write_case(oc.make_spec("straight", None, params=PLAIN, resolution="smoke", motion=motion,
                                       tow=tw.Tow(0.0, 30.0)), tmp_path / "towed")
    still = oc.write_case(oc.make_spec("straight", None, params=PLAIN, resolution="smoke", motion=motion),
                          tmp_path / "still")
    for rel in ("0.orig/U", "0.orig/p", "system/blockMeshDict", "system/snappyHexMeshDict", "system/controlDict"):
        assert (towed / rel).read_text() == (still / rel).read_text(), rel
    assert oc.read_manifest(towed)["tow"]["speed_m_s"] == 0.0


def test_the_manifest_records_the_tow_and_the_setup_reproduces_it(towed_case, tmp_path):
    spec, case = towed_case
    manifest = oc.read_manifest(case)
    assert manifest["tow"]["speed_m_s"] == 0.1 and manifest["tow"]["offset_deg"] == 30.0
    assert manifest["tow"]["forward_axis"] == pytest.approx([-math.cos(math.radians(50)), -math.sin(math.radians(50)), 0])
    again = oc.write_case(oc.spec_from_manifest(manifest), tmp_path / "again")
    for rel in ("system/controlDict", "system/blockMeshDict", "system/snappyHexMeshDict", "0.orig/U", "0.orig/p"):
        assert (again / rel).read_text() == (case / rel).read_text(), rel


def test_the_wake_box_follows_the_stream_one_cycle_downstream(towed_case, tmp_path):
    spec, case = towed_case
    still = oc.write_case(oc.make_spec("straight", None, params=PLAIN, resolution="smoke",
                                       motion=mo.Sculling(20, 1.0, 2)), tmp_path / "still")

    def wake_box(folder):
        text = (folder / "system/snappyHexMeshDict").read_text()
        box = re.search(r"wakeBox\s*\{[^}]*min\s+\(([^)]*)\);\s*max\s+\(([^)]*)\);", text)
        return np.array(box.group(1).split(), float), np.array(box.group(2).split(), float)

    (lo0, hi0), (lo1, hi1) = wake_box(still), wake_box(case)
    assert (lo1 <= lo0 + 1e-12).all() and (hi1 >= hi0 - 1e-12).all()
    # the stream (10-50 deg in the mesh) carries the wake toward +x, +y: U T further along y at least
    shift = 0.1 * spec.motion.period * math.sin(math.radians(10))
    assert hi1[1] >= hi0[1] + shift - 1e-9


def test_the_tip_speed_caps_include_the_stream(towed_case):
    spec, case = towed_case
    still = oc.make_spec("straight", None, params=PLAIN, resolution="smoke", motion=mo.Sculling(20, 1.0, 2))
    arm = build_arm("straight", PLAIN)
    radius = float(np.linalg.norm(arm.mesh.vertices[:, :2], axis=1).max())
    dt0, cap0 = oc.time_steps(still, 1e-3, radius)
    dt1, cap1 = oc.time_steps(spec, 1e-3, radius)
    tip = still.motion.peak_rate * radius
    assert dt1 / dt0 == pytest.approx(tip / (tip + 0.1), rel=1e-12)
    assert cap1 <= cap0


def test_checkpoints_default_to_a_quarter_cycle_and_keep_two(towed_case, tmp_path):
    spec, case = towed_case
    control = (case / "system/controlDict").read_text()
    assert re.search(r"writeInterval\s+" + re.escape(f"{spec.motion.period / 4:.9g}") + ";", control)
    assert re.search(r"purgeWrite\s+2;", control)
    # cycles T / (4 cycles) against T / 4: a few roundings (tests/roundoff.py)
    assert oc.read_manifest(case)["checkpoint_interval_s"] == pytest.approx(spec.motion.period / 4, rel=ulps(4))
    legacy = oc.write_case(oc.make_spec("straight", 1.0, params=PLAIN, resolution="smoke", checkpoint_s=None),
                           tmp_path / "legacy")
    text = (legacy / "system/controlDict").read_text()
    end = re.search(r"endTime\s+(\S+);", text).group(1)
    assert re.search(r"writeInterval\s+" + re.escape(end) + ";", text) and re.search(r"purgeWrite\s+0;", text)
    assert "checkpoint_interval_s" not in oc.read_manifest(legacy)
    with pytest.raises(InputError, match="checkpoint"):
        oc.make_spec("straight", 1.0, params=PLAIN, resolution="smoke", checkpoint_s=-1.0)


def test_the_rig_is_towed_along_its_symmetry_plane(tmp_path):
    A, psi = math.radians(10), math.radians(30)
    spec = oc.make_spec("straight", None, params=PLAIN, resolution="smoke", motion=mo.Sculling(10, 1.0, 2),
                        rig=tr.TwoArmRig(30.0), tow=tw.Tow(0.08, 30.0))
    case = oc.write_case(spec, tmp_path / "rig")
    forward, lateral = tr.body_axes(psi, A)
    stream = spec.tow.stream(A)
    # -U (cos, sin) against the axes' (cos, sin): products and sums on magnitudes up to U (tests/roundoff.py)
    assert stream @ lateral == pytest.approx(0, abs=ulps(8, 0.08))  # along the symmetry plane
    assert stream @ forward == pytest.approx(-0.08, rel=ulps(8))
    assert "freestreamVelocity" in field_entry((case / "0.orig/U").read_text(), "farfield")
    lo, _ = tr.domain_box(spec.rig, A, D, PLAIN.L, towed=True)
    assert lo[0] == pytest.approx(-(PLAIN.L + tw.DOWNSTREAM_D * D))  # 20 D of water aft of the tip
    with pytest.raises(InputError, match="not the rig's"):
        oc.make_spec("straight", None, params=PLAIN, resolution="smoke", motion=mo.Sculling(10, 1.0, 2),
                     rig=tr.TwoArmRig(30.0), tow=tw.Tow(0.08, 35.0))


@pytest.mark.parametrize("argv, message", [
    (["--tow", "-0.1", "--offset", "30"], "--tow: expected a towing speed >= 0"),
    (["--tow", "inf", "--offset", "30"], "--tow: expected a finite number"),
    (["--tow", "0.1"], "--offset: missing; --tow needs"),
    (["--tow", "0.1km", "--offset", "30"], "--tow: unknown unit 'km'"),
    (["--tow", "0.1", "--offset", "30", "--arms", "2", "--tank", "0.4x0.5x0.5"], "cannot carry a stream"),
    (["--tow", "0.1", "--offset", "30", "--spacing", "0.03"], "--spacing: applies to --arms 2"),
    (["--checkpoint", "-1"], "checkpoint"),
])
def test_the_command_line_checks_the_tow(tmp_path, capsys, argv, message):
    code = main(["cfd", "setup", "straight", "--motion", "sculling", "--amplitude", "10", "--omega", "1",
                 "--resolution", "smoke", "--out", str(tmp_path / "c"), *argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and message in err[0], err
    assert not (tmp_path / "c").exists()


def test_a_tow_needs_the_sculling_motion(tmp_path, capsys):
    code = main(["cfd", "setup", "straight", "--omega", "1", "--tow", "0.1", "--offset", "30",
                 "--out", str(tmp_path / "c")])
    assert code == 2 and "--tow: the towed arm sculls" in capsys.readouterr().err


def test_a_tow_with_a_unit_is_in_m_s(tmp_path):
    assert main(["cfd", "setup", "straight", "--set", "n_sucker_pairs=0", "--motion", "sculling", "--amplitude", "20",
                 "--omega", "1", "--resolution", "smoke", "--tow", "5cm/s", "--offset", "30",
                 "--out", str(tmp_path / "c")]) == 0
    # 5 times the factor 0.01: one rounding of a product of two rounded numbers (tests/roundoff.py)
    assert oc.read_manifest(tmp_path / "c")["tow"]["speed_m_s"] == pytest.approx(0.05, rel=ulps(2))
