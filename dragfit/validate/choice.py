"""The rule that picks a table's model (docs/force-model-protocol.md section 7), on the training runs only.

The candidate (``inflow``) becomes the table's ``best`` if all of

1. it is passive by construction on the fitted parameters: alpha >= 0 on every segment (a positive
   water mass) and the coupling's bound |kappa_c|^3 <= (27/4) lambda_T lambda'_N^2 (docs/model.md
   section 4: then the coupling's work never exceeds the dissipation it rides on);
2. on each impulsive case, the median over segments of F_N's NRMSE after the transient window is
   within :data:`IMPULSIVE_MARGIN` of law (1)'s;
3. over the two training directions (each training run predicted by the memories refitted on the
   other alone, the table's band refits), the mean of its three whole-force errors (the mean force
   vector, the two impulses) is below the fallback's (``law1+coupling+added_mass``);

else the fallback. :func:`choose` returns the table with that ``best`` and the evidence in its
``laws.choice``.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from dragfit.coefficients import table_models
from dragfit.identify.kinematics import case_kinematics
from dragfit.identify.wake import CANDIDATE, FALLBACK, band_tables
from dragfit.laws.formulas import ROW
from dragfit.laws.protocol import provenance
from dragfit.validate import metrics
from dragfit.validate.whole_force import prediction
from dragfit.validate.sculling import validate_sculling

#: The impulsive check's allowance on the median NRMSE of F_N over law (1)'s [-]: within the mesh
#: error of lambda_N at the bundled level (3.5-20 % per segment, docs/force-model-protocol.md section 7).
IMPULSIVE_MARGIN = 0.05
#: The whole-force errors criterion 3 averages.
WHOLE_FORCE = ("force_relative", "impulse_power_relative", "impulse_recovery_relative")


def passivity(model) -> dict:
    """Return criterion 1 on a model of a memory, the coupling and law (1): alpha >= 0 and the coupling's bound.

    ``margin``: min over segments of (27/4) lambda_T lambda'_N^2 / |kappa_c|^3 (inf without coupling; >= 1 passes).
    """
    rows = model.rows(np.ones(model.n), np.ones(model.n))
    lam_N, lam_T, kappa = rows[:, ROW.index("lambda_N")], rows[:, ROW.index("lambda_T")], rows[:, ROW.index("kappa_c")]
    n_T = rows[:, ROW.index("n_T")]
    with np.errstate(divide="ignore"):
        margin = np.where(kappa != 0, 27.0 / 4.0 * lam_T * lam_N ** 2 / np.abs(kappa) ** 3, np.inf)
    alpha = np.asarray(model.memory_law.alpha, dtype=float) if model.memory else np.zeros(model.n)
    ok = bool(np.all(alpha >= 0) and np.all(margin >= 1.0) and np.all((n_T == 2.0) | (kappa == 0)))
    return {"alpha_min": float(alpha.min()), "margin": float(margin.min()), "passes": ok}


def impulsive_check(model, law1, datasets, window: float) -> list[dict]:
    """Return criterion 2 per impulsive case: the median over segments of F_N's NRMSE after ``window`` [s]."""
    out = []
    for ds in datasets:
        kin = case_kinematics(ds)
        later = kin["time"].values >= window
        observed = kin["F_N"].values[later]
        medians = {}
        for name, m in (("model", model), ("law1", law1)):
            F = m.forces(kin)[0][later]
            medians[name] = float(np.median([metrics.nrmse(F[:, i], observed[:, i]) for i in range(F.shape[1])]))
        out.append({"case": str(ds.attrs.get("case")), "median_nrmse_model": medians["model"],
                    "median_nrmse_law1": medians["law1"],
                    "passes": medians["model"] - medians["law1"] <= IMPULSIVE_MARGIN})
    return out


def directions_check(table, training) -> list[dict]:
    """Return criterion 3 per training direction: each run predicted by the band refit on the other alone."""
    refits = band_tables(table)
    out = []
    for train, predict in ((training[0], training[1]), (training[1], training[0])):
        name = str(train.attrs.get("case"))
        if name not in refits:
            continue
        p = prediction(validate_sculling(predict, refits[name]))
        means = {m: float(np.mean([p["models"][m]["errors"][k] for k in WHOLE_FORCE])) for m in (CANDIDATE, FALLBACK)}
        out.append({"direction": f"{name} -> {predict.attrs.get('case')}",
                    "errors": {m: {k: p["models"][m]["errors"][k] for k in WHOLE_FORCE} for m in (CANDIDATE, FALLBACK)},
                    "mean": means})
    return out


def choose(table, impulsive, training) -> "object":
    """Return ``table`` with its ``laws.best`` set by the protocol's rule and the evidence in ``laws.choice``.

    table : carrying the protocol's models and band refits (:func:`dragfit.identify.wake.carry_models`);
    impulsive : the impulsive forces datasets of the table; training : the two training sculling runs.
    """
    models = table_models(table)
    window = float(table.method.get("transient_window_s", 0.2))
    evidence = {"rule": "docs/force-model-protocol.md section 7", "protocol": provenance(), "candidate": CANDIDATE,
                "fallback": FALLBACK}
    if CANDIDATE in models and len(training) == 2:
        passive = passivity(models[CANDIDATE])
        cases = impulsive_check(models[CANDIDATE], models["law1"], impulsive, window)
        directions = directions_check(table, training)
        mean = {m: float(np.mean([d["mean"][m] for d in directions])) if directions else None
                for m in (CANDIDATE, FALLBACK)}
        criteria = {"passive": passive, "impulsive": cases, "directions": directions, "mean_whole_force_error": mean}
        ok = (passive["passes"] and bool(cases) and all(c["passes"] for c in cases) and len(directions) == 2
              and mean[CANDIDATE] < mean[FALLBACK])
        evidence.update(criteria=criteria, met=[bool(passive["passes"]), all(c["passes"] for c in cases) and bool(cases),
                                                len(directions) == 2 and mean[CANDIDATE] < mean[FALLBACK]])
    else:
        ok = False
        evidence["criteria"] = None
    evidence["best"] = CANDIDATE if ok else FALLBACK
    return dataclasses.replace(table, laws={**table.laws, "best": evidence["best"], "choice": evidence})
