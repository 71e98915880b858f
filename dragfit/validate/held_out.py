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

import math

import numpy as np

from dragfit.validate.sculling import validate_sculling

#: The protocol's goals for the new model on every held-out run (docs/held-out.md section 6).
GOALS = {"thrust_30deg_relative": 0.10, "direction_deg": 5.0, "impulse_relative": 0.15}


def _relative(model, cfd) -> float:
    model, cfd = np.asarray(model, dtype=float), np.asarray(cfd, dtype=float)
    return float(np.linalg.norm(model - cfd) / np.linalg.norm(cfd))


def _angle(a, b) -> float:
    """Return the signed angle from vector b to vector a [deg], in (-180, 180]."""
    d = math.degrees(math.atan2(a[1], a[0]) - math.atan2(b[1], b[0]))
    return (d + 180.0) % 360.0 - 180.0


def prediction(result: dict) -> dict:
    """Return the held-out quantities and errors of one :func:`~dragfit.validate.sculling.validate_sculling` result."""
    cfd_mean = result["cycle_mean_force_cfd_N"]
    impulse = result["impulse_per_stroke_N_s"]
    thrust = result["thrust_at_30deg_N"]
    out = {"case": result["case"], "motion": result["motion"], "mesh_band": result["mesh_band"],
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
            "errors": errors, "goals_met": {**met, "all": all(met.values())}}
    return out


def held_out_study(directions: list[dict]) -> list[dict]:
    """Return the predictions of every direction of the protocol.

    directions : list of ``{"name", "trained_on": [case names], "table": a table carrying its models,
        "predict": [forces datasets]}``; each predicted case is compared with every model the table
        gives (its wake model fitted on ``trained_on`` only).
    """
    return [{"direction": d["name"], "trained_on": list(d["trained_on"]),
             "predictions": [prediction(validate_sculling(ds, d["table"])) for ds in d["predict"]]}
            for d in directions]
