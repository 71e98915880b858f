"""The swimming prediction with its uncertainty: V/L of a gait under the coefficient intervals.

Each draw takes every lambda_N,i and lambda_T,i from a normal distribution with the table's value
as mean and its standard uncertainty (the interval's half-width over z) as spread, independently
per coefficient (the budget does not record correlations between segments; a common mesh error
moving all segments together would partly cancel in V, which depends mostly on the ratio of
thrust to drag), floored at a thousandth of the value (lambda > 0), into every term that holds
them (law (1), a memory's steady lambda_N); a memory's alpha, kappa stay at their fit: their
uncertainty is the model-form band (refits on other runs, docs/force-model-protocol.md section 4),
which the residuals' bootstrap intervals do not measure; the interval is the central percentiles
of V/L over the draws.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.stats import norm

from dragfit.coefficients import table_models
from dragfit.laws import MemoryLaw, QuadraticDrag, TangentialLaw
from dragfit.sim.forces import on_swimmer
from dragfit.sim.model import SwimmerParameters
from dragfit.sim.swim import steady_state_batch

def _draw(values, ci, z, rng, floor=None):
    u = (ci[:, 1] - ci[:, 0]) / (2.0 * z)
    out = values + u * rng.standard_normal(values.size)
    return out if floor is None else np.maximum(out, floor)


def _drawn_model(model, lam_N, lam_T):
    """Return ``model`` with the coefficients of one draw in every term that holds them."""
    laws = []
    for law in model.laws:
        if isinstance(law, QuadraticDrag):
            law = QuadraticDrag(lam_N, lam_T)
        elif isinstance(law, MemoryLaw):
            law = dataclasses.replace(law, lambda_N=lam_N)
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
    law : the model (``law1``, or one the table carries, e.g. ``inflow``).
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
    samples = []
    for _ in range(int(draws)):
        lam_N = _draw(table.lambda_N, ci_N, z, rng, 1e-3 * table.lambda_N)
        lam_T = _draw(table.lambda_T, ci_T, z, rng, 1e-3 * table.lambda_T)
        fluid = on_swimmer(params, _drawn_model(model, lam_N, lam_T), table)
        samples.append(float(steady_state_batch([gait], params, fluid=fluid)["V_over_L"][0]))
    alpha = (1.0 - confidence) / 2.0
    return {"V_over_L": value, "ci": np.quantile(samples, [alpha, 1.0 - alpha]).tolist(), "draws": int(draws),
            "confidence": confidence, "law": law, "method": __doc__.split("\n\n")[1].replace("\n", " ")}
