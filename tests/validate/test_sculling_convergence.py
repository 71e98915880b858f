"""Mesh convergence of a sculling series (dragfit.validate.sculling_convergence), on synthetic series.

Independent references: a series whose every force is the generating law's times 1 + c h_k^p
(h_k = 2^(-k/3), the ladder's cell size) has, for every quantity linear in the forces, the
observed order p and the Richardson value of the unscaled case; that value is computed here by
a second path, the sculling validation's own cycle-mean force (dragfit.validate.sculling). A
series whose forces are turned by delta_0 h_k^p about +z has a direction that converges to the
unturned one with order p, while its magnitude does not change at all ("converged").
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from dragfit.cfd import ingest
from dragfit.cfd.motion import Impulsive, Sculling
from dragfit.cli import main
from dragfit.coefficients import load_table
from dragfit.errors import InputError
from dragfit.identify.synthetic import motion_forces
from dragfit.validate.sculling import validate_sculling
from dragfit.validate import sculling_convergence as sc
from tests.motion_cases import write_motion_case

MOTION = Sculling(10.0, 1.0, cycles=3)
LEVELS = (-3, -2, -1, 0)
P = 1.5  # the order the synthetic series converges with [-]
C = 0.3  # the relative error at h = 1 [-]: 30 % at k = 0, so the series is far from converged
DELTA = math.radians(4.0)  # the direction's error at h = 1 [rad]


def h(k):
    return 2.0 ** (-k / 3.0)


def rotate(forces, angle):
    c, s = math.cos(angle), math.sin(angle)
    out = forces.copy()
    out[..., 0], out[..., 1] = c * forces[..., 0] - s * forces[..., 1], s * forces[..., 0] + c * forces[..., 1]
    return out


def write_level(folder, forces, time, k, motion=MOTION):
    write_motion_case(folder, motion, forces, time=time)
    manifest = json.loads((folder / "dragfit-case.json").read_text())
    manifest["resolution"] = f"k{k}"
    (folder / "dragfit-case.json").write_text(json.dumps(manifest))
    # a run's cost record, cells growing 1.5x a level (docs/cfd.md)
    summary = {"cells": int(1e5 * 1.5 ** k), "steps": int(3000 * 1.3 ** k), "cpu_s": 2000.0 * 1.9 ** k,
               "wall_total_s": 2100.0 * 1.9 ** k}
    (folder / "run-summary.json").write_text(json.dumps(summary))
    return folder


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    time = np.linspace(0.0, MOTION.end_time, 2401)[1:]  # 2 ms steps: the 2.9 ms ramps on 1-2 samples
    strip = load_table("strip")
    return time, motion_forces(MOTION, time, strip.lambda_N, strip.lambda_T, None), strip


@pytest.fixture(scope="module")
def scaled_series(base, tmp_path_factory):
    time, forces, _ = base
    root = tmp_path_factory.mktemp("scaled")
    return [write_level(root / f"sculling-k{k}", forces * (1 + C * h(k) ** P), time, k) for k in LEVELS]


def test_a_scaled_series_gives_its_order_and_the_unscaled_values(base, scaled_series, tmp_path):
    time, forces, strip = base
    report = sc.analyse_series(scaled_series, shipped=-1)
    exact = sc.sculling_quantities(ingest([write_level(tmp_path / "exact", forces, time, 5)]))
    # the second path: the sculling validation's cycle-mean force of the unscaled case
    mean = validate_sculling(ingest([tmp_path / "exact"]), strip)["cycle_mean_force_cfd_N"]
    assert exact["force_magnitude_N"] == pytest.approx(math.hypot(*mean), rel=1e-12)
    for key in ("force_magnitude_N", "thrust_30deg_N", "power_impulse_N_s", "recovery_impulse_N_s"):
        est = report["totals"][key]
        assert est["kind"] == "monotone" and est["from_levels"] == ["k-2", "k-1", "k0"], key
        assert est["observed_order"] == pytest.approx(P, rel=1e-9), key
        assert est["extrapolated"] == pytest.approx(exact[key], rel=1e-9), key
        # four levels: the coarser triplet confirms the order (the asymptotic range)
        assert report["coarse_triplet"][key]["observed_order"] == pytest.approx(P, rel=1e-9), key
        # the shipped level's error is its scale factor's, against the Richardson value
        shipped = report["shipped"][key]
        assert shipped["reference"] == "richardson"
        assert shipped["error"] == pytest.approx(C * h(-1) ** P, rel=1e-9), key
    for i, est in enumerate(report["segments"]["F_N_mean_N"]):
        assert est["extrapolated"] == pytest.approx(exact["F_N_mean_N"][i], rel=1e-9)
    # a scale leaves the direction as it is: converged, error 0
    assert report["totals"]["force_direction_deg"]["kind"] == "converged"
    assert report["shipped"]["force_direction_deg"]["error"] == pytest.approx(0.0, abs=1e-9)


def test_the_goal_and_the_cheapest_level_follow_the_errors(scaled_series):
    # errors C h_k^P: 30 % at k0 (h = 1), 44 % at k-1, 0.3 * 2^(2/3 * 1.5) = 60 % at k-2 ... so with a
    # target of 50 % the cheapest level holding it is k-1, with 5 % none of them
    loose = sc.analyse_series(scaled_series, shipped=-1, target=0.5)
    assert [k for k, v in loose["goal"]["thrust_30deg_N"]["levels"].items() if v["holds"]] == ["k-1", "k0"]
    assert loose["goal"]["cheapest_level"] == "k-1" and loose["goal"]["thrust_30deg_N"]["met"]
    strict = sc.analyse_series(scaled_series, shipped=-1, target=0.05)
    assert strict["goal"]["cheapest_level"] is None and not strict["goal"]["thrust_30deg_N"]["met"]
    assert strict["costs"]["k0"]["cells"] == int(1e5)


def test_a_turned_series_gives_the_directions_order(base, tmp_path):
    time, forces, _ = base
    folders = [write_level(tmp_path / f"turned-k{k}", rotate(forces, DELTA * h(k) ** P), time, k) for k in LEVELS]
    report = sc.analyse_series(folders, shipped=-1)
    est = report["totals"]["force_direction_deg"]
    exact = sc.sculling_quantities(ingest([write_level(tmp_path / "exact", forces, time, 5)]))
    assert est["kind"] == "monotone" and est["observed_order"] == pytest.approx(P, rel=1e-6)
    assert est["extrapolated"] == pytest.approx(exact["force_direction_deg"], abs=1e-7)
    # angles are judged in degrees: the shipped level is 4 deg h^P off, above the 2 deg goal
    shipped = report["shipped"]["force_direction_deg"]
    assert shipped["unit"] == "deg" and shipped["error"] == pytest.approx(4.0 * h(-1) ** P, rel=1e-6)
    assert not report["goal"]["force_direction_deg"]["met"]
    assert report["totals"]["force_magnitude_N"]["kind"] == "converged"  # a turn keeps the magnitude


def test_per_cycle_values_see_a_start_up_transient_that_the_totals_leave_out(base, tmp_path):
    # a force of 0.2 N along +x during the first cycle only: cycle 1's mean force moves by 0.2 N, the
    # totals (cycles 2 and 3) and the periodicity (cycle 3 against 2) do not
    time, forces, _ = base
    kicked = forces.copy()
    kicked[time < MOTION.period, 0, 0] += 0.2
    plain = sc.sculling_quantities(ingest([write_level(tmp_path / "plain", forces, time, -1)]))
    q = sc.sculling_quantities(ingest([write_level(tmp_path / "kicked", kicked, time, -1)]))
    assert q["per_cycle"][0]["cycle_mean_force_N"][0] - plain["per_cycle"][0]["cycle_mean_force_N"][0] == \
        pytest.approx(0.2, rel=2e-3)  # the trapezoid's edge sample at the cycle's end
    assert q["force_magnitude_N"] == pytest.approx(plain["force_magnitude_N"], rel=1e-9)
    assert max(sc.periodicity(q).values()) < 1e-9  # law (1) is periodic from the first cycle


def test_a_settings_effect_on_one_cycle(base, tmp_path):
    # a run whose forces are 2 % larger and turned by 0.5 deg from the second cycle on (a stand-in for a
    # smaller time step): on cycle 2 every force total moves by +2 % and the direction by 0.5 deg; a
    # change that touches only the first cycle moves nothing on cycle 2
    time, forces, _ = base
    later = time >= MOTION.period
    changed = forces.copy()
    changed[later] = rotate(1.02 * forces[later], math.radians(0.5))
    kicked = forces.copy()
    kicked[~later, 0, 0] += 0.2
    reference = sc.sculling_quantities(ingest([write_level(tmp_path / "reference", forces, time, -1)]))
    effect = sc.setting_effect(reference, sc.sculling_quantities(ingest([write_level(tmp_path / "v", changed, time, -1)])))
    for key in ("force_magnitude_N", "power_impulse_N_s", "recovery_impulse_N_s"):
        assert effect[key] == pytest.approx(0.02, rel=1e-9), key
    assert effect["force_direction_deg"] == pytest.approx(0.5, rel=1e-9)
    start_only = sc.setting_effect(reference, sc.sculling_quantities(ingest([write_level(tmp_path / "k", kicked, time, -1)])))
    assert max(abs(v) for v in start_only.values()) < 1e-9
    with pytest.raises(InputError, match="cycle: 4; the reference run has 3 cycles"):
        sc.setting_effect(reference, reference, cycle=4)


def test_the_command_reports_a_sculling_series_and_refuses_a_mixed_one(scaled_series, tmp_path, capsys):
    out = tmp_path / "sculling-convergence.json"
    assert main(["cfd", "convergence", *map(str, scaled_series), "--shipped", "k-1", "--out", str(out)]) == 0
    report = json.loads(out.read_text())
    assert report["schema"] == "dragfit.convergence/1" and report["series"] == "sculling"
    err = capsys.readouterr().err
    assert "thrust_30deg_N at k-1" in err and "cheapest level holding 5 %" in err
    impulsive = write_motion_case(tmp_path / "impulsive", Impulsive(1.0), time=np.linspace(0.0, 1.5, 101)[1:])
    assert main(["cfd", "convergence", str(scaled_series[0]), str(impulsive)]) == 2
    assert "either sculling cases or impulsive ones" in capsys.readouterr().err
    other = write_level(tmp_path / "other", np.zeros((100, 10, 3)), np.linspace(0, 1.2, 101)[1:], 1,
                        Sculling(20.0, 1.0, cycles=3))
    with pytest.raises(InputError, match="differ in more than their level"):
        sc.analyse_series([*scaled_series[:3], other], shipped=-1)
