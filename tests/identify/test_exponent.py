"""The speed exponent of law (1) (dragfit.laws.power): known exponents recovered from cases at
different rates, impulsive and sculling (through the real file formats), and intervals on noise."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from dragfit.cfd import ingest, write_forces
from dragfit.cfd.motion import Sculling
from dragfit.cli import main
from dragfit.errors import FitError
from dragfit.geometry import DEFAULT_BENDS, ArmParameters, segment_frames
from dragfit.identify import case_kinematics, rotation_about_z, segment_velocities, synthetic_case
from dragfit.laws.power import fit_exponent
from tests.motion_cases import write_motion_case

LAMBDA = np.linspace(0.5, 0.05, 10)  # [kg/m at n = 2]
N_N = np.linspace(1.7, 2.0, 10)  # the truth's exponents: not 2 (but 2 at the tip), per segment
N_T = 1.5  # Blasius-like skin friction


def power_law(kin, noise=0.0, rng=None, phi=0.9):
    """Return ``kin`` with F_N = -lambda sgn(v) |v|^n_N, F_T = -lambda/3 sgn(v) |v|^1.5 (times AR(1) noise)."""
    v_N, v_T = kin["velocity_N"].values, kin["velocity_T"].values
    F_N = -LAMBDA * np.sign(v_N) * np.abs(v_N) ** N_N
    F_T = -LAMBDA / 3 * np.sign(v_T) * np.abs(v_T) ** N_T
    if noise:
        e = np.empty((2, *F_N.shape))
        e[:, 0] = rng.standard_normal((2, F_N.shape[1]))
        for j in range(1, F_N.shape[0]):
            e[:, j] = phi * e[:, j - 1] + math.sqrt(1 - phi ** 2) * rng.standard_normal((2, F_N.shape[1]))
        F_N, F_T = F_N * (1 + noise * e[0]), F_T * (1 + noise * e[1])
    return kin.assign(F_N=kin["F_N"].copy(data=F_N), F_T=kin["F_T"].copy(data=F_T))


def impulsive(configuration, omega):
    return case_kinematics(synthetic_case(LAMBDA, LAMBDA / 3, configuration, omega))


def test_known_exponents_are_recovered_from_two_rates():
    # a power law at 1 and 2 rad/s (the convex arm's two bundled rates) gives n exactly: the fit
    # is linear in log space, so the recovery is exact to float round-off (1e-9)
    cases = [power_law(impulsive(c, w)) for c in ("straight", "concave") for w in (1.0, 2.0)]
    fit_N, fit_T = fit_exponent(cases, "N"), fit_exponent(cases, "T")
    np.testing.assert_allclose(fit_N.n, N_N, rtol=1e-9)
    np.testing.assert_allclose(fit_N.lambda_n, LAMBDA, rtol=1e-9)
    assert not fit_N.quadratic[:-1].any()  # the exact intervals exclude 2 except at the tip
    fitted = np.isfinite(fit_T.n)
    assert fitted[5:].all() and not fitted[:3].any()  # lambda_T where the concave arm has v_T (segments 6-10)
    np.testing.assert_allclose(fit_T.n[fitted], N_T, rtol=1e-9)


def sculling_forces(motion, time, configuration="straight"):
    """Return (n_time, n, 3) inertial forces of the power law under ``motion`` (as motion_forces, with n)."""
    params = ArmParameters()
    theta, rate, _ = motion.state(time)
    centres, tangents, normals = segment_frames(params, DEFAULT_BENDS[configuration])
    g_N, g_T = segment_velocities(1.0, centres, tangents, normals)
    v_N, v_T = rate[:, None] * g_N, rate[:, None] * g_T
    F_N = -LAMBDA * np.sign(v_N) * np.abs(v_N) ** N_N
    F_T = -LAMBDA / 3 * np.sign(v_T) * np.abs(v_T) ** N_T
    arm = F_N[:, :, None] * normals[None] + F_T[:, :, None] * tangents[None]
    return np.einsum("kab,kib->kia", rotation_about_z(theta), arm)


def test_one_sculling_case_gives_the_exponent_from_its_two_plateaus(tmp_path):
    # the power stroke's plateau (about 6.3 omega) and the recovery's (omega): one sculling case,
    # written as OpenFOAM files and ingested, spans a factor 6 in speed; the ramps are left out
    # (omega_dot != 0), so the fit sees the plateaus only and is exact
    motion = Sculling(20.0, 1.0, cycles=2)
    time = np.linspace(0.0, motion.end_time, 3001)[1:]
    ds = ingest([write_motion_case(tmp_path / "scull", motion, sculling_forces(motion, time), time=time)])
    fit = fit_exponent([case_kinematics(ds)], "N", window=0.0)
    np.testing.assert_allclose(fit.n, N_N, rtol=1e-9)
    assert fit.speed_range[9, 1] / fit.speed_range[9, 0] == pytest.approx(
        motion.plateau_rates[0] / motion.plateau_rates[1], rel=1e-9)


def test_intervals_cover_the_exponent_on_correlated_noise():
    # 3 % multiplicative AR(1) noise (correlated over ~19 samples) on the two-rate straight arm:
    # the nominal 95 % intervals of n cover the truth in at least 80 % of 20 realisations x 10
    # segments (measured 88 %, interval width ~0.04; the block bootstrap undercovers slightly, as for
    # the added mass)
    rng = np.random.default_rng(11)
    base = [impulsive("straight", w) for w in (1.0, 2.0)]
    hits = []
    for k in range(20):
        fit = fit_exponent([power_law(kin, 0.03, rng) for kin in base], "N", n_boot=200, seed=k)
        hits.append((fit.n_ci[:, 0] <= N_N) & (N_N <= fit.n_ci[:, 1]))
    assert np.mean(hits) >= 0.8, np.mean(hits)


def test_one_rate_cannot_give_an_exponent():
    with pytest.raises(FitError, match="no segment's N samples span more than one speed"):
        fit_exponent([power_law(impulsive("straight", 1.0))], "N")


def test_identify_writes_the_exponents(tmp_path):
    # the CLI path: forces files of the two rates -> dragfit identify --exponent -> JSON; the
    # straight arm alone has no tangential velocity, which the JSON says instead of failing
    paths = []
    for w in (1.0, 2.0):
        ds = synthetic_case(LAMBDA, LAMBDA / 3, "straight", w, case=f"straight-{w:g}")
        paths.append(str(write_forces(ds, tmp_path / f"s{w:g}.nc")))
    out = tmp_path / "exponent.json"
    assert main(["identify", *paths, "--out", str(tmp_path / "t.json"), "--exponent", str(out)]) == 0
    doc = json.loads(out.read_text())
    np.testing.assert_allclose([r["n"] for r in doc["F_N"]["segments"]], 2.0, rtol=1e-9)  # law (1) data: n = 2
    assert all(r["quadratic"] for r in doc["F_N"]["segments"][1:])
    assert "span more than one speed" in doc["F_T"]["error"]
