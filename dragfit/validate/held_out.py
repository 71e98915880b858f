"""Out of sample: the sculling runs each model predicts without having seen them (docs/held-out.md).

For one sculling case and every model of the validation (law (1), law (1) + added mass, the wake
model a table carries, ...), :func:`prediction` compares with the CFD, over the complete cycles
after the first: the cycle-mean force vector, its magnitude and direction, the isolated arm's
thrust at psi = 30 deg, the power and recovery impulse vectors and the per-segment NRMSE of F_N;
errors relative to the CFD (an impulse's as the vector difference over the CFD impulse's
magnitude), and whether the protocol's goals are met. :func:`held_out_study` runs the protocol's
directions: the models of each direction fitted on its training runs only.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from dragfit.coefficients import table_models
from dragfit.identify import identify
from dragfit.identify.bundle import bundled_arm
from dragfit.identify.kinematics import motion_kind
from dragfit.identify.wake import NAME, carry_models, with_models
from dragfit.laws import AddedMass, FluidModel, TangentialLaw, WakeDrag
from dragfit.laws.added_mass import potential_added_mass
from dragfit.markdown import pipe_table
from dragfit.validate.cfd_band import describe
from dragfit.validate.report import MODEL_NAMES
from dragfit.validate.sculling import validate_sculling
from dragfit.water import DENSITY

#: The protocol's goals for the new model on every held-out run (docs/held-out.md section 6).
GOALS = {"thrust_30deg_relative": 0.10, "direction_deg": 5.0, "impulse_relative": 0.15}


def _relative(model, cfd) -> float:
    model, cfd = np.asarray(model, dtype=float), np.asarray(cfd, dtype=float)
    return float(np.linalg.norm(model - cfd) / np.linalg.norm(cfd))


def _angle(a, b) -> float:
    """Return the signed angle from vector b to vector a [deg], in (-180, 180]."""
    d = math.degrees(math.atan2(a[1], a[0]) - math.atan2(b[1], b[0]))
    return (d + 180.0) % 360.0 - 180.0


def inside_band(errors: dict, band: dict | None) -> dict | None:
    """Return per quantity whether a model's error lies inside the CFD's own band (then it is no
    evidence against the model), None without a band (:func:`dragfit.validate.cfd_band.sculling_band`)."""
    if band is None:
        return None
    return {"thrust": abs(errors["thrust_30deg_relative"]) <= band["thrust_30deg_N"],
            "direction": abs(errors["direction_deg"]) <= band["force_direction_deg"],
            "impulse_power": errors["impulse_power_relative"] <= band["power_impulse_N_s"],
            "impulse_recovery": errors["impulse_recovery_relative"] <= band["recovery_impulse_N_s"]}


def prediction(result: dict, band: dict | None = None) -> dict:
    """Return the held-out quantities and errors of one :func:`~dragfit.validate.sculling.validate_sculling` result.

    band : the sculling CFD's band (:func:`dragfit.validate.cfd_band.sculling_band`), carried to this
    run where its result has none (measured on one stroke of the same level: an assumption).
    """
    cfd_mean = result["cycle_mean_force_cfd_N"]
    impulse = result["impulse_per_stroke_N_s"]
    thrust = result["thrust_at_30deg_N"]
    band = result["mesh_band"] if result["mesh_band"] is not None else band
    out = {"case": result["case"], "motion": result["motion"], "mesh_band": band,
           "cfd": {"cycle_mean_force_N": cfd_mean, "cycle_mean_magnitude_N": float(np.hypot(*cfd_mean)),
                   "direction_deg": result["cycle_mean_direction_deg"]["cfd"], "thrust_30deg_N": thrust["cfd"],
                   "impulse_power_N_s": impulse["power"]["cfd"], "impulse_recovery_N_s": impulse["recovery"]["cfd"]},
           "models": {}}
    for name, mean in result["cycle_mean_force_model_N"].items():
        nrmse = [s["F_N"][f"nrmse_{name}"] for s in result["segments"]]
        errors = {"thrust_30deg_relative": thrust[name] / thrust["cfd"] - 1.0,
                  "direction_deg": _angle(mean, cfd_mean),
                  "magnitude_relative": float(np.hypot(*mean) / np.hypot(*cfd_mean) - 1.0),
                  "impulse_power_relative": _relative(impulse["power"][name], impulse["power"]["cfd"]),
                  "impulse_recovery_relative": _relative(impulse["recovery"][name], impulse["recovery"]["cfd"])}
        met = {"thrust": abs(errors["thrust_30deg_relative"]) <= GOALS["thrust_30deg_relative"],
               "direction": abs(errors["direction_deg"]) <= GOALS["direction_deg"],
               "impulses": max(errors["impulse_power_relative"], errors["impulse_recovery_relative"])
               <= GOALS["impulse_relative"]}
        out["models"][name] = {
            "cycle_mean_force_N": mean, "cycle_mean_magnitude_N": float(np.hypot(*mean)),
            "direction_deg": result["cycle_mean_direction_deg"][name], "thrust_30deg_N": thrust[name],
            "impulse_power_N_s": impulse["power"][name], "impulse_recovery_N_s": impulse["recovery"][name],
            "nrmse_F_N": nrmse, "median_nrmse_F_N": float(np.median([v for v in nrmse if v is not None])),
            "errors": errors, "goals_met": {**met, "all": all(met.values())},
            "inside_cfd_band": inside_band(errors, band)}
    return out


def held_out_study(directions: list[dict], band: dict | None = None) -> list[dict]:
    """Return the predictions of every direction of the protocol.

    directions : list of ``{"name", "trained_on": [case names], "table": a table carrying its models,
        "predict": [forces datasets]}``; each predicted case is compared with every model the table
        gives (its wake model fitted on ``trained_on`` only).
    band : the sculling CFD's band, for every prediction (:func:`prediction`).
    """
    return [{"direction": d["name"], "trained_on": list(d["trained_on"]),
             **({"arm_cases": d["arm_cases"]} if "arm_cases" in d else {}),
             "predictions": [prediction(validate_sculling(ds, d["table"]), band) for ds in d["predict"]]}
            for d in directions]


def other_arm_table(identification, table, fit_source):
    """Return the table of another arm carrying the wake model transferred from ``fit_source``.

    identification : the :class:`~dragfit.identify.Identification` of the other arm's impulsive cases
    (its law (1) and coupling); table : the bundled arm's table, whose C_a,N per segment gives the
    other arm its added mass on its own segments (rho pi d^2 l / 4 times C_a: no oscillation of that
    arm was run); fit_source : the bundled arm's table carrying its wake model, whose alpha, kappa
    the other arm takes (docs/held-out.md section 5: does the wake transfer between geometries?).
    """
    own = identification.table
    segments = own.segments.copy()
    C_a = np.asarray(table.segments["C_a_N"], dtype=float)
    segments["added_mass_N"] = C_a * potential_added_mass(segments["d"], segments["l"], DENSITY)
    segments["C_a_N"] = C_a
    own = dataclasses.replace(own, segments=segments)
    wake = table_models(fit_source)[NAME].law(NAME)
    mass = AddedMass.of_segments(own.added_mass_N, own.segments["l"].values)
    model = FluidModel(NAME, (WakeDrag(own.lambda_N, wake.alpha, wake.kappa), TangentialLaw.from_table(own), mass))
    return with_models(own, [model])


#: The direction of the runs no fit and no choice of the model's form has seen (docs/held-out.md section 5).
UNSEEN = "both -> unseen"


def protocol_directions(identification, datasets, training) -> list[dict]:
    """Return the protocol's directions (docs/held-out.md section 5) for the sculling cases among ``datasets``.

    identification : the bundled arm's identification (its table, law (1) and added mass);
    datasets : forces datasets: the training runs and any held-out ones (``cfd_data/held-out/``);
    training : the two sculling case names the wake is trained on (A = 10 and 20 deg). Directions:
    each of the two predicts the other; both predict every other sculling case of the bundled arm
    (:data:`UNSEEN`, absent without such a case); another arm's sculling cases are predicted with
    its own impulsive cases' law (1) and the bundled arm's C_a and wake parameters (:func:`other_arm_table`).
    """
    base = identification.table
    sculling = {ds.attrs["case"]: ds for ds in datasets if motion_kind(ds) == "sculling" and bundled_arm(ds)}
    first, second = training
    out = []
    for train, predict in ((first, second), (second, first)):
        if train in sculling and predict in sculling:
            out.append({"name": f"{train} -> {predict}", "trained_on": [train],
                        "table": carry_models(base, [sculling[train]]), "predict": [sculling[predict]]})
    both = carry_models(base, [sculling[c] for c in training if c in sculling])
    unseen = [ds for case, ds in sorted(sculling.items()) if case not in training]
    if unseen:
        out.append({"name": UNSEEN, "trained_on": [c for c in training if c in sculling], "table": both,
                    "predict": unseen})
    others = [ds for ds in datasets if not bundled_arm(ds)]
    impulsive = [ds for ds in others if motion_kind(ds) == "impulsive"]
    moving = [ds for ds in others if motion_kind(ds) == "sculling"]
    if impulsive and moving:
        own = identify(impulsive, transient_window=float(base.method.get("transient_window_s", 0.2)))
        out.append({"name": "both -> another arm", "trained_on": [c for c in training if c in sculling],
                    "table": other_arm_table(own, base, both), "predict": moving,
                    "arm_cases": [ds.attrs["case"] for ds in impulsive]})
    return out


#: The models of the held-out table, in order (the report's names, :data:`dragfit.validate.report.MODEL_NAMES`).
SHOWN = ("law1", "law1_added_mass", "law1_tangential", "wake")


def markdown(study: list[dict]) -> list[str]:
    """Return the held-out study as Markdown lines: one table per predicted run, every model a row."""
    lines = []
    if not any(d["direction"] == UNSEEN for d in study):
        lines += ["", "The runs no fit has seen (`cfd_data/held-out/`, docs/held-out.md section 5) are absent from "
                  "these data: only the directions between the two training amplitudes are reported."]
    for direction in study:
        for p in direction["predictions"]:
            cfd = p["cfd"]
            band = describe(p["mesh_band"])
            lines += ["", f"**{p['case']}** predicted by `{direction['direction']}` (trained on "
                      f"{', '.join(direction['trained_on'])}); the CFD's mesh band: {band}. Errors relative to the "
                      "CFD's (an impulse's: the vector difference over the CFD impulse's magnitude).", ""]
            mean = cfd["cycle_mean_force_N"]
            rows = [["CFD", f"{mean[0] * 1e3:.2f}, {mean[1] * 1e3:.2f}", f"{cfd['thrust_30deg_N'] * 1e3:.2f}",
                     f"{cfd['direction_deg']:.1f}°", "", "", "", "", ""]]
            for name in (n for n in SHOWN if n in p["models"]):
                m = p["models"][name]
                e = m["errors"]
                met = "all" if m["goals_met"]["all"] else ", ".join(k for k, v in m["goals_met"].items()
                                                                    if v and k != "all") or "none"
                rows.append([MODEL_NAMES[name], f"{m['cycle_mean_force_N'][0] * 1e3:.2f}, "
                             f"{m['cycle_mean_force_N'][1] * 1e3:.2f}",
                             f"{m['thrust_30deg_N'] * 1e3:.2f} ({e['thrust_30deg_relative']:+.1%})",
                             f"{m['direction_deg']:.1f}° ({e['direction_deg']:+.1f}°)",
                             f"{e['impulse_power_relative']:.1%}", f"{e['impulse_recovery_relative']:.1%}",
                             f"{m['median_nrmse_F_N']:.3f}", met, _inside(m["inside_cfd_band"])])
            lines += pipe_table(["model", "F_x, F_y [mN]", "thrust at ψ = 30° [mN]", "direction",
                                 "power impulse error", "recovery impulse error", "median NRMSE F_N", "goals met",
                                 "errors inside the CFD's band"], rows)
    return lines


def _inside(flags: dict | None) -> str:
    if flags is None:
        return "n/a"
    return ", ".join(k.replace("_", " ") for k, v in flags.items() if v) or "none"
