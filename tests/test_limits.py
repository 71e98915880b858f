"""The limits, the output policy and the joint-angle ranges, unit by unit (docs/limits.md)."""

from __future__ import annotations

import json
import math
import os

import pytest

from dragfit import inputs, limits, outputs
from dragfit.errors import FormatError, InputError
from dragfit.limits import LimitError
from dragfit.sim.gaits import Sculling
from dragfit.sim.ranges import check_gait


def test_json_depth_ignores_brackets_inside_strings():
    assert inputs.json_depth('{"a": [1, {"b": "[[[{{{"}], "c": "\\"]]"}') == 3
    assert inputs.json_depth("[]") == 1 and inputs.json_depth('"x"') == 0


def test_deep_json_is_a_limit_error_not_a_recursion_error():
    with pytest.raises(LimitError, match="100,000 levels exceeds the limit of 64.*DRAGFIT_MAX_JSON_DEPTH"):
        inputs.loads_json("[" * 100_000 + "]" * 100_000, "deep.json")
    assert inputs.loads_json(json.dumps([[[1]]]), "ok.json") == [[[1]]]
    with pytest.raises(FormatError, match="bad.json: line 1: not valid JSON"):
        inputs.loads_json("{", "bad.json")


def test_a_limit_is_raised_or_lowered_by_its_variable(monkeypatch):
    limits.check("segments", 100, "n")  # at the limit: accepted
    with pytest.raises(LimitError, match="raise it with the environment variable DRAGFIT_MAX_SEGMENTS=N"):
        limits.check("segments", 101, "n")
    monkeypatch.setenv("DRAGFIT_MAX_SEGMENTS", "200")
    limits.check("segments", 200, "n")
    monkeypatch.setenv("DRAGFIT_MAX_SEGMENTS", "many")
    with pytest.raises(InputError, match="DRAGFIT_MAX_SEGMENTS='many': expected a whole number > 0"):
        limits.check("segments", 1, "n")


def test_an_option_limit_names_the_option():
    with pytest.raises(LimitError, match="10 runs exceeds the limit of 9 .*raise it with --max-runs N"):
        limits.check("runs", 10, "grid", "--max-runs", 9)


def test_line_length_is_checked_exactly_and_names_the_line(monkeypatch):
    """A line of L bytes passes at limit L, L + 1 fails, and the message gives its 1-based number."""
    monkeypatch.setenv("DRAGFIT_MAX_LINE_BYTES", "10")
    limits.check_lines(b"0123456789\n" * 50, "f")
    with pytest.raises(LimitError, match="f: line 31: longer than the limit of 10 bytes"):
        limits.check_lines(b"0123456789\n" * 30 + b"0123456789X\n" + b"1\n", "f")
    with pytest.raises(FormatError, match="f: line 2: NUL byte"):
        limits.check_lines(b"1 2\n3 \x00\n", "f")


def _sculling(A_deg, psi_deg):
    return Sculling(math.radians(A_deg), math.radians(psi_deg), 1.0)


def test_joint_ranges_refuse_the_body_and_past_180_degrees():
    """phi_1 spans [psi - A, psi + A] exactly (sampled at the reversals): the bounds are sharp."""
    assert check_gait(_sculling(45, -45)) is not None  # psi - A = -90: the edge of the body, allowed (warned)
    with pytest.raises(InputError, match="below -90 deg segment 1 points into the body"):
        check_gait(_sculling(45.001, -45))
    check_gait(_sculling(90, 90))  # psi + A = 180: pointing straight forward, allowed
    with pytest.raises(InputError, match="reaches 180.001 deg"):
        check_gait(_sculling(90.001, 90))


def test_crossing_warning_matches_the_geometry():
    """A straight arm from the anchor at y = W/2 = 0.05 m, length L = 0.2 m, reaches the body axis
    when sin(-Phi) > W / (2 L) = 0.25, i.e. Phi < -14.4775 deg (docs/model.md 5)."""
    edge = math.degrees(math.asin(0.25))
    assert check_gait(_sculling(20, 20 - edge + 0.01)) is None
    assert "cross the body axis" in check_gait(_sculling(20, 20 - edge - 0.01))


def test_outputs_refuse_a_folder_that_cannot_be_written(tmp_path, monkeypatch):
    """As root every folder is writable, so the permission is simulated at os.access."""
    monkeypatch.setattr(outputs.os, "access", lambda path, mode: False)
    with pytest.raises(InputError, match="cannot be written \\(permission denied\\)"):
        outputs.check_file_target("--out", tmp_path / "x.nc")


def test_outputs_see_the_same_file_through_a_link(tmp_path):
    (tmp_path / "in.out").write_text("1")
    os.symlink(tmp_path / "in.out", tmp_path / "alias.out")
    with pytest.raises(InputError, match="is the input"):
        outputs.check_outputs([tmp_path / "in.out"], [("--out", tmp_path / "alias.out")])
    outputs.check_outputs([tmp_path / "in.out"], [("--out", tmp_path / "new.nc"), ("--csv", None)])
