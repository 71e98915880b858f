"""The swimming prediction with its uncertainty: V/L of a gait under the coefficient intervals.

Each draw takes every lambda_N,i and lambda_T,i from a normal distribution with the table's value
as mean and its standard uncertainty (the interval's half-width over z) as spread, independently
per coefficient (the budget does not record correlations between segments; a common mesh error
moving all segments together would partly cancel in V, which depends mostly on the ratio of
thrust to drag), floored at a thousandth of the value (lambda > 0); the interval is the central
percentiles of V/L over the draws.
"""

from __future__ import annotations

import numpy as np
from scipy.stats import norm

from dragfit.sim.forces import drag_from_coefficients
from dragfit.sim.model import SwimmerParameters
from dragfit.sim.swim import steady_state_batch


def speed_interval(table, gait, *, draws: int = 200, confidence: float = 0.95, seed=0, params=None) -> dict:
    """Return ``{"V_over_L", "ci", "draws", "confidence", "method"}`` for ``gait`` with ``table``. [1/s]

    table : CoefficientTable
        With intervals (``table.ci``); a table without them gives ``ci`` None.
    gait : a gait of :mod:`dragfit.sim.gaits` (e.g. FIG9).
    """
    params = params or SwimmerParameters()
    value = float(steady_state_batch([gait], params, table, law="law1")["V_over_L"][0])
    ci_N, ci_T = table.ci("N"), table.ci("T")
    if not (np.isfinite(ci_N).all() and np.isfinite(ci_T).all()):
        return {"V_over_L": value, "ci": None, "draws": 0, "confidence": confidence,
                "method": "no coefficient intervals in the table"}
    z = float(norm.ppf(0.5 + confidence / 2.0))
    rng = np.random.default_rng(seed)
    samples = []
    for _ in range(int(draws)):
        lam = []
        for centre, ci in ((table.lambda_N, ci_N), (table.lambda_T, ci_T)):
            u = (ci[:, 1] - ci[:, 0]) / (2.0 * z)
            lam.append(np.maximum(centre + u * rng.standard_normal(centre.size), 1e-3 * centre))
        fluid = drag_from_coefficients(params, lam[1], lam[0], table.body_lambda_T, table.body_lambda_N)
        samples.append(float(steady_state_batch([gait], params, fluid=fluid)["V_over_L"][0]))
    alpha = (1.0 - confidence) / 2.0
    return {"V_over_L": value, "ci": np.quantile(samples, [alpha, 1.0 - alpha]).tolist(), "draws": int(draws),
            "confidence": confidence, "method": __doc__.split("\n\n")[1].replace("\n", " ")}
