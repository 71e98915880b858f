"""The dynamic inflow and the protocol's models: steady rotation, impulsive starts, fits through real files,
the simulator against the validation, the table that carries them (docs/model.md section 4).

References: law (1) in a steady rotation (an exact reduction, derived in the model's docstring);
the model's own forces (known alpha, kappa per segment) written as OpenFOAM v1912 function-object
files and read back by ingest; the simulator's tethered swimmer (RK4 on the states with the arms'
motion) against the validation's sampled kinematics (sub-stepped RK4 between samples).
"""

import json
import math

import numpy as np
import pytest

from dragfit.cfd import ingest
from dragfit.cfd.motion import Impulsive, Sculling
from dragfit.coefficients import best_model, load_table, table_models
from dragfit.identify.synthetic import model_motion_forces, motion_kinematics
from dragfit.identify.wake import MODELS, carry_models, protocol_models, straight_radii, table_added_mass, with_models
from dragfit.laws import AddedMass, Coupling, FluidModel, Inflow, QuadraticDrag, WakeDrag
from dragfit.validate.held_out import prediction
from dragfit.validate.sculling import validate_sculling

from tests.motion_cases import write_motion_case

#: The inflow fit on the two training runs (the bundled table's), the truth of the synthetic runs.
ALPHA = np.array([0.36, 0.26, 0.17, 0.19, 0.16, 0.26, 0.30, 0.36, 0.39, 0.41])
KAPPA = np.array([0.36, 0.28, 0.31, 0.34, 0.32, 0.42, 0.42, 0.31, 0.27, 0.16])


@pytest.fixture(scope="module")
def table():
    return load_table("bundled")


def truth(table) -> FluidModel:
    mass, _ = table_added_mass(table)
    return next(m for m in protocol_models(table, {"inflow": Inflow(table.lambda_N, ALPHA, KAPPA)}, mass)
                if m.name == "inflow")


def test_a_steady_rotation_is_law_1_exactly(table):
    # derived in dragfit.laws.inflow: with v_T = 0 the state settles at u = alpha v_N, where the
    # force is -lambda_N v_N |v_N|; 200 relaxation lengths of travel leave exp(-200 (1+a)/(1-a))
    # of the start, so the last sample equals law (1) to a few ulps (the integrator's round-off
    # at its fixed point, not its truncation error: the fixed point is exact)
    kin = motion_kinematics(Impulsive(1.0), np.linspace(0.0, 200 * KAPPA.max(), 20001))
    model = FluidModel("inflow", (QuadraticDrag(table.lambda_N, table.lambda_T), Inflow(table.lambda_N, ALPHA, KAPPA)))
    F_N = model.forces(kin)[0][-1]
    v = kin["velocity_N"].values[-1]
    np.testing.assert_allclose(F_N, -table.lambda_N * v * np.abs(v), rtol=1e-12)
    np.testing.assert_allclose(model.state(kin)[-1], ALPHA * v, rtol=1e-12)


def test_the_impulsive_start_decays_to_law_1_over_a_relaxation_angle(table):
    # from still water the force starts at lambda_N v^2 / (1 - alpha)^2 (u = 0: the water has not moved
    # yet) and falls monotonically to law (1) over a few relaxation lengths kappa r, i.e. over a rotation
    # angle of a few kappa whatever the segment: the same at 1 and at 2 rad/s in the angle (the model is
    # homogeneous in the rates). Measured with the fitted alpha, kappa: 1.06-1.36 times law (1) at theta
    # = 0.2 rad (the CFD's lambda_N(theta) over its mean: 1.10-1.26 on segments 6-10, where it falls as
    # the model does, but 0.70-0.96 on 1-4, where it rises: a lagging water no alpha >= 0 gives), within
    # 1.2 % by 1 rad. Checked here: the start, the monotone fall and 1.2 % at 1 rad, at both rates.
    model = FluidModel("inflow", (QuadraticDrag(table.lambda_N, table.lambda_T), Inflow(table.lambda_N, ALPHA, KAPPA)))
    ratios = []
    for omega in (1.0, 2.0):
        kin = motion_kinematics(Impulsive(omega), np.linspace(0.0, math.pi / 2 / omega, 3001))
        v = kin["velocity_N"].values
        ratio = model.forces(kin)[0] / (-table.lambda_N * v * np.abs(v))
        np.testing.assert_allclose(ratio[0], 1.0 / (1.0 - ALPHA) ** 2, rtol=1e-12)
        # non-increasing to round-off (1e-12 of a ratio of order one)
        assert np.all(np.diff(ratio, axis=0) <= 1e-12)
        assert np.all(ratio[np.searchsorted(kin["theta"].values, 1.0)] < 1.012)
        ratios.append(ratio)
    # the same curve in the angle at both rates, to the sampled integrator's error at this sampling
    np.testing.assert_allclose(ratios[1], ratios[0], rtol=1e-6)


@pytest.fixture(scope="module")
def cases(table, tmp_path_factory):
    """Sculling cases at A = 10 and 20 deg of the known inflow model, through OpenFOAM files and ingest."""
    out = {}
    for amplitude in (10.0, 20.0):
        motion = Sculling(amplitude, 1.0, cycles=3)
        time = np.linspace(0.0, motion.end_time, 4001)[1:]
        folder = tmp_path_factory.mktemp(f"sculling-A{amplitude:g}")
        out[amplitude] = ingest([write_motion_case(folder, motion, model_motion_forces(motion, time, truth(table)),
                                                   time=time)])
    return out


def test_the_inflow_is_recovered_through_real_files_and_the_table_carries_the_protocols_models(table, cases):
    # the files keep 7 significant digits of the forces (OpenFOAM's writePrecision): alpha to 1e-4,
    # kappa to 1e-3 relative (measured 2e-5 and 2e-4); every model of the protocol is carried, each the
    # sum of its terms, the coupling net of the added mass's steady part where both are in it
    carrying = carry_models(table, [cases[10.0], cases[20.0]], n_boot=0)
    inflow = table_models(carrying)["inflow"].law("inflow")
    np.testing.assert_allclose(inflow.alpha, ALPHA, atol=1e-4)
    np.testing.assert_allclose(inflow.kappa, KAPPA, rtol=1e-3)
    models = table_models(carrying)
    assert list(models)[:2] == ["law1", "law1+added_mass"] and set(models) == set(MODELS)
    for name, terms in MODELS.items():
        assert set(models[name].terms) == set(terms), name
    measured = Coupling.from_table(table).kappa_c
    np.testing.assert_array_equal(models["law1+coupling"].law("coupling").kappa_c, measured)
    np.testing.assert_allclose(models["inflow"].law("coupling").kappa_c,
                               measured - table.added_mass_N / straight_radii(table), rtol=1e-12)
    np.testing.assert_array_equal(models["wake"].law("coupling").kappa_c, measured)   # the present model, as it was
    # the band's refits: each training run alone
    assert sorted(carrying.laws["band"]) == sorted(ds.attrs["case"] for ds in cases.values())
    # and the other amplitude's whole force, which the known model predicts to the files' precision
    held = prediction(validate_sculling(cases[10.0], carrying))
    errors = held["models"]["inflow"]["errors"]
    assert errors["force_relative"] < 1e-3 and held["models"]["inflow"]["goals_met"]["all"]
    assert not held["models"]["law1"]["goals_met"]["all"]


def test_the_simulators_tethered_thrust_is_the_validations_under_the_inflow(table, tmp_path):
    # second method for the memory: the simulator's tethered two-arm swimmer (RK4 on the states, arms
    # turning about their anchors) against the validation's sampled kinematics (sub-stepped RK4 between
    # samples) on the same sculling stroke: one arm's cycle-mean axial thrust at three offsets.
    # Different integrators of the same ODE, the simulator's automatic steps against 12,000 samples,
    # and a ramp of 1e-4 s in the CFD-frame motion: agreement to 0.5 % (measured 0.05-0.2 %). The model
    # without its added mass: the tethered run's mean is the fluid's drag (the added mass's force is
    # -d/dt of a periodic impulse, mean 0), while the trapezoid rule over a ramp shorter than the sampling
    # leaves a residue of it in the CFD frame (docs/prescribed-motions.md)
    from dragfit.sim.gaits import Sculling as Gait
    from dragfit.sim.model import SwimmerParameters
    from dragfit.sim.swim import tether

    motion = Sculling(20.0, 1.0, cycles=3, ramp_s=1e-4)
    time = np.linspace(0.0, motion.end_time, 12001)[1:]
    model = truth(table).without("law1+inflow+coupling", "added_mass")
    case = ingest([write_motion_case(tmp_path / "sharp", motion, model_motion_forces(motion, time, model), time=time)])
    carrying = with_models(table, [model])
    r = validate_sculling(case, carrying)
    thrust = dict(zip(r["thrust_offsets_deg"], r["thrust_N"][model.name]))
    for psi in (10.0, 30.0, 45.0):
        gait = Gait(math.radians(20.0), math.radians(psi), 1.0)
        reference = tether(gait, SwimmerParameters(), carrying, law=model.name).mean_axial_force / 2
        assert thrust[psi] == pytest.approx(reference, rel=5e-3), psi


def test_identify_command_carries_the_models_and_simulate_swims_with_the_best(table, cases, tmp_path, capsys):
    # dragfit identify IMPULSIVE... --wake A10.nc --wake A20.nc: the table carries the protocol's models,
    # its best by the protocol's rule (recorded with its evidence), read back by every format, and
    # simulate then swims with it by default
    from dragfit.cfd import write_forces
    from dragfit.cli import main
    from dragfit.coefficients import read_csv, read_table
    from dragfit.identify import synthetic_case

    impulsive = [write_forces(synthetic_case(table.lambda_N, table.lambda_T, cfg, 1.0, case=cfg, frame="rotating"),
                              tmp_path / f"{cfg}.nc") for cfg in ("straight", "concave")]
    sculling = [write_forces(cases[a], tmp_path / f"sculling-{a:g}.nc") for a in (10.0, 20.0)]
    out = tmp_path / "table.json"
    assert main(["identify", *map(str, impulsive), *[x for s in sculling for x in ("--wake", str(s))],
                 "--out", str(out), "--csv", str(tmp_path / "t.csv")]) == 0
    assert "inflow memory on" in capsys.readouterr().err
    for path in (out, tmp_path / "t.csv"):
        carried = read_table(path) if path.suffix == ".json" else read_csv(path)
        assert best_model(carried) == carried.laws["choice"]["best"] and set(table_models(carried)) == set(MODELS)
    best = best_model(read_table(out))
    assert main(["simulate", "--coefficients", str(out), "--amplitude", "20", "--offset", "30", "--omega", "40",
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["law"] == best


def test_automatic_steps_follow_a_stiff_memory(table, tmp_path, capsys):
    # a memory needs more RK4 steps than law (1)'s default 140 to keep its accuracy: with no number
    # given the simulator takes the fewest multiple of 7 that keeps its stiffness x step within 0.2; a
    # number too small for RK4's stability (above 1.5 a step) is refused with the number it needs, by
    # the command line as --steps. Checked: an inflow over 5 % of each segment's distance from the
    # base and the fitted one each agree with a run at twice their automatic steps to 1e-6 (the
    # simulator's default accuracy; measured 1e-9); law (1) keeps 140 (no memory)
    from dragfit.cli import main
    from dragfit.coefficients import write_table
    from dragfit.errors import InputError
    from dragfit.sim.gaits import FIG9
    from dragfit.sim.swim import DEFAULT_STEPS, swim

    mass = AddedMass.of_segments(table.added_mass_N, table.segments["l"].values)
    stiff = FluidModel("inflow", (QuadraticDrag.from_table(table), Inflow(table.lambda_N, ALPHA, np.full(10, 0.05)),
                                  mass))
    for carrying in (with_models(table, [stiff]), with_models(table, [truth(table)])):
        auto = swim(FIG9, coefficients=carrying, law="inflow")
        assert auto.steps_per_cycle > DEFAULT_STEPS and auto.steps_per_cycle % 7 == 0 and auto.converged
        fine = swim(FIG9, coefficients=carrying, law="inflow", steps_per_cycle=2 * auto.steps_per_cycle)
        assert auto.V_over_L == pytest.approx(fine.V_over_L, rel=1e-6)
    with pytest.raises(InputError, match=r"^steps_per_cycle: 140 steps .* expected at least \d+$"):
        swim(FIG9, coefficients=with_models(table, [stiff]), law="inflow", steps_per_cycle=DEFAULT_STEPS,
             engine="numpy")
    assert swim(FIG9, coefficients=table, law="law1", engine="numpy").steps_per_cycle == DEFAULT_STEPS
    path = write_table(with_models(table, [stiff], best="inflow"), tmp_path / "stiff.json")
    assert main(["simulate", "--coefficients", str(path), "--amplitude", "20", "--offset", "30", "--omega",
                 "40deg/s", "--steps", "140"]) == 2
    assert capsys.readouterr().err.startswith("dragfit: error: --steps: 140 steps let the memory state relax")


def test_a_swimmer_leaves_the_water_it_set_moving_behind():
    # the decay runs at the speed through the water: a segment pushes the water for 0.1 s (v_N = 0.1
    # m/s), then stops pushing (v_N = 0) and glides along its axis at U (a swimmer's forward speed,
    # mostly along its trailing arms). The water it set moving then decays as exp(-U t / L) (the model's
    # ODE with w = -u drives nothing back at v_N = 0 beyond alpha w|w| / ((1-alpha)^2 L), second order
    # in u), and not at all without the glide; the present memory, which decays at |v_N| only, keeps it
    # however fast the segment glides
    t = np.linspace(0.0, 0.6, 6001)
    push = np.where(t < 0.1, 0.1, 0.0)[:, None]
    L = 0.02                                           # [m]: kappa = 0.2 at r = 0.1 m
    kept = {}
    for U in (0.0, 0.1):
        glide = np.full_like(push, U)
        for law in (Inflow([0.1], [0.3], [0.2]), WakeDrag([0.1], [0.3], [L / 0.2])):
            model = FluidModel(law.name, (QuadraticDrag([0.1], [0.05]), law))
            kin = motion_kinematics_of(t, push, glide)
            u = model.state(kin)[:, 0]
            kept[law.name, U] = u[-1] / u[np.searchsorted(t, 0.1)]
    # inflow: at U = 0.1 m/s the 0.5 s of glide are 2.5 relaxation lengths, exp(-2.5) = 0.082, plus the
    # second-order drive of the water on itself (measured 0.07-0.09): below 0.12; at rest above 0.5
    assert kept["inflow", 0.1] < 0.12 and kept["inflow", 0.0] > 0.5
    assert kept["wake", 0.1] == kept["wake", 0.0] == 1.0   # |v_N| = 0: the present memory never decays


def motion_kinematics_of(t, v_N, v_T):
    """Prescribed kinematics of one body at 0.1 m from its base: FluidModel.state reads these."""
    import xarray as xr

    return xr.Dataset({"velocity_N": (("time", "segment"), v_N), "velocity_T": (("time", "segment"), v_T),
                       "centre_x": ("segment", [0.1]), "centre_y": ("segment", [0.0])},
                      coords={"time": t}, attrs={"stroke_rad": 1.0})


def test_the_bootstrap_intervals_cover_on_correlated_noise(table):
    # the residual block bootstrap's nominal 95 % intervals (99 replicas here, 199 in the table) on
    # synthetic training runs (A = 10 and 20 deg, 3 cycles, CFD-like sampling) of the known inflow with
    # AR(1) noise in time (0.3 of each stroke's RMS force, correlated over 20 ms, as the real fits'
    # residuals): 8 seeds, segments 5 and 9, 16 intervals per parameter, at least 13 must cover (for a
    # true coverage of 0.95 fewer than 13 happens with probability 0.7 %). The proof over 40 seeds,
    # three segments and two noise levels is benchmarks/bench_memory_coverage.py. Fixed seeds.
    from dragfit.laws.coverage import coverage_study

    result = coverage_study(range(8), law=Inflow, lambda_N=table.lambda_N, alpha=ALPHA, kappa=KAPPA,
                            added_mass_N=table.added_mass_N, segments=[5, 9], noise=0.3, correlation_s=0.02,
                            n_boot=99)
    assert result["intervals"] == 16
    assert min(result["covered_fraction"].values()) >= 13 / 16
