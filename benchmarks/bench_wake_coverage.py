"""Coverage of the wake fit's 95 % intervals over 40 seeds (issue 20, item 2; dragfit.laws.coverage).

Synthetic sculling runs (A = 20 deg, 1 rad/s, 3 cycles, steps of 0.2 ms in the power stroke and
0.56 ms in the recovery, as the bundled CFD) of a known wake model, alpha and kappa those fitted on
cfd_data/sculling-A20, with AR(1) noise in time at two levels: 0.3 and 0.6 of each stroke's RMS
force (the bundled fits' weighted residuals are 0.15-0.9), correlation time 20 ms (their
residuals': 10-40 ms on segments 3-10). Segments 2, 5 and 9 (base, middle, tip). Target: 90 % of
the nominal 95 % intervals covering. Measured: 0.89 (alpha) and 0.87-0.88 (kappa) at both levels,
so the target is not quite met; the shortfall is the fit's nonlinearity in log kappa, whose
sampling distribution is skewed (and biased low) where kappa is poorly determined (segments 2, 5).
"""

from __future__ import annotations

import time

import numpy as np

from dragfit.laws.coverage import coverage_study

SEEDS = 40
#: The A = 20 deg fit's parameters (dragfit.laws.wake.fit_wake on cfd_data/sculling-A20, bundled table).
ALPHA = np.array([0.377, 0.266, 0.171, 0.215, 0.158, 0.286, 0.308, 0.38, 0.389, 0.413])
KAPPA = np.array([0.153, 0.221, 0.391, 0.297, 0.311, 0.24, 0.254, 0.118, 0.11, 0.062])


def main() -> dict:
    from dragfit.coefficients import load_table

    table = load_table("bundled")
    out = {"seeds": SEEDS, "segments": [2, 5, 9], "target_covered_fraction": 0.90}
    for noise in (0.3, 0.6):
        start = time.perf_counter()
        result = coverage_study(range(SEEDS), lambda_N=table.lambda_N, alpha=ALPHA, kappa=KAPPA,
                                added_mass_N=table.added_mass_N, segments=[2, 5, 9], noise=noise, correlation_s=0.02)
        result.pop("per_seed")
        out[f"noise_{noise:g}"] = {"covered_fraction": result["covered_fraction"],
                                   "met": min(result["covered_fraction"].values()) >= out["target_covered_fraction"],
                                   "median_relative_half_width": result["median_relative_half_width"],
                                   "seconds": time.perf_counter() - start}
    return out
