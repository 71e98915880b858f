"""The whole force of a sculling run, model against CFD (docs/force-model-protocol.md section 6).

From one :func:`~dragfit.validate.sculling.validate_sculling` result, over the complete cycles
after the first: the cycle-mean force vector's error |F_model - F_CFD| / |F_CFD| (and its magnitude
and direction), the isolated arm's axial thrust T(psi) over psi = 0-90 deg (the mean force
projected, :func:`~dragfit.validate.sculling.axial_thrust`): its worst relative error where
|T_CFD| is at least :data:`THRUST_FLOOR` of its largest value (near a zero a ratio measures
nothing), its largest error over the CFD's peak thrust, the peak (the largest T and where it is)
and psi = 30 deg; a towed run's axial force at its own psi (the stream fixes psi); each stroke's
impulse error |J_model - J_CFD| / |J_CFD|; and whether the protocol's goals are met (:data:`GOALS`).
"""

from __future__ import annotations

import math

import numpy as np

from dragfit.validate.sculling import axial_thrust

#: The protocol's goals on every held-out run (section 6), relative [-].
GOALS = {"force_relative": 0.10, "impulse_relative": 0.15, "speed_relative": 0.10}
#: The thrust curve's offsets [deg], and the share of its largest |T_CFD| below which a ratio is not taken. [-]
THRUST_OFFSETS_DEG = np.arange(0.0, 90.5, 0.5)
THRUST_FLOOR = 0.2


def _relative(model, cfd) -> float:
    model, cfd = np.asarray(model, dtype=float), np.asarray(cfd, dtype=float)
    return float(np.linalg.norm(model - cfd) / np.linalg.norm(cfd))


def _angle(a, b) -> float:
    """Return the signed angle from vector b to vector a [deg], in (-180, 180]."""
    d = math.degrees(math.atan2(a[1], a[0]) - math.atan2(b[1], b[0]))
    return (d + 180.0) % 360.0 - 180.0


def thrust_errors(model_mean, cfd_mean, amplitude: float) -> dict:
    """Return the thrust curve's errors over psi = 0-90 deg (:data:`THRUST_OFFSETS_DEG`).

    model_mean, cfd_mean : (2,) cycle-mean CFD-frame forces [N];  amplitude : A [rad].
    ``worst_relative``: max |T_m / T_CFD - 1| where |T_CFD| >= :data:`THRUST_FLOOR` max |T_CFD|;
    ``sup_over_peak``: max |T_m - T_CFD| / max |T_CFD|; ``peak_relative``: max T_m / max T_CFD - 1;
    ``peak_offset_deg``: where each is largest; ``at_30deg_relative``.
    """
    psi = np.radians(THRUST_OFFSETS_DEG)
    tm, tc = axial_thrust(model_mean, amplitude, psi), axial_thrust(cfd_mean, amplitude, psi)
    scale = np.abs(tc).max()
    big = np.abs(tc) >= THRUST_FLOOR * scale
    at_30 = int(np.argmin(np.abs(THRUST_OFFSETS_DEG - 30.0)))
    return {"worst_relative": float(np.max(np.abs(tm[big] / tc[big] - 1.0))),
            "worst_offset_deg": float(THRUST_OFFSETS_DEG[big][np.argmax(np.abs(tm[big] / tc[big] - 1.0))]),
            "sup_over_peak": float(np.max(np.abs(tm - tc)) / scale),
            "peak_relative": float(tm.max() / tc.max() - 1.0),
            "peak_offset_deg": {"model": float(THRUST_OFFSETS_DEG[np.argmax(tm)]),
                                "cfd": float(THRUST_OFFSETS_DEG[np.argmax(tc)])},
            "at_30deg_relative": float(tm[at_30] / tc[at_30] - 1.0)}


def prediction(result: dict) -> dict:
    """Return the held-out quantities and errors of one :func:`~dragfit.validate.sculling.validate_sculling` result."""
    cfd_mean = result["cycle_mean_force_cfd_N"]
    impulse = result["impulse_per_stroke_N_s"]
    towed = result.get("towed")
    A = math.radians(result["motion"]["amplitude_deg"])
    out = {"case": result["case"], "motion": result["motion"],
           "cfd": {"cycle_mean_force_N": cfd_mean, "cycle_mean_magnitude_N": float(np.hypot(*cfd_mean)),
                   "direction_deg": result["cycle_mean_direction_deg"]["cfd"],
                   "impulse_power_N_s": impulse["power"]["cfd"], "impulse_recovery_N_s": impulse["recovery"]["cfd"],
                   **({"towed_axial_N": towed["axial_N"]["cfd"]} if towed else {})},
           "models": {}}
    for name, mean in result["cycle_mean_force_model_N"].items():
        thrust = thrust_errors(mean, cfd_mean, A)
        errors = {"force_relative": _relative(mean, cfd_mean),
                  "magnitude_relative": float(np.hypot(*mean) / np.hypot(*cfd_mean) - 1.0),
                  "direction_deg": _angle(mean, cfd_mean),
                  "impulse_power_relative": _relative(impulse["power"][name], impulse["power"]["cfd"]),
                  "impulse_recovery_relative": _relative(impulse["recovery"][name], impulse["recovery"]["cfd"]),
                  "thrust_worst_relative": thrust["worst_relative"], "thrust_peak_relative": thrust["peak_relative"],
                  "thrust_30deg_relative": thrust["at_30deg_relative"]}
        if towed:
            errors["towed_axial_relative"] = towed["axial_N"][name] / towed["axial_N"]["cfd"] - 1.0
        met = {"force": errors["force_relative"] <= GOALS["force_relative"],
               "impulses": max(errors["impulse_power_relative"], errors["impulse_recovery_relative"])
               <= GOALS["impulse_relative"]}
        nrmse = [s["F_N"][f"nrmse_{name}"] for s in result["segments"]]
        out["models"][name] = {"cycle_mean_force_N": mean, "impulse_power_N_s": impulse["power"][name],
                               "impulse_recovery_N_s": impulse["recovery"][name], "thrust": thrust,
                               "median_nrmse_F_N": float(np.median([v for v in nrmse if v is not None])),
                               "errors": errors, "goals_met": {**met, "all": all(met.values())}}
    return out
