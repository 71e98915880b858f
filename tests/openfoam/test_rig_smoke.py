"""The two-arm rig end to end at the smoke level: dragfit cfd setup --arms 2, dragfit cfd run (the
pre-move, checkMesh at both extremes, the solver on the morphing mesh), the arm where the motion
puts it, and no jump at the start.

About 3 min of CPU on one rank: the plain frustum at the smoke level without layers (about 32k
cells), one short cycle (A = 2 deg, omega = 1 rad/s, T = 0.081 s), about 130 time steps. The
mesh is written at the end (ASCII), so the arm's position OpenFOAM really reached is read back.
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from dragfit.cfd.motion import Sculling
from dragfit.cfd.openfoam_run import ascii_points
from dragfit.cli import main
from dragfit.identify import rotation_about_z

pytestmark = pytest.mark.openfoam
MOTION = Sculling(2.0, 1.0, cycles=1, ramp_s=0.003)
PSI = 30.0


@pytest.fixture(scope="module")
def rig_case(tmp_path_factory):
    case = tmp_path_factory.mktemp("rig") / "pair-smoke"
    assert main(["cfd", "setup", "straight", "--arms", "2", "--offset", str(PSI), "--motion", "sculling",
                 "--amplitude", str(MOTION.amplitude_deg), "--omega", str(MOTION.omega_rad_s), "--cycles", "1",
                 "--ramp", str(MOTION.ramp_s), "--out", str(case), "--resolution", "smoke",
                 "--set", "n_sucker_pairs=0", "--no-layers", "--np", "1"]) == 0
    control = case / "system/controlDict"
    # ASCII with 15 digits: at the default 8 the symmetry plane's points are no longer coplanar to
    # v1912's test (|n_face - n_mean|^2 <= 1e-15) and every tool stops
    text = re.sub(r"^writeFormat\s+\S+;", "writeFormat     ascii;", control.read_text(), flags=re.M)
    control.write_text(re.sub(r"^writePrecision\s+\S+;", "writePrecision  15;", text, flags=re.M))
    assert main(["cfd", "run", str(case), "--np", "1"]) == 0
    return case


def test_the_mesh_passes_checkmesh_at_both_extremes_and_every_step_between(rig_case):
    summary = json.loads((rig_case / "dragfit-run.json").read_text())
    extremes = summary["check_mesh_extremes"]
    assert extremes["theta_2A"]["ok"] and extremes["theta_0"]["ok"]
    assert extremes["sweep"]["steps"] >= 24 and extremes["sweep"]["failed_steps"] == 0
    assert extremes["settle_max_move_m"] < 1e-3  # the start mesh is (nearly) what the solver computes
    assert summary["complete"]


def test_the_arm_ends_the_cycle_where_the_motion_puts_it(rig_case):
    # constant/polyMesh is the mesh generated at mid-stroke (theta = A); after one cycle theta = 0,
    # so the arm's tip, as OpenFOAM moved it, is the generated tip turned by -A about +z
    generated = ascii_points(rig_case / "constant/polyMesh/points")  # ASCII: the fixture's controlDict
    end = max((p for p in rig_case.iterdir() if re.fullmatch(r"[0-9.]+", p.name) and p.name != "0"),
              key=lambda p: float(p.name))
    A = MOTION.amplitude
    axis = np.array([math.cos(A), math.sin(A), 0.0])
    along = generated @ axis
    off_axis = np.linalg.norm(generated - along[:, None] * axis, axis=1)
    on_arm = np.flatnonzero((off_axis < 1.5e-3) & (along < 0.2002))  # on the arm: its tip is 1 mm across at 0.2 m
    tip = on_arm[np.argmax(along[on_arm])]
    moved = ascii_points(end / "polyMesh/points")
    expected = rotation_about_z(np.array([-A]))[0] @ generated[tip]
    np.testing.assert_allclose(moved[tip], expected, atol=1e-6)


def test_the_solver_starts_without_a_jump(rig_case):
    # the first step's Courant number is that of a mesh at rest starting its ramp, not of a mesh
    # that jumps (34 when the arm's reference was the start mesh; docs/cfd.md)
    log = (rig_case / "log.pimpleFoam").read_text()
    courant = [float(v) for v in re.findall(r"^Courant Number mean: \S+ max: (\S+)", log, re.M)]
    assert max(courant[:4]) < 1.5
    first = [ln for ln in (rig_case / "postProcessing/forces_seg05/0/force.dat").read_text().splitlines()
             if ln and not ln.startswith("#")][0]
    force = np.array(first.split("(")[1].split(")")[0].split(), dtype=float)
    assert np.abs(force).max() < 0.5  # N: the ramp's added mass, not a kilonewton spike
