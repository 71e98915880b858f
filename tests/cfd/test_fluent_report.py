"""Fluent report files: every quirk of docs/formats.md, read from hand-written fixtures.

Reference values: the fixture rule of conftest.py (exact decimal inputs). Values are compared
to 1e-12 relative: the files hold at most 7 significant digits, so the only error is the
decimal-to-binary rounding of one parse (< 1e-15) plus the 0.1 k arithmetic of the rule.
"""

import warnings

import numpy as np
import pytest

from dragfit.cfd import fluent_report, ingest
from dragfit.cfd.ingest import UnmappedZoneWarning
from dragfit.errors import FormatError, InputError


def _ingest(paths, geometry, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnmappedZoneWarning)
        return ingest(paths, omega=1.0, geometry=geometry, **kw)


@pytest.mark.parametrize("name, steps", [
    ("fluent_transient_step0.out", [1, 2, 3]),            # the step-0 row of initial values is dropped
    ("fluent_restart_repeated_steps.out", [1, 2, 3, 4]),  # resumed from an older autosave: last wins
    ("fluent_repeated_header.out", [1, 2, 3, 4]),         # a continued run appends a second header block
    ("fluent_crlf.out", [1, 2, 3]),                       # CRLF line endings
    ("fluent_numbered_siblings/report.out", [1, 2, 3, 4]),  # report_2.out continues it, overlap at step 2
    ("fluent_column_order_names.out", [1, 2]),           # columns in any order, mixed segment naming styles
])
def test_transient_reports_read_the_rule(fixtures, geometry, rule, name, steps):
    ds = _ingest([fixtures / name], geometry)
    np.testing.assert_allclose(ds["time"].values, 0.01 * np.array(steps), rtol=1e-12)
    np.testing.assert_allclose(ds["force"].values, rule(steps), rtol=1e-12)
    np.testing.assert_allclose(ds["theta"].values, ds["time"].values)  # omega = 1 rad/s: theta = t
    assert ds.attrs["solver"] == "Fluent" and ds.attrs["format"] == "fluent-report"


def test_time_step_change_keeps_the_flow_time_column(fixtures, geometry, rule):
    ds = _ingest([fixtures / "fluent_timestep_change.out"], geometry)
    np.testing.assert_allclose(ds["time"].values, [0.01, 0.02, 0.025, 0.03], rtol=1e-12)
    np.testing.assert_allclose(ds["force"].values, rule([1, 2, 3, 4]), rtol=1e-12)


def test_siblings_are_found_and_hashed(fixtures, geometry):
    ds = _ingest([fixtures / "fluent_numbered_siblings" / "report.out"], geometry)
    names = [p.split("/")[-1] for p in __import__("json").loads(ds.attrs["inputs"]) for p in [p["path"]]]
    assert names == ["report.out", "report_2.out"]


def test_one_report_file_per_segment_are_joined_on_time(fixtures, geometry, rule):
    ds = _ingest([fixtures / "fluent_split_seg01.out", fixtures / "fluent_split_seg02.out"], geometry)
    np.testing.assert_allclose(ds["force"].values, rule([1, 2]), rtol=1e-12)


def test_unmapped_zones_are_kept_and_named(fixtures, geometry):
    with pytest.warns(UnmappedZoneWarning, match="base.*cd-1|cd-1.*base"):
        ds = ingest([fixtures / "fluent_column_order_names.out"], omega=1.0, geometry=geometry)
    # the base cap is its own zone, never added into a segment: values 7, 8, 9 of the file
    np.testing.assert_array_equal(ds["unmapped_force"].sel(zone="base").values, [[7, 8, 9], [7, 8, 9]])
    np.testing.assert_array_equal(ds["unmapped_report"].sel(report="cd-1").values, [0.9, 0.8])


def test_number_formats(fixtures):
    raw = fluent_report.read(fixtures / "fluent_number_formats.out")
    row = raw.table.iloc[0].to_numpy()
    # shortest round-trip, 7-digit, exponent and float32-artifact forms parse to the nearest double
    assert row.tolist() == [0.6000000000000001, 2.7e-28, 293.1499938964844, -123.4568, 1e-3, -0.0]


def test_steady_report_is_the_last_iteration_at_t0(fixtures, geometry, rule):
    ds = _ingest([fixtures / "fluent_steady.out"], geometry, frame="rotating")
    assert ds["time"].values.tolist() == [0.0]
    np.testing.assert_allclose(ds["force"].values, rule([1]), rtol=1e-12)


def test_legacy_history_file(fixtures):
    raw = fluent_report.read(fixtures / "legacy_cd-1-history")
    # %.5e values separated by runs of spaces, CRLF, no parenthesised column line
    np.testing.assert_array_equal(raw.table.index.to_numpy(), [0.01, 0.02, 0.03])
    np.testing.assert_array_equal(raw.table[("cd", "", "")].to_numpy(), [1.2345, 1.1345, -0.0025])


@pytest.mark.parametrize("name, message", [
    ("bad_empty.out", r"bad_empty.out: empty file"),
    ("bad_binary.out", r"bad_binary.out: binary data"),
    ("bad_header_no_data.out", r"header but no data rows"),
    ("bad_truncated_last_row.out", r"line 6: truncated last row has 5 values, expected 8"),
    ("bad_text_in_column.out", r"line 6: 'oops' is not a number"),
    ("bad_nan_value.out", r"line 6: 'nan': expected a finite number"),
    ("bad_inf_value.out", r"line 6: 'inf': expected a finite number"),
    ("bad_duplicate_columns.out", r"line 3: duplicate column names \['fx-seg01'\]"),
    ("bad_time_backwards.out", r"line 7: flow time 0.015 at step 3 does not exceed 0.02"),
])
def test_bad_files_raise_one_clear_format_error(fixtures, name, message):
    with pytest.raises(FormatError, match=message):
        fluent_report.read(fixtures / name)


@pytest.mark.parametrize("name, message", [
    ("bad_missing_segment.out", r"missing segment/component 2x, 2y, 2z; found segments \[1\] of 1..2"),
    ("bad_duplicate_segment.out", r"segment 1 force x appears twice: columns 'fx-seg01' and 'fx-segment_1'"),
    ("bad_no_component.out", r"'drag-seg01' maps to segment 1 but its name gives no force component"),
])
def test_bad_mappings_raise_input_errors(fixtures, geometry, name, message):
    with pytest.raises(InputError, match=message):
        _ingest([fixtures / name], geometry)


def test_explicit_map_gives_component_and_segment(fixtures, geometry):
    # drag-segNN reports carry no direction: --map gives it; the y, z parts are still missing
    with pytest.raises(InputError, match="missing segment/component 1y, 1z, 2y, 2z"):
        _ingest([fixtures / "bad_no_component.out"], geometry, mapping=["drag-seg01=1:x", "drag-seg02=2:x"])


def test_flow_time_is_required_for_transient(tmp_path):
    path = tmp_path / "no-time.out"
    path.write_text('"t"\n"Time Step" "fx-seg01"\n("Time Step" "fx-seg01")\n0 0\n1 2\n')
    with pytest.raises(FormatError, match="transient report without a 'flow-time' column"):
        fluent_report.read(path)


def test_repeated_header_with_other_columns_is_an_error(tmp_path):
    path = tmp_path / "changed.out"
    path.write_text('"t"\n"Time Step" "a etc.."\n("Time Step" "a" "flow-time")\n1 2 0.1\n'
                    '"t"\n"Time Step" "b etc.."\n("Time Step" "b" "flow-time")\n2 3 0.2\n')
    with pytest.raises(FormatError, match=r"line 5: repeated header lists columns \['Time Step', 'b', 'flow-time'\]"):
        fluent_report.read(path)
