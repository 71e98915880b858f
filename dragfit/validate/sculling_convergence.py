"""Mesh convergence of a prescribed-motion series: the sculling CFD's own error band.

A series is a set of sculling cases (``dragfit cfd setup --motion sculling``) that differ only in
their level on the mesh ladder (cell sizes h_k = h_0 2^(-k/3), constant ratio r = 2^(1/3)): the
same arm, motion, layers and solver settings. Every level gives the CFD quantities the sculling
validation (:mod:`dragfit.validate.sculling`) compares law (1) with, over the cycles after the
first (the first starts from still water):

- the cycle-mean force of the arm in the CFD frame, as its magnitude ``force_magnitude_N`` [N]
  and direction ``force_direction_deg`` [deg from +x], and so the offset psi that maximises
  the tethered thrust, ``thrust_max_offset_deg`` [deg] (the direction less A, modulo 360);
- the tethered thrust at psi = 30 deg, ``thrust_30deg_N`` [N] (either arm's axial force);
- the magnitudes of the power and the recovery stroke's impulse, ``power_impulse_N_s`` and
  ``recovery_impulse_N_s`` [N s] (each the mean over the cycles compared);
- per segment, the cycle-mean normal force ``F_N_mean_N`` [N] (segment frame).

Per quantity the procedure of Celik et al. (2008) on the three finest levels
(:func:`dragfit.identify.grid_convergence.celik`: observed order, Richardson extrapolation,
GCI with Fs = 1.25, monotone / oscillatory / diverging, p outside [0.5, 4] gets the band); with
four or more levels the three coarsest-but-one are assessed too (``coarse_triplet``): two
triplets that agree on the order are the evidence that the series is in the asymptotic range.
The direction is an angle: its errors are absolute, in degrees.

Each cycle's own quantities (``per_cycle``) say whether the flow is periodic from the second
cycle on, i.e. whether a later run may stop after two cycles.
"""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import numpy as np

from dragfit.cfd import UnmappedZoneWarning, ingest
from dragfit.cfd.case_manifest import MANIFEST, read_case_manifest
from dragfit.cfd.motion import Sculling
from dragfit.cfd.openfoam_case import resolution_mesh
from dragfit.errors import InputError
from dragfit.identify import case_kinematics, dataset_motion
from dragfit.identify.grid_convergence import RATIO, SAFETY_FACTOR, ORDER_RANGE, read_run_summary, run_cost, \
    series_estimates
from dragfit.validate.sculling import arm_force, axial_thrust, window_integral

SCHEMA = "dragfit.convergence/1"
#: The offset at which the thrust is reported, as the paper's Fig. 14 peak. [deg]
THRUST_OFFSET_DEG = 30.0
#: The arm-total quantities of a level (scalars), in the report's order.
TOTALS = ("force_magnitude_N", "force_direction_deg", "thrust_max_offset_deg", "thrust_30deg_N",
          "power_impulse_N_s", "recovery_impulse_N_s")
#: Quantities that are angles: their errors are absolute, in degrees.
ANGLES = ("force_direction_deg", "thrust_max_offset_deg")
#: Default goals: the relative error of the forces and an angle's error. [-], [deg]
TARGET = 0.05
ANGLE_TARGET_DEG = 2.0


def _window_quantities(t, arm, F_N, amplitude: float, t0: float, t1: float, tau: float, period: float,
                       cycles) -> dict:
    """Return the arm totals over [t0, t1] (whole cycles ``cycles``) of one case. [N, N s, deg]"""
    mean = window_integral(t, arm, t0, t1) / (t1 - t0)
    power = np.mean([window_integral(t, arm, k * period, k * period + tau) for k in cycles], axis=0)
    recovery = np.mean([window_integral(t, arm, k * period + tau, (k + 1) * period) for k in cycles], axis=0)
    direction = math.degrees(math.atan2(mean[1], mean[0]))
    return {"force_magnitude_N": float(np.hypot(*mean)), "force_direction_deg": direction,
            "thrust_max_offset_deg": float((math.degrees(math.atan2(-mean[1], -mean[0]) - amplitude)) % 360.0),
            "thrust_30deg_N": float(axial_thrust(mean, amplitude, [math.radians(THRUST_OFFSET_DEG)])[0]),
            "power_impulse_N_s": float(np.hypot(*power)), "recovery_impulse_N_s": float(np.hypot(*recovery)),
            "cycle_mean_force_N": mean.tolist(),
            "F_N_mean_N": (window_integral(t, F_N, t0, t1) / (t1 - t0)).tolist()}


def sculling_quantities(ds) -> dict:
    """Return the CFD quantities of one sculling case (module docstring), over the cycles after the first.

    ds : xarray.Dataset
        A forces dataset (docs/data-model.md section 3) of a complete sculling run of 2 or more cycles.

    Returns the totals of :data:`TOTALS`, ``F_N_mean_N`` : (n_segment,) [N], ``cycle_mean_force_N``
    : (2,) [N], and ``per_cycle``: the same totals of every cycle on its own (the first included).
    """
    case = str(ds.attrs.get("case", "dataset"))
    motion = dataset_motion(ds.attrs, case)
    if not isinstance(motion, Sculling) or motion.cycles < 2:
        found = f"{motion.cycles} cycle(s) of sculling" if isinstance(motion, Sculling) else f"a {motion.kind} motion"
        raise InputError(f"case {case}: {found}; a sculling series needs sculling cases of 2 or more cycles")
    kin = case_kinematics(ds)
    t = kin["time"].values
    if t[-1] < motion.end_time * (1 - 1e-6):
        raise InputError(f"case {case}: forces end at t = {t[-1]:.6g} s before the motion's end "
                         f"({motion.end_time:.6g} s); expected a complete run")
    F_N = kin["F_N"].values
    arm = arm_force(kin, F_N, kin["F_T"].values)
    T, tau, A = motion.period, motion.strokes[0], motion.amplitude
    out = _window_quantities(t, arm, F_N, A, T, motion.end_time, tau, T, range(1, motion.cycles))
    out["per_cycle"] = [{key: value for key, value in
                         _window_quantities(t, arm, F_N, A, k * T, (k + 1) * T, tau, T, [k]).items()
                         if key != "F_N_mean_N"} for k in range(motion.cycles)]
    return out


def _error_bound(value: float, estimate: dict, angle: bool) -> tuple[float, float, str]:
    """Return (error, bound, reference kind) of one level's value against a series estimate.

    Relative [-] for forces, absolute [deg] for angles. Against a Richardson value the bound is
    the error; against the finest level (no Richardson accepted) the error plus that level's band.
    """
    reference = estimate["reference"]
    kind = "richardson" if estimate["extrapolated"] is not None else "finest"
    band = estimate["gci_fine"] * (abs(reference) if angle else 1.0)
    error = abs(value - reference) if angle else abs(value - reference) / abs(reference)
    return error, error if kind == "richardson" else error + band, kind


def _levels_check(per_level: dict, key: str, estimate: dict, angle: bool, target: float) -> dict:
    out = {}
    for k, q in sorted(per_level.items()):
        error, bound, kind = _error_bound(q[key], estimate, angle)
        out[f"k{k}"] = {"error": error, "error_bound": bound, "reference": kind, "holds": bound <= target}
    return out


def series_report(per_level: dict, costs: dict, shipped: int, target: float = TARGET,
                  angle_target: float = ANGLE_TARGET_DEG, r: float = RATIO) -> dict:
    """Return the convergence report of a sculling series (JSON-ready, the shape of ``dragfit.convergence/1``).

    per_level : {k: dict}
        :func:`sculling_quantities` of each ladder level k (int), 3 or more levels.
    costs : {k: dict}
        :func:`~dragfit.identify.grid_convergence.run_cost` of each level's run.
    shipped : int
        The level of the bundled sculling runs.
    target, angle_target : the goals for the forces' relative error [-] and the direction's [deg].

    ``goal`` holds per total the shipped level's error and bound against the reference, whether
    its target is met, and per level whether it holds (the finest level's bound is its own band),
    so ``cheapest_level`` is the coarsest level whose thrust at 30 deg, cycle-mean force and
    direction all hold.
    """
    if len(per_level) < 3:
        raise InputError(f"convergence: {len(per_level)} level(s); a series needs 3 or more")
    if shipped not in per_level:
        raise InputError(f"shipped level k{shipped}: no case of the series is at that level; levels: "
                         f"{', '.join(f'k{k}' for k in sorted(per_level))}")
    totals, coarse = {}, {}
    for key in TOTALS:
        values = {k: q[key] for k, q in per_level.items()}
        totals[key] = series_estimates(values, r)
        if len(values) >= 4:
            coarser = dict(sorted(values.items())[:-1])
            coarse[key] = series_estimates(coarser, r)
    n = len(next(iter(per_level.values()))["F_N_mean_N"])
    segments = {"F_N_mean_N": [series_estimates({k: q["F_N_mean_N"][i] for k, q in per_level.items()}, r)
                               for i in range(n)]}
    shipped_block = {"level": f"k{shipped}", "F_N_mean_rel_error": [
        _error_bound(per_level[shipped]["F_N_mean_N"][i], segments["F_N_mean_N"][i], False)[1] for i in range(n)]}
    goal = {"target": target, "angle_target_deg": angle_target}
    for key in ("thrust_30deg_N", "force_magnitude_N", "force_direction_deg", "thrust_max_offset_deg",
                "power_impulse_N_s", "recovery_impulse_N_s"):
        angle = key in ANGLES
        limit = angle_target if angle else target
        error, bound, kind = _error_bound(per_level[shipped][key], totals[key], angle)
        shipped_block[key] = {"error": error, "error_bound": bound, "reference": kind,
                              "unit": "deg" if angle else "relative"}
        goal[key] = {"met": bound <= limit, "error_bound": bound,
                     "levels": _levels_check(per_level, key, totals[key], angle, limit)}
    holding = [k for k in sorted(per_level)
               if all(goal[key]["levels"][f"k{k}"]["holds"]
                      for key in ("thrust_30deg_N", "force_magnitude_N", "force_direction_deg"))]
    goal["cheapest_level"] = f"k{holding[0]}" if holding else None
    return {"schema": SCHEMA, "series": "sculling", "ratio": r, "safety_factor": SAFETY_FACTOR,
            "order_range": list(ORDER_RANGE),
            "per_level": {f"k{k}": q for k, q in sorted(per_level.items())},
            "segments": segments, "totals": totals, "coarse_triplet": coarse,
            "shipped": shipped_block, "goal": goal,
            "costs": {f"k{k}": c for k, c in sorted(costs.items())}}


def periodicity(quantities: dict) -> dict:
    """Return how much the last cycle differs from the one before, per total: relative [-], angles [deg].

    quantities : :func:`sculling_quantities` of one case of 3 or more cycles.
    """
    cycles = quantities["per_cycle"]
    if len(cycles) < 3:
        raise InputError(f"periodicity: {len(cycles)} cycles; comparing cycle 2 with cycle 3 needs 3")
    return {key: abs(value) for key, value in difference(cycles[-2], cycles[-1]).items()}


def difference(reference: dict, other: dict) -> dict:
    """Return ``other`` less ``reference`` per total of :data:`TOTALS`: relative to the reference [-], angles in deg."""
    return {key: (other[key] - reference[key]) if key in ANGLES else (other[key] - reference[key]) / abs(reference[key])
            for key in TOTALS}


def setting_effect(reference: dict, variant: dict, cycle: int = 2) -> dict:
    """Return what a change of a run's settings (time step, ramp) moves, on one cycle of both runs.

    reference, variant : :func:`sculling_quantities` of two runs of the same arm, motion and level
        that differ in one setting; cycle : the (1-based) cycle compared, which both runs have
        (the second: the first starts from still water, two cycles suffice).
    Returns :func:`difference` of the variant's cycle against the reference's: relative [-], angles [deg].
    """
    for name, q in (("reference", reference), ("variant", variant)):
        if not 1 <= cycle <= len(q["per_cycle"]):
            raise InputError(f"cycle: {cycle}; the {name} run has {len(q['per_cycle'])} cycles")
    return difference(reference["per_cycle"][cycle - 1], variant["per_cycle"][cycle - 1])


def is_sculling_case(path) -> bool:
    """Return whether the case folder's manifest records a sculling motion."""
    motion = read_case_manifest(Path(path) / MANIFEST).get("motion")
    return isinstance(motion, dict) and motion.get("kind") == "sculling"


def _signature(manifest: dict) -> str:
    # what must not differ between the levels of one series: the arm, the motion, the layers, the solver
    keep = {key: manifest.get(key) for key in ("configuration", "motion", "geometry", "max_courant")}
    keep["layers"] = {key: value for key, value in (manifest.get("layers") or {}).items() if key != "per_segment"}
    return json.dumps(keep, sort_keys=True)


def analyse_series(paths, shipped: int, target: float = TARGET, angle_target: float = ANGLE_TARGET_DEG) -> dict:
    """Return :func:`series_report` of sculling case folders ``paths`` that differ only in level."""
    paths = [Path(p) for p in paths]
    manifests = {path: read_case_manifest(path / MANIFEST) for path in paths}
    if len({_signature(m) for m in manifests.values()}) > 1:
        raise InputError("convergence: the sculling cases differ in more than their level (arm, motion, layers or "
                         f"maxCo): {', '.join(map(str, paths))}; expected one series")
    names = {}
    for path, manifest in manifests.items():
        k = resolution_mesh(manifest["resolution"]).k
        if k in names:
            raise InputError(f"{path}: a second case at level k{k} ({names[k]}); expected one per level")
        names[k] = path
    per_level, costs = {}, {}
    for k, path in names.items():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UnmappedZoneWarning)  # the base cap: no segment by design
            per_level[k] = sculling_quantities(ingest([path]))
        costs[k] = run_cost(read_run_summary(path))
    report = series_report(per_level, costs, shipped, target, angle_target)
    report["cases"] = {f"k{k}": names[k].name for k in sorted(names)}
    report["case_folders"] = [str(p) for p in paths]
    return report
