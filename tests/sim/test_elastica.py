"""The table's law (1) in PyElastica (issue 23): a stiff rod against dragfit's rigid arm, the export, the errors.

The check (``test_stiff_rod_reproduces_the_rigid_arms_law1``): the bundled arm as a rod stiff in
bending (E = 30 GPa; its tip stays within 0.042 % of L of the rigid arm's tip, asserted below
0.1 %), driven through the sculling stroke of cfd_data/sculling-A10 (A = 10 deg, 1 rad/s, the
CFD's ramps), gives over its second cycle the cycle-mean force that ``dragfit validate`` predicts
with law (1) on that case (its ``law1`` number, cycles 2-3 of the CFD's 1,100 samples per cycle),
and per segment the cycle-mean force of law (1) at the case's own kinematics (validate's
functions over cycle 2), within 1 %. It tests the coupling, not the law (both evaluate
drag_law_forces): the table's segments on the rod's nodes, the frames, the base drive on the time
steps, PyElastica's integration of the driven rod. The tolerance: the measured gap is 0.15 % in F_x
and F_y, 0.01-0.21 % per segment and 0.32 % in the base power (the rod's residual bending rings
after every ramp, and drag is quadratic in the ringing velocity; at E = 100 GPa the gap is -0.25 %
and -0.11 %, so it is a residue within +-0.3 %, not a bias that vanishes with stiffness);
validate's trapezoid over the CFD's samples differs from a fine grid by 0.02 %. 1 % leaves room
for another CPU's round-off over 35,000 explicit steps and still fails the errors that matter:
law (1) at every element instead of at the segment centre is 25 % off on segment 1
(``test_element_velocities_follow_the_closed_form``), a lost half of every node force 50 %.
"""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import elastica  # noqa: F401 - dragfit[elastica] is in the test extra; a missing install fails here, visibly
from dragfit.cfd import ingest
from dragfit.cfd.motion import Sculling
from dragfit.cli import main
from dragfit.coefficients import load_table
from dragfit.errors import InputError, SolverNotFoundError
from dragfit.identify import case_kinematics
from dragfit.sim import rod_forcing, sculling_arm
from dragfit.sim.rod_forcing import segment_nodes
from dragfit.sim.soft_arm import arm_rod, run_tethered
from dragfit.laws import FluidModel, QuadraticDrag
from dragfit.validate.sculling import arm_force, validate_sculling, window_integral

ROOT = Path(__file__).resolve().parents[2]
TOLERANCE = 0.01  # [-] relative, see the module docstring
RIGID = 3.0e10  # [Pa]


@pytest.fixture(scope="module")
def sculling_a10():
    return ingest([ROOT / "cfd_data" / "sculling-A10"])


@pytest.fixture(scope="module")
def table():
    return load_table("bundled")


def law1_per_segment(ds, table, t0, t1):
    """Cycle-mean force of each segment under law (1) at the case's kinematics over [t0, t1] : (n, 2) [N]."""
    kin = case_kinematics(ds)
    F_N, F_T = law1_model(table).forces(kin)
    t = kin["time"].values
    out = []
    for k in range(kin.sizes["segment"]):
        one = kin.isel(segment=[k])
        out.append(window_integral(t, arm_force(one, F_N[:, [k]], F_T[:, [k]]), t0, t1) / (t1 - t0))
    return np.array(out)


def law1_model(table) -> FluidModel:
    """Law (1) of the table (dragfit.laws), as the validation evaluates it."""
    return FluidModel("law1", (QuadraticDrag.from_table(table),))


def relative(a, b):
    return float(np.linalg.norm(np.subtract(a, b)) / np.linalg.norm(b))


def test_stiff_rod_reproduces_the_rigid_arms_law1(sculling_a10, table):
    report = validate_sculling(sculling_a10, table)
    motion = Sculling(report["motion"]["amplitude_deg"], report["motion"]["omega_rad_s"], cycles=2,
                      ramp_s=report["motion"]["ramp_s"])
    result = run_tethered(table, motion, arm_rod(table, RIGID))
    assert result["max_tip_deflection_over_L"] < 1e-3          # stiff: the bound
    law1 = report["cycle_mean_force_model_N"]["law1"]
    for component in range(2):
        assert result["cycle_mean_force_N"][component] == pytest.approx(law1[component], rel=TOLERANCE)
        assert result["cycle_mean_base_force_N"][component] == pytest.approx(law1[component], rel=TOLERANCE)
    T = report["period_s"]
    per_segment = law1_per_segment(sculling_a10, table, T, 2 * T)
    for rod_segment, rigid in zip(result["segment_cycle_mean_force_N"], per_segment):
        assert relative(rod_segment, rigid) < TOLERANCE
    # the thrust at psi = 30 deg, validate's mapping of the same mean force
    i = report["thrust_offsets_deg"].index(30.0)
    assert result["thrust_N"] == pytest.approx(report["thrust_N"]["law1"][i], rel=TOLERANCE)
    # the base's mean power is the drag's dissipation, sum lambda |v_N|^3, of the rigid arm
    kin = case_kinematics(sculling_a10)
    F_N, _ = law1_model(table).forces(kin)
    t = kin["time"].values
    rigid_power = window_integral(t, -(F_N * kin["velocity_N"].values).sum(axis=1), T, 2 * T) / T
    assert result["base_power_W"] == pytest.approx(rigid_power, rel=TOLERANCE)


def test_element_velocities_follow_the_closed_form(table):
    # law (1) at every element's own velocity on a rigid rotation about the base: segment i gets
    # law (1) at its centre times mean(z_e^2) / z_c^2, (z_c^2 + (l/4)^2) / z_c^2 with two elements
    # (1.25 on segment 1, 1.0007 on segment 10), whatever the motion; a short stroke with the A10
    # case's ramp rate keeps it cheap
    motion = Sculling(2.0, 1.0, cycles=2, ramp_s=0.0029)
    rod = arm_rod(table, RIGID, elements_per_segment=2)
    by_element = run_tethered(table, motion, rod, velocity="element")
    by_segment = run_tethered(table, motion, rod)
    z_c = (np.arange(10) + 0.5) * 0.02
    expected = (z_c**2 + (0.02 / 4) ** 2) / z_c**2
    ratio = (np.linalg.norm(by_element["segment_cycle_mean_force_N"], axis=1)
             / np.linalg.norm(by_segment["segment_cycle_mean_force_N"], axis=1))
    np.testing.assert_allclose(ratio, expected, rtol=TOLERANCE)
    assert ratio[0] > 1.2   # the segment-centre check above would fail on it


def test_segment_ends_must_fall_on_nodes():
    assert segment_nodes(np.full(20, 0.01), np.full(10, 0.02)).tolist() == list(range(0, 21, 2))
    with pytest.raises(InputError, match="expected every segment end of the table at a node"):
        segment_nodes(np.full(15, 0.2 / 15), np.full(10, 0.02))
    with pytest.raises(InputError, match="expected the table's arm length"):
        segment_nodes(np.full(10, 0.01), np.full(10, 0.02))


def test_without_pyelastica_one_line_names_the_install(monkeypatch, capsys, tmp_path, table):
    monkeypatch.setattr(rod_forcing, "elastica", None)
    with pytest.raises(SolverNotFoundError, match=r"pip install dragfit\[elastica\]"):
        rod_forcing.TableForcing(table)
    from dragfit.coefficients import write_table
    path = write_table(table, tmp_path / "table.json")
    assert sculling_arm.main(["--table", str(path), "--cycles", "2"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "PyElastica is not installed" in err


def test_export_writes_a_module_a_pyelastica_user_imports(tmp_path, capsys, table):
    out = tmp_path / "arm"
    assert main(["export", "elastica", "--coefficients", "bundled", "--out", str(out), "--json"]) == 0
    files = json.loads(capsys.readouterr().out)["files"]
    assert sorted(files) == ["module", "readme", "script", "table"]
    spec = importlib.util.spec_from_file_location("arm_forcing", out / "arm_forcing.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.TableForcing is rod_forcing.TableForcing and issubclass(module.TableForcing, elastica.NoForces)
    np.testing.assert_array_equal(module.TABLE.lambda_N, table.lambda_N)
    # the example runs as a user runs it, in its folder, and prints one JSON object (a soft rod, a short stroke)
    run = subprocess.run([sys.executable, str(out / "sculling_arm.py"), "--amplitude", "2", "--youngs-modulus", "1e6"],
                         capture_output=True, text=True, cwd=out, timeout=600)
    assert run.returncode == 0, run.stderr
    result = json.loads(run.stdout)
    assert result["table"] == table.name and result["thrust_N"] > 0 and result["max_bend_deg"] > 1.0


def test_the_soft_arm_study_on_the_page_is_the_one_its_script_wrote():
    # docs/elsewhere.md quotes docs/figures/soft-arm-stiffness.json (python3 docs/soft_arm_study.py, minutes:
    # not rerun here) through the script's own table function, and shows its figure
    spec = importlib.util.spec_from_file_location("soft_arm_study", ROOT / "docs" / "soft_arm_study.py")
    study = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(study)
    numbers = json.loads(study.NUMBERS.read_text(encoding="utf-8"))
    page = (ROOT / "docs" / "elsewhere.md").read_text(encoding="utf-8")
    assert study.table_markdown(numbers) in page
    assert study.FIGURE.is_file() and "figures/soft-arm-stiffness.png" in page
