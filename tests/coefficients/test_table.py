"""The coefficient table: the strip-theory estimate, round trips, and every malformed table.

References: docs/coefficients.md (format and the list of tables a reader must reject), docs/model.md
section 1 (c_i), and the strip-theory formula lambda_N = 1/2 rho C_N d l evaluated by hand.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import dragfit.coefficients as coefficients
from dragfit.coefficients import (CoefficientTable, load_table, make_table, read_csv, read_netcdf, read_table,
                                  strip_theory_table, write_csv, write_netcdf, write_table)
from dragfit.errors import FormatError, InputError
from dragfit.geometry import ArmParameters


def _identified_like(params=None):
    """A table with every optional field used: spreads, NaN spreads, both sources."""
    params = params or ArmParameters()
    n = params.n_segments
    lam_n = np.linspace(0.21, 0.02, n)
    lam_t = lam_n / 3.0
    std_t = np.where(np.arange(n) >= n // 2, 0.001, np.nan)
    source = ["extrapolated" if k < n // 2 else "cfd" for k in range(n)]
    return make_table("test-arm", params, lam_n, lam_t, lambda_N_std=np.full(n, 0.004), lambda_T_std=std_t,
                      lambda_T_source=source, method={"name": "paper-section-IV", "transient_window_s": 0.2},
                      provenance={"inputs": [{"path": "a.nc", "sha256": "0" * 64, "case": "straight-1rad"}]})


def test_strip_theory_first_segment_by_hand():
    # lambda_N,1 = 1/2 * 1000 kg/m^3 * 1.1 * d_1 * l_1 with d_1 = D (1 - 0.9 * 0.05) = 0.0191 m,
    # l_1 = 0.02 m: 0.2101 kg/m, computed by hand; exact up to float rounding (1e-12).
    table = strip_theory_table()
    assert table.lambda_N[0] == pytest.approx(0.5 * 1000 * 1.1 * 0.0191 * 0.02, rel=1e-12)
    # lambda_T = lambda_N / 3.2 (the paper's ratio, Section IV-B), exact by construction
    np.testing.assert_allclose(table.lambda_T, table.lambda_N / 3.2, rtol=1e-12)
    # docs/coefficients.md's example row (segment 1 of a D = 20 mm arm: lambda_N 0.21, c 0.1047):
    # the estimate is of the same size; 1 % is the rounding of the example's printed digits
    assert table.lambda_N[0] == pytest.approx(0.21, rel=0.01)
    assert table.c[0] == pytest.approx(0.1047, rel=1e-3)


def test_strip_theory_is_labelled_an_estimate_and_scales_with_the_arm():
    table = strip_theory_table(ArmParameters(D=0.03, n_segments=8))
    assert "estimate" in table.name and "estimate" in table.method["name"]
    assert table.n_segments == 8 and table.D == 0.03
    assert set(table.segments["lambda_T_source"]) == {"extrapolated"}
    # lambda ~ d l ~ D^2 at fixed proportions: doubling D multiplies every lambda by 4 (exact)
    small, large = strip_theory_table(ArmParameters(D=0.01)), strip_theory_table(ArmParameters(D=0.02))
    np.testing.assert_allclose(large.lambda_N, 4 * small.lambda_N, rtol=1e-12)
    # c_i = (l D)/(d L) is independent of D at fixed proportions (docs/model.md section 1)
    np.testing.assert_allclose(large.c, small.c, rtol=1e-12)


@pytest.mark.parametrize("kwargs", [{"C_N": 0.0}, {"ratio": -1.0}, {"rho": float("nan")}])
def test_strip_theory_rejects_bad_constants(kwargs):
    with pytest.raises(InputError, match=next(iter(kwargs))):
        strip_theory_table(**kwargs)


@pytest.mark.parametrize("write, read, suffix", [(write_table, read_table, ".json"),
                                                 (write_csv, read_csv, ".csv"),
                                                 (write_netcdf, read_netcdf, ".nc")])
def test_round_trip_is_exact(tmp_path, write, read, suffix):
    # JSON and CSV write shortest round-trip float text, NetCDF float64: the round trip is exact
    table = _identified_like()
    back = read(write(table, tmp_path / f"table{suffix}"))
    assert back.to_dict() == table.to_dict()
    assert list(back.segments["lambda_T_source"]) == list(table.segments["lambda_T_source"])
    assert np.isnan(back.segments["lambda_T_std"].iloc[0])
    assert load_table(tmp_path / f"table{suffix}").to_dict() == table.to_dict()


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(lam=st.lists(st.floats(1e-9, 1e3, allow_nan=False), min_size=3, max_size=3),
       ratio=st.floats(0.1, 10.0))
def test_round_trip_property(tmp_path, lam, ratio):
    # Property: any positive coefficients from 1e-9 to 1e3 kg/m survive JSON and CSV exactly
    # (shortest round-trip float text), so the comparison is equality, no tolerance
    params = ArmParameters(n_segments=3, n_sucker_pairs=0)
    table = make_table("prop", params, lam, np.asarray(lam) / ratio)
    for write, read, suffix in ((write_table, read_table, ".json"), (write_csv, read_csv, ".csv")):
        assert read(write(table, tmp_path / f"p{suffix}")).to_dict() == table.to_dict()


def test_schema_file_ships_in_the_package():
    schema = coefficients.json_schema()
    assert schema["$id"] == "dragfit.coefficients/1"
    assert schema["properties"]["schema"]["const"] == "dragfit.coefficients/1"


def _doc():
    return _identified_like().to_dict()


def _drop(doc, *path):
    target = doc
    for key in path[:-1]:
        target = target[key]
    del target[path[-1]]
    return doc


def _set(doc, value, *path):
    target = doc
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    return doc


# Every malformed table of docs/coefficients.md, and the field the message must name.
MALFORMED = {
    "wrong schema": (lambda d: _set(d, "dragfit.coefficients/2", "schema"), "'schema'"),
    "missing schema": (lambda d: _drop(d, "schema"), "'schema'"),
    "missing lambda_N": (lambda d: _drop(d, "segments", 3, "lambda_N"), "segments[3].lambda_N"),
    "missing lambda_T": (lambda d: _drop(d, "segments", 0, "lambda_T"), "segments[0].lambda_T"),
    "negative lambda_N": (lambda d: _set(d, -0.1, "segments", 2, "lambda_N"), "segments[2].lambda_N"),
    "zero lambda_T": (lambda d: _set(d, 0.0, "segments", 5, "lambda_T"), "segments[5].lambda_T"),
    "duplicate index": (lambda d: _set(d, 3, "segments", 3, "index"), "segments[3].index"),
    "missing index": (lambda d: _set(d, 11, "segments", 9, "index"), "segments"),
    "count differs": (lambda d: _set(d, 9, "arm", "n_segments"), "arm.n_segments"),
    "segment dropped": (lambda d: _drop(d, "segments", 4), "arm.n_segments"),
    "NaN lambda": (lambda d: _set(d, float("nan"), "segments", 1, "lambda_N"), "segments[1].lambda_N"),
    "infinite l": (lambda d: _set(d, float("inf"), "segments", 7, "l"), "segments[7].l"),
    "infinite std": (lambda d: _set(d, float("-inf"), "segments", 7, "lambda_N_std"), "segments[7].lambda_N_std"),
    "non-finite body": (lambda d: _set(d, float("nan"), "body", "lambda_N"), "body.lambda_N"),
    "string lambda": (lambda d: _set(d, "0.2", "segments", 0, "lambda_N"), "segments[0].lambda_N"),
    "bad source": (lambda d: _set(d, "guess", "segments", 0, "lambda_T_source"), "segments[0].lambda_T_source"),
    "missing arm": (lambda d: _drop(d, "arm"), "'arm'"),
    # contradictions (issue 22.2): a derived field that disagrees with what it derives from
    "c of 1000": (lambda d: _set(d, 1000.0, "segments", 4, "c"), "segments[4].c"),
    "lambda_N_norm not lambda_N / c": (lambda d: _set(d, 2 * d["segments"][2]["lambda_N_norm"], "segments", 2,
                                                      "lambda_N_norm"), "segments[2].lambda_N_norm"),
    "inverted interval": (lambda d: _set(d, [1.5 * d["segments"][1]["lambda_N"], 0.5 * d["segments"][1]["lambda_N"]],
                                          "segments", 1, "lambda_N_ci"),
                          "segments[1].lambda_N_ci"),
    "interval beside the value": (lambda d: _set(d, [9.0, 10.0], "segments", 1, "lambda_T_ci"),
                                  "segments[1].lambda_T_ci"),
}


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_reader_rejects_malformed_table_naming_the_field(tmp_path, case):
    corrupt, field = MALFORMED[case]
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(corrupt(_doc())))  # json writes NaN / Infinity, as careless tools do
    with pytest.raises(FormatError) as info:
        read_table(path)
    message = str(info.value)
    assert str(path) in message and field in message and "\n" not in message


def test_reader_rejects_text_that_is_not_json(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text('{"schema": "dragfit.coefficients/1",\n "name": }')
    with pytest.raises(FormatError, match=r"bad.json: line 2: not valid JSON"):
        read_table(path)


def test_csv_reader_rejects_a_non_positive_lambda_naming_the_field(tmp_path):
    path = write_csv(_identified_like(), tmp_path / "t.csv")
    lines = path.read_text().splitlines()
    header = lines[1].split(",")
    row = lines[4].split(",")
    row[header.index("lambda_N")] = "-1"
    lines[4] = ",".join(row)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(FormatError, match=r"segments\[2\]\.lambda_N.*positive"):
        read_csv(path)


def test_csv_reader_rejects_a_file_without_the_table_line(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("index,l\n1,0.02\n")
    with pytest.raises(FormatError, match="line 1"):
        read_csv(path)


def test_constructing_a_bad_table_raises_the_same_errors():
    table = _identified_like()
    segments = table.segments.copy()
    segments.loc[4, "lambda_T"] = math.nan
    with pytest.raises(FormatError, match=r"segments\[4\]\.lambda_T"):
        CoefficientTable(name="x", D=0.02, L=0.2, segments=segments)


def test_load_table_names_and_errors(tmp_path, monkeypatch):
    assert load_table("strip").to_dict()["method"]["name"] == "strip-theory-estimate"
    missing = tmp_path / "nowhere" / "bundled.json"
    monkeypatch.setattr(coefficients, "bundled_path", lambda: missing)
    with pytest.raises(InputError, match="strip"):
        load_table("bundled")
    missing.parent.mkdir()
    write_table(_identified_like(), missing)
    assert load_table("bundled").name == "test-arm"
    with pytest.raises(InputError, match="no such file.*strip"):
        load_table(tmp_path / "absent.json")
    other = tmp_path / "table.yaml"
    other.write_text("x")
    with pytest.raises(InputError, match="unknown coefficient-table format"):
        load_table(other)


def test_a_failed_write_leaves_no_file(tmp_path, monkeypatch):
    import xarray as xr

    def boom(self, path=None, **kwargs):  # dragfit builds the file in memory (path None), then writes it
        if path is not None:
            open(path, "wb").write(b"partial")
        raise OSError("disk full")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", boom)
    with pytest.raises(OSError):
        write_netcdf(_identified_like(), tmp_path / "t.nc")
    assert list(tmp_path.iterdir()) == []


def test_pandas_reads_the_csv_rows_as_docs_coefficients_md_says(tmp_path):
    # the first line holds the rest of the table as JSON (20 kB for the bundled one): pandas takes it for the
    # header (461 junk columns) unless told to skip it, as docs/coefficients.md and --csv's help say
    import pandas as pd

    table = load_table("bundled")
    path = write_csv(table, tmp_path / "table.csv")
    assert len(path.read_text().splitlines()[0]) > 10_000
    rows = pd.read_csv(path, skiprows=1)
    assert list(rows.columns) == list(table.columns) and len(rows) == table.n_segments
    np.testing.assert_array_equal(rows["lambda_N"], table.lambda_N)  # shortest round-trip form: exact
    assert list(pd.read_csv(path, comment="#").columns) == list(table.columns)
