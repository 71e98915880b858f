"""The laws themselves: JSON forms, rows, fits on known data, the memory state's integrator, refusals."""

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from dragfit.cfd.motion import Sculling as SculledMotion
from dragfit.coefficients import load_table, read_table, table_from_dict, table_models, write_csv, write_netcdf, \
    write_table, read_csv, read_netcdf
from dragfit.errors import FitError, InputError
from dragfit.identify import case_kinematics, synthetic_case
from dragfit.identify.synthetic import motion_kinematics
from dragfit.laws import LAWS, FluidModel, Inflow, QuadraticDrag, WakeDrag, law_from_json, model_from_json, state_history
from dragfit.laws import formulas
from dragfit.laws.memory_fit import fit_memory

from tests.laws.test_consumers import NAMES, models


@pytest.fixture(scope="module")
def table():
    return load_table("bundled")


@pytest.mark.parametrize("name", NAMES)
def test_json_forms_round_trip_through_text(table, name):
    # each law's JSON form read back gives the same rows and added mass, bit for bit (17 digits)
    model = models(table)[name]
    back = model_from_json(json.loads(json.dumps(model.to_json())))
    stroke, radius = np.linspace(0.01, 0.1, 10), np.linspace(0.01, 0.19, 10)
    np.testing.assert_array_equal(back.rows(stroke, radius), model.rows(stroke, radius))
    assert back.name == model.name and back.memory == model.memory and back.homogeneous == model.homogeneous
    if model.added_mass is not None:
        np.testing.assert_array_equal(back.added_mass.m_N, model.added_mass.m_N)
    for law in model.laws:
        assert LAWS[law.name] is type(law)


@pytest.mark.parametrize("name", ["wake", "inflow"])
def test_a_memory_with_none_on_the_main_body_keeps_infinity_as_null(table, name):
    model = models(table)[name].swimmer(2)
    doc = json.loads(json.dumps(model.to_json(), allow_nan=False))  # no NaN/inf in the text
    assert doc["laws"][0]["kappa"][0] is None
    back = model_from_json(doc)
    assert back.law(name).kappa[0] == math.inf
    assert np.all(back.rows(np.ones(21), np.ones(21))[0, 5:] == 0.0)   # the body: no memory at all


def test_bad_json_forms_are_refused_with_the_field():
    with pytest.raises(InputError, match="field 'law': 'drag'; expected one of law1, law_n"):
        law_from_json({"law": "drag"})
    with pytest.raises(InputError, match="field 'lambda_T'"):
        law_from_json({"law": "law1", "lambda_N": [0.1, 0.2], "lambda_T": [0.1]})
    with pytest.raises(FitError, match="below 1"):
        WakeDrag([0.1], [1.2], [0.3])
    with pytest.raises(InputError, match="inflow alpha: expected non-negative"):   # a negative water mass
        Inflow([0.1], [-0.1], [0.3])
    law1 = QuadraticDrag([0.1], [0.05])
    with pytest.raises(InputError, match="more than one memory"):
        FluidModel("two", (law1, WakeDrag([0.1], [0.2], [0.3]), Inflow([0.1], [0.2], [0.3])))
    with pytest.raises(InputError, match="kappa_c is set by"):
        FluidModel("twice", (law1, *models_coupled_twice()))


def test_the_table_carries_its_laws_and_v1_readers_are_unaffected(table, tmp_path):
    # optional top-level field 'laws': read back by every format; a v1 document without it reads as
    # before (law1, law1+added_mass only), and the schema check accepts the field
    doc = table.to_dict()
    doc.pop("laws", None)
    v1 = table_from_dict(doc, "v1 table")
    doc["laws"] = {"models": [models(table)["wake"].to_json()], "best": "wake"}
    carrying = table_from_dict(doc, "with laws")
    for path, write, read in ((tmp_path / "t.json", write_table, read_table), (tmp_path / "t.csv", write_csv, read_csv),
                              (tmp_path / "t.nc", write_netcdf, read_netcdf)):
        back = read(write(carrying, path))
        assert set(table_models(back)) == {"law1", "law1+added_mass", "wake"}
        np.testing.assert_array_equal(table_models(back)["wake"].rows(np.ones(10), np.ones(10)),
                                      models(table)["wake"].rows(np.ones(10), np.ones(10)))
    assert set(table_models(v1)) == {"law1", "law1+added_mass"} and "laws" not in v1.to_dict()


def test_law1_fit_recovers_the_table_from_its_own_forces(table):
    # noise-free impulsive cases of law (1) (with the coupling on the straight arm, outside the fit's
    # tangential samples): the least-squares fit returns lambda to round-off
    kins = [case_kinematics(synthetic_case(table.lambda_N, table.lambda_T, cfg, 1.0, frame="rotating"))
            for cfg in ("straight", "concave")]
    fit = QuadraticDrag.fit(kins)
    np.testing.assert_allclose(fit.lambda_N, table.lambda_N, rtol=1e-12)
    tangential = np.abs(kins[1]["v_T"].values) >= 0.3 * kins[1]["speed"].values
    np.testing.assert_allclose(fit.lambda_T[tangential], table.lambda_T[tangential], rtol=1e-12)


def models_coupled_twice():
    from dragfit.laws import Coupling, TangentialLaw

    return Coupling([0.01]), TangentialLaw([0.05], [2.0], [0.01])


@pytest.mark.parametrize("name", ["wake", "inflow"])
def test_state_history_converges_to_the_ode(table, name):
    # the sampled history (sub-stepped RK4 at the interval's mean velocity) against DOP853 on the
    # memory's ODE with the motion's v(t), for segment 9 of the consumers' test models: halving the
    # sampling divides the error by more than 2 (the mean velocity is a second-order midpoint on
    # smooth stretches, less at the kinks of |v| where the rate reverses), and the finer sampling's
    # error is below 0.2 % of the state's scale (the sampling of the CFD runs is finer still)
    model = models(table)[name]
    motion = SculledMotion(20.0, 1.0, cycles=2)
    i = 8
    kin = motion_kinematics(motion, np.linspace(0.0, motion.end_time, 11))
    row = model.kinematic_rows(kin)[i, 5:]
    g = float(np.hypot(kin["centre_x"].values[i], kin["centre_y"].values[i]))   # [m/rad]: v_N = omega(t) g

    def rhs(t, u):
        v = motion.state(np.array([t]))[1][0] * g
        return formulas.state_rate(0.0, v, u, *row)
    t_end, (tau_p, tau_r), ramp = motion.end_time, motion.strokes, motion.ramp_s
    # restarted where the rate's polynomial pieces meet (the ramps' ends), so each piece is smooth
    one = [0.0, ramp, tau_p - ramp, tau_p, tau_p + ramp, tau_p + tau_r - ramp]
    edges = [k * motion.period + e for k in range(motion.cycles) for e in one] + [t_end]
    pieces, u0 = [], [0.0]
    for lo, hi in zip(edges[:-1], edges[1:]):
        pieces.append(solve_ivp(rhs, (lo, hi), u0, method="DOP853", rtol=1e-11, atol=1e-13, dense_output=True))
        u0 = pieces[-1].y[:, -1]
    errors = []
    for n in (2000, 4000):
        t = np.linspace(0.0, t_end, n + 1)
        v = motion.state(t)[1][:, None] * g
        u = state_history(t, np.zeros_like(v), v, row[None, :])[:, 0]
        k = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, len(pieces) - 1)
        exact = np.array([pieces[j].sol(tj)[0] for j, tj in zip(k, t)])
        errors.append(np.max(np.abs(u - exact)))
    assert errors[0] / errors[1] > 2.0 and errors[1] < 2e-3 * max(np.max(np.abs(p.y)) for p in pieces)


@pytest.mark.parametrize("name", ["wake", "inflow"])
def test_the_memory_fit_recovers_known_parameters(table, name):
    # a sculling case generated by the model itself (noise-free, law (1)'s lambda, the table's added
    # mass): the fit returns alpha and kappa to 1e-6 (a least-squares optimum on exact data: the
    # solver's tolerance, far above round-off) and the memory's residual to round-off
    motion = SculledMotion(20.0, 1.0, cycles=3)
    time = np.linspace(0.0, motion.end_time, 6001)
    kin = motion_kinematics(motion, time)
    truth = models(table)[name]
    F_N, _ = truth.forces(kin)
    kin = kin.assign(F_N=(("time", "segment"), F_N))
    kin.attrs["case"] = f"synthetic-{name}"
    fit = fit_memory([kin], table.lambda_N, truth.added_mass.m_N, type(truth.memory_law))
    np.testing.assert_allclose(fit.alpha, truth.memory_law.alpha, rtol=0, atol=1e-6)
    np.testing.assert_allclose(fit.kappa, truth.memory_law.kappa, rtol=1e-6)
    assert np.all(fit.nrmse_model < 1e-6) and np.all(fit.nrmse_law1 > 1e-2)
