"""The laws themselves: JSON forms, rows, fits on known data, the wake state's integrators, refusals."""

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
from dragfit.laws import LAWS, QuadraticDrag, WakeDrag, law_from_json, model_from_json, wake_history
from dragfit.laws import formulas

from tests.laws.test_consumers import models


@pytest.fixture(scope="module")
def table():
    return load_table("bundled")


@pytest.mark.parametrize("name", ["law1", "law1_added_mass", "law_n", "law1_tangential", "wake"])
def test_json_forms_round_trip_through_text(table, name):
    # each law's JSON form read back gives the same rows and added mass, bit for bit (17 digits)
    model = models(table)[name]
    back = model_from_json(json.loads(json.dumps(model.to_json())))
    stroke = np.linspace(0.01, 0.1, 10)
    np.testing.assert_array_equal(back.rows(stroke), model.rows(stroke))
    assert back.name == model.name and back.memory == model.memory and back.homogeneous == model.homogeneous
    if model.added_mass is not None:
        np.testing.assert_array_equal(back.added_mass.m_N, model.added_mass.m_N)
    for law in model.laws:
        assert LAWS[law.name] is type(law)


def test_a_wake_with_no_memory_on_the_main_body_keeps_infinity_as_null(table):
    wake = models(table)["wake"].swimmer(2)
    doc = json.loads(json.dumps(wake.to_json(), allow_nan=False))  # no NaN/inf in the text
    assert doc["laws"][0]["kappa"][0] is None
    assert model_from_json(doc).law("wake").kappa[0] == math.inf


def test_bad_json_forms_are_refused_with_the_field():
    with pytest.raises(InputError, match="field 'law': 'drag'; expected one of law1, law_n"):
        law_from_json({"law": "drag"})
    with pytest.raises(InputError, match="field 'lambda_T'"):
        law_from_json({"law": "law1", "lambda_N": [0.1, 0.2], "lambda_T": [0.1]})
    with pytest.raises(FitError, match="below 1"):
        WakeDrag([0.1], [1.2], [0.3])


def test_the_table_carries_its_laws_and_v1_readers_are_unaffected(table, tmp_path):
    # optional top-level field 'laws': read back by every format; a v1 document without it reads as
    # before (law1, law1_added_mass only), and the schema check accepts the field
    doc = table.to_dict()
    doc.pop("laws", None)
    v1 = table_from_dict(doc, "v1 table")
    doc["laws"] = {"models": [models(table)["wake"].to_json()], "best": "wake"}
    carrying = table_from_dict(doc, "with laws")
    for path, write, read in ((tmp_path / "t.json", write_table, read_table), (tmp_path / "t.csv", write_csv, read_csv),
                              (tmp_path / "t.nc", write_netcdf, read_netcdf)):
        back = read(write(carrying, path))
        assert set(table_models(back)) == {"law1", "law1_added_mass", "wake"}
        np.testing.assert_array_equal(table_models(back)["wake"].rows(np.ones(10)),
                                      models(table)["wake"].rows(np.ones(10)))
    assert set(table_models(v1)) == {"law1", "law1_added_mass"} and "laws" not in v1.to_dict()


def test_law1_fit_recovers_the_table_from_its_own_forces(table):
    # noise-free impulsive cases of law (1) (with the coupling on the straight arm, outside the fit's
    # tangential samples): the least-squares fit returns lambda to round-off
    kins = [case_kinematics(synthetic_case(table.lambda_N, table.lambda_T, cfg, 1.0, frame="rotating"))
            for cfg in ("straight", "concave")]
    fit = QuadraticDrag.fit(kins)
    np.testing.assert_allclose(fit.lambda_N, table.lambda_N, rtol=1e-12)
    tangential = np.abs(kins[1]["v_T"].values) >= 0.3 * kins[1]["speed"].values
    np.testing.assert_allclose(fit.lambda_T[tangential], table.lambda_T[tangential], rtol=1e-12)


def test_wake_history_converges_to_the_ode(table):
    # the exact exponential step at the interval's mean velocity, against DOP853 on du/dt =
    # inv_length |v| (alpha v - u) with the motion's v(t): halving the sampling divides the error by
    # 2.8 (measured; second order on smooth stretches, less at the kinks of |v| where the rate
    # reverses), so more than 2 is asked, and 0.2 % of the state's scale at the finer sampling
    motion = SculledMotion(20.0, 1.0, cycles=2)
    alpha, inv_length = 0.3, 80.0          # about seg 9's relaxation over 0.15 of its stroke
    g = 0.17                               # [m/rad]: v = omega(t) g

    def rhs(t, u):
        v = motion.state(np.array([t]))[1][0] * g
        return formulas.wake_rate(v, u, alpha, inv_length)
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
        u = wake_history(t, v, [alpha], [inv_length])[:, 0]
        k = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, len(pieces) - 1)
        exact = np.array([pieces[i].sol(ti)[0] for i, ti in zip(k, t)])
        errors.append(np.max(np.abs(u - exact)))
    assert errors[0] / errors[1] > 2.0 and errors[1] < 2e-3 * max(np.max(np.abs(p.y)) for p in pieces)


def test_the_wake_fit_recovers_known_parameters(table):
    # a sculling case generated by the wake model itself (noise-free, law (1)'s lambda, the table's
    # added mass): the fit returns alpha and kappa to 1e-6 and its intervals are of round-off width
    from dragfit.laws.wake import fit_wake

    motion = SculledMotion(20.0, 1.0, cycles=3)
    time = np.linspace(0.0, motion.end_time, 6001)
    kin = motion_kinematics(motion, time)
    truth = models(table)["wake"]
    F_N, _ = truth.forces(kin)
    kin = kin.assign(F_N=(("time", "segment"), F_N))
    kin.attrs["case"] = "synthetic-wake"
    fit = fit_wake([kin], table.lambda_N, truth.added_mass.m_N)
    np.testing.assert_allclose(fit.alpha, truth.law("wake").alpha, rtol=0, atol=1e-6)
    np.testing.assert_allclose(fit.kappa, truth.law("wake").kappa, rtol=1e-6)
    assert np.all(fit.nrmse_wake < 1e-6) and np.all(fit.nrmse_law1 > 1e-2)
