"""The sculling CFD's band (dragfit.validate.cfd_band): read from a sculling series' analysis, carried to a ratio."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from dragfit.errors import InputError
from dragfit.validate.cfd_band import describe, ratio_interval, sculling_band

SERIES = Path(__file__).resolve().parents[2] / "cfd_data" / "convergence" / "sculling.json"


def test_the_band_is_the_larger_of_the_shipped_bound_and_the_gci():
    analysis = json.loads(SERIES.read_text())
    band = sculling_band(analysis, "cfd_data/convergence/sculling.json")
    totals, shipped = analysis["totals"], analysis["shipped"]
    # the thrust converges monotonically: k-1 is 1.4 % from Richardson, whose GCI (p capped at 2) is wider
    assert shipped["thrust_30deg_N"]["error_bound"] < totals["thrust_30deg_N"]["gci_fine"] == band["thrust_30deg_N"]
    # the magnitude oscillates: its band is the Fs-scaled spread of the three levels, both figures equal
    assert band["force_magnitude_N"] == totals["force_magnitude_N"]["gci_fine"]
    # the direction's band in degrees: the relative band times |direction|
    assert band["force_direction_deg"] == pytest.approx(
        totals["force_direction_deg"]["gci_fine"] * abs(totals["force_direction_deg"]["reference"]), rel=1e-12)
    assert band["level"] == "k-1" and band["source"].endswith("sculling.json")
    assert describe(band).startswith("mean force vector ±15.5 %, thrust at 30° ±3.6 %, power impulse ±4.7 %, "
                                     "recovery impulse ±8.4 %")
    # the mean force vector's band: its magnitude's and its direction's (in radians) in quadrature
    assert band["force_vector"] == pytest.approx(math.hypot(band["force_magnitude_N"],
                                                            math.radians(band["force_direction_deg"])), rel=1e-12)
    assert describe(None) == "not measured"


def test_a_ratio_under_the_band():
    # analytic: the CFD value is trusted within (1 +- b) of the shipped one, so law / CFD within ratio / (1 +- b)
    lo, hi = ratio_interval(1.51, 0.036)
    assert lo == pytest.approx(1.51 / 1.036) and hi == pytest.approx(1.51 / 0.964)
    assert ratio_interval(1.0, 1.0) is None


def test_an_impulsive_analysis_is_refused():
    with pytest.raises(InputError, match="expected the analysis of a sculling series"):
        sculling_band({"series": "impulsive"}, "convergence.json")
    with pytest.raises(InputError, match="x.json: 'shipped' missing"):
        sculling_band({"series": "sculling"}, "x.json")
