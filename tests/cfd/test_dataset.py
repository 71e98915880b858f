"""The forces dataset: lossless NetCDF round trip, validation on read, the arm-frame rotation."""

import json
import warnings

import numpy as np
import pytest
import xarray as xr

from dragfit.cfd import ingest, read_forces, to_arm_frame, write_forces
from dragfit.cfd.ingest import UnmappedZoneWarning
from dragfit.errors import FormatError, InputError
from tests.roundoff import ulps


@pytest.fixture
def dataset(fixtures, geometry):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnmappedZoneWarning)
        return ingest([fixtures / "openfoam_v1912"], omega=1.5, geometry=geometry)


def test_contract_of_data_model_section_3(dataset):
    ds = dataset
    assert ds["force"].dims == ("time", "segment", "component")
    assert ds["segment"].values.tolist() == [1, 2] and ds["component"].values.tolist() == ["x", "y", "z"]
    assert ds["force"].attrs["units"] == "N" and ds["theta"].attrs["units"] == "rad"
    assert ds["moment"].attrs["units"] == "N m" and ds["time"].attrs["units"] == "s"
    assert ds.attrs["schema"] == "dragfit.forces/1" and ds.attrs["frame"] == "inertial"
    inputs = json.loads(ds.attrs["inputs"])
    assert len(inputs) == 5 and all(len(i["sha256"]) == 64 for i in inputs)
    np.testing.assert_array_equal(ds["theta"].values, 1.5 * ds["time"].values)  # theta = omega t, the one product


def test_netcdf_round_trip_is_lossless(dataset, tmp_path):
    path = write_forces(dataset, tmp_path / "forces.nc")
    xr.testing.assert_identical(read_forces(path), dataset)


def test_read_back_is_validated(dataset, tmp_path):
    bad = dataset.copy()
    bad.attrs["frame"] = "body"
    bad.to_netcdf(tmp_path / "bad.nc", engine="h5netcdf")
    with pytest.raises(FormatError, match="attribute 'frame' is 'body'"):
        read_forces(tmp_path / "bad.nc")
    (tmp_path / "text.nc").write_text("not netcdf")
    with pytest.raises(FormatError, match="text.nc: not a NetCDF forces dataset"):
        read_forces(tmp_path / "text.nc")
    with pytest.raises(InputError, match="missing.nc: no such file"):
        read_forces(tmp_path / "missing.nc")


def test_write_refuses_an_invalid_dataset_and_leaves_no_file(dataset, tmp_path):
    bad = dataset.copy(deep=True)
    bad["force"][0, 0, 0] = np.nan
    with pytest.raises(FormatError, match="variable 'force' holds NaN"):
        write_forces(bad, tmp_path / "out.nc")
    assert list(tmp_path.iterdir()) == []


def test_arm_frame_undoes_a_rigid_rotation(dataset):
    # Analytic reference: a force fixed in the arm frame, F_arm, appears in the inertial frame as
    # Rz(theta) F_arm; to_arm_frame must give F_arm back to rounding (1e-12 absolute on O(1) N).
    ds = dataset.copy(deep=True)
    theta = np.linspace(0.0, 2 * np.pi, ds.sizes["time"])
    ds["theta"].values[:] = theta
    f_arm = np.array([[0.3, -1.2, 0.4], [2.0, 0.5, -0.1]])
    c, s = np.cos(theta)[:, None], np.sin(theta)[:, None]
    ds["force"].values[:] = np.stack([c * f_arm[:, 0] - s * f_arm[:, 1], s * f_arm[:, 0] + c * f_arm[:, 1],
                                      np.broadcast_to(f_arm[:, 2], c.shape * np.array([1, 2]))], axis=-1)
    out = to_arm_frame(ds)
    assert out.dims == ("time", "segment", "component") and out.name == "force_arm"
    np.testing.assert_allclose(out.values, np.broadcast_to(f_arm, out.shape), atol=1e-12)


def test_arm_frame_quarter_turn_and_rotating_identity(dataset):
    # At theta = 90 deg the arm points along +y: an inertial +y force is along the arm (+x, arm frame)
    ds = dataset.isel(time=[0]).copy(deep=True)
    ds["theta"].values[:] = np.pi / 2
    ds["force"].values[:] = [0.0, 1.0, 0.0]
    # cos(pi/2) is 6e-17 (pi/2 is rounded) and sin, cos are good to a few ulps (tests/roundoff.py)
    np.testing.assert_allclose(to_arm_frame(ds).values[0, 0], [1.0, 0.0, 0.0], atol=ulps(4))
    ds.attrs["frame"] = "rotating"  # MRF: already in the arm frame
    np.testing.assert_array_equal(to_arm_frame(ds).values, ds["force"].values)
