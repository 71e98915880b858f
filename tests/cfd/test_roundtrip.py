"""Round trip per format: forces written by each writer are read back equal.

The writers print the shortest round-trip form (``repr``) and pandas' C parser reads it back
to the same double, so totals compare exactly; where the reader sums two written parts
(Foundation: pressure + viscous) the tolerance is a few ulp of the largest force.
"""

import warnings

import numpy as np
import pytest

from dragfit.cfd import csv_forces, fluent_forces, fluent_report, fluent_xy, ingest, openfoam_forces
from dragfit.cfd.ingest import UnmappedZoneWarning
from dragfit.cfd.mapping import segment_zones

N_TIME, N_SEG = 7, 10  # ten segments: the default ArmParameters of --config


@pytest.fixture
def forces():
    rng = np.random.default_rng(3)
    time = np.cumsum(rng.uniform(1e-4, 2e-3, N_TIME))
    total = {f"seg{i:02d}": rng.standard_normal((N_TIME, 3)) * 10.0 ** rng.integers(-6, 2) for i in range(1, 11)}
    pressure = {k: v * rng.uniform(0.5, 1.0, v.shape) for k, v in total.items()}
    total["base"] = rng.standard_normal((N_TIME, 3))
    return time, total, pressure


def _read(paths, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnmappedZoneWarning)
        return ingest(paths, config="straight", omega=1.0, **kw)


def _expected(total):
    return np.stack([total[f"seg{i:02d}"] for i in range(1, 11)], axis=1)


@pytest.mark.parametrize("layout", ["v1912", "v2206", "foundation"])
def test_openfoam(tmp_path, forces, layout):
    time, total, pressure = forces
    moments = {k: v[:, ::-1] * 0.1 for k, v in total.items()}
    openfoam_forces.write(tmp_path, time, total, pressure_by_zone=pressure, moments_by_zone=moments, layout=layout)
    ds = _read([tmp_path])
    np.testing.assert_array_equal(ds["time"].values, time)
    exact = layout != "foundation"
    ulp = 0 if exact else 4 * np.finfo(float).eps * np.abs(_expected(total)).max()
    np.testing.assert_allclose(ds["force"].values, _expected(total), rtol=0, atol=ulp)
    np.testing.assert_array_equal(ds["force_pressure"].values, _expected(pressure))
    np.testing.assert_allclose(ds["moment"].values, _expected(moments), rtol=0,
                               atol=4 * np.finfo(float).eps * np.abs(_expected(moments)).max())


def test_openfoam_restart_round_trip(tmp_path, forces):
    time, total, _ = forces
    # the first run goes on to time[5] with values the restart from time[4] replaces
    first = {k: np.concatenate([v[:4], v[4:6] + 1.0]) for k, v in total.items()}
    openfoam_forces.write(tmp_path, time[:6], first)
    openfoam_forces.write(tmp_path, time[4:], {k: v[4:] for k, v in total.items()}, start_time=time[4])
    ds = _read([tmp_path])
    np.testing.assert_array_equal(ds["time"].values, time)
    np.testing.assert_array_equal(ds["force"].values, _expected(total))


@pytest.mark.parametrize("module, suffix", [(fluent_report, ".out"), (fluent_xy, ".xy"), (csv_forces, ".csv")])
def test_fluent_and_csv(tmp_path, forces, module, suffix):
    time, total, _ = forces
    path = module.write(tmp_path / f"forces{suffix}", time, total)
    ds = _read([path])
    np.testing.assert_array_equal(ds["time"].values, time)
    np.testing.assert_array_equal(ds["force"].values, _expected(total))
    np.testing.assert_array_equal(ds["unmapped_force"].sel(zone="base").values, total["base"])


def test_segment_zones_feed_the_writers(tmp_path, forces):
    time, total, _ = forces
    array = _expected(total)  # (n_time, n_segment, 3)
    zones = segment_zones(array)
    assert list(zones) == [f"seg{i:02d}" for i in range(1, 11)]
    fluent_report.write(tmp_path / "r.out", time, zones)
    np.testing.assert_array_equal(_read([tmp_path / "r.out"])["force"].values, array)


def test_fluent_report_moments_and_steps(tmp_path, forces):
    time, total, _ = forces
    moments = {k: v * 0.5 for k, v in total.items()}
    path = fluent_report.write(tmp_path / "r.out", time, total, moments_by_zone=moments, steps=np.arange(10, 17))
    ds = _read([path])
    np.testing.assert_array_equal(ds["moment"].values, _expected(moments))


def test_fluent_force_report(tmp_path, forces):
    _, total, pressure = forces
    snap = {k: v[0] for k, v in total.items()}
    path = fluent_forces.write(tmp_path / "report.txt", snap, pressure_by_zone={k: v[0] for k, v in pressure.items()})
    ds = _read([path], frame="rotating")
    np.testing.assert_array_equal(ds["force"].values[0], _expected(total)[0])
    np.testing.assert_array_equal(ds["force_pressure"].values[0], _expected(pressure)[0])
