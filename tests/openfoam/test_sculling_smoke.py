"""One smoke sculling case end to end: dragfit cfd setup --motion sculling, dragfit cfd run (2 ranks),
the mesh's written points, and dragfit ingest.

About 2 min of CPU on 2 ranks (5 min wall on a machine busy with other runs): the smoke level
(plain frustum, about 31k cells), one short cycle (A = 2 deg, omega = 1 rad/s, T = 0.081 s, a
3 ms ramp), about 130 time steps. The test makes OpenFOAM write the mesh at 12 times of the
cycle (writeInterval T/12, ASCII), so the rotation OpenFOAM really applied (tabulated6DoFMotion
interpolating dragfit's table) is read back from the points and checked against the formula.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from dragfit.cfd import ingest, to_arm_frame
from dragfit.cfd.motion import TABLE_TOLERANCE, Sculling
from dragfit.cli import main

MOTION = Sculling(2.0, 1.0, cycles=1, ramp_s=0.003)
WRITES = 12  # mesh snapshots per cycle


@pytest.fixture(scope="module")
def sculling_case(tmp_path_factory):
    case = tmp_path_factory.mktemp("scull") / "straight-scull-smoke"
    assert main(["cfd", "setup", "straight", "--motion", "sculling", "--amplitude", str(MOTION.amplitude_deg),
                 "--omega", str(MOTION.omega_rad_s), "--cycles", "1", "--ramp", str(MOTION.ramp_s),
                 "--out", str(case), "--resolution", "smoke", "--set", "n_sucker_pairs=0",
                 "--no-layers"]) == 0  # layers would cut the power stroke's time step several times
    control = case / "system/controlDict"
    text = re.sub(r"^writeInterval\s+\S+;", f"writeInterval   {MOTION.period / WRITES:.12g};",
                  control.read_text(), flags=re.M)
    text = re.sub(r"^writeFormat\s+\S+;", "writeFormat     ascii;", text, flags=re.M)
    # every written time kept, not the checkpoints' last two (docs/cfd.md "Checkpoints and resuming")
    control.write_text(re.sub(r"^purgeWrite\s+\S+;", "purgeWrite      0;", text, flags=re.M))
    assert main(["cfd", "run", str(case), "--np", "2"]) == 0
    return case


def read_points(path) -> np.ndarray:
    """Return (n, 3) float: an ASCII OpenFOAM pointField. [m]"""
    rows = re.findall(r"^\(([-0-9.eE+]+) ([-0-9.eE+]+) ([-0-9.eE+]+)\)$", path.read_text(), re.M)
    return np.array(rows, dtype=float)


@pytest.mark.openfoam
def test_mesh_turns_as_the_formula_says(sculling_case):
    # reference: theta(t) of eq. (3) (dragfit.cfd.motion), an independent closed form. Every written
    # mesh is the initial one turned rigidly about +z by theta(t): the angle read back from the
    # points equals the formula within the table's interpolation tolerance (1e-5 rad) plus the
    # 8 digits OpenFOAM writes (~1e-7 m on points >= 1 cm from the axis: 1e-5 rad)
    proc = sculling_case / "processor0"
    p0 = read_points(proc / "constant/polyMesh/points")
    far = np.hypot(p0[:, 0], p0[:, 1]) > 0.01
    times = sorted((float(d.name), d) for d in proc.iterdir() if re.fullmatch(r"[0-9.e-]+", d.name) and d.name != "0")
    assert len(times) == WRITES
    checked = []
    for t, folder in times:
        p = read_points(folder / "polyMesh/points")
        angle = np.arctan2(p0[far, 0] * p[far, 1] - p0[far, 1] * p[far, 0],
                           p0[far, 0] * p[far, 0] + p0[far, 1] * p[far, 1])
        expected = float(MOTION.state(t)[0])
        assert np.abs(angle - expected).max() < TABLE_TOLERANCE + 1e-5, f"t = {t}"
        np.testing.assert_allclose(p[:, 2], p0[:, 2], atol=1e-9)  # a rotation about z alone
        checked.append(expected)
    # the snapshots span the stroke: the power stroke (T/7) reaches 2A = 4 deg, near T/12 and 2T/12
    assert max(checked) > math.radians(3) and abs(checked[-1]) < 1e-12


@pytest.mark.openfoam
@pytest.mark.filterwarnings("ignore::dragfit.cfd.UnmappedZoneWarning")  # the base cap, no segment by design
def test_sculling_case_ingests_its_motion(sculling_case):
    # ingest takes the motion from the manifest: theta, omega, omega_dot of the formula at the
    # solver's times; the drag opposes the power stroke (+n at about 8 rad/s) on the outer segments
    ds = ingest([sculling_case])
    t = ds["time"].values
    theta, rate, accel = MOTION.state(t)
    np.testing.assert_array_equal(ds["theta"].values, theta)
    np.testing.assert_array_equal(ds["omega"].values, rate)
    np.testing.assert_array_equal(ds["omega_dot"].values, accel)
    assert t[-1] == pytest.approx(MOTION.end_time, rel=1e-6)
    plateau = (t > 1.5 * MOTION.ramp_s) & (t < MOTION.period / 7 - MOTION.ramp_s)
    F_N = to_arm_frame(ds).sel(component="y").values  # normal of the straight arm = +y in the arm frame
    assert plateau.sum() >= 10
    assert np.all(F_N[plateau][:, 4:] < 0)
