"""Mesh convergence of the identified coefficients: observed order, Richardson, GCI, cost.

A series is a set of OpenFOAM cases of one arm on the mesh ladder of
:mod:`dragfit.cfd.openfoam_case` (level k has every cell size h_k = h_0 2^(-k/3), so neighbouring
levels have the constant refinement ratio r = 2^(1/3)). Every level is identified with the
identification's own estimators (:func:`dragfit.identify.identify` on the cases of that level:
lambda_N of the straight arm, its coupling kappa, lambda_T of the fully bent arm after the
coupling subtraction, and r), so the series measures the discretisation error of exactly the
numbers that go into the table. The arm totals are the time means after the transient window of
the summed normal and tangential forces and of the drag torque about the rotation axis.

Per quantity, from the three finest levels (fine 1, medium 2, coarse 3), the procedure of
Celik et al. (2008), "Procedure for estimation and reporting of uncertainty due to
discretization in CFD applications", J. Fluids Eng. 130, 078001, for a constant ratio r:

    e21 = phi2 - phi1,  e32 = phi3 - phi2,  s = sgn(e32 / e21)
    p = |ln |e32 / e21|| / ln r                                     (observed order)
    phi_ext = (r^p phi1 - phi2) / (r^p - 1)                          (Richardson extrapolation)
    GCI_fine = Fs |e21 / phi1| / (r^p - 1),  Fs = 1.25               (Roache's safety factor)

and its caveats, applied as stated: ``s < 0`` is oscillatory convergence, for which Celik's
order is not meaningful; ``|e32| < |e21|`` (the differences grow) is divergence. For those, and
for monotone series whose observed order lies outside [0.5, 4] (far from the schemes' formal
order 2, so the series is not in the asymptotic range), no Richardson value is used: the error
estimate is the range of the three finest levels over the finest value, times Fs (a band, not
an extrapolation; Roache, Verification and Validation in Computational Science and
Engineering, 1998, ch. 5), and the report says so. Where p is accepted, the GCI uses
min(p, 2): an observed order above the formal one would shrink the interval on luck alone
(Eca & Hoekstra 2014, J. Comput. Phys. 262, 104-130, limit p likewise).
"""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import numpy as np

from dragfit.cfd import UnmappedZoneWarning, ingest
from dragfit.cfd.case_manifest import (COLLECTED_SUMMARY, MANIFEST, RUN_SUMMARY, load_run_summary,
                                       read_case_manifest)
from dragfit.cfd.openfoam_case import resolution_mesh
from dragfit.errors import InputError, ParameterError
from dragfit.identify.kinematics import case_kinematics
from dragfit.identify.normal import after_window
from dragfit.identify.pipeline import DEFAULT_WINDOW, identify

#: Cell-size ratio between neighbouring ladder levels (h_k = h_0 2^(-k/3)). [-]
RATIO = 2.0 ** (1.0 / 3.0)

#: Roache's safety factor for a study of three or more grids. [-]
SAFETY_FACTOR = 1.25

#: Observed orders accepted for Richardson extrapolation; outside, the band is used. [-]
ORDER_RANGE = (0.5, 4.0)

#: Level-to-level differences below this fraction of the value count as none (rounding). [-]
CONVERGED = 1e-12

#: Formal order of the schemes (backward in time, linearUpwind / linear in space). [-]
FORMAL_ORDER = 2.0


def celik(phi1, phi2, phi3, r: float = RATIO) -> dict:
    """Return the grid-convergence estimates of one quantity from its fine, medium, coarse values.

    phi1, phi2, phi3 : float
        The quantity on the fine, medium and coarse level (any unit).
    r : float
        Constant refinement ratio h_coarse / h_fine between neighbours. [-]

    Returns ``{"kind", "observed_order", "extrapolated", "gci_fine", "reference", "error_band"}``:
    ``kind`` is ``monotone``, ``oscillatory``, ``diverging`` or ``converged`` (differences at the
    rounding level, :data:`CONVERGED`);
    ``reference`` is the value the error of another level is measured against (Richardson where
    it is accepted, else the finest value) and ``gci_fine`` the relative uncertainty of the fine
    value (the GCI, or the Fs-scaled band of the three levels where Richardson is not accepted).
    """
    phi1, phi2, phi3 = float(phi1), float(phi2), float(phi3)
    e21, e32 = phi2 - phi1, phi3 - phi2
    if phi1 == 0.0:
        raise InputError("convergence: the finest level's value is 0; a relative error is undefined")
    band = SAFETY_FACTOR * (max(phi1, phi2, phi3) - min(phi1, phi2, phi3)) / abs(phi1)
    out = {"kind": None, "observed_order": None, "extrapolated": None, "gci_fine": band,
           "reference": phi1, "error_band": band}
    if max(abs(e21), abs(e32)) <= CONVERGED * abs(phi1):  # differences at rounding level
        return out | {"kind": "converged"}
    if e21 == 0.0:
        return out | {"kind": "oscillatory"}
    if e32 == 0.0:
        return out | {"kind": "diverging"}
    p = abs(math.log(abs(e32 / e21))) / math.log(r)
    out["observed_order"] = p
    if e32 / e21 < 0:
        return out | {"kind": "oscillatory"}
    if abs(e32) < abs(e21):
        return out | {"kind": "diverging"}
    out["kind"] = "monotone"
    if not ORDER_RANGE[0] <= p <= ORDER_RANGE[1]:
        return out
    p_used = min(p, FORMAL_ORDER)
    extrapolated = (r ** p * phi1 - phi2) / (r ** p - 1.0)
    gci = SAFETY_FACTOR * abs(e21 / phi1) / (r ** p_used - 1.0)
    return out | {"extrapolated": extrapolated, "reference": extrapolated, "gci_fine": gci}


def relative_error(value: float, reference: float) -> float:
    """Return |value - reference| / |reference|: a level's discretisation error. [-]"""
    return abs(value - reference) / abs(reference)


def arm_totals(ds, window: float = DEFAULT_WINDOW) -> dict:
    """Return the arm's summed forces and torque, time means after ``window``. [N, N m]

    ``F_N_N`` and ``F_T_N`` are the means of sum_i F_N,i and sum_i F_T,i (segment frames, base cap
    excluded), ``torque_N_m`` the mean drag torque sum_i (r_i x F_i) . e_z about the rotation axis,
    with r_i the segment centres and F_i = F_N,i n_i + F_T,i t_i in the arm frame.
    """
    kin = after_window(case_kinematics(ds), window)
    F_N, F_T = kin["F_N"].values, kin["F_T"].values  # (time, segment) [N]
    rx, ry = kin["centre_x"].values, kin["centre_y"].values
    Fx = F_N * kin["normal_x"].values + F_T * kin["tangent_x"].values
    Fy = F_N * kin["normal_y"].values + F_T * kin["tangent_y"].values
    return {"F_N_N": float(F_N.sum(axis=1).mean()), "F_T_N": float(F_T.sum(axis=1).mean()),
            "torque_N_m": float((rx * Fy - ry * Fx).sum(axis=1).mean())}


def level_quantities(straight, bent=None, window: float = DEFAULT_WINDOW, **identify_options) -> dict:
    """Return the identified quantities of one level from its straight case and, optionally, a bent one.

    straight, bent : xarray.Dataset
        Forces datasets (docs/data-model.md section 3) of the straight and the fully bent arm on
        the same mesh level; identified together, as the table is.

    Returns per segment ``lambda_N`` (the straight case's, [kg/m]), ``kappa_norm`` (its coupling,
    [kg/m]) and, with ``bent``, ``lambda_T`` (the bent case's, None where it has no tangential
    data, [kg/m]) and ``tangential_ratio`` r [-]; and the totals of :func:`arm_totals` per case.
    """
    cases = [straight] + ([bent] if bent is not None else [])
    ident = identify(cases, transient_window=window, **identify_options)
    s = ident.cases[0]
    n = s.lambda_N_mean.size
    out = {"lambda_N": s.lambda_N_mean.tolist(), "kappa_norm": s.kappa_norm.mean("time").values.tolist(),
           "straight": arm_totals(straight, window)}
    if bent is not None:
        b = ident.cases[1]
        lam_T = [None] * n  # JSON has no NaN: None where the bent case has no tangential data
        if b.lambda_T_mean is not None:
            for seg, value in zip(b.tangential_segments, b.lambda_T_mean):
                lam_T[int(seg) - 1] = float(value)
        out.update({"lambda_T": lam_T, "bent_lambda_N": b.lambda_N_mean.tolist(),
                    "tangential_ratio": float(ident.ratio), "bent": arm_totals(bent, window)})
    return out


def series_estimates(values: dict, r: float = RATIO) -> dict | None:
    """Return :func:`celik` of one quantity over a series ``{k: value}``, from its three finest levels."""
    ks = sorted(k for k, v in values.items() if v is not None and math.isfinite(v))
    if len(ks) < 3:
        return None
    fine, medium, coarse = (values[k] for k in ks[-1:-4:-1])
    return celik(fine, medium, coarse, r) | {"from_levels": [f"k{k}" for k in ks[-3:]]}


def level_to_reach(error: float, k: int, order: float, target: float) -> float:
    """Return the ladder index where an error ``error`` [-] at level ``k``, falling as h^order, is ``target``."""
    if error <= target:
        return float(k)
    return k + 3.0 * math.log2((error / target) ** (1.0 / order))


def cost_fit(levels: dict, key: str) -> tuple[float, float]:
    """Return (a, b) of log(value) = a + b k fitted over the levels' ``key`` (cells, steps, cpu_s)."""
    ks = np.array(sorted(levels), dtype=float)
    y = np.log([levels[int(k)][key] for k in ks])
    if ks.size < 2:
        raise InputError(f"cost fit: need two levels with {key!r}, got {ks.size}")
    b, a = np.polyfit(ks, y, 1)
    return float(a), float(b)


def extrapolated_cost(levels: dict, k: float) -> dict:
    """Return cells, steps and core-hours at ladder index ``k``, from log-linear fits over the levels."""
    out = {}
    for key, name in (("cells", "cells"), ("steps", "steps"), ("cpu_s", "core_hours")):
        a, b = cost_fit(levels, key)
        value = math.exp(a + b * k)
        out[name] = value / 3600.0 if key == "cpu_s" else value
    return out


def _per_segment(per_level: dict, key: str, r: float) -> list:
    n = len(next(iter(per_level.values()))["lambda_N"])
    out = []
    for i in range(n):
        values = {k: q[key][i] for k, q in per_level.items() if key in q and q[key][i] is not None}
        out.append(series_estimates(values, r))
    return out


def _total(per_level: dict, arm: str, key: str, r: float) -> dict | None:
    return series_estimates({k: q[arm][key] for k, q in per_level.items() if arm in q}, r)


def _shipped_error(per_level: dict, estimate: dict | None, value_of, shipped: int):
    """Return (error, error bound, reference kind) of the shipped level's value of one quantity. [-]

    ``error`` is the relative difference from the estimate's reference; the bound is that error
    against a Richardson value, and the difference plus the finest level's own band where the
    reference is only the finest level (whose error is not zero, merely unknown).
    """
    if estimate is None or shipped not in per_level:
        return None, None, None
    value = value_of(per_level[shipped])
    if value is None or not np.isfinite(value):
        return None, None, None
    kind = "richardson" if estimate["extrapolated"] is not None else "finest"
    error = relative_error(value, estimate["reference"])
    return error, (error if kind == "richardson" else error + estimate["gci_fine"]), kind


def series_report(per_level: dict, costs: dict, shipped: int, target: float = 0.05, r: float = RATIO) -> dict:
    """Return the convergence report of a series: per-segment and total estimates, the shipped error, the goal.

    per_level : {k: dict}
        :func:`level_quantities` of each ladder level k (int).
    costs : {k: dict}
        Per level the measured cost of its runs: ``cells``, ``steps``, ``cpu_s`` [s] (of the
        straight case, the one every level has), for the cost of the level a target needs.
    shipped : int
        The ladder index of the level the bundled cases use.
    target : float
        The discretisation error the shipped level should stay within. [-]

    ``shipped`` holds per quantity the bound on the shipped level's relative error: against the
    Richardson value where :func:`celik` accepts it, else the difference from the finest level
    plus that level's own band (so the finest level itself gets its band, not zero); ``goal`` says per
    arm-total component whether ``target`` is met (judged on the error bound: against Richardson the
    error itself, against the finest level the difference plus the finest level's own band) and,
    if not, the ladder index that would reach
    it (the error falling as h^p with the observed order, or the formal order 2 where none was
    accepted) and its cost from log-linear fits of the measured levels.
    """
    segments = {key: _per_segment(per_level, key, r) for key in ("lambda_N", "kappa_norm", "lambda_T")}
    totals = {f"{arm}_{key}": _total(per_level, arm, key, r)
              for arm in ("straight", "bent") for key in ("F_N_N", "F_T_N", "torque_N_m")}
    totals["tangential_ratio"] = series_estimates(
        {k: q.get("tangential_ratio") for k, q in per_level.items()}, r)
    n = len(segments["lambda_N"])
    shipped_block = {"level": f"k{shipped}", "reference": [], "lambda_N_rel_error": [], "lambda_T_rel_error": []}
    for i in range(n):
        _, e_N, ref = _shipped_error(per_level, segments["lambda_N"][i], lambda q: q["lambda_N"][i], shipped)
        _, e_T, _ = _shipped_error(per_level, segments["lambda_T"][i], lambda q: q.get("lambda_T", [None] * n)[i],
                                   shipped)
        shipped_block["reference"].append(ref)
        shipped_block["lambda_N_rel_error"].append(e_N)
        shipped_block["lambda_T_rel_error"].append(e_T)
    goal = {"target": target}
    for name, key, value_of in (("arm_F_N", "straight_F_N_N", lambda q: q["straight"]["F_N_N"]),
                                ("arm_F_T", "bent_F_T_N", lambda q: q.get("bent", {}).get("F_T_N")),
                                ("r", "tangential_ratio", lambda q: q.get("tangential_ratio"))):
        error, bound, ref = _shipped_error(per_level, totals[key], value_of, shipped)
        shipped_block[f"{name}_rel_error"] = bound
        shipped_block[f"{name}_reference"] = ref
        if error is None:
            goal[name] = None
            continue
        estimate = totals[key]
        order = estimate["observed_order"] if estimate["extrapolated"] is not None else FORMAL_ORDER
        k_needed = level_to_reach(bound, shipped, min(order, FORMAL_ORDER), target)
        goal[name] = {"shipped_error": error, "shipped_error_bound": bound, "reference": ref,
                      "met": bound <= target, "order_used": min(order, FORMAL_ORDER),
                      "level_needed": k_needed, "cost_at_level_needed": extrapolated_cost(costs, k_needed)
                      if len(costs) >= 2 else None}
    return {"schema": "dragfit.convergence/1", "ratio": r, "safety_factor": SAFETY_FACTOR,
            "order_range": list(ORDER_RANGE), "per_level": {f"k{k}": q for k, q in sorted(per_level.items())},
            "segments": segments, "totals": totals,
            "shipped": shipped_block, "goal": goal}


def read_run_summary(case: Path) -> dict:
    """Return the run summary of a case: run-summary.json as collected, or dragfit-run.json as run."""
    for name in (COLLECTED_SUMMARY, RUN_SUMMARY):  # collected into cfd_data/, or as run
        if (case / name).exists():
            return load_run_summary(case / name)
    raise InputError(f"{case}: no run-summary.json or dragfit-run.json; expected a case run by `dragfit cfd run`")


def run_cost(summary: dict) -> dict:
    """Return the cost record of one run: cells, layer coverage, steps, wall [s], CPU [s], CPU share, memory."""
    cpu = summary.get("cpu_s")
    wall = summary.get("wall_total_s")
    return {"cells": summary.get("cells"), "steps": summary.get("steps"), "wall_s": wall, "cpu_s": cpu,
            "cpu_share": round(cpu / wall, 3) if cpu and wall else None,
            "peak_rss_mb": summary.get("peak_rss_mb"),
            "layer_coverage": (summary.get("layers") or {}).get("arm_coverage")}


def read_series(paths) -> tuple[dict, dict]:
    """Return ``({k: {"straight": ds, "bent": ds}}, {k: {"straight": cost, "bent": cost}})`` of case folders.

    Each folder is a case written by ``dragfit cfd setup`` and run (its manifest gives the
    configuration and the ladder level); per level one straight case is required and one fully
    bent (concave) case is optional. All cases must share one layer setting.
    """
    data, costs, layers = {}, {}, {}
    for path in map(Path, paths):
        manifest = read_case_manifest(path / MANIFEST)
        role = {"straight": "straight", "concave": "bent"}.get(manifest["configuration"])
        if role is None:
            raise InputError(f"{path}: configuration {manifest['configuration']!r}; a convergence series takes "
                             "straight and concave cases")
        k = resolution_mesh(manifest["resolution"]).k
        if role in data.get(k, {}):
            raise InputError(f"{path}: a second {manifest['configuration']} case at level k{k}; expected one per level")
        layers[str(path)] = json.dumps({key: v for key, v in (manifest.get("layers") or {}).items()
                                        if key != "per_segment"}, sort_keys=True)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UnmappedZoneWarning)  # the base cap: no segment by design
            data.setdefault(k, {})[role] = ingest([path])
        costs.setdefault(k, {})[role] = run_cost(read_run_summary(path))
    if len(set(layers.values())) > 1:
        raise InputError(f"convergence: the cases differ in their prism layers ({sorted(set(layers.values()))}); "
                         "expected one series on one layer setting")
    missing = [f"k{k}" for k, v in data.items() if "straight" not in v]
    if missing:
        raise InputError(f"convergence: levels {', '.join(missing)} have no straight case; expected one per level")
    return data, costs


def analyse_series(paths, shipped: int, target: float = 0.05, window: float = DEFAULT_WINDOW) -> dict:
    """Return :func:`series_report` of the case folders ``paths`` (see :func:`read_series`)."""
    data, costs = read_series(paths)
    if shipped not in data:
        raise ParameterError("shipped", f" k{shipped}: no case of the series is at that level; levels: "
                             f"{', '.join(f'k{k}' for k in sorted(data))}")
    # the least-squares cross-check's bootstrap does not enter these quantities: its minimum size will do
    per_level = {k: level_quantities(v["straight"], v.get("bent"), window, n_boot=10) for k, v in data.items()}
    straight_costs = {k: v["straight"] for k, v in costs.items()
                      if all(v["straight"].get(key) for key in ("cells", "steps", "cpu_s"))}
    report = series_report(per_level, straight_costs, shipped, target)
    report["costs"] = {f"k{k}": v for k, v in sorted(costs.items())}
    report["cases"] = {f"k{k}": {role: str(ds.attrs.get("case")) for role, ds in v.items()} for k, v in sorted(data.items())}
    report["case_folders"] = [str(p) for p in paths]
    report["window_s"] = window
    return report
