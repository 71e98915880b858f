"""``dragfit export mujoco``: the swimmer as MJCF and a simulate.py that drives it (issue 12, item 3).

The exported script runs MuJoCo's own mechanics (its mass matrix and bias forces) with the
table's drag through ``mjcb_passive``; ``dragfit simulate`` runs dragfit's momentum formulation.
Two implementations of the same model: the issue asks for Fig. 9's V/L within 1 %; both take
the same 140 RK4 steps per period and the same steady-state rule, so they agree far closer
(measured 5e-10 relative for Fig. 9), and the test asserts 1e-6 on Fig. 9 and a second gait.
"""

import json
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from dragfit.cli import main
from dragfit.coefficients import load_table
from dragfit.sim.gaits import Sculling
from dragfit.sim.mujoco_export import USER
from dragfit.sim.model import SwimmerParameters, body_masses
from dragfit.sim.swim import swim


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    out = tmp_path_factory.mktemp("mujoco")
    assert main(["export", "mujoco", "--coefficients", "bundled", "--out", str(out)]) == 0
    return out


def test_mjcf_carries_the_swimmer_and_the_table(tmp_path):
    """Without mujoco: the XML has the body, 2 x 10 segments, and law (1)'s lambdas as user data, exactly."""
    assert main(["export", "mujoco", "--coefficients", "bundled", "--law", "law1", "--out", str(tmp_path)]) == 0
    exported = tmp_path
    root = ET.parse(exported / "swimmer.xml").getroot()
    bodies = {b.get("name"): b for b in root.iter("body")}
    assert len(bodies) == 21 and (exported / "simulate.py").is_file()
    table = load_table("bundled")
    for arm in (0, 1):
        for i in range(10):
            user = dict(zip(USER, map(float, bodies[f"arm{arm}_seg{i + 1:02d}"].get("user").split())))
            assert (user["lambda_T"], user["lambda_N"]) == (table.lambda_T[i], table.lambda_N[i])
    mass, _ = body_masses(SwimmerParameters())
    assert float(bodies["arm1_seg03"].find("inertial").get("mass")) == pytest.approx(mass[13], rel=1e-11)


def _mujoco_V_over_L(folder, amplitude, offset, omega):
    run = subprocess.run([sys.executable, str(folder / "simulate.py"), "--amplitude", str(amplitude),
                          "--offset", str(offset), "--omega", f"{omega}deg/s", "--json"],
                         capture_output=True, text=True, check=True)
    return json.loads(run.stdout)


@pytest.mark.parametrize("amplitude, offset, omega", [(20, 30, 40), (10, 20, 60)])  # Fig. 9, and a second gait
def test_mujoco_agrees_with_dragfit_simulate(exported, amplitude, offset, omega):
    pytest.importorskip("mujoco", reason="mujoco not installed (pip install 'dragfit[mujoco]')")
    got = _mujoco_V_over_L(exported, amplitude, offset, omega)
    ref = swim(Sculling(*np.radians([amplitude, offset, omega])), coefficients="bundled")
    assert got["converged"] and got["cycles"] == ref.cycles
    # the same steps as dragfit's automatic ones for the bundled (wake) model: 469, not law (1)'s 140
    assert got["steps_per_cycle"] == ref.steps_per_cycle and got["law"] == ref.law
    assert got["V_over_L"] == pytest.approx(ref.V_over_L, rel=1e-6)


def test_mujoco_model_masses_and_inertias(exported):
    """MuJoCo's compiled model has dragfit's masses and planar (z) inertias, body by body."""
    mujoco = pytest.importorskip("mujoco", reason="mujoco not installed (pip install 'dragfit[mujoco]')")
    model = mujoco.MjModel.from_xml_path(str(exported / "swimmer.xml"))
    mass, inertia = body_masses(SwimmerParameters())
    names = ["body"] + [f"arm{a}_seg{i:02d}" for a in (0, 1) for i in range(1, 11)]
    ids = [model.body(n).id for n in names]
    np.testing.assert_allclose(model.body_mass[ids], mass, rtol=1e-11)
    # the planar inertia is about z; the segments' principal frame may be permuted by the compiler
    izz = [model.body_inertia[b][np.argmax(np.abs(mujoco_z(mujoco, model, b)))] for b in ids]
    np.testing.assert_allclose(izz, inertia, rtol=1e-11)


def mujoco_z(mujoco, model, body):
    """Return the world z axis in the body's principal inertia frame (at qpos0, all planar)."""
    q = model.body_iquat[body]
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, q)
    return R.reshape(3, 3).T @ np.array([0.0, 0.0, 1.0])


def test_fitted_ellipsoid_reproduces_the_table_along_the_axes(exported):
    """simulate.py's fit of MuJoCo's ellipsoid drag: a capsule moving along its axis / across it
    feels lambda_T v^2 / lambda_N v^2 in MuJoCo itself (round-off). Oblique motion it cannot match
    (its drag is parallel to v): the README's comparison of the built-in models rests on this fit."""
    mujoco = pytest.importorskip("mujoco", reason="mujoco not installed (pip install 'dragfit[mujoco]')")
    sys.path.insert(0, str(exported))
    try:
        import simulate
    finally:
        sys.path.remove(str(exported))
    root = ET.fromstring(simulate.ellipsoid_mjcf(exported / "swimmer.xml"))
    body = next(b for b in root.iter("body") if b.get("name") == "arm0_seg04")
    user = dict(zip(USER, map(float, body.get("user").split())))
    geom, lam_T, lam_N = body.find("geom"), user["lambda_T"], user["lambda_N"]
    xml = (f'<mujoco><option gravity="0 0 0" density="1000" viscosity="0"/><worldbody><body>'
           f'<joint type="slide" axis="1 0 0"/><joint type="slide" axis="0 1 0"/>'
           f'<geom type="capsule" fromto="{geom.get("fromto")}" size="{geom.get("size")}" fluidshape="ellipsoid" '
           f'fluidcoef="{geom.get("fluidcoef")}"/></body></worldbody></mujoco>')
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    for axis, lam in ((0, lam_T), (1, lam_N)):
        data.qvel[:] = 0.0
        data.qvel[axis] = 0.1
        mujoco.mj_forward(model, data)
        assert -data.qfrc_fluid[axis] == pytest.approx(lam * 0.01, rel=1e-9)


def test_the_exported_script_warns_of_a_bare_rate_as_dragfit_simulate_does(tmp_path):
    # docs/elsewhere.md: `simulate.py --omega 40` is 40 rad/s (V/L 26 with the strip table), not the paper's
    # 40 deg/s; the script now says so on stderr, in dragfit simulate's words, and runs as asked
    pytest.importorskip("mujoco", reason="mujoco not installed (pip install 'dragfit[mujoco]')")
    assert main(["export", "mujoco", "--coefficients", "strip", "--out", str(tmp_path)]) == 0
    base = [sys.executable, str(tmp_path / "simulate.py"), "--amplitude", "20", "--offset", "30", "--steps", "7",
            "--rtol", "1"]  # a coarse, short run: the warning is the point
    bare = subprocess.run([*base, "--omega", "40"], capture_output=True, text=True)
    assert bare.returncode == 0 and json.loads(bare.stdout)["omega_rad_s"] == 40.0
    assert bare.stderr.strip() == ("simulate.py: warning: --omega 40: read as 40 rad/s (2292 deg/s), as every command "
                                   "reads a bare angular speed; for the paper's degrees per second write --omega 40deg/s")
    unit = subprocess.run([*base, "--omega", "40deg/s"], capture_output=True, text=True)
    assert unit.returncode == 0 and unit.stderr == ""
    wrong = subprocess.run([*base, "--omega", "4x"], capture_output=True, text=True)
    assert wrong.returncode == 2 and wrong.stderr.count("\n") == 1 and "--omega '4x'" in wrong.stderr
