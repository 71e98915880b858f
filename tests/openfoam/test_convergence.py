"""The mesh-convergence reports of cfd_data/convergence/ are what `dragfit cfd convergence` computes.

Each JSON report there was written by the command from the case folders it lists
(``case_folders``, relative to the repository root); recomputing it from the committed force files
must give the same numbers (rounding only: the same code on the same files), so the published
orders, GCIs and shipped-level errors cannot drift from the data behind them.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from dragfit.cfd.openfoam_case import resolution_mesh
from dragfit.identify.grid_convergence import analyse_series
from dragfit.validate import sculling_convergence

REPO = Path(__file__).resolve().parents[2]
REPORTS = sorted((REPO / "cfd_data" / "convergence").glob("*.json"))


def assert_same(a, b, where="report"):
    if isinstance(a, dict):
        assert set(a) == set(b), where
        for key in a:
            assert_same(a[key], b[key], f"{where}.{key}")
    elif isinstance(a, list):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same(x, y, f"{where}[{i}]")
    elif isinstance(a, float) and isinstance(b, float):
        # the committed reports were computed on another machine: the fits (least squares, Richardson
        # extrapolation) carry the inputs' round-off times their condition, far below 1e-9 relative on
        # these series. Their zeros are a level's difference from itself: exact, so no abs_tol
        assert math.isclose(a, b, rel_tol=1e-9), where
    else:
        assert a == b, where


def test_there_are_reports_for_both_series():
    assert {p.name for p in REPORTS} >= {"convergence.json", "no-layers.json", "sculling.json"}


@pytest.mark.parametrize("report", REPORTS, ids=lambda p: p.name)
def test_report_is_what_the_command_computes_from_its_cases(report, monkeypatch):
    stored = json.loads(report.read_text())
    monkeypatch.chdir(REPO)
    shipped = resolution_mesh(stored["shipped"]["level"]).k
    if stored.get("series") == "sculling":  # a prescribed-motion series (dragfit.validate.sculling_convergence)
        fresh = sculling_convergence.analyse_series(stored["case_folders"], shipped, stored["goal"]["target"],
                                                    stored["goal"]["angle_target_deg"])
    else:
        fresh = analyse_series(stored["case_folders"], shipped, stored["goal"]["target"], stored["window_s"])
    assert_same(json.loads(json.dumps(fresh)), stored)
