"""The uncertainty budget's parts: the discretisation reader, the between-case component, and the
table's intervals in every file format, with v1 tables (no intervals) still read.

References: hand-computed values of the formulas in dragfit.identify.uncertainty, and the
committed convergence series of cfd_data/convergence (its lambda_N.csv).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from dragfit.coefficients import read_csv, read_netcdf, read_table, strip_theory_table, table_from_dict, write_csv
from dragfit.coefficients import write_netcdf, write_table
from dragfit.errors import InputError
from dragfit.identify.uncertainty import between_cases, discretisation_errors

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("content, message", [("{", "not valid JSON"), ("{}", "field 'shipped': missing"),
                                              ('{"shipped": {"level": "k-2"}}', "shipped.reference"),
                                              ('{"shipped": {"level": "k-2", "reference": [], "lambda_N_rel_error": '
                                               '"x", "lambda_T_rel_error": null, "arm_F_N_rel_error": 0, '
                                               '"arm_F_T_rel_error": null, "r_rel_error": null}}',
                                               "shipped.lambda_N_rel_error")])
def test_malformed_series_names_the_field(tmp_path, content, message):
    path = tmp_path / "convergence.json"
    path.write_text(content)
    with pytest.raises(InputError, match=message):
        discretisation_errors(path)
    assert discretisation_errors(None) is None  # user data without a series: not assessed


def test_between_case_component_is_the_spread_beyond_sampling():
    # Four case values 1, 1, 1, 1.5: s^2 = 0.0625 (ddof 1), s^2 / K = 0.015625; with a sampling
    # component 0.1 the excess is sqrt(0.015625 - 0.01) = 0.075; with 0.2 nothing is left.
    values = np.array([[1.0], [1.0], [1.0], [1.5]])
    assert between_cases(values, np.array([0.1]))[0] == pytest.approx(math.sqrt(0.015625 - 0.01))
    assert between_cases(values, np.array([0.2]))[0] == 0.0
    assert between_cases(values[:1], np.array([0.0]))[0] == 0.0  # one case: nothing to compare


def test_intervals_survive_every_file_format_and_v1_tables_still_read(tmp_path):
    table = read_table(REPO / "dragfit" / "coefficients" / "data" / "bundled.json")
    doc = table.to_dict()
    row = doc["segments"][0]
    assert row["lambda_N_ci"][0] < row["lambda_N"] < row["lambda_N_ci"][1]
    assert row["lambda_N_norm_ci"] == pytest.approx([v / row["c"] for v in row["lambda_N_ci"]])
    for write, read, suffix in ((write_table, read_table, "json"), (write_csv, read_csv, "csv"),
                                (write_netcdf, read_netcdf, "nc")):
        assert read(write(table, tmp_path / f"t.{suffix}")).to_dict() == doc
    # a v1 table without intervals (the strip estimate) writes no interval field and reads back
    plain = strip_theory_table().to_dict()
    assert "lambda_N_ci" not in plain["segments"][0]
    assert table_from_dict(plain).to_dict() == plain
    assert np.isnan(strip_theory_table().ci("T")).all()
