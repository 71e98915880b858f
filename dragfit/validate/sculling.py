"""The sculling validation (issue 15, item 4): law (1), with and without added mass, on the gait it is used for.

On a sculling case (``dragfit cfd setup --motion sculling``) each segment's CFD F_N(t), F_T(t) is
compared with law (1) at the segment's time-resolved centre velocity,

    F_N = -lambda_N v_N |v_N|,  F_T = -lambda_T v_T |v_T|,

and with law (1) plus the normal added mass m_a,N (the table's ``added_mass_N``, or strip
theory's rho pi d^2 l / 4 where the table has none; ``added_mass_source`` says which): the force
-d/dt (m_a,N v_N n) of the fluid impulse a segment carries, i.e. -m_a,N dv_N/dt along n (the
Morison term) and +m_a,N omega v_N along t (the turning of n, dn/dt = -omega t; the term
Omega x (M V) of Kirchhoff's equations, which the simulator's locked inertia contains too). Each
stroke starts and ends at rest, where that impulse is 0, so the added mass changes the force
history but neither the strokes' impulses nor the cycle-mean force: whatever the CFD shows
beyond law (1) in those is not added mass. Compared over the complete cycles after the first
(the first starts from still water). Given the fitted speed exponents (``exponents``),
the law F = -lambda_n sgn(v) |v|^n (``law_n``, no added mass) is compared beside them.

The arm's force (summed over its segments, the base cap excluded) in the CFD frame,
F = sum_i R(theta) (F_N,i n_i + F_T,i t_i), gives the impulse of every power and recovery stroke
and the cycle-mean force ``cycle_mean_force_cfd_N`` = [F_x, F_y], time-weighted over those cycles.

From the CFD frame to the swimmer (docs/model.md sections 5-6): the case starts a power stroke at
theta = 0 and turns by +2A, the swimmer's arm starts it at phi_1 = psi + A and closes by 2A, so
phi_1 = psi + A - theta. The left arm (anchor +y, direction (-cos phi, sin phi)) is the CFD arm
turned by pi - (psi + A); the right arm is its mirror image (direction (-cos phi, -sin phi)).
Both map a CFD-frame force F to the same axial (body +x, forward) component

    thrust(psi) = -cos(psi + A) F_x - sin(psi + A) F_y,

and to opposite lateral ones, which cancel between mirror-symmetric arms. Since an isolated arm's
flow only turns with psi, one case gives the cycle-mean thrust of that arm at every offset: the
curve over psi = 0..60 deg and its peak ``thrust_peak_offset_deg`` for the CFD and each model,
and, since that curve is the sinusoid |F| cos(psi + A - beta*) of the mean force's direction
beta*, the offset of its maximum over all psi, ``thrust_max_offset_deg``
(the experiment's two arms, 25 mm apart, may interact: a stated limit).
"""

from __future__ import annotations

import json
import math

import numpy as np
import xarray as xr

from dragfit.cfd.motion import Sculling
from dragfit.coefficients import table_models
from dragfit.errors import InputError
from dragfit.identify import case_kinematics, dataset_motion, rotation_about_z
from dragfit.laws import AddedMass, FluidModel, PowerLawDrag
from dragfit.water import DENSITY
from dragfit.validate import metrics
from dragfit.validate.cfd_band import ratio_interval

MODELS = ("law1", "law1+added_mass")
#: The model with the fitted speed exponents (``validate_sculling(..., exponents=...)``).
FITTED = "law_n"
OFFSETS_DEG = np.arange(0.0, 60.5, 0.5)  # [deg] the thrust curve's offsets psi
#: A run is complete when its last time is within this of the end time, relative: OpenFOAM
#: writes times to 6 significant digits (timePrecision 6), 2.44346 for 2.4434609... [-]
END_TOLERANCE = 1e-6


def sculling_models(table, kin: xr.Dataset, exponents=None) -> tuple[dict, str]:
    """Return ``({name: FluidModel}, added_mass_source)``: every model a sculling case is compared with.

    ``law1``; ``law1+added_mass`` with the table's added mass, or strip theory's rho pi d^2 l / 4
    where it has none; ``law_n`` given a ``dragfit.exponent/1`` document ``exponents``; and every
    model the table carries (:func:`dragfit.coefficients.table_models`, e.g. ``wake``).
    """
    models = table_models(table)
    source = "table (identified)"
    if "law1+added_mass" not in models:
        rho = float(kin.attrs.get("density_kg_m3", DENSITY))
        strip = AddedMass.strip(kin["d"].values, kin["l"].values, rho)
        models["law1+added_mass"] = models["law1"].with_laws("law1+added_mass", strip)
        source = "strip theory (C_a = 1)"
    if exponents is not None:
        models[FITTED] = FluidModel(FITTED, (PowerLawDrag.from_exponents(table, exponents, "exponent"),))
    order = [*MODELS, FITTED]
    return {k: models[k] for k in sorted(models, key=lambda k: order.index(k) if k in order else len(order))}, source


def arm_force(kin: xr.Dataset, F_N, F_T) -> np.ndarray:
    """Return the arm's in-plane force in the CFD frame : (time, 2) float, summed over segments. [N]"""
    t = np.column_stack([kin["tangent_x"].values, kin["tangent_y"].values, np.zeros(kin.sizes["segment"])])
    n = np.column_stack([kin["normal_x"].values, kin["normal_y"].values, np.zeros(kin.sizes["segment"])])
    arm = (np.asarray(F_N)[:, :, None] * n[None] + np.asarray(F_T)[:, :, None] * t[None]).sum(axis=1)
    return np.einsum("kab,kb->ka", rotation_about_z(kin["theta"].values), arm)[:, :2]


def window_integral(t, y, t0: float, t1: float) -> np.ndarray:
    """Return the trapezoid integral of ``y`` (time, ...) over [t0, t1], y linear between samples. [y s]"""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    inside = (t > t0) & (t < t1)
    ends = [np.array([np.interp(b, t, column) for column in y.reshape(t.size, -1).T]).reshape(y.shape[1:])
            for b in (t0, t1)]
    tt = np.concatenate([[t0], t[inside], [t1]])
    yy = np.concatenate([ends[0][None], y[inside], ends[1][None]])
    return np.trapezoid(yy, tt, axis=0)


def axial_thrust(mean_force, amplitude: float, offsets) -> np.ndarray:
    """Return thrust(psi) = -cos(psi + A) F_x - sin(psi + A) F_y : (k,) float, either arm's axial force. [N]

    mean_force : (2,) float, the cycle-mean CFD-frame force [N];  amplitude A, offsets psi : [rad].
    """
    beta = np.asarray(offsets, dtype=float) + amplitude
    return -np.cos(beta) * mean_force[0] - np.sin(beta) * mean_force[1]


def validate_sculling(ds: xr.Dataset, table, exponents=None, band=None) -> dict:
    """Return the sculling validation of ``table`` on one sculling case (JSON-ready dict).

    ds : a forces dataset whose ``motion`` is sculling with at least 2 cycles;
    table : a CoefficientTable (``lambda_N``, ``lambda_T`` [kg/m], optional ``added_mass_N`` [kg],
        optional carried laws).
    exponents : a ``dragfit.exponent/1`` document (``dragfit identify --exponent``), optional: then
        the model ``law_n``, F = -lambda_n sgn(v) |v|^n without added mass, is compared too.
    band : the sculling CFD's own band (:func:`dragfit.validate.cfd_band.sculling_band`), optional:
        carried as ``mesh_band`` and into ``thrust_at_30deg_over_cfd``, each model's thrust at 30 deg
        over the CFD's with the interval the band alone allows (None without a band).
    Every model of :func:`sculling_models` is compared under its own name.
    """
    motion = dataset_motion(ds.attrs, str(ds.attrs.get("case", "dataset")))
    case = str(ds.attrs.get("case"))
    if not isinstance(motion, Sculling):
        raise InputError(f"case {case}: a {motion.kind} motion; the sculling validation needs a sculling case")
    if motion.cycles < 2:
        raise InputError(f"case {case}: {motion.cycles} sculling cycle; the validation compares the cycles after "
                         "the first, expected a case of 2 or more cycles")
    kin = case_kinematics(ds)
    T, A = motion.period, motion.amplitude
    t = kin["time"].values
    if t[-1] < motion.end_time * (1 - END_TOLERANCE):
        raise InputError(f"case {case}: forces end at t = {t[-1]:.6g} s before the motion's {motion.cycles} cycles "
                         f"({motion.end_time:.6g} s); expected a complete run")
    fluid, source = sculling_models(table, kin, exponents)
    forces = {"cfd": (kin["F_N"].values, kin["F_T"].values), **{k: m.forces(kin) for k, m in fluid.items()}}
    models = tuple(fluid)
    mass = fluid["law1+added_mass"].added_mass.m_N
    later = (t >= T) & (t <= motion.end_time * (1 + 1e-12))
    segments = []
    for k, segment in enumerate(kin["segment"].values):
        row = {"segment": int(segment)}
        for c, name in enumerate(("F_N", "F_T")):
            observed = forces["cfd"][c][later, k]
            row[name] = {f"nrmse_{m}": _finite(metrics.nrmse(forces[m][c][later, k], observed)) for m in models}
            row[name]["rms_cfd_N"] = float(metrics.rms(observed))
        segments.append(row)
    arm = {key: arm_force(kin, *value) for key, value in forces.items()}
    cycles = range(1, motion.cycles)
    tau = motion.strokes[0]
    impulse = {stroke: {key: np.mean([window_integral(t, f, k * T + lo, k * T + hi) for k in cycles], axis=0).tolist()
                        for key, f in arm.items()}
               for stroke, (lo, hi) in (("power", (0.0, tau)), ("recovery", (tau, T)))}
    span = (T, motion.end_time)
    mean = {key: window_integral(t, f, *span) / (span[1] - span[0]) for key, f in arm.items()}
    offsets = np.radians(OFFSETS_DEG)
    thrust = {key: axial_thrust(value, A, offsets) for key, value in mean.items()}
    peak = {key: float(OFFSETS_DEG[int(np.argmax(values))]) for key, values in thrust.items()}
    # thrust(psi) = |F| cos(psi + A - beta*), beta* = atan2(-F_y, -F_x): its maximum over all psi
    unbounded = {key: float(np.degrees(math.atan2(-value[1], -value[0]) - A) % 360.0) for key, value in mean.items()}
    at_peak = int(np.argmax(thrust["cfd"]))
    at_30 = {key: float(axial_thrust(value, A, [math.radians(30.0)])[0]) for key, value in mean.items()}
    towed = _towed(ds, t, arm, mean, motion)
    return {**({"towed": towed} if towed else {}),
        "case": case, "motion": {"kind": "sculling", "amplitude_deg": motion.amplitude_deg,
                                 "omega_rad_s": motion.omega_rad_s, "cycles": motion.cycles, "ramp_s": motion.ramp_s,
                                 "power_ratio": motion.power_ratio},
        "period_s": T, "cycles_compared": [k + 1 for k in cycles], "samples": int(later.sum()),
        "added_mass_source": source, "added_mass_N_kg": mass.tolist(),
        "segments": segments,
        "impulse_per_stroke_N_s": impulse,
        "cycle_mean_force_cfd_N": mean["cfd"].tolist(),
        "cycle_mean_force_model_N": {m: mean[m].tolist() for m in models},
        "cycle_mean_direction_deg": {key: float(np.degrees(math.atan2(value[1], value[0]))) for key, value in mean.items()},
        "thrust_at_30deg_N": at_30,
        # the sculling CFD's own discretisation band (a mesh series of this stroke, issue 24): a model error
        # inside it is no evidence against the model
        "mesh_band": band,
        "thrust_at_30deg_over_cfd": {m: {"ratio": at_30[m] / at_30["cfd"],
                                         "interval": None if band is None else
                                         ratio_interval(at_30[m] / at_30["cfd"], band["thrust_30deg_N"])}
                                     for m in models},
        "thrust_offsets_deg": OFFSETS_DEG.tolist(),
        "thrust_N": {key: values.tolist() for key, values in thrust.items()},
        "thrust_peak_offset_deg": peak,
        "thrust_max_offset_deg": unbounded,
        "thrust_at_cfd_peak_N": {key: float(values[at_peak]) for key, values in thrust.items()},
        "thrust_mapping": "either arm's axial (forward) thrust at offset psi is -cos(psi + A) F_x - sin(psi + A) F_y "
                          "of the cycle-mean CFD-frame force (phi_1 = psi + A - theta; the left arm is the CFD arm "
                          "turned by pi - psi - A, the right arm its mirror image; lateral parts cancel)",
        "limits": "an isolated arm: the experiment's two arms, 25 mm apart, may interact",
    }


def _towed(ds, t, arm: dict, mean: dict, motion) -> dict | None:
    """Return a towed case's axial forces along the tow's forward axis (None in still water). [N]

    ``axial_N``: the cycle-mean arm force . e_fwd of the CFD and every model (the thrust at the
    tow's offset; the curve over psi of a tethered case does not apply: the stream fixes psi);
    ``axial_per_cycle_cfd_N``: the CFD's per cycle, the first included (periodicity check).
    """
    text = ds.attrs.get("tow")
    if text is None:
        return None
    tow = json.loads(text)
    e = np.asarray(tow["forward_axis"], dtype=float)[:2]
    T = motion.period
    cycles = [float(window_integral(t, arm["cfd"], k * T, (k + 1) * T) @ e / T) for k in range(motion.cycles)]
    return {"speed_m_s": float(tow["speed_m_s"]), "offset_deg": float(tow["offset_deg"]),
            "forward_axis": tow["forward_axis"], "axial_N": {key: float(value @ e) for key, value in mean.items()},
            "axial_per_cycle_cfd_N": cycles}


def _finite(value):
    return float(value) if value is not None and math.isfinite(value) else None
