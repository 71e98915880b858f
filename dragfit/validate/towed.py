"""The towed arm: the CFD's thrust T(U) against every model's, and the speed where thrust meets drag.

A towing tank's self-propulsion test done in the CFD (docs/model.md, "The towed swimmer"): the
sculling arm towed at several speeds U (``dragfit cfd setup --tow U --offset PSI``, docs/cfd.md
"Towed cases"), its cycle-mean axial force T(U) = F . e_fwd over the complete cycles after the
first (the first starts with the arm set impulsively into the stream), and the speed V_CFD where
the swimmer's arms balance its body's drag,

    n_arms T(V) + F_body(V) = 0,   F_body(U) = -lambda_body U |U|,

with the simulator's body law (docs/model.md section 5: the block's lambda_T, 0.19 kg/m of the
paper unless the table says otherwise). What the construction leaves out: the body's flow and its
interaction with the arms (there is no body in the CFD), the second arm (each isolated arm alone;
the two-arm rig beside its symmetry plane), and the free swimmer's surge within a cycle (towed at a
constant speed).

From the same table each model gives (:func:`model_curves`) its arm thrust T(U) on the CFD's own
kinematics (:func:`~dragfit.validate.sculling.validate_sculling` of each towed case: the model
evaluated at the segment velocities relative to the water, wake state from the run's start), its
towed self-propulsion speed from the simulator's towed mode (:func:`dragfit.sim.swim.towed_forces`,
the periodic state of the same construction) and its free-swimming V (:func:`dragfit.sim.swim.swim`)
with the within-cycle speed fluctuation that separates the two.

The crossing is found by linear interpolation between the two towed speeds that bracket the sign
change of the whole force; the quadratic through the three nearest speeds gives a second value,
and their difference is reported as the interpolation's share of the uncertainty.
"""

from __future__ import annotations

import json
import math

import numpy as np

from dragfit.errors import InputError
from dragfit.identify import dataset_motion
from dragfit.validate.sculling import validate_sculling

#: Speeds of the simulator's towed curves: 0 to this [m/s] in steps of MODEL_STEP (the models'
#: crossings are found on it; a step of 2.5 mm/s puts the linear interpolation's error far below
#: a tenth of a per cent of the speed, tests/validate/test_towed.py).
MODEL_SPEEDS = (0.0, 0.25)
MODEL_STEP = 0.0025


def tow_record(ds) -> dict | None:
    """Return the ``tow`` object of a forces dataset (None for a case in still water)."""
    text = ds.attrs.get("tow")
    return None if text is None else json.loads(text)


def towed_case(ds, table) -> dict:
    """Return one towed case's axial forces: the CFD's per cycle and mean, and every model's. [N]

    ds : a forces dataset of a towed sculling case (attribute ``tow``), 2 or more cycles;
    table : the coefficient table whose models are compared (as :func:`validate_sculling`, whose
    ``towed`` block this is, with the motion and the change between the last two cycles).
    The axial force is the arm's cycle-mean force along the body's forward axis e_fwd (the tow's
    ``forward_axis``), positive forward.
    """
    case = str(ds.attrs.get("case"))
    if tow_record(ds) is None:
        raise InputError(f"case {case}: not a towed case (no attribute 'tow'); expected a case set up towed "
                         "(docs/cfd.md, Towed cases)")
    result = validate_sculling(ds, table)
    towed = result["towed"]
    motion = dataset_motion(ds.attrs, case)
    cfd = np.asarray(result["cycle_mean_force_cfd_N"])
    cycles = towed["axial_per_cycle_cfd_N"]
    later = float(np.mean(cycles[1:]))
    return {"case": case, "resolution": ds.attrs.get("resolution"), "amplitude_deg": motion.amplitude_deg,
            "omega_rad_s": motion.omega_rad_s, "power_ratio": motion.power_ratio, "cycles": motion.cycles,
            **towed,
            "cycle_mean_force_cfd_N": result["cycle_mean_force_cfd_N"],
            "cycle_mean_force_model_N": result["cycle_mean_force_model_N"],
            # each model's cycle-mean force vector against the CFD's: |dF| / |F_CFD|
            "force_error_relative": {m: float(np.linalg.norm(np.asarray(v) - cfd) / np.linalg.norm(cfd))
                                     for m, v in result["cycle_mean_force_model_N"].items()},
            # the last two cycles' difference over the mean's scale: how periodic the run is
            "cycle_change_N": abs(cycles[-1] - cycles[-2]) if motion.cycles >= 3 else None,
            "cycle_change_relative": (abs(cycles[-1] - cycles[-2]) / abs(later)
                                      if motion.cycles >= 3 and later != 0 else None)}


def crossing(speeds, force) -> dict | None:
    """Return where ``force`` (k,) [N] falls through 0 over ascending ``speeds`` (k,) [m/s], or None.

    ``speed_m_s`` by linear interpolation between the bracketing speeds; ``quadratic_m_s`` from the
    quadratic through the three nearest (None with two speeds); ``bracket_m_s`` the two speeds.
    The first change from >= 0 to < 0 counts (thrust left over, then drag).
    """
    U, F = np.asarray(speeds, dtype=float), np.asarray(force, dtype=float)
    order = np.argsort(U)
    U, F = U[order], F[order]
    down = np.flatnonzero((F[:-1] >= 0) & (F[1:] < 0))
    if down.size == 0:
        return None
    i = int(down[0])
    linear = float(U[i] - F[i] * (U[i + 1] - U[i]) / (F[i + 1] - F[i]))
    quadratic = None
    starts = [j for j in (i - 1, i) if j >= 0 and j + 3 <= U.size]  # three speeds around the bracket
    if starts:
        j = min(starts, key=lambda j: abs(float(np.mean(U[j:j + 3])) - linear))
        c = np.polyfit(U[j:j + 3], F[j:j + 3], 2)
        roots = [r.real for r in np.roots(c) if abs(r.imag) < 1e-12 and U[i] - 1e-12 <= r.real <= U[i + 1] + 1e-12]
        quadratic = float(roots[0]) if roots else None
    return {"speed_m_s": linear, "quadratic_m_s": quadratic, "bracket_m_s": [float(U[i]), float(U[i + 1])]}


def body_drag(speed, body_lambda: float):
    """Return the main body's axial force -lambda_body U |U| at forward speed U [m/s]. [N]"""
    U = np.asarray(speed, dtype=float)
    return -body_lambda * U * np.abs(U)


def self_propulsion(speeds, arm_thrust, n_arms: int, body_lambda: float) -> dict:
    """Return the whole force n_arms T(U) + F_body(U) at each speed [N] and its zero crossing.

    speeds, arm_thrust : (k,) float, towing speeds [m/s] and one arm's cycle-mean axial force [N].
    """
    U = np.asarray(speeds, dtype=float)
    whole = n_arms * np.asarray(arm_thrust, dtype=float) + body_drag(U, body_lambda)
    return {"whole_N": whole.tolist(), "crossing": crossing(U, whole)}


def self_propulsion_band(speeds, arm_thrust, n_arms: int, body_lambda: float, band_N: float) -> list[float] | None:
    """Return the self-propulsion speeds [m/s] at the ends of a band on one arm's thrust, or None.

    band_N : the absolute uncertainty of one arm's T(U) at every speed [N] (the CFD's mesh band): the
    crossings of n_arms (T -+ band_N) + F_body, the lower and the higher. None if either end leaves
    the towed speeds without a crossing.
    """
    ends = [self_propulsion(speeds, np.asarray(arm_thrust, dtype=float) + sign * band_N, n_arms,
                            body_lambda)["crossing"] for sign in (-1.0, 1.0)]
    if any(e is None for e in ends):
        return None
    return sorted(e["speed_m_s"] for e in ends)


def free_swimmer(gait, table, law: str, params) -> dict:
    """Return the free swimmer's V [m/s] and its within-cycle surge (last cycle, body-axis speed) under ``law``."""
    from dragfit.sim.swim import swim

    result = swim(gait, params, table, law=law)
    n = result.steps_per_cycle
    v = result.velocity[-n:, 0]
    return {"V_m_s": result.V, "V_over_L": result.V_over_L, "converged": bool(result.converged),
            "surge_min_m_s": float(v.min()), "surge_max_m_s": float(v.max()), "surge_rms_m_s": float(v.std())}


def model_curves(gait, table, names, params=None) -> dict:
    """Return per model the simulator's towed curve on :data:`MODEL_SPEEDS`, its crossing and the free V.

    gait : the simulator's sculling gait of the towed cases (:class:`dragfit.sim.gaits.Sculling`);
    names : the models (``table_models`` names). Each entry: ``speed_m_s``, ``whole_N``, ``arms_N``
    (both arms), ``body_N`` (k,) lists, ``towed_crossing`` (:func:`crossing` of the whole force),
    ``free`` (:func:`free_swimmer`).
    """
    from dragfit.sim.model import SwimmerParameters
    from dragfit.sim.swim import towed_forces

    params = params or SwimmerParameters()
    speeds = np.arange(MODEL_SPEEDS[0], MODEL_SPEEDS[1] + MODEL_STEP / 2, MODEL_STEP)
    out = {}
    for name in names:
        curve = towed_forces(gait, speeds, params, table, law=name)
        out[name] = {"speed_m_s": speeds.tolist(), "whole_N": curve["whole_N"].tolist(),
                     "arms_N": curve["arms_N"].tolist(), "body_N": curve["body_N"].tolist(),
                     "towed_crossing": crossing(speeds, curve["whole_N"]),
                     "free": free_swimmer(gait, table, name, params)}
    return out


def towed_study(datasets, table, params=None, simulate=None) -> list[dict]:
    """Return one study per towed series: the same stroke and level at several speeds (JSON-ready).

    datasets : forces datasets; those with a ``tow`` attribute are used, grouped by motion,
    offset, resolution and arm (a band on V_CFD from the CFD's mesh band: :func:`self_propulsion_band`).
    Each study: ``cases`` (:func:`towed_case`, by speed), ``thrust_N`` per model and the CFD (per
    arm, at the towed speeds), ``errors`` (model over CFD - 1 per speed), ``cfd``
    (:func:`self_propulsion`), ``models`` (:func:`model_curves` and each model's crossing on the
    CFD's own kinematics), ``body_lambda_kg_m``, ``n_arms``. simulate : the models whose simulator
    curves are computed (default every model of the table).
    """
    from dragfit.coefficients import table_models
    from dragfit.sim.forces import body_lambdas
    from dragfit.sim.gaits import Sculling
    from dragfit.sim.model import SwimmerParameters

    params = params or SwimmerParameters()
    groups: dict = {}
    for ds in datasets:
        if tow_record(ds) is None:
            continue
        entry = towed_case(ds, table)
        key = (entry["amplitude_deg"], entry["omega_rad_s"], entry["power_ratio"], entry["offset_deg"],
               entry["resolution"], ds.attrs.get("arm_geometry"))
        groups.setdefault(key, []).append(entry)
    body_lambda = body_lambdas(table)[1]  # the block moves along its axis: its tangential coefficient
    n_arms = params.n_arms
    names = [m for m in table_models(table)]
    studies = []
    for (A, omega, ratio, psi, level, _), cases in groups.items():
        cases.sort(key=lambda c: c["speed_m_s"])
        speeds = [c["speed_m_s"] for c in cases]
        thrust = {key: [c["axial_N"][key] for c in cases] for key in cases[0]["axial_N"]}
        cfd = self_propulsion(speeds, thrust["cfd"], n_arms, body_lambda)
        gait = Sculling(math.radians(A), math.radians(psi), omega, params.n_segments, ratio)
        chosen = names if simulate is None else [m for m in names if m in simulate]
        curves = model_curves(gait, table, [m for m in chosen if m in thrust], params)
        for name, curve in curves.items():
            curve["on_cfd_kinematics"] = self_propulsion(speeds, thrust[name], n_arms, body_lambda)
        studies.append({
            "amplitude_deg": A, "omega_rad_s": omega, "power_ratio": ratio, "offset_deg": psi, "resolution": level,
            "speeds_m_s": speeds, "cases": cases,
            "thrust_N": thrust,
            # each model's arm thrust against the CFD's: over the CFD's at that speed, and over the
            # tethered CFD thrust (the scale of the curve; T(U) passes near 0 close to the crossing)
            "errors": {m: [_relative(v, c) for v, c in zip(values, thrust["cfd"])] for m, values in thrust.items()
                       if m != "cfd"},
            # ... and over the curve's scale, the CFD's largest |T| over the speeds (the tethered thrust
            # when U = 0 is run): the measure of the whole curve, finite where T(U) crosses 0
            "errors_over_scale": {m: [(v - c) / max(abs(x) for x in thrust["cfd"]) for v, c in
                                      zip(values, thrust["cfd"])] for m, values in thrust.items() if m != "cfd"},
            "body_lambda_kg_m": body_lambda, "n_arms": n_arms, "L_m": params.L, "cfd": cfd,
            "models": curves})
    return studies


def _relative(model: float, cfd: float) -> float | None:
    return None if cfd == 0 else float(model / cfd - 1.0)


def towed_series(datasets, table, refit_tables: dict, goal: float, simulate=None) -> list[dict]:
    """Return :func:`towed_study` of the towed runs ``datasets`` with each model's self-propulsion speed judged.

    refit_tables : ``{label: table}``, the model-form band's refits (:func:`dragfit.identify.wake.band_tables`);
    goal : the relative error the protocol allows the speed (docs/force-model-protocol.md section 6);
    simulate : the models whose simulator curves are computed (default the table's best, law (1) and
    law (1) + coupling). Each study gains ``speed``: per model its crossing on the CFD's kinematics,
    ``error`` (over V_CFD - 1), ``band`` (the range of the crossing over the nominal and the refits)
    and ``met`` (|error| <= goal; False without a crossing).
    """
    from dragfit.coefficients import best_model

    simulate = simulate or ("law1", "law1+coupling", best_model(table))
    studies = towed_study(datasets, table, simulate=simulate)
    refit_studies = {label: {_key(s): s for s in towed_study(datasets, t, simulate=())} for label, t in refit_tables.items()}
    for study in studies:
        cfd = study["cfd"]["crossing"]
        speed = {}
        for name in study["errors"]:
            own = self_propulsion(study["speeds_m_s"], study["thrust_N"][name], study["n_arms"],
                                  study["body_lambda_kg_m"])["crossing"]
            values = [own] + [self_propulsion(r["speeds_m_s"], r["thrust_N"][name], r["n_arms"], r["body_lambda_kg_m"])
                              ["crossing"] for r in (refits.get(_key(study)) for refits in refit_studies.values())
                              if r is not None and name in r["thrust_N"]]
            found = [v["speed_m_s"] for v in values if v is not None]
            error = None if cfd is None or own is None else own["speed_m_s"] / cfd["speed_m_s"] - 1.0
            speed[name] = {"on_cfd_kinematics": own, "error": error,
                           "band": [min(found), max(found)] if len(found) == len(values) and found else None,
                           "met": error is not None and abs(error) <= goal}
        study["speed"] = speed
    return studies


def _key(study: dict) -> tuple:
    return (study["amplitude_deg"], study["omega_rad_s"], study["power_ratio"], study["offset_deg"], study["resolution"])

