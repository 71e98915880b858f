"""The two-arm rig's thrust over psi (dragfit.validate.two_arm) and its Fig. 14 finding."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from dragfit.cfd import ingest
from dragfit.cfd import tethered_rig as tr
from dragfit.coefficients import load_table
from dragfit.validate import validate
from dragfit.validate.findings import two_arm_findings
from dragfit.validate.sculling import axial_thrust
from dragfit.validate.cfd_band import level_band, read_sculling_band
from dragfit.validate.two_arm import located_peak, pair_series
from tests.roundoff import ulps

CFD_DATA = Path(__file__).resolve().parents[2] / "cfd_data"


@pytest.mark.parametrize("psi_deg, A_deg", [(30, 10), (55, 10), (25, 20)])
def test_the_mirror_arm_adds_the_same_axial_force_and_cancels_the_lateral(psi_deg, A_deg):
    # the other arm is this arm reflected in the symmetry plane: F' = F - 2 (F . n) n; its forward
    # component equals this arm's and its lateral component is opposite (a property of the mirror,
    # not of the data: it holds for any force)
    psi, A = math.radians(psi_deg), math.radians(A_deg)
    forward, lateral = tr.body_axes(psi, A)
    rng = np.random.default_rng(7)
    for F in rng.normal(size=(20, 3)) * [1, 1, 0]:
        mirror = F - 2 * (F @ lateral) * lateral
        # each side is a few dot products and sums of terms up to |F|_1, with cos and sin of psi + A
        # (a few ulps each) in them: 16 roundings of |F|_1 bound them on any CPU and BLAS
        # (tests/roundoff.py); a wrong mirror or axis errs by order |F|
        tol = ulps(16, np.abs(F).sum())
        assert mirror @ forward == pytest.approx(F @ forward, abs=tol)
        assert mirror @ lateral == pytest.approx(-(F @ lateral), abs=tol)
        assert tr.pair_axial_force(F, psi, A) == pytest.approx(F @ forward + mirror @ forward, abs=2 * tol)
        assert tr.pair_axial_force(F, psi, A) == pytest.approx(2 * axial_thrust(F[:2], A, [psi])[0], abs=2 * tol)


def curve(A, offsets, forces, iso=None):
    return [{"amplitude_deg": A, "offset_deg": o, "tank_m": None, "case": f"A{A}-{o}",
             "pair_axial_force_cfd_N": f, "pair_axial_force_law1_N": 2 * f,
             "twice_isolated_axial_force_cfd_N": iso} for o, f in zip(offsets, forces)]


def test_the_series_sorts_the_offsets_and_says_when_the_largest_is_at_an_edge():
    interior, edge = pair_series(curve(10.0, [35, 20, 30, 25], [0.030, 0.020, 0.031, 0.025])
                                 + curve(20.0, [20, 30, 35], [0.02, 0.03, 0.04]))
    assert interior["offsets_deg"] == [20, 25, 30, 35] and interior["peak_offset_deg"] == 30
    assert not interior["peak_at_edge"]
    assert edge["peak_offset_deg"] == 35 and edge["peak_at_edge"]
    tanked = curve(10.0, [30], [0.05])
    tanked[0]["tank_m"] = [0.4, 0.5, 0.5]
    assert pair_series(tanked) == []  # the tank is its own question, not a point of the open-water curve


@pytest.mark.parametrize("second, reproduced", [
    (([20, 30, 35], [0.02, 0.03, 0.025]), True),   # both interior at 30
    (([20, 30, 35], [0.02, 0.03, 0.04]), False),   # A = 20 largest at the edge
    (([20, 25, 35], [0.02, 0.03, 0.012]), False),  # interior, located at 26.4 (+-2.5 without a band)
    (None, False),                                 # one amplitude only
])
def test_the_fig14_finding_needs_an_interior_peak_at_30_for_both_amplitudes(second, reproduced):
    pairs = curve(10.0, [20, 25, 30, 35, 55], [0.02, 0.025, 0.031, 0.03, 0.01])
    if second:
        pairs += curve(20.0, *second)
    (finding,) = two_arm_findings(pair_series(pairs))
    assert finding["kind"] == "data" and finding["figure"] == "Fig. 14"
    assert finding["reproduced"] is reproduced


@pytest.fixture(scope="module")
def bundled_a10():
    return ingest([CFD_DATA / "sculling-A10"])


def test_the_bundled_isolated_arm_as_a_pair_gives_twice_its_thrust(bundled_a10):
    # plumbing, on the bundled isolated run: labelled as a rig at psi = 30 deg its pair force must be
    # twice the isolated arm's thrust at psi = 30 (13.06 mN at k = -1, cfd_data/README.md), its
    # ratio to twice the isolated arm exactly 1, and its segments must add up to the whole arm
    rig = bundled_a10.copy()
    rig.attrs = dict(bundled_a10.attrs, case="as-pair", rig=json.dumps(tr.TwoArmRig(30.0).record(math.radians(10))))
    result = validate([rig, bundled_a10], load_table("bundled"), leave_out=False)
    (pair,) = result["two_arm"]["pairs"]
    assert pair["isolated_case"] == "sculling-A10"
    assert pair["pair_axial_force_cfd_N"] == pytest.approx(2 * 13.06e-3, rel=2e-3)
    assert pair["pair_over_twice_isolated"] == pytest.approx(1.0, abs=1e-12)
    assert sum(pair["pair_segment_axial_force_cfd_N"]) == pytest.approx(pair["pair_axial_force_cfd_N"], rel=1e-9)
    strokes = pair["pair_stroke_axial_impulse_cfd_N_s"]
    period = result["sculling"][0]["period_s"]
    assert (strokes["power"] + strokes["recovery"]) / period == pytest.approx(pair["pair_axial_force_cfd_N"], rel=0.01)
    assert strokes["power"] > 0 > strokes["recovery"]  # the inward power stroke pushes, the recovery drags


TWO_ARM = sorted(p.parent for p in (CFD_DATA / "two-arm").glob("*/dragfit-case.json"))


@pytest.mark.parametrize("case", TWO_ARM, ids=lambda p: p.name)
def test_a_bundled_two_arm_run_kept_its_mesh_valid_and_pushes_forward(case):
    # the mesh passed checkMesh at both ends of the stroke and at every step of the pre-move between
    # them; the pair's cycle-mean force points forward (the inward power stroke, docs/cfd.md)
    summary = json.loads((case / "run-summary.json").read_text())
    extremes = summary["check_mesh_extremes"]
    assert extremes["theta_2A"]["ok"] and extremes["theta_0"]["ok"] and extremes["sweep"]["failed_steps"] == 0
    assert summary["complete"] and summary["solver_finished"]
    result = validate([ingest([case])], load_table("bundled"), leave_out=False)
    (entry,) = result["two_arm"]["pairs"] or result["two_arm"]["far_plane"]  # a pair, or one arm by a far plane
    assert entry.get("pair_axial_force_cfd_N", entry.get("arm_axial_force_cfd_N")) > 0


def test_the_far_plane_run_is_the_pairs_like_for_like_reference():
    # docs/cfd.md "The two-arm rig": the isolated arm beside a far symmetry plane (0.3 m, 15 D), on the
    # rig's own mesh and level, is the reference of the interaction factor pair / (2 x isolated). A
    # consistency check of the two code paths (the pair's reference looked up by motion, the far-plane
    # record's own force), not physics: they must agree to round-off (1e-12 of the force).
    far, pair_case = CFD_DATA / "two-arm" / "far-A10-psi30", CFD_DATA / "two-arm" / "k3-pair-A10-psi30"
    if not far.is_dir():
        pytest.skip("cfd_data/two-arm/far-A10-psi30 not bundled")
    result = validate([ingest([far]), ingest([pair_case])], load_table("bundled"), leave_out=False)
    (pair,), (reference,) = result["two_arm"]["pairs"], result["two_arm"]["far_plane"]
    assert reference["spacing_m"] == pytest.approx(0.6) and pair["isolated_case"] == "far-A10-psi30"
    assert pair["isolated_like_for_like"] and reference["resolution"] == pair["resolution"]
    assert pair["twice_isolated_axial_force_cfd_N"] == pytest.approx(2 * reference["arm_axial_force_cfd_N"], rel=1e-12)
    assert pair["pair_over_twice_isolated"] == pytest.approx(
        pair["pair_axial_force_cfd_N"] / pair["twice_isolated_axial_force_cfd_N"], rel=1e-12)


def test_the_report_has_the_pair_table_and_the_fig14_layout_figure(bundled_a10, tmp_path):
    from dragfit.validate.report import write_report

    rigs = []
    for psi in (20.0, 30.0, 55.0):  # the isolated run labelled as rigs: plumbing, not physics
        rig = bundled_a10.copy()
        rig.attrs = dict(bundled_a10.attrs, case=f"as-pair-{psi:g}",
                         rig=json.dumps(tr.TwoArmRig(psi).record(math.radians(10))))
        rigs.append(rig)
    table = load_table("bundled")
    result = validate([*rigs, bundled_a10], table, leave_out=False)
    (curve,) = result["two_arm"]["series"]
    assert curve["offsets_deg"] == [20.0, 30.0, 55.0] and curve["peak_offset_deg"] == 55.0 and curve["peak_at_edge"]
    written = write_report(result, [*rigs, bundled_a10], table, tmp_path / "report")
    assert written["two_arm"].stat().st_size > 10_000
    text = written["markdown"].read_text()
    assert "## The two-arm rig" in text
    assert "| as-pair-30 | k-1 | 10 | 30 | open water | 26.122 | 26.122 | sculling-A10 (same arm, level) | 1.000 |" in text
    assert "the grid's edge: no peak" in text
    assert "ψ = 20° 1.000, ψ = 30° 1.000, ψ = 55° 1.000" in text  # the interaction factor: the same run


def test_the_located_peak_is_the_parabolas_vertex_and_its_band_holds_it():
    # samples of y = 1 - (psi - 31.7)^2 / 400 at 5 deg: the parabola through three of them is the
    # curve itself, so its vertex is 31.7 to rounding (1e-9 deg: a quotient of sums of ~1e2)
    offsets = [20, 25, 30, 35, 45]
    values = [1 - (p - 31.7) ** 2 / 400 for p in offsets]
    peak = located_peak(offsets, values)
    assert peak["offset_deg"] == pytest.approx(31.7, abs=1e-9) and peak["band_deg"] is None
    banded = located_peak(offsets, values, 0.02)
    lo, hi = banded["band_deg"]
    assert lo < 31.7 < hi and 25 <= lo and hi <= 35  # inside the three offsets it was fitted on
    assert located_peak(offsets, values, 0.04)["band_deg"][1] - located_peak(offsets, values, 0.04)["band_deg"][0] > hi - lo
    assert located_peak(offsets, sorted(values)) is None  # largest at the edge: no peak


def test_each_level_of_the_sculling_series_has_its_own_thrust_band():
    band = read_sculling_band(CFD_DATA / "convergence" / "sculling.json")
    analysis = json.loads((CFD_DATA / "convergence" / "sculling.json").read_text())
    for level in ("k-3", "k-2", "k-1"):
        assert level_band(band, level) == analysis["goal"]["thrust_30deg_N"]["levels"][level]["error_bound"]
    # a dataset records k = -3 as the resolution "smoke": the same level
    assert level_band(band, "smoke") == level_band(band, "k-3") is not None
    assert level_band(band, "k-7") is None and level_band(None, "k-3") is None
