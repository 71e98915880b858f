"""The towed swimmer and the self-propulsion speed (dragfit.validate.towed, dragfit.sim.swim's towed mode).

Checked against independent results: the crossing against exact linear and quadratic data; the
simulator's towed mode at U = 0 against its tethered run and vectorised against its scalar form;
the body's force against -lambda U^2; the simulator's arm thrust (its periodic state, velocity
jumps) against law (1) evaluated on the kinematics of a towed case written as the CFD writes it
(ramped rate, sampled): two methods of the same construction; and the self-propulsion speed the
study finds in law (1) "CFD" data against the simulator's own crossing.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from dragfit.cfd import ingest
from dragfit.cfd.motion import Sculling as CfdSculling
from dragfit.cfd.towing import Tow
from dragfit.coefficients import load_table, make_table
from dragfit.errors import InputError
from dragfit.geometry import ArmParameters
from dragfit.identify.synthetic import model_motion_forces
from dragfit.laws import FluidModel, QuadraticDrag
from dragfit.sim.gaits import Sculling
from dragfit.sim.swim import tether, towed_forces
from dragfit.validate import towed as tw
from dragfit.validate import validate
from dragfit.validate.report import write_report
from tests.motion_cases import write_motion_case
from tests.roundoff import ulps

A, PSI, OMEGA = 20.0, 30.0, 1.0
GAIT = Sculling(math.radians(A), math.radians(PSI), OMEGA)


@pytest.fixture(scope="module")
def table():
    bundled = load_table("bundled")
    return make_table("law1-only", ArmParameters(), bundled.lambda_N, bundled.lambda_T)


def test_the_crossing_is_exact_on_linear_and_quadratic_forces():
    U = np.array([0.0, 0.05, 0.1, 0.15])
    linear = tw.crossing(U, 0.3 - 3.0 * U)  # zero at 0.1 exactly
    assert linear["speed_m_s"] == pytest.approx(0.1, rel=1e-12) and linear["bracket_m_s"] in ([0.05, 0.1], [0.1, 0.15])
    quad = tw.crossing(U, 0.02 - 2.0 * U ** 2)  # zero at 0.1: linear interpolation is off, the quadratic exact
    assert quad["quadratic_m_s"] == pytest.approx(0.1, rel=1e-9)
    quad = tw.crossing(U, 0.0162 - 2.0 * U ** 2)  # zero at 0.09
    assert quad["quadratic_m_s"] == pytest.approx(0.09, rel=1e-9) and quad["speed_m_s"] != pytest.approx(0.09, rel=1e-3)
    assert tw.crossing(U, 1.0 + U) is None and tw.crossing(U[:2], [1.0, -1.0])["quadratic_m_s"] is None


def test_towing_at_zero_is_the_tethered_run_and_the_vectorised_curve_is_the_scalar_one(table):
    # the same arithmetic (the twist's speed entry 0.0): equal to rounding; 1e-12 relative
    held = tether(GAIT, coefficients=table)
    zero = tether(GAIT, coefficients=table, towed=0.0)
    assert zero.mean_force[0] == pytest.approx(held.mean_force[0], rel=1e-12)
    curve = towed_forces(GAIT, [0.0, 0.04, 0.11], coefficients=table)
    for U, whole, arms, body in zip(curve["speed_m_s"], curve["whole_N"], curve["arms_N"], curve["body_N"]):
        one = tether(GAIT, coefficients=table, towed=float(U))
        # Simpson's sums over some 500 samples of forces under 0.05 N, in another array shape
        assert whole == pytest.approx(one.mean_force[0], rel=1e-12, abs=ulps(500, 0.05))
        assert arms == pytest.approx(one.mean_axial_parts["arms"], rel=1e-12, abs=ulps(500, 0.05))
        # the block moves straight at U: its drag is -lambda_T U^2 at every sample (0.19 kg/m)
        assert body == pytest.approx(-0.19 * U ** 2, rel=1e-12, abs=ulps(500, 0.19 * 0.11 ** 2))
    # thrust falls with the speed: the arms meet the stream
    assert curve["arms_N"][0] > curve["arms_N"][1] > curve["arms_N"][2]
    with pytest.raises(InputError, match="towing speed"):
        tether(GAIT, coefficients=table, towed=-0.1)


def towed_dataset(folder, table, speed, ramp_fraction=1e-3, n_time=4001):
    """A towed case as the CFD leaves it, its forces law (1) of ``table`` on its own kinematics."""
    motion = CfdSculling(A, OMEGA, cycles=2, ramp_s=ramp_fraction * (7 * math.radians(A) / (3 * OMEGA)) / 7)
    tow = Tow(speed, PSI)
    time = np.linspace(0.0, motion.end_time, n_time)[1:]
    law1 = FluidModel("law1", (QuadraticDrag(table.lambda_N, table.lambda_T),))
    forces = model_motion_forces(motion, time, law1, stream=tow.stream(motion.amplitude))
    return ingest([write_motion_case(folder, motion, forces, time=time, tow=tow)])


def test_the_simulators_arm_thrust_is_law_1_on_the_towed_cases_kinematics(table, tmp_path):
    # two methods of one construction: the simulator (periodic state, the rate jumping at the
    # reversals) and law (1) on a towed case's sampled kinematics (the rate ramped over 0.1 % of
    # the power stroke). The ramp moves the stroke's velocity by its fraction of the stroke, and the
    # trapezoid rule over 20,000 samples a cycle adds (dt/T)^2: 0.5 % relative covers both, and the
    # law (1) "CFD" of the case is law (1) itself (0 error by construction, a check of the plumbing)
    for speed in (0.0, 0.08):
        ds = towed_dataset(tmp_path / f"U{speed}", table, speed)
        case = tw.towed_case(ds, table)
        assert case["speed_m_s"] == speed and case["axial_N"]["law1"] == pytest.approx(case["axial_N"]["cfd"], rel=1e-9)
        sim = tether(GAIT, coefficients=table, towed=speed).mean_axial_parts["arms"] / 2
        assert case["axial_N"]["cfd"] == pytest.approx(sim, rel=5e-3)


@pytest.mark.slow  # five towed cases ingested and validated, the free swimmer: ~15 s
def test_the_self_propulsion_speed_of_law_1_data_is_law_1s_crossing(table, tmp_path):
    speeds = (0.0, 0.05, 0.1, 0.15)
    data = [towed_dataset(tmp_path / f"U{u}", table, u) for u in speeds]
    [study] = tw.towed_study(data, table)
    assert study["speeds_m_s"] == list(speeds) and study["n_arms"] == 2 and study["body_lambda_kg_m"] == 0.19
    own = study["models"]["law1"]["towed_crossing"]["speed_m_s"]  # the simulator's, on a 2.5 mm/s grid
    cfd = study["cfd"]["crossing"]
    # law (1) data: the quadratic through three of the 5 cm/s points finds law (1)'s own crossing to
    # 1 %, the linear interpolation to 3 % (the curve bends over 5 cm/s); the ramp and sampling add < 0.5 %
    assert cfd["quadratic_m_s"] == pytest.approx(own, rel=0.01)
    assert cfd["speed_m_s"] == pytest.approx(own, rel=0.03)
    # on the CFD kinematics, the model's crossing is the CFD's (the same law)
    assert study["models"]["law1"]["on_cfd_kinematics"]["crossing"]["speed_m_s"] == pytest.approx(cfd["speed_m_s"],
                                                                                                rel=1e-9)
    # the free swimmer of law (1) is slower than the towed balance: its surge within a cycle
    free = study["models"]["law1"]["free"]
    assert free["surge_max_m_s"] > own > free["surge_min_m_s"] and free["V_m_s"] < own
    # the model's errors are zero where the model made the data
    assert max(abs(e) for e in study["errors"]["law1"]) < 1e-9
    # the whole validation carries the towed block on every towed case
    report = validate(data, table, leave_out=False)
    assert report["sculling"] == [] and len(report["towed"]) == 1  # towed cases are not tethered ones
    written = write_report(report, data, table, tmp_path / "report")
    assert written["towed_1.png"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = written["markdown"].read_text()
    assert "## The towed arm" in text and f"{cfd['speed_m_s']:.4f}" in text


def test_the_grid_crossing_is_the_simulators_root(table):
    # the study's 2.5 mm/s grid against a root found on the scalar towed run (bisection to 1e-7 m/s):
    # linear interpolation's error, h^2 F'' / (8 F'), is far below 0.1 %
    grid = tw.model_curves(GAIT, table, ["law1"])["law1"]["towed_crossing"]["speed_m_s"]
    lo, hi = 0.05, 0.2
    for _ in range(24):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if tether(GAIT, coefficients=table, towed=mid).mean_force[0] > 0 else (lo, mid)
    assert grid == pytest.approx(0.5 * (lo + hi), rel=1e-3)
