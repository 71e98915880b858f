"""Sweeps: grid parsing, the Dataset layout, and the same numbers from every executor."""

import math

import numpy as np
import pytest
import xarray as xr

from dragfit.errors import InputError
from dragfit.sim import Sculling, steady_state_batch
from dragfit.cli.sweep import parse_values
from dragfit.sim.sweep import run_sweep, runs_list, write_sweep

deg = math.radians
GRID = {"amplitude": np.radians([10.0, 20.0]), "offset": np.radians([20.0, 30.0]), "omega": np.radians([40.0])}


@pytest.mark.parametrize("text, expected", [("5:25:5", [5, 10, 15, 20, 25]), ("0:1:0.25", [0, 0.25, 0.5, 0.75, 1]),
                                            ("40", [40]), ("1.5, 2,3e0", [1.5, 2, 3]), ("0:0.3:0.1", [0, 0.1, 0.2, 0.3])])
def test_lists_and_inclusive_ranges(text, expected):
    # START:STOP:STEP includes STOP even when STEP does not divide it exactly in binary (0.1).
    # start + k step: a product and a sum, far inside 1e-12 (tests/roundoff.py); a 0 comes out exact
    np.testing.assert_allclose(parse_values(text, "--x"), expected, rtol=1e-12, atol=0)


@pytest.mark.parametrize("text", ["", "5:x", "1:2", "5:1:1", "1:2:0", "1,,2", "1,1", "nan"])
def test_bad_lists_name_the_option(text):
    with pytest.raises(InputError, match="--amplitude"):
        parse_values(text, "--amplitude")


def test_sweep_dataset_has_one_dimension_per_parameter_and_matches_direct_runs(strip, tmp_path):
    ds = run_sweep(GRID, "sculling", coefficients=strip)
    assert ds["V_over_L"].dims == ("amplitude", "offset", "omega") and ds["V_over_L"].shape == (2, 2, 1)
    assert ds["amplitude"].attrs["units"] == "rad" and ds["V"].attrs["units"] == "m/s"
    direct = steady_state_batch([Sculling(deg(20), deg(30), deg(40))], coefficients=strip)["V"][0]
    assert float(ds["V"].sel(amplitude=deg(20), offset=deg(30)).item()) == direct
    write_sweep(ds, tmp_path / "s.nc")
    back = xr.open_dataset(tmp_path / "s.nc", engine="h5netcdf")
    xr.testing.assert_identical(back.load(), ds)
    runs = runs_list(ds)
    assert len(runs) == 4 and runs[0]["amplitude_deg"] == pytest.approx(10) and runs[0]["converged"] is True


def test_local_pool_and_dask_cluster_give_the_same_numbers(strip):
    # The executors only distribute chunks; each chunk runs the same code, so results are identical.
    from dask.distributed import LocalCluster

    base = run_sweep(GRID, "sculling", coefficients=strip, chunk=2)
    pooled = run_sweep(GRID, "sculling", coefficients=strip, chunk=2, workers=2)
    xr.testing.assert_identical(pooled, base)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        seen = []
        dasked = run_sweep(GRID, "sculling", coefficients=strip, chunk=2, scheduler=cluster.scheduler_address,
                           progress=lambda done, total: seen.append((done, total)))
    xr.testing.assert_identical(dasked, base)
    assert seen[-1] == (4, 4)


def test_undulation_and_tethered_sweeps(strip):
    und = run_sweep({**GRID, "B": [deg(10)], "k": [0.4, 0.8]}, "undulation", coefficients=strip)
    assert und["V_over_L"].dims == ("amplitude", "offset", "omega", "B", "k", "chi")
    assert und.attrs["direction"] == "tip"
    teth = run_sweep(GRID, "sculling", coefficients=strip, tethered=True)
    assert set(teth.data_vars) == {"mean_axial_force", "mean_lateral_force", "mean_yaw_moment"}
    assert np.all(teth["mean_axial_force"] > 0)


def test_sweep_rejects_wrong_parameters(strip):
    with pytest.raises(InputError, match="B"):
        run_sweep({**GRID, "B": [0.1]}, "sculling", coefficients=strip)
    with pytest.raises(InputError, match="k"):
        run_sweep({**GRID, "B": [0.1]}, "undulation", coefficients=strip)
    with pytest.raises(InputError, match="amplitude"):
        run_sweep({**GRID, "amplitude": [0.0]}, "sculling", coefficients=strip)
    with pytest.raises(InputError, match="gait"):
        run_sweep(GRID, "crawling", coefficients=strip)


OMEGA_GRID = {"amplitude": np.radians([10.0, 20.0]), "offset": np.radians([20.0, 35.0]),
              "omega": np.radians([10.0, 40.0, 70.0])}


@pytest.mark.parametrize("tethered", [False, True])
def test_omega_axis_from_one_run_per_point_equals_full_runs(strip, tethered):
    # Quadratic drag plus inertia is invariant under a rescaling of time (the gait at s omega is the
    # gait at omega, s times faster): V ~ omega, forces ~ omega^2. With a scale-free steady-state
    # test (atol = 0) the rescaled sweep equals full runs to rounding (1e-9 relative); a symmetry
    # check, true for any positive table. With the default atol [m/s], within the tolerance.
    for atol, rel in ((0.0, 1e-9), (1e-9, 1e-5)):
        fast = run_sweep(OMEGA_GRID, "sculling", coefficients=strip, tethered=tethered, atol=atol)
        full = run_sweep(OMEGA_GRID, "sculling", coefficients=strip, tethered=tethered, atol=atol, scale_omega=False)
        assert fast.attrs["omega_axis"].startswith("scaled") and full.attrs["omega_axis"] == "one run per point"
        # the lateral force and yaw moment are zero by the mirror symmetry: round-off of the axial force
        floor = 1e-12 * float(np.abs(full["mean_axial_force"]).max()) if tethered else 0.0
        for name in full.data_vars:
            np.testing.assert_allclose(fast[name].values, full[name].values, rtol=rel, atol=floor, err_msg=name)


def test_omega_shortcut_only_for_a_homogeneous_model(strip):
    # A fluid model with an exponent other than 2 (the fitted |v|^n law) is not homogeneous in the
    # rates: it gets full runs; law (1) and a single omega (nothing to scale) as before.
    from dragfit.laws import FluidModel, PowerLawDrag
    from dragfit.sim.forces import drag_from_table
    from dragfit.sim.model import SwimmerParameters
    from dragfit.sim.sweep import omega_scalable

    drag = drag_from_table(SwimmerParameters(), strip)
    assert drag.homogeneous and omega_scalable(drag, OMEGA_GRID)
    n = np.full(drag.n, 1.8)
    power = FluidModel("law_n", (PowerLawDrag(drag.law("law1").lambda_N, drag.law("law1").lambda_T, n, n),))
    assert not power.homogeneous and not omega_scalable(power, OMEGA_GRID)
    assert not omega_scalable(drag, {**OMEGA_GRID, "omega": np.radians([40.0])})  # nothing to scale
