"""The Morison fit (dragfit.laws.added_mass): known lambda_N and added mass recovered through the real
file formats, and the coverage of its intervals on correlated noise."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from dragfit.cfd import ingest
from dragfit.cfd.motion import Oscillation, Sculling
from dragfit.coefficients import load_table
from dragfit.errors import FitError
from dragfit.geometry import ArmParameters
from dragfit.identify import case_kinematics, synthetic_case
from dragfit.stats import correlation_block
from dragfit.laws.added_mass import morison_fit, potential_added_mass, stokes_wang_added_mass
from dragfit.identify.synthetic import motion_forces
from tests.motion_cases import write_motion_case
from tests.roundoff import ulps

PARAMS = ArmParameters()
C_A = 0.8  # [-] the truth's added-mass coefficient: not potential flow's 1, so the two cannot be confused


def truth():
    """Return ``(lambda_N, lambda_T [kg/m], m_a [kg])``: the bundled table and C_a = 0.8 of a cylinder."""
    table = load_table("bundled")
    s = (np.arange(10) + 0.5) * PARAMS.segment_length
    mass = C_A * potential_added_mass(PARAMS.diameter(s), np.full(10, PARAMS.segment_length), 1000.0)
    return table.lambda_N, table.lambda_T, mass


def motion_case(folder, motion, configuration="straight", n_time=2001):
    lam_N, lam_T, mass = truth()
    time = np.linspace(0.0, motion.end_time, n_time)[1:]
    forces = motion_forces(motion, time, lam_N, lam_T, mass, configuration=configuration)
    return ingest([write_motion_case(folder, motion, forces, configuration=configuration, time=time)])


@pytest.fixture(scope="module")
def oscillation(tmp_path_factory):
    return motion_case(tmp_path_factory.mktemp("osc") / "oscillation-20", Oscillation(20.0, 0.5, 2))


def test_potential_added_mass_of_a_cylinder():
    # rho pi d^2 l / 4: a 2 cm x 2 cm water cylinder holds 6.283e-3 kg (arithmetic, by hand)
    # the same product of five factors, maybe in another order: a few roundings (tests/roundoff.py)
    assert potential_added_mass([0.02], [0.02], 1000.0)[0] == pytest.approx(1000 * math.pi * 0.02 ** 3 / 4, rel=ulps(8))


def test_stokes_wang_added_mass_by_hand_and_its_inviscid_limit():
    # beta = d^2 f / nu = 100 (d = 1 cm, f = 1 Hz, nu = 1e-6): pi beta = 314.159...,
    # 1 + 4 / 17.7245 + 1 / 5568.3 = 1 + 0.225676 + 0.000180 = 1.225856 by hand; beta -> infinity: 1
    assert stokes_wang_added_mass([0.01], 1.0)[0] == pytest.approx(1.225856, abs=2e-6)
    assert stokes_wang_added_mass([1.0], 1.0e3)[0] == pytest.approx(1.0, abs=1e-4)


def test_oscillation_alone_recovers_lambda_N_and_the_added_mass(oscillation):
    # the test: synthetic Morison forces on a known table, written as OpenFOAM v1912
    # force.dat with a case manifest, ingested, recover lambda_N and m_a to 1e-4 (the files keep
    # repr precision, so the recovery is exact to ~1e-12; 1e-4 is the bar)
    lam_N, _, mass = truth()
    fit = morison_fit([case_kinematics(oscillation)])
    np.testing.assert_allclose(fit.lambda_N, lam_N, rtol=1e-4)
    np.testing.assert_allclose(fit.added_mass_N, mass, rtol=1e-4)
    np.testing.assert_allclose(fit.C_a_N, C_A, rtol=1e-4)
    assert np.all(fit.rms_N < 1e-9)


def test_sculling_of_a_bent_arm_recovers_them_too(tmp_path):
    # sculling: the acceleration is confined to the ramps (5 % of the power stroke); the concave
    # arm adds tangential velocities, whose law (1) force the normal fit must not absorb
    lam_N, _, mass = truth()
    ds = motion_case(tmp_path / "sculling", Sculling(20.0, 1.0, 2), configuration="concave", n_time=3001)
    fit = morison_fit([case_kinematics(ds)])
    np.testing.assert_allclose(fit.lambda_N, lam_N, rtol=1e-4)
    np.testing.assert_allclose(fit.added_mass_N, mass, rtol=1e-4)


def ar1(rng, shape, phi):
    """Return unit-variance AR(1) noise along axis 0 (correlation phi per sample)."""
    e = np.empty(shape)
    e[0] = rng.standard_normal(shape[1:])
    for j in range(1, shape[0]):
        e[j] = phi * e[j - 1] + math.sqrt(1 - phi ** 2) * rng.standard_normal(shape[1:])
    return e


def test_intervals_cover_on_correlated_noise(oscillation):
    # realistic CFD noise is serially correlated: AR(1) at phi = 0.9 per sample (integrated
    # correlation time 19 samples, 1 % of the run), 5 % of each segment's RMS force. Over 30
    # realisations x 10 segments the nominal 95 % intervals must cover the truth at least 80 % of
    # the time; measured 89 % for both. With the usual block length samples^(1/3) = 13 instead
    # of the correlation-based one they covered 81 % (phi = 0.9) and 66-70 % (phi = 0.95); a percentile
    # block bootstrap is known to undercover slightly, hence the 80 % bar and not 95 %
    lam_N, _, mass = truth()
    rng = np.random.default_rng(7)
    force = oscillation["force"].values
    scale = 0.05 * np.sqrt((force ** 2).sum(axis=-1).mean(axis=0))  # (n,) [N]
    hits = []
    for k in range(30):
        noisy = oscillation.copy()
        noisy["force"] = oscillation["force"].copy(data=force + ar1(rng, force.shape, 0.9) * scale[None, :, None])
        fit = morison_fit([case_kinematics(noisy)], seed=k, n_boot=200)
        hits.append([(fit.lambda_N_ci[:, 0] <= lam_N) & (lam_N <= fit.lambda_N_ci[:, 1]),
                     (fit.added_mass_N_ci[:, 0] <= mass) & (mass <= fit.added_mass_N_ci[:, 1])])
    coverage = np.asarray(hits).mean(axis=(0, 2))
    assert np.all(coverage >= 0.8), coverage


def test_correlation_block_follows_the_correlation():
    # AR(1): tau = (1 + phi) / (1 - phi) = 19 at phi = 0.9, so the block is about 38 samples; white
    # noise keeps the samples^(1/3) floor (13 for 2000). Tolerance: the estimate of tau from 2000
    # samples scatters by ~20 %
    rng = np.random.default_rng(3)
    assert 28 <= correlation_block(ar1(rng, (2000, 10), 0.9)) <= 50
    assert correlation_block(rng.standard_normal((2000, 10))) == 13


def test_impulsive_cases_alone_cannot_give_an_added_mass():
    # constant omega: dv_N/dt = 0 in every sample, so m_a is not identifiable; one FitError naming it
    kin = case_kinematics(synthetic_case(np.ones(10), np.ones(10), "straight", 1.0))
    with pytest.raises(FitError, match="segment 1, cases straight-1rad: the Morison fit is ill-conditioned"):
        morison_fit([kin])


def test_identify_command_on_an_oscillation_alone(oscillation, tmp_path, capsys):
    # `dragfit identify` on one oscillation case: lambda_N and the added mass per segment (JSON)
    from dragfit.cfd import write_forces
    from dragfit.cli import main

    lam_N, _, mass = truth()
    nc = write_forces(oscillation, tmp_path / "osc.nc")
    out = tmp_path / "added-mass.json"
    assert main(["identify", str(nc), "--out", str(out), "--transient-window", "0"]) == 0
    doc = json.loads(out.read_text())
    assert doc["schema"] == "dragfit.added-mass/1" and doc["units"]["added_mass_N"] == "kg"
    np.testing.assert_allclose([r["lambda_N"] for r in doc["segments"]], lam_N, rtol=1e-4)
    np.testing.assert_allclose([r["added_mass_N"] for r in doc["segments"]], mass, rtol=1e-4)
    assert main(["identify", str(nc), "--out", str(tmp_path / "x.json"), "--csv", str(tmp_path / "x.csv")]) == 2
    assert "--csv: the inputs all have a prescribed motion" in capsys.readouterr().err


def test_table_carries_the_added_mass_through_every_format(oscillation, tmp_path):
    # with impulsive cases beside it, the table is law (1)'s and gains added_mass_N, C_a_N; JSON,
    # CSV and NetCDF keep them exactly (round trip), and a table without them still reads (v1)
    from dragfit.coefficients import read_any, write_csv, write_netcdf, write_table
    from dragfit.identify import identify

    lam_N, lam_T, mass = truth()
    cases = [synthetic_case(lam_N, lam_T, "straight", 1.0), synthetic_case(lam_N, lam_T, "concave", 1.0)]
    table = identify([*cases, oscillation], n_boot=20).table
    np.testing.assert_allclose(table.added_mass_N, mass, rtol=1e-4)
    np.testing.assert_allclose(table.segments["C_a_N"], C_A, rtol=1e-4)
    np.testing.assert_allclose(table.lambda_N, lam_N, rtol=1e-9)  # law (1) from the impulsive cases alone
    for write, suffix in ((write_table, "json"), (write_csv, "csv"), (write_netcdf, "nc")):
        back = read_any(write(table, tmp_path / f"t.{suffix}"))
        np.testing.assert_array_equal(back.added_mass_N, table.added_mass_N)
        np.testing.assert_array_equal(back.segments["C_a_N"], table.segments["C_a_N"])
    plain = identify(cases, n_boot=20).table
    assert plain.added_mass_N is None and "added_mass_N" not in plain.to_dict()["segments"][0]
    assert read_any(write_table(plain, tmp_path / "plain.json")).added_mass_N is None
