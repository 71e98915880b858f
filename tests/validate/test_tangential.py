"""The tangential law held out (issue 20, item 4): the candidate that is the data's own law is found.

Synthetic impulsive cases of the paper's four (straight, concave, convex at 1 and 2 rad/s) from a
known table whose tangential force carries the straight arm's coupling kappa v_N^2 (Section IV-A),
noise-free: held out, law (1) + coupling predicts F_T exactly (skill 1 to round-off) on the bent
arms, law (1) without the coupling does not; the straight arm held out loses its coupling (the
fallback) and every candidate ties with strip theory there (both predict F_T = 0).
"""

import numpy as np
import pytest

from dragfit.coefficients import strip_theory_table
from dragfit.identify import synthetic_case
from dragfit.validate.tangential import tangential_loo


@pytest.fixture(scope="module")
def paper_cases():
    strip = strip_theory_table()
    lam_N = strip.lambda_N * 1.3
    lam_T = lam_N / 2.5                              # a table with r = 2.5
    kappa = 0.08 * lam_N                             # the coupling: 8 % of the normal coefficient, every arm
    return [synthetic_case(lam_N, lam_T, cfg, omega, kappa=kappa, frame="rotating", case=f"{cfg}-{omega:g}")
            for cfg, omega in
            (("straight", 1.0), ("concave", 1.0), ("convex", 1.0), ("convex", 2.0))]


def test_the_coupled_law_predicts_the_bent_arms_and_law1_does_not(paper_cases):
    results = {e["case"]: e for e in tangential_loo(paper_cases, 0.2, strip_theory_table(), n_boot=10)}
    for case in ("concave-1", "convex-1", "convex-2"):
        skill = results[case]["skill_F_T"]
        assert skill["law1_coupling"] == pytest.approx(1.0, abs=1e-9), case
        assert skill["law1"] < 0.9 and skill["blasius_coupling"] < skill["law1_coupling"]
    straight = results["straight-1"]
    assert straight["fallback"] and all(abs(v) < 1e-12 for v in straight["skill_F_T"].values() if v is not None)
