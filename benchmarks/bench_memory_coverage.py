"""Coverage of the inflow fit's 95 % intervals over 40 seeds (docs/force-model-protocol.md section 4).

Synthetic sculling runs at A = 10 and 20 deg (1 rad/s, 3 cycles each, steps of 0.2 ms in the
power stroke and 0.56 ms in the recovery, as the training CFD runs) of a known inflow model, alpha
and kappa those fitted on cfd_data/sculling-A10 and -A20, with AR(1) noise in time at two levels,
0.3 and 0.6 of each stroke's RMS force (the training fits' weighted residuals are 0.2-0.8),
correlation time 20 ms (theirs: 10-40 ms on segments 3-10); segments 2, 5 and 9 (base, middle,
tip); the residual block bootstrap with 199 replicas (dragfit.laws.coverage). Target: the nominal
95 % covered within the Monte Carlo error of 120 intervals per parameter (binomial sd 2 %: at
least 0.91). The noise is the CFD's scatter about the model, not the model's own error, which no
interval from within the runs sees: the model-form band measures that.
"""

from __future__ import annotations

import time

import numpy as np

from dragfit.laws import Inflow
from dragfit.laws.coverage import coverage_study

SEEDS = 40
#: The inflow fit on the two training runs (dragfit.laws.memory_fit.fit_memory, the bundled table).
ALPHA = np.array([0.361, 0.257, 0.169, 0.186, 0.156, 0.256, 0.300, 0.360, 0.390, 0.408])
KAPPA = np.array([0.356, 0.278, 0.309, 0.339, 0.318, 0.415, 0.423, 0.312, 0.267, 0.155])
TARGET = 0.91


def main() -> dict:
    from dragfit.coefficients import load_table

    table = load_table("bundled")
    out = {"seeds": SEEDS, "segments": [2, 5, 9], "target_covered_fraction": TARGET}
    for noise in (0.3, 0.6):
        start = time.perf_counter()
        result = coverage_study(range(SEEDS), law=Inflow, lambda_N=table.lambda_N, alpha=ALPHA, kappa=KAPPA,
                                added_mass_N=table.added_mass_N, segments=[2, 5, 9], noise=noise, correlation_s=0.02)
        result.pop("per_seed")
        out[f"noise_{noise:g}"] = {"covered_fraction": result["covered_fraction"],
                                   "met": min(result["covered_fraction"].values()) >= TARGET,
                                   "median_relative_half_width": result["median_relative_half_width"],
                                   "seconds": time.perf_counter() - start}
    return out
