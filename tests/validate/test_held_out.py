"""The protocol's held-out study (docs/force-model-protocol.md sections 5-6) on synthetic runs of a known model.

The runs are written as OpenFOAM v1912 files and ingested, as the CFD leaves them: the training
runs, one held-out stroke and a towed series, all the forces of a known inflow model. The study
must then predict every run that exists under its folder's name, report the others as not run yet,
give each model's whole-force errors with the model-form band, and find each model's
self-propulsion speed on the towed runs' kinematics: the known model meets every goal to the files'
seven digits, law (1) (no memory) does not. Then the same arithmetic by hand on one run.
"""

import math

import numpy as np
import pytest

from dragfit.cfd import ingest
from dragfit.cfd.motion import Sculling
from dragfit.cfd.towing import Tow
from dragfit.coefficients import load_table
from dragfit.identify.synthetic import model_motion_forces
from dragfit.identify.wake import carry_models
from dragfit.validate.held_out import PROTOCOL_RUNS, held_out_study, markdown
from dragfit.validate.whole_force import GOALS, prediction, thrust_errors
from dragfit.validate.sculling import axial_thrust, validate_sculling

from tests.laws.test_inflow import truth
from tests.motion_cases import write_motion_case


@pytest.fixture(scope="module")
def table():
    return load_table("bundled")


def run(root, name, table, motion, tow=None):
    time = np.linspace(0.0, motion.end_time, 3001)[1:]
    folder = root / name
    folder.mkdir(parents=True)
    stream = None if tow is None else tow.stream(motion.amplitude)
    forces = model_motion_forces(motion, time, truth(table), stream=stream)
    return ingest([write_motion_case(folder, motion, forces, time=time, tow=tow)])


@pytest.fixture(scope="module")
def study(table, tmp_path_factory):
    root = tmp_path_factory.mktemp("protocol")
    training = [run(root, f"sculling-A{a:g}", table, Sculling(a, 1.0, cycles=3)) for a in (10.0, 20.0)]
    carrying = carry_models(table, training, n_boot=0)
    runs = {"held-out/sculling-A15-w2": run(root, "sculling-A15-w2", table, Sculling(15.0, 2.0, cycles=2))}
    for U in (0.0, 0.1, 0.2):                      # the whole force crosses 0 between 0.1 and 0.2 m/s
        name = f"towed-A20-psi30-U{U:.2f}"
        runs[f"towed/{name}"] = run(root, name, table, Sculling(20.0, 1.0, cycles=3), Tow(U, 30.0))
    return carrying, runs, held_out_study(runs, carrying)


def test_every_protocol_run_is_predicted_or_reported_not_run_yet(study):
    _, runs, result = study
    folders = [f"{g}/{n}" for g, names in PROTOCOL_RUNS.items() for n in names]
    # the protocol's list, then every other run of its folders (a towed speed it did not name)
    assert [e["folder"] for e in result["runs"]] == [*folders[:5], "towed/towed-A20-psi30-U0.20", *folders[5:]]
    for entry in result["runs"]:
        assert entry["status"] == ("predicted" if entry["folder"] in runs else "not run yet"), entry["folder"]
    text = "\n".join(markdown(result))
    assert "Not run yet" in text and "`held-out/sculling-A25-w0.7`" in text


def test_the_known_model_meets_every_goal_and_law_1_does_not(study):
    # seven-digit files: the known model's errors are ~1e-5 (measured up to 3e-5), far inside the goals
    _, _, result = study
    for entry in (e for e in result["runs"] if e["status"] == "predicted"):
        inflow, law1 = entry["models"]["inflow"], entry["models"]["law1"]
        assert inflow["goals_met"]["all"] and inflow["errors"]["force_relative"] < 1e-3, entry["folder"]
        assert law1["errors"]["impulse_recovery_relative"] > GOALS["impulse_relative"], entry["folder"]
        # the band's refits fit the same known forces: the same errors to the files' precision
        low, high = entry["model_form_band"]["inflow"]["force_relative"]
        assert high - low < 1e-3 and entry["band_refits"] == ["sculling-A10", "sculling-A20"]
    series, = result["towed"]
    assert series["speeds_m_s"] == [0.0, 0.1, 0.2]
    speed = series["speed"]["inflow"]
    assert speed["met"] and abs(speed["error"]) < 1e-3
    # each model's crossing on the CFD's kinematics is that of its own thrust column (law (1): simulated too)
    assert series["speed"]["law1"]["on_cfd_kinematics"] == series["models"]["law1"]["on_cfd_kinematics"]["crossing"]
    assert not series["speed"]["law1"]["met"]


def test_the_measures_are_the_arithmetic_they_say(table, study):
    # the mean force's and an impulse's error: the vector difference over the CFD's magnitude; the
    # thrust curve's worst error over psi = 0-90 deg where |T_CFD| is at least a fifth of its peak
    carrying, runs, _ = study
    result = validate_sculling(runs["held-out/sculling-A15-w2"], carrying)
    p = prediction(result)
    cfd, law1 = np.asarray(result["cycle_mean_force_cfd_N"]), np.asarray(result["cycle_mean_force_model_N"]["law1"])
    assert p["models"]["law1"]["errors"]["force_relative"] == pytest.approx(
        np.linalg.norm(law1 - cfd) / np.linalg.norm(cfd), rel=1e-12)
    J = result["impulse_per_stroke_N_s"]["recovery"]
    assert p["models"]["law1"]["errors"]["impulse_recovery_relative"] == pytest.approx(
        np.linalg.norm(np.subtract(J["law1"], J["cfd"])) / np.linalg.norm(J["cfd"]), rel=1e-12)
    A = math.radians(15.0)
    psi = np.radians(np.arange(0.0, 90.5, 0.5))
    tm, tc = axial_thrust(law1, A, psi), axial_thrust(cfd, A, psi)
    keep = np.abs(tc) >= 0.2 * np.abs(tc).max()
    errors = thrust_errors(law1, cfd, A)
    assert errors["worst_relative"] == pytest.approx(np.max(np.abs(tm[keep] / tc[keep] - 1)), rel=1e-12)
    assert errors["peak_relative"] == pytest.approx(tm.max() / tc.max() - 1, rel=1e-12)
