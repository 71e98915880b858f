"""The convergence analysis of cfd_data/convergence: Richardson on an analytic series, and the bundled result."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parents[2] / "cfd_data" / "convergence"
spec = importlib.util.spec_from_file_location("analyse", HERE / "analyse.py")
analyse = importlib.util.module_from_spec(spec)
spec.loader.exec_module(analyse)


def test_richardson_recovers_an_analytic_series():
    # f(h) = f0 + C h^p on h = 1, r, r^2 (r = 2^(1/3)): the observed order and the extrapolated value
    # are exact for such a series, so round-off (1e-9) is the only tolerance
    r, f0 = analyse.RATIO, np.array([0.2, 0.05, 0.6])
    p_true, c = np.array([2.0, 1.0, 1.5]), np.array([0.03, -0.01, 0.2])
    f1, f2, f3 = (f0 + c * h ** p_true for h in (1.0, r, r * r))
    p, f_exact, gci, kind = analyse.observed_order(f1, f2, f3)
    np.testing.assert_allclose(p, p_true, rtol=1e-9)
    np.testing.assert_allclose(f_exact, f0, rtol=1e-9)
    np.testing.assert_allclose(gci, 1.25 * np.abs((f2 - f1) / f1) / (r ** p_true - 1), rtol=1e-9)
    assert kind.tolist() == ["monotone"] * 3


def test_non_monotone_series_get_no_order():
    p, f_exact, _, kind = analyse.observed_order([1.0, 1.0], [1.1, 1.2], [1.0, 1.25])
    assert kind.tolist() == ["oscillatory", "diverging"]
    assert np.isnan(p).all() and np.isnan(f_exact).all()


@pytest.mark.filterwarnings("ignore::dragfit.cfd.UnmappedZoneWarning")  # the base cap, no segment by design
def test_bundled_convergence_result_matches_its_data():
    # convergence.json is what analyse.py computes from the bundled force files
    stored = json.loads((HERE / "convergence.json").read_text())
    assert len(stored["levels"]) >= 3
    assert stored["ratio"] == pytest.approx(2 ** (1 / 3), rel=1e-12)
    levels = analyse.levels()
    assert [f"k{k}" for k in levels] == list(stored["levels"])
    for key, case in zip(stored["levels"], levels.values()):
        lam, _, summary = analyse.lambda_n(case)
        assert summary["cells"] == stored["levels"][key]["cells"]
        assert analyse.arm_torque(lam, case) == pytest.approx(stored["levels"][key]["arm_torque_N_m"], rel=1e-12)
