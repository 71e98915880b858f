"""The wake model: its fit through real files, its intervals' coverage, the table that carries it, the held-out
comparison (issue 20, items 2 and 3).

References: the model's own forces (a known alpha, kappa per segment) written as OpenFOAM v1912
function-object files and read back by ingest; the coverage of nominal intervals on AR(1) noise
in time (dragfit.laws.coverage); the held-out quantities against the same arithmetic done here.
"""

import numpy as np
import pytest

from dragfit.cfd import ingest
from dragfit.cfd.motion import Sculling
from dragfit.coefficients import load_table, table_models
from dragfit.identify.synthetic import model_motion_forces
from dragfit.identify.wake import wake_model, with_models
from dragfit.laws import AddedMass, FluidModel, TangentialLaw, WakeDrag
from dragfit.laws.coverage import coverage_study
from dragfit.validate.held_out import GOALS, prediction
from dragfit.validate.sculling import validate_sculling

from tests.motion_cases import write_motion_case

ALPHA = np.array([0.38, 0.27, 0.17, 0.22, 0.16, 0.29, 0.31, 0.38, 0.39, 0.41])
KAPPA = np.array([0.15, 0.22, 0.39, 0.30, 0.31, 0.24, 0.25, 0.12, 0.11, 0.062])


@pytest.fixture(scope="module")
def table():
    return load_table("bundled")


def truth(table) -> FluidModel:
    mass = AddedMass.of_segments(table.added_mass_N, table.segments["l"].values)
    return FluidModel("wake", (WakeDrag(table.lambda_N, ALPHA, KAPPA), TangentialLaw.from_table(table), mass))


@pytest.fixture(scope="module")
def cases(table, tmp_path_factory):
    """Sculling cases at A = 10 and 20 deg of the known wake model, through OpenFOAM files and ingest."""
    out = {}
    for amplitude in (10.0, 20.0):
        motion = Sculling(amplitude, 1.0, cycles=3)
        time = np.linspace(0.0, motion.end_time, 4001)[1:]
        folder = tmp_path_factory.mktemp(f"sculling-A{amplitude:g}")
        forces = model_motion_forces(motion, time, truth(table))
        out[amplitude] = ingest([write_motion_case(folder, motion, forces, time=time)])
    return out


def test_the_wake_model_is_recovered_through_real_files(table, cases):
    # the files keep 7 significant digits of the forces (OpenFOAM's writePrecision): alpha to 1e-4,
    # kappa to 1e-3 relative; the rest of the model is the table's own
    model, fit = wake_model(table, [cases[20.0]])
    np.testing.assert_allclose(fit.alpha, ALPHA, atol=1e-4)
    np.testing.assert_allclose(fit.kappa, KAPPA, rtol=1e-3)
    assert [law.name for law in model.laws] == ["wake", "tangential", "added_mass"]
    np.testing.assert_array_equal(model.law("wake").lambda_N, table.lambda_N)


def test_a_table_carrying_the_model_is_validated_under_its_name(table, cases):
    # the validation then compares law1, law1_added_mass and wake; the wake model, the very one the
    # forces came from, predicts the other amplitude's cycle-mean force and impulses to 1e-4 (the
    # fit's error through 7-digit files), and meets every goal there; law (1) does not
    model, _ = wake_model(table, [cases[20.0]])
    carrying = with_models(table, [model])
    assert set(table_models(carrying)) == {"law1", "law1_added_mass", "wake"}
    result = validate_sculling(cases[10.0], carrying)
    assert list(result["cycle_mean_force_model_N"]) == ["law1", "law1_added_mass", "wake"]
    np.testing.assert_allclose(result["cycle_mean_force_model_N"]["wake"], result["cycle_mean_force_cfd_N"],
                               rtol=1e-4)
    held = prediction(result)
    errors = held["models"]["wake"]["errors"]
    assert abs(errors["thrust_30deg_relative"]) < 1e-4 and abs(errors["direction_deg"]) < 1e-2
    assert held["models"]["wake"]["goals_met"]["all"] and not held["models"]["law1"]["goals_met"]["all"]
    # the errors are the arithmetic they say: the vector difference over the CFD impulse's magnitude
    cfd, law1 = held["cfd"]["impulse_recovery_N_s"], held["models"]["law1"]["impulse_recovery_N_s"]
    assert held["models"]["law1"]["errors"]["impulse_recovery_relative"] == pytest.approx(
        np.linalg.norm(np.subtract(law1, cfd)) / np.linalg.norm(cfd), rel=1e-12)
    assert held["mesh_band"] is None and GOALS["impulse_relative"] == 0.15


def test_nominal_intervals_cover_on_correlated_noise(table):
    # 16 seeds, segment 9, noise 0.3 of each stroke's RMS force, AR(1) in time over 20 ms (the
    # bundled fits' weighted residuals are 0.15-0.9 of it, correlated over 10-40 ms): the nominal
    # 95 % intervals of alpha and kappa must cover in at least 13 of 16 (0.81; measured 0.95-1.0 on
    # this segment; over segments 2, 5, 9 and 40 seeds, benchmarks/bench_wake_coverage.py). Fixed seeds.
    result = coverage_study(range(16), lambda_N=table.lambda_N, alpha=ALPHA, kappa=KAPPA,
                            added_mass_N=table.added_mass_N, segments=[9], noise=0.3, correlation_s=0.02)
    assert result["covered_fraction"]["alpha"] >= 13 / 16 and result["covered_fraction"]["kappa"] >= 13 / 16
    assert result["median_relative_half_width"]["alpha"] < 0.2


def test_the_simulators_tethered_thrust_is_the_validations_under_the_wake_model(table, tmp_path):
    # second method for the memory: the simulator's tethered two-arm swimmer (RK4 on the wake states,
    # arms turning about their anchors) against the validation's prescribed kinematics (the exact
    # exponential step between samples) on the same sculling stroke: one arm's cycle-mean axial
    # thrust at three offsets. Different integrators of the same ODE, 700 steps a period against
    # 12,000 samples, and a ramp of 1e-4 s in the CFD-frame motion: agreement to 0.5 % (measured
    # 0.14-0.2 %). The model without its added mass: the tethered run's mean is the fluid's drag
    # (the added mass's force is -d/dt of a periodic impulse, mean 0), while the trapezoid rule over
    # a ramp shorter than the sampling leaves a residue of it in the CFD frame (docs/prescribed-motions.md)
    import math

    from dragfit.sim.gaits import Sculling as SculGait
    from dragfit.sim.model import SwimmerParameters
    from dragfit.sim.swim import tether

    motion = Sculling(20.0, 1.0, cycles=3, ramp_s=1e-4)
    time = np.linspace(0.0, motion.end_time, 12001)[1:]
    model = FluidModel("wake", truth(table).laws[:2])
    case = ingest([write_motion_case(tmp_path / "sharp", motion, model_motion_forces(motion, time, model),
                                     time=time)])
    carrying = with_models(table, [model])
    r = validate_sculling(case, carrying)
    thrust = dict(zip(r["thrust_offsets_deg"], r["thrust_N"]["wake"]))
    for psi in (10.0, 30.0, 45.0):
        gait = SculGait(math.radians(20.0), math.radians(psi), 1.0)
        reference = tether(gait, SwimmerParameters(), carrying, law="wake", steps_per_cycle=700).mean_axial_force / 2
        assert thrust[psi] == pytest.approx(reference, rel=5e-3), psi


def test_identify_command_carries_the_wake_model(table, cases, tmp_path, capsys):
    # dragfit identify IMPULSIVE... --wake SCULLING.nc: the table carries law1_tangential and the wake
    # model as its best, read back by every format, and simulate then swims with it by default
    import json

    from dragfit.cfd import write_forces
    from dragfit.cli import main
    from dragfit.coefficients import best_model, read_csv, read_table
    from dragfit.identify import synthetic_case

    impulsive = [write_forces(synthetic_case(table.lambda_N, table.lambda_T, cfg, 1.0, case=cfg, frame="rotating"),
                              tmp_path / f"{cfg}.nc") for cfg in ("straight", "concave")]
    sculling = write_forces(cases[20.0], tmp_path / "sculling.nc")
    out = tmp_path / "table.json"
    assert main(["identify", *map(str, impulsive), "--wake", str(sculling), "--out", str(out), "--csv",
                 str(tmp_path / "t.csv")]) == 0
    assert "wake model on" in capsys.readouterr().err
    for path in (out, tmp_path / "t.csv"):
        carried = read_table(path) if path.suffix == ".json" else read_csv(path)
        assert best_model(carried) == "wake" and set(table_models(carried)) >= {"law1_tangential", "wake"}
    assert main(["simulate", "--coefficients", str(out), "--amplitude", "20", "--offset", "30", "--omega", "40",
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["law"] == "wake"


def test_automatic_steps_follow_a_fast_wake(table, tmp_path, capsys):
    # a wake needs more RK4 steps than law (1)'s default 140 to keep its accuracy (halving the step
    # changes V/L by under 1e-6, tests/sim/test_dynamics.py): with no number given the simulator
    # takes the fewest multiple of 7 that keeps the relaxation rate x step within 0.2; a number too
    # small for RK4's stability on the relaxation (above 1.5 a step) is refused with the number it
    # needs, by the command line as --steps. Checked here: a wake over 2 % of the stroke and the
    # bundled one (kappa 0.07-0.37) each agree with a run at twice their automatic steps to 1e-6
    # (measured: 1,757 steps, 7.4e-8; 469 steps, 2.1e-8); law (1) keeps 140 (no memory)
    from dragfit.cli import main
    from dragfit.coefficients import write_table
    from dragfit.errors import InputError
    from dragfit.sim.gaits import FIG9
    from dragfit.sim.swim import DEFAULT_STEPS, swim

    mass = AddedMass.of_segments(table.added_mass_N, table.segments["l"].values)
    fast = FluidModel("wake", (WakeDrag(table.lambda_N, ALPHA, np.full(10, 0.02)), TangentialLaw.from_table(table),
                               mass))
    for carrying in (with_models(table, [fast]), table):
        auto = swim(FIG9, coefficients=carrying, law="wake")
        assert auto.steps_per_cycle > DEFAULT_STEPS and auto.steps_per_cycle % 7 == 0 and auto.converged
        fine = swim(FIG9, coefficients=carrying, law="wake", steps_per_cycle=2 * auto.steps_per_cycle)
        assert auto.V_over_L == pytest.approx(fine.V_over_L, rel=1e-6)
    with pytest.raises(InputError, match=r"^steps_per_cycle: 140 steps .* expected at least \d+$"):
        swim(FIG9, coefficients=with_models(table, [fast]), law="wake", steps_per_cycle=DEFAULT_STEPS, engine="numpy")
    assert swim(FIG9, coefficients=table, law="law1", engine="numpy").steps_per_cycle == DEFAULT_STEPS
    path = write_table(with_models(table, [fast], best="wake"), tmp_path / "fast.json")
    assert main(["simulate", "--coefficients", str(path), "--amplitude", "20", "--offset", "30", "--omega",
                 "40deg/s", "--steps", "140"]) == 2
    assert capsys.readouterr().err.startswith("dragfit: error: --steps: 140 steps let the wake state relax")



@pytest.fixture(scope="module")
def protocol_cases(table, tmp_path_factory):
    """The protocol's runs by name (docs/held-out.md section 5), 2 cycles each, of the known wake model:
    the training amplitudes 10 and 20 deg and the two unseen runs (A = 15 deg at 2 rad/s; power ratio 4)."""
    root = tmp_path_factory.mktemp("protocol")
    out = {}
    for name, motion in (("sculling-A10", Sculling(10.0, 1.0, cycles=2)), ("sculling-A20", Sculling(20.0, 1.0, cycles=2)),
                         ("sculling-A15-w2", Sculling(15.0, 2.0, cycles=2)),
                         ("sculling-A10-r4", Sculling(10.0, 1.0, cycles=2, power_ratio=4.0))):
        time = np.linspace(0.0, motion.end_time, 3001)[1:]
        (root / name).mkdir()
        out[name] = ingest([write_motion_case(root / name, motion, model_motion_forces(motion, time, truth(table)),
                                              time=time)])
    return out


def test_the_protocol_predicts_the_unseen_runs_when_they_are_there(table, protocol_cases):
    # docs/held-out.md section 5: without the unseen runs, the two directions between the training
    # amplitudes and a report that says the unseen runs are absent; with them, a third direction
    # trained on both predicts each. The forces are the known model's, so the wake model fitted on the
    # training runs predicts the unseen ones within the goals (7-digit files: errors ~1e-4) while
    # law (1), which has no memory, misses the recovery impulse
    from types import SimpleNamespace

    from dragfit.validate.held_out import UNSEEN, held_out_study, markdown, protocol_directions

    ident = SimpleNamespace(table=table)
    training = ("sculling-A10", "sculling-A20")
    seen = [protocol_cases[c] for c in training]
    directions = protocol_directions(ident, seen, training)
    assert [d["name"] for d in directions] == ["sculling-A10 -> sculling-A20", "sculling-A20 -> sculling-A10"]
    assert any("are absent" in line for line in markdown(held_out_study(directions[:0])))
    study = held_out_study(protocol_directions(ident, list(protocol_cases.values()), training))
    unseen = next(d for d in study if d["direction"] == UNSEEN)
    assert unseen["trained_on"] == list(training)
    assert [p["case"] for p in unseen["predictions"]] == ["sculling-A10-r4", "sculling-A15-w2"]
    for p in unseen["predictions"]:
        assert p["models"]["wake"]["goals_met"]["all"], p["case"]
        assert abs(p["models"]["wake"]["errors"]["thrust_30deg_relative"]) < 1e-3
        assert p["models"]["law1"]["errors"]["impulse_recovery_relative"] > GOALS["impulse_relative"]
    assert not any("are absent" in line for line in markdown(study))
