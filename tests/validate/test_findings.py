"""The findings' kinds and criteria (issue 10, item 5) on small inputs with known answers."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from dragfit.sim.gaits import FIG9
from dragfit.sim.swim import swim
from dragfit.validate.findings import score, swimming_findings


def _fig10(peak_deg: float, omega_exponent: float = 1.0):
    """V/L over (A, psi, omega) rising with psi up to ``peak_deg`` then falling, ~ omega^exponent."""
    A, psi, omega = np.radians([10.0, 20.0]), np.radians(np.arange(10, 46, 5.0)), np.radians([20.0, 40.0, 60.0])
    shape = -np.abs(np.degrees(psi) - peak_deg)
    V = (1.0 + 0.01 * shape)[None, :, None] * (omega ** omega_exponent)[None, None, :] * np.ones((2, 1, 1))
    return xr.Dataset({"V_over_L": (("amplitude", "offset", "omega"), V)},
                      coords={"amplitude": A, "offset": psi, "omega": omega})


@pytest.fixture(scope="module")
def fixed():
    fig11 = xr.Dataset({"V_over_L": (("B", "k"), [[1.0, 2.0]])}, coords={"B": [0.1], "k": [0.5, 1.0]})
    tethered = xr.Dataset({"mean_axial_force": (("amplitude", "offset"), [[1.0, 2.0, 1.5]])},
                          coords={"amplitude": [0.2], "offset": np.radians([25.0, 30.0, 35.0])})
    return {"run9": swim(FIG9, coefficients="strip"), "fig11": fig11, "sculling_fig11": 0.5, "tethered": tethered}


@pytest.mark.parametrize("peak, reproduced", [(30, True), (25, True), (35, True), (20, False), (40, False)])
def test_fig10_offset_is_within_one_grid_step_of_30_deg(fixed, peak, reproduced):
    # The criterion's words: the peak within 5 deg of 30 (the old code accepted anything >= 25).
    found = {f["id"]: f for f in swimming_findings(fig10=_fig10(peak), **fixed)}
    assert found["fig10-offset"]["reproduced"] is reproduced


def test_v_over_omega_is_a_structural_check(fixed):
    # V proportional to omega passes (to 1e-9); V ~ omega^1.01 fails, though it still "rises".
    ok = {f["id"]: f for f in swimming_findings(fig10=_fig10(30), **fixed)}
    bad = {f["id"]: f for f in swimming_findings(fig10=_fig10(30, 1.01), **fixed)}
    assert ok["fig10-omega"]["reproduced"] and not bad["fig10-omega"]["reproduced"]
    kinds = {f["id"]: f["kind"] for f in ok.values()}
    assert {k for k, v in kinds.items() if v == "structural"} == {"fig9-straight", "fig10-omega", "fig14-A11"}
    assert all("for any table" in f["why"] for f in ok.values() if f["kind"] == "structural")
    assert score(list(ok.values()), "structural").endswith("of 3")


@pytest.mark.parametrize("peak, reproduced", [(30.0, True), (34.5, True), (25.0, True), (36.0, False), (60.0, False)])
def test_the_cfd_thrust_peak_is_a_data_check_within_5_deg_of_30(peak, reproduced):
    # the criterion is the band of the Fig. 10 check (one 5 deg grid step), fixed before any run;
    # law (1)'s peak is quoted, not tested (it rises with psi for any table)
    from dragfit.validate.findings import sculling_findings

    psi = np.arange(0.0, 60.5, 0.5)
    case = {"case": "sculling-A20", "motion": {"amplitude_deg": 20.0}, "thrust_offsets_deg": psi.tolist(),
            "thrust_N": {"cfd": (-(psi - peak) ** 2).tolist(), "law1": psi.tolist(), "law1+added_mass": psi.tolist()}}
    (f,) = sculling_findings([case])
    assert f["id"] == "fig14-cfd-A20" and f["kind"] == "data" and f["reproduced"] is reproduced
    assert "law (1) largest at the grid's upper edge, psi 60 deg" in f["measured"]  # rising: no peak, said so
    assert ("peak at psi" in f["measured"].split(";")[0]) == (peak < 60.0)
