"""What a reader of the reports trips on (issue 22, section 3): tables that stay tables, a grid's
edge that is no peak, captions that state what the data show, names and counts that agree."""

from __future__ import annotations

import re

import numpy as np
import pytest

from dragfit.markdown import cell, pipe_table, split_row
from dragfit.validate.html import to_html
from dragfit.validate.metrics import describe_maximum, grid_maximum, peak_cell

LAW = "fitted |v|^n law"


def test_a_cell_holding_pipes_stays_one_cell():
    """`|F| = lambda_n |v|^n` in a header once split the table into extra columns (report.md)."""
    lines = pipe_table(["", "CFD", LAW], [["thrust [mN]", "13.1", "18.9"]])
    assert lines[0] == r"|  | CFD | fitted \|v\|^n law |"
    assert [split_row(line) for line in (lines[0], lines[2])] == [["", "CFD", LAW], ["thrust [mN]", "13.1", "18.9"]]
    assert cell(cell(LAW)) == cell(LAW)  # escaping twice is escaping once


def test_the_html_report_keeps_every_value_under_its_heading(tmp_path):
    html = to_html("\n".join(pipe_table(["segment", f"NRMSE F_N {LAW}", "NRMSE F_T"], [["1", "0.1", "0.2"]])), tmp_path)
    head = re.findall(r"<th>(.*?)</th>", html)
    body = re.findall(r"<td>(.*?)</td>", html)
    assert len(head) == len(body) == 3 and head[1] == "NRMSE F_N fitted |v|^n law" and body == ["1", "0.1", "0.2"]


@pytest.mark.parametrize("values, where, edge", [([1, 3, 2], 25.0, None), ([1, 2, 3], 30.0, "upper"),
                                                 ([3, 2, 1], 20.0, "lower")])
def test_a_maximum_at_the_grid_edge_is_no_peak(values, where, edge):
    grid = [20.0, 25.0, 30.0]
    assert grid_maximum(grid, values) == (where, edge)
    text = describe_maximum(grid, values, "deg", "offset")
    assert (text == f"peak at offset {where:g} deg") == (edge is None)
    assert edge is None or f"grid's {edge} edge" in text and "no peak inside the grid" in text
    assert peak_cell(where, grid).endswith("(grid edge: no peak)") == (edge is not None)


def test_fig14_finding_on_a_grid_that_still_rises_is_not_a_peak():
    """The demo's tethered grid is 20-35 deg, where law (1)'s thrust rises with psi for any table: the
    finding once read 'peak 43.6 mN at offset 35 deg'; now it says the maximum is the grid's edge."""
    import xarray as xr

    from dragfit.validate.findings import tethered_findings

    offsets = np.radians([20.0, 25.0, 30.0, 35.0])
    for force, expect in (([0.030, 0.036, 0.041, 0.0436], "largest at the grid's upper edge, offset 35 deg"),
                          ([0.030, 0.036, 0.041, 0.0400], "peak at offset 30 deg")):
        data = xr.DataArray([force], coords={"amplitude": [np.radians(20.0)], "offset": offsets},
                            dims=("amplitude", "offset"))
        [finding] = tethered_findings(xr.Dataset({"mean_axial_force": data}))
        assert expect in finding["measured"] and finding["reproduced"] == expect.startswith("peak")


def test_the_fig6_caption_states_the_spread_the_data_show():
    """The caption once said lambda_N 'hardly depends on the angle' while the concave arm's segments 2-3
    swing from 0.15 to 0.28 kg/m: now it quotes the spread, per segment, from the case itself."""
    from types import SimpleNamespace

    import xarray as xr

    from dragfit.identify.figures import angle_spread_words
    from dragfit.validate.report import caption

    lam = np.array([[0.50, 0.15, 0.10], [0.52, 0.28, 0.10], [0.51, 0.20, 0.11]])  # (time, segment) [kg/m]
    result = SimpleNamespace(lambda_N=xr.DataArray(lam, dims=("time", "segment")), lambda_N_mean=lam.mean(axis=0),
                             case="concave-1rad")
    words = angle_spread_words(result)
    # ranges: segment 2 (0.28 - 0.15) / 0.21 = 62 %, segment 1 0.02 / 0.51 = 4 %, segment 3 0.01 / 0.1033 = 10 %;
    # standard deviations over the mean: 1.6 %, 25.4 %, 4.6 %, median 5 %
    assert words == ("Here λ_N ranges over the angles by 4 % of its mean (segment 1) to 62 % (segment 2: 0.15 to "
                     "0.28 kg/m), 10 % in the median segment; its standard deviation over the angles is 5 % of the "
                     "mean in the median segment.")
    text = caption("fig6_lambda_N_concave-1rad", {"spread": words})[3]
    assert "hardly" not in text and text.endswith(words)


def test_the_validation_reports_tangential_table_keeps_its_columns():
    """Its header once held `|v_T|^1.5` unescaped, so every row had fewer cells than the header (validation.md)."""
    from dragfit.validate.report import TANGENTIAL_NAMES, markdown

    skills = {name: 0.1 * k for k, name in enumerate(TANGENTIAL_NAMES)}
    result = {"table": "t.json", "transient_window_s": 0.2, "leave_one_out": [], "cases": [],
              "tangential_held_out": [{"case": "convex-1rad", "skill_F_T": skills}]}
    lines = markdown(result, {}).splitlines()
    header = next(line for line in lines if line.startswith("| held out |"))
    rows = [split_row(line) for line in lines[lines.index(header):] if line.startswith("|")]
    assert rows[0] == ["held out", *TANGENTIAL_NAMES.values()] and any("|v_T|^1.5" in c for c in rows[0])
    assert len(rows[2]) == len(rows[0]) and rows[2][0] == "convex-1rad"
