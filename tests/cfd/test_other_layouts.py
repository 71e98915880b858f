"""Fluent XY plots, the Fluent force report table, plain CSV, and the registry's sniffing.

Reference values: the fixture rule of conftest.py; tolerance 1e-12 relative (decimal inputs
of at most 4 significant digits, one parse).
"""

import warnings

import numpy as np
import pytest

from dragfit.cfd import detect, fluent_forces, fluent_xy, ingest
from dragfit.cfd.ingest import UnmappedZoneWarning
from dragfit.errors import FormatError, InputError


def _ingest(paths, geometry, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnmappedZoneWarning)
        return ingest(paths, omega=1.0, geometry=geometry, **kw)


def test_xy_curves_sorted_and_aligned(fixtures, geometry, rule):
    raw = fluent_xy.read(fixtures / "fluent_xy_unsorted_unequal.xy")
    # the short "wall upper fx" curve has no point at 0.03: NaN there, not shifted
    assert np.isnan(raw.table[("wall upper fx", "", "")].to_numpy()[-1])
    ds = _ingest([fixtures / "fluent_xy_unsorted_unequal.xy"], geometry)
    np.testing.assert_allclose(ds["force"].values, rule([1, 2, 3]), rtol=1e-12)
    np.testing.assert_array_equal(ds["unmapped_force"].sel(zone="wall-upper", component="x").values[:2], [7, 7])


def _xy_curves(points: dict) -> str:
    text = '(title "F")\n'
    for name, pts in points.items():
        text += f'\n((xy/key/label "{name}")\n' + "".join(f"{0.01 * k}\t{k}\n" for k in range(1, pts + 1)) + ")\n"
    return text


def test_xy_mapped_curve_with_missing_times_is_an_error(tmp_path, geometry):
    one = tmp_path / "one.json"
    one.write_text('{"schema": "dragfit.geometry/1", "configuration": "straight", "parameters": {"n_segments": 1}}')
    path = tmp_path / "short.xy"
    path.write_text(_xy_curves({"fx-seg01": 3, "fy-seg01": 3, "fz-seg01": 2}))
    with pytest.raises(InputError, match="column 'fz-seg01' lacks 1 of the 3 times"):
        _ingest([path], one)
    path.write_text(_xy_curves({"fx-seg01": 3, "fy-seg01": 3, "fz-seg01": 3}))  # the same curves, complete: read
    assert _ingest([path], one).sizes["time"] == 3


def test_xy_unclosed_block(tmp_path):
    path = tmp_path / "open.xy"
    path.write_text('(title "F")\n((xy/key/label "fx-seg01")\n0.01\t1\n')
    with pytest.raises(FormatError, match=r"line 2: curve 'fx-seg01' not closed by '\)'"):
        fluent_xy.read(path)


def test_force_report_by_header_names(fixtures, geometry, rule):
    ds = _ingest([fixtures / "fluent_force_report_axes.txt"], geometry, frame="rotating")
    np.testing.assert_allclose(ds["force"].values, rule([1]), rtol=1e-12)
    np.testing.assert_allclose(ds["force_pressure"].values, rule([1], "pressure"), rtol=1e-12)
    np.testing.assert_allclose(ds["moment"].sel(component="z").values, [[0.1, 0.2]])
    # the Net row and the base cap stay apart; Net is their sum over all zones (conservation)
    net = ds["unmapped_force"].sel(zone="Net").values
    np.testing.assert_allclose(net, ds["force"].sum("segment").values + ds["unmapped_force"].sel(zone="base").values)


def test_force_report_vector_table(fixtures, geometry, rule):
    ds = _ingest([fixtures / "fluent_force_report_vectors.txt"], geometry, frame="rotating")
    np.testing.assert_allclose(ds["force"].values, rule([1]), rtol=1e-12)
    np.testing.assert_allclose(ds["force_viscous"].values, rule([1], "viscous"), rtol=1e-12)


def test_force_report_oblique_direction_is_an_error(tmp_path):
    path = tmp_path / "oblique.txt"
    path.write_text("Forces - Direction Vector (1 1 0)\nZone Pressure Viscous Total\nseg01 1 2 3\n")
    with pytest.raises(FormatError, match=r"line 1: direction \(1.0, 1.0, 0.0\); expected a coordinate axis"):
        fluent_forces.read(path)


def test_csv(fixtures, geometry, rule):
    ds = _ingest([fixtures / "csv_segment_columns.csv"], geometry)
    np.testing.assert_allclose(ds["force"].values, rule([1, 2, 3]), rtol=1e-12)
    with pytest.raises(FormatError, match=r"line 1: duplicate column names \['seg01_x'\]"):
        _ingest([fixtures / "bad_csv_duplicate_columns.csv"], geometry)


@pytest.mark.parametrize("name, layout", [
    ("fluent_transient_step0.out", "fluent-report"), ("legacy_cd-1-history", "fluent-report"),
    ("fluent_xy_unsorted_unequal.xy", "fluent-xy"), ("fluent_force_report_axes.txt", "fluent-forces"),
    ("fluent_force_report_vectors.txt", "fluent-forces"), ("csv_segment_columns.csv", "csv"),
    ("openfoam_v1912", "openfoam"), ("openfoam_v2206_flat/postProcessing/forces_seg01/0/force.dat", "openfoam"),
    ("openfoam_foundation8_porous/postProcessing/forces_seg01/0/forces.dat", "openfoam"),
])
def test_registry_sniffs_the_header(fixtures, name, layout):
    assert detect(fixtures / name) == layout


def test_unknown_layout_lists_the_known_ones(fixtures, geometry):
    with pytest.raises(FormatError, match="unknown force-file layout.*known layouts: fluent-report.*openfoam.*csv"):
        _ingest([fixtures / "bad_unknown_layout.txt"], geometry)
    with pytest.raises(InputError, match="fmt 'ansys'"):
        _ingest([fixtures / "csv_segment_columns.csv"], geometry, fmt="ansys")
