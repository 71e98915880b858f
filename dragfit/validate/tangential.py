"""The tangential law held out: does it predict F_T of an arm its fit has not seen? (issue 20, item 4)

Each impulsive case is held out in turn, as :mod:`dragfit.validate.loo` does: the table is
identified from the other cases, and each candidate law for F_T is fitted on those same cases
only (docs/held-out.md section 7), then predicts the held-out case's tangential force. Skill =
1 - MSE / MSE_strip of F_T over the samples after the transient window, against the
strip-theory table (which uses no CFD; its F_T is law (1)'s with lambda_T = lambda_N / 3.2).

Candidates, each with the straight arm's coupling kappa~_c c v_N^2 (Section IV-A) added to the
prediction (the paper's identification subtracts it before forming lambda_T, law (1) then leaves
it out):

- ``law1``: law (1) as the table has it, no coupling (the reference);
- ``law1_coupling``: law (1)'s lambda_T, plus the coupling;
- ``blasius_coupling``: -lambda~_T,1.5 c sgn(v_T) |v_T|^1.5, lambda~ refitted on the same
  segments (a laminar skin friction's speed law);
- ``fitted_n_coupling``: the fitted exponent n_T of one bent arm at two rates in the training set
  (the convex arm's tip; law (1)'s 2 where not fitted), lambda~ refitted; not defined without it.

Segments without tangential data keep law (1)'s extrapolated lambda~_T = lambda~_N / r, moved to
exponent n at the median tangential speed of the bent training cases there, or over all their
segments where that one never moves tangentially (lambda~_n = lambda~_2 v_ref^(2 - n), the same
force at v_ref).
"""

from __future__ import annotations

import numpy as np

from dragfit.errors import FitError, InputError
from dragfit.identify import case_kinematics
from dragfit.laws import FluidModel, QuadraticDrag, TangentialLaw
from dragfit.laws.base import after_window
from dragfit.laws.power import fit_exponent
from dragfit.validate import metrics
from dragfit.validate.loo import _train

CANDIDATES = ("law1", "law1_coupling", "blasius_coupling", "fitted_n_coupling")
#: A laminar boundary layer's friction speed law (Blasius): F ~ v^1.5. [-]
BLASIUS = 1.5


def _reference_speed(kins) -> np.ndarray:
    """Return the median |v_T| [m/s] per segment over the bent training cases where it is not zero
    (a segment that never moves tangentially there: the median over all segments)."""
    speeds = np.abs(np.array([k["v_T"].values for k in kins]))         # (case, segment), constant rates
    overall = float(np.median(speeds[speeds > 0])) if np.any(speeds > 0) else 1.0
    return np.array([np.median(column[column > 0]) if np.any(column > 0) else overall for column in speeds.T])


def candidate_laws(table, kins, window: float) -> dict:
    """Return ``{name: TangentialLaw on normalised coefficients}`` fitted on the training cases ``kins``."""
    method = table.method
    kappa = np.asarray(method.get("coupling_kappa_norm_kg_m") or np.zeros(table.n_segments), dtype=float)
    segments = {c["case"]: c["tangential_segments"] for c in method.get("cases", [])}
    lam2 = np.asarray(table.segments["lambda_T_norm"], dtype=float)
    v_ref = _reference_speed([k for k in kins if k.attrs["bend_angle_rad"] != 0.0] or kins)
    out = {"law1": TangentialLaw(lam2, np.full(lam2.size, 2.0), np.zeros(lam2.size)),
           "law1_coupling": TangentialLaw(lam2, np.full(lam2.size, 2.0), kappa)}
    exponents = {"blasius_coupling": np.full(lam2.size, BLASIUS)}
    shapes = {}
    for kin in kins:
        if kin.attrs["bend_angle_rad"] != 0.0:
            shapes.setdefault(kin.attrs["configuration"], []).append(kin)
    pairs = [group for group in shapes.values() if len({float(k.attrs["omega_rad_s"]) for k in group}) > 1]
    if pairs:  # the exponent of one bent arm at two or more rates (the convex arm at 1 and 2 rad/s)
        try:
            n = fit_exponent(pairs[0], "T", window=window).n
            exponents["fitted_n_coupling"] = np.where(np.isfinite(n), n, 2.0)
        except FitError:
            pass  # no segment's speeds span a range: not defined for this training set
    for name, n in exponents.items():
        out[name] = TangentialLaw.fit(kins, n, kappa, segments, lam2 * v_ref ** (2.0 - n), window=window)
    return out


def tangential_loo(datasets, window: float, baseline, n_boot: int = 50) -> list[dict]:
    """Return per held-out case the F_T skill against strip theory of every candidate (None where undefined).

    datasets : forces datasets of impulsive cases of one arm (two or more); baseline : the strip table.
    """
    datasets = list(datasets)
    if len(datasets) < 2:
        raise InputError("tangential law held out: expected two or more impulsive cases")
    kins = [case_kinematics(ds) for ds in datasets]
    results = []
    for k, held in enumerate(kins):
        others = [d for j, d in enumerate(datasets) if j != k]
        table, fallback = _train(others, window, n_boot)
        laws = candidate_laws(table, [kin for j, kin in enumerate(kins) if j != k], window)
        part = after_window(held, window)
        observed = part["F_T"].values
        strip = FluidModel("strip", (QuadraticDrag(baseline.lambda_N, baseline.lambda_T),)).forces(part)[1]
        law1 = QuadraticDrag(table.lambda_N, table.lambda_T)
        skill = {}
        for name in CANDIDATES:
            if name not in laws:
                skill[name] = None
                continue
            predicted = FluidModel(name, (law1, laws[name].on_arm(part["c"].values))).forces(part)[1]
            skill[name] = float(metrics.skill(predicted, strip, observed))
        results.append({"case": held.attrs["case"], "configuration": held.attrs["configuration"],
                        "bent": bool(held.attrs["bend_angle_rad"] != 0.0), "fallback": fallback,
                        "skill_F_T": skill, "exponents": {n: laws[n].n_T.tolist() for n in laws}})
    return results
