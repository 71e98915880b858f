"""The swimming prediction with its uncertainty: V/L of a gait under the coefficient intervals.

Each draw takes every lambda_N,i and lambda_T,i from a normal distribution with the table's value
as mean and its standard uncertainty (the interval's half-width over z) as spread, independently
per coefficient (the budget does not record correlations between segments; a common mesh error
moving all segments together would partly cancel in V, which depends mostly on the ratio of
thrust to drag), floored at a thousandth of the value (lambda > 0); under the wake model also
every alpha_i and log kappa_i from its fit's intervals the same way (alpha kept below 0.95);
the interval is the central percentiles of V/L over the draws.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.stats import norm

from dragfit.coefficients import table_models
from dragfit.laws import QuadraticDrag, TangentialLaw, WakeDrag
from dragfit.sim.forces import on_swimmer
from dragfit.sim.model import SwimmerParameters
from dragfit.sim.swim import steady_state_batch

#: The largest alpha a draw may take (the law needs alpha < 1). [-]
ALPHA_MAX = 0.95


def _draw(values, ci, z, rng, floor=None):
    u = (ci[:, 1] - ci[:, 0]) / (2.0 * z)
    out = values + u * rng.standard_normal(values.size)
    return out if floor is None else np.maximum(out, floor)


def _drawn_model(model, lam_N, lam_T, wake_draw):
    """Return ``model`` with law (1)'s coefficients (and the wake's parameters) of one draw."""
    laws = []
    for law in model.laws:
        if isinstance(law, QuadraticDrag):
            law = QuadraticDrag(lam_N, lam_T)
        elif isinstance(law, WakeDrag):
            law = WakeDrag(lam_N, *wake_draw)
        elif isinstance(law, TangentialLaw):   # law (1)'s lambda_T with the coupling (TangentialLaw.from_table)
            law = dataclasses.replace(law, lambda_T=lam_T)
        laws.append(law)
    return dataclasses.replace(model, laws=tuple(laws))


def speed_interval(table, gait, *, law: str = "law1", draws: int = 200, confidence: float = 0.95, seed=0,
                   params=None) -> dict:
    """Return ``{"V_over_L", "ci", "draws", "confidence", "method", "law"}`` for ``gait`` with ``table``. [1/s]

    table : CoefficientTable
        With intervals (``table.ci``); a table without them gives ``ci`` None.
    gait : a gait of :mod:`dragfit.sim.gaits` (e.g. FIG9).
    law : the model (``law1``, or one the table carries, e.g. ``wake``, whose alpha and kappa
        intervals the table's ``laws.fits`` records).
    """
    params = params or SwimmerParameters()
    value = float(steady_state_batch([gait], params, table, law=law)["V_over_L"][0])
    ci_N, ci_T = table.ci("N"), table.ci("T")
    if not (np.isfinite(ci_N).all() and np.isfinite(ci_T).all()):
        return {"V_over_L": value, "ci": None, "draws": 0, "confidence": confidence,
                "method": "no coefficient intervals in the table"}
    z = float(norm.ppf(0.5 + confidence / 2.0))
    rng = np.random.default_rng(seed)
    model = table_models(table)[law]
    wake = model.law("wake")
    fit = {r["segment"]: r for r in ((table.laws.get("fits") or {}).get("wake") or {}).get("segments", [])} \
        if wake is not None else {}
    if wake is not None and len(fit) != wake.n:
        return {"V_over_L": value, "ci": None, "draws": 0, "confidence": confidence, "law": law,
                "method": "no intervals of the wake model's alpha, kappa in the table"}
    samples = []
    for _ in range(int(draws)):
        lam_N = _draw(table.lambda_N, ci_N, z, rng, 1e-3 * table.lambda_N)
        lam_T = _draw(table.lambda_T, ci_T, z, rng, 1e-3 * table.lambda_T)
        wake_draw = None
        if wake is not None:
            rows = [fit[i + 1] for i in range(wake.n)]
            alpha = _draw(wake.alpha, np.array([r["alpha_ci"] for r in rows]), z, rng)
            log_kappa = _draw(np.log(wake.kappa), np.log([r["kappa_ci"] for r in rows]), z, rng)
            wake_draw = (np.minimum(alpha, ALPHA_MAX), np.exp(log_kappa))
        fluid = on_swimmer(params, _drawn_model(model, lam_N, lam_T, wake_draw), table)
        samples.append(float(steady_state_batch([gait], params, fluid=fluid)["V_over_L"][0]))
    alpha = (1.0 - confidence) / 2.0
    return {"V_over_L": value, "ci": np.quantile(samples, [alpha, 1.0 - alpha]).tolist(), "draws": int(draws),
            "confidence": confidence, "law": law, "method": __doc__.split("\n\n")[1].replace("\n", " ")}
