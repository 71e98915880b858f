"""Identification through the real pipeline: known table -> geometry -> rotation kinematics -> forces
in OpenFOAM / Fluent / CSV files -> the cfd readers -> NetCDF -> identify.

The independent reference is the table the synthetic forces were made from (conftest.py): law (1)
plus the straight-arm coupling, so the paper's method (docs/model.md 3, Section IV) must give it back.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from dragfit.errors import FitError, InputError, SuspectResultWarning
from dragfit.geometry import ArmParameters
from dragfit.identify import identify, synthetic_case


def test_known_table_is_recovered_through_export_files(paper_cases, truth, relative_error):
    # No noise; the transient (gone at 0.15 s) lies inside the default 0.2 s window; files are written
    # in shortest round-trip form: the only error left is float rounding. 1e-6 is the bound.
    result = identify(paper_cases)
    table = result.table
    assert relative_error(table.lambda_N, truth["lambda_N"]) < 1e-6
    assert relative_error(table.lambda_T, truth["lambda_T"]) < 1e-6
    assert result.ratio == pytest.approx(truth["ratio"], rel=1e-6)  # measured, not the paper's 3.2
    assert "data" in table.method["tangential_ratio_source"]
    # the paper's segments (Section IV-B): concave 6-10, convex 8-10
    tangential = {c["case"]: c["tangential_segments"] for c in table.method["cases"]}
    assert tangential == {"straight-1rad": [], "concave-1rad": [6, 7, 8, 9, 10],
                          "convex-1rad": [8, 9, 10], "convex-2rad": [8, 9, 10]}
    assert list(table.segments["lambda_T_source"]) == ["extrapolated"] * 5 + ["cfd"] * 5
    # both readings of r give the true ratio on exact data (they part only where the ratio varies)
    for value in table.method["tangential_ratio_estimates"].values():
        assert value == pytest.approx(truth["ratio"], rel=1e-6)
    # the straight arm's coupling is measured: kappa / c = 0.1 lambda_N / c
    np.testing.assert_allclose(result.kappa_norm * table.c, truth["kappa"], rtol=1e-6)
    # the second estimator agrees with the truth and with the first: no disagreements
    np.testing.assert_allclose(result.lsq.lambda_N_norm * table.c, truth["lambda_N"], rtol=1e-6)
    np.testing.assert_allclose(result.lsq.lambda_T_norm * table.c, truth["lambda_T"], rtol=1e-6)
    assert result.disagreements == []
    # lambda~ = lambda / c collapses the cases (Fig. 7): every case's normalised values are equal
    for case in result.cases:
        np.testing.assert_allclose(case.lambda_N_norm, result.lambda_N_norm, rtol=1e-6)


def test_noisy_cases_fall_within_the_intervals(truth, tmp_path, cases_factory):
    # 2 % white Gaussian noise per sample (relative to each segment's force), fixed seeds. With correct
    # 95 % intervals, each of the 20 coefficients is covered with probability 0.95; at least 17 of 20
    # fails by chance with probability < 2 % (binomial), so a real under-coverage is caught. The
    # correlated-noise coverage study over many seeds is tests/identify/test_coverage.py.
    cases = cases_factory(truth, tmp_path, noise=0.02, seed=11)
    result = identify(cases, n_boot=300, seed=5)
    table = result.table
    covered = 0
    for kind in ("N", "T"):
        ci, true = table.ci(kind), truth[f"lambda_{kind}"]
        covered += int(np.sum((ci[:, 0] <= true) & (true <= ci[:, 1])))
    assert covered >= 17, covered
    # white noise: the automatic block length is one sample in every case
    assert set(table.method["uncertainty"]["bootstrap"]["block_samples"].values()) == {1}
    # the least-squares cross-check's lambda_N intervals (sampling only) cover too, and are not
    # vacuous: half-widths below 5 % (2 % noise averaged over about 360 samples)
    ls_ci = result.lsq.lambda_N_norm_ci * table.c[:, None]
    assert np.sum((ls_ci[:, 0] <= truth["lambda_N"]) & (truth["lambda_N"] <= ls_ci[:, 1])) >= 8
    width = (result.lsq.lambda_N_norm_ci[:, 1] - result.lsq.lambda_N_norm_ci[:, 0]) / result.lsq.lambda_N_norm
    assert np.all(width < 0.1) and np.all(width > 0)
    # the per-angle (paper) estimate of lambda_N is within 2 % too (the same noise averaged per case)
    np.testing.assert_allclose(table.lambda_N, truth["lambda_N"], rtol=0.02)


def test_tangential_segments_by_list_or_threshold(paper_cases, truth, relative_error):
    # An explicit list (by case name, then by configuration) replaces the paper's; the threshold rule
    # |v_T|/|v| > 0.3 gives concave 5-10, convex 9-10 (test_kinematics). Exact data: every choice
    # recovers the truth (rounding, 1e-6), and the method records what was used.
    chosen = identify(paper_cases, n_boot=10, tangential_segments={"convex-2rad": [10], "convex": [9, 10]})
    used = {c["case"]: c["tangential_segments"] for c in chosen.table.method["cases"]}
    assert used["convex-2rad"] == [10] and used["convex-1rad"] == [9, 10] and used["concave-1rad"] == [6, 7, 8, 9, 10]
    threshold = identify(paper_cases, n_boot=10, tangential_threshold=0.3)
    used = {c["case"]: c["tangential_segments"] for c in threshold.table.method["cases"]}
    assert used["concave-1rad"] == [5, 6, 7, 8, 9, 10] and used["convex-1rad"] == [9, 10]
    assert threshold.table.method["tangential_selection"] == "threshold"
    for result in (chosen, threshold):
        assert relative_error(result.table.lambda_T, truth["lambda_T"]) < 1e-6
    with pytest.raises(FitError, match="case concave-1rad: tangential segments \\[11\\]"):
        identify(paper_cases, n_boot=10, tangential_segments={"concave": [10, 11]})


def test_the_two_ratio_estimators():
    # r of the paper read two ways over the same segments; a hand-computed example: lambda~_N = (2, 4),
    # lambda~_T = (1, 1) -> ratio of means 6/2 = 3, mean of ratios (2 + 4)/2 = 3; lambda~_T = (1, 0.5)
    # -> 6/1.5 = 4 against (2 + 8)/2 = 5 (the small lambda~_T weighs more in the mean of ratios).
    from dragfit.identify import tangential_ratio

    N, T = np.array([2.0, 4.0]), np.array([1.0, 0.5])
    assert tangential_ratio(N, T, [1, 2], "ratio_of_means") == pytest.approx(4.0)
    assert tangential_ratio(N, T, [1, 2], "mean_of_ratios") == pytest.approx(5.0)
    assert tangential_ratio(N, np.ones(2), [1, 2], "mean_of_ratios") == pytest.approx(3.0)


def test_coefficients_do_not_depend_on_omega(truth, relative_error):
    # Law (1) scales every force with omega^2 and every v^2 with omega^2: lambda is the same at 1 and
    # 2 rad/s. Rounding only (1e-9).
    slow = identify([synthetic_case(truth["lambda_N"], truth["lambda_T"], cfg, 1.0, kappa=truth["kappa"])
                     for cfg in ("straight", "convex")])
    fast = identify([synthetic_case(truth["lambda_N"], truth["lambda_T"], cfg, 2.0, kappa=truth["kappa"])
                     for cfg in ("straight", "convex")])
    assert relative_error(fast.table.lambda_N, slow.table.lambda_N) < 1e-9
    assert relative_error(fast.table.lambda_T, slow.table.lambda_T) < 1e-9


def test_a_rigid_rotation_of_the_cfd_frame_changes_nothing(truth, relative_error):
    # The same flow seen in a CFD frame turned by 0.7 rad about the rotation axis (the arm starts at
    # theta = 0.7), or given in the rotating (MRF) frame instead of the inertial one: identical results.
    def run(**kwargs):
        return identify([synthetic_case(truth["lambda_N"], truth["lambda_T"], cfg, 1.0, kappa=truth["kappa"],
                                        noise=0.01, seed=k, **kwargs)
                         for k, cfg in enumerate(("straight", "concave"))], n_boot=20)
    base, turned, rotating = run(), run(theta0=0.7), run(frame="rotating")
    for other in (turned, rotating):
        assert relative_error(other.table.lambda_N, base.table.lambda_N) < 1e-9
        assert relative_error(other.table.lambda_T, base.table.lambda_T) < 1e-9


def test_the_transient_window_excludes_the_impulsive_start(paper_cases, truth, relative_error):
    # The synthetic transient triples the normal force at t = 0 and vanishes at 0.15 s: with no window
    # it biases lambda_N by several percent, with any window >= 0.15 s it is gone (rounding, 1e-6).
    biased = identify(paper_cases, transient_window=0.0, n_boot=20)
    assert relative_error(biased.table.lambda_N, truth["lambda_N"]) > 0.01
    clean = identify(paper_cases, transient_window=0.15, n_boot=20)
    assert relative_error(clean.table.lambda_N, truth["lambda_N"]) < 1e-6
    assert clean.table.method["transient_window_s"] == 0.15


def test_without_bent_arms_the_ratio_falls_back_to_the_papers(paper_cases, truth):
    # Only the straight arm: no tangential data, r = 3.2 (Section IV-B) and the method says so
    result = identify(paper_cases[:1], n_boot=20)
    assert result.ratio == 3.2
    assert "3.2" in result.table.method["tangential_ratio_source"]
    assert set(result.table.segments["lambda_T_source"]) == {"extrapolated"}
    np.testing.assert_allclose(result.table.lambda_T, truth["lambda_N"] / 3.2, rtol=1e-6)


def test_without_the_straight_arm_the_bent_arms_give_no_tangential_data_by_default(truth):
    # docs/coefficients.md: without a straight case the coupling kappa v_N^2 cannot be subtracted, so
    # by default the bent arms' F_T are set aside and lambda_T = lambda~_N c / 3.2 everywhere, with a
    # warning that says why (the bundled convex-2rad alone would otherwise give r = 0.35)
    bent = [synthetic_case(truth["lambda_N"], truth["lambda_T"], cfg, w, kappa=-truth["kappa"])
            for cfg, w in (("concave", 1.0), ("convex", 1.0))]
    for lists in (None, {}):  # {}: the command line's default, no --tangential-segments given
        with pytest.warns(SuspectResultWarning, match="no straight-arm case given") as caught:
            result = identify(bent, n_boot=20, tangential_segments=lists)
        assert len(caught) == 1
        assert result.ratio == 3.2 and "no straight-arm case" in result.table.method["tangential_ratio_source"]
        assert set(result.table.segments["lambda_T_source"]) == {"extrapolated"}
        # (lambda~_N / 3.2) c against (lambda~_N c) / 3.2: a few roundings, far inside 1e-12
        np.testing.assert_allclose(result.table.lambda_T, result.table.lambda_N / 3.2, rtol=1e-12)
        assert result.table.method["warnings"] == [str(caught[0].message)]


def test_without_the_straight_arm_named_segments_are_used_uncorrected_with_a_warning(paper_cases, truth):
    # Leaving out the straight case leaves the coupling kappa v_N^2 in the bent arms' F_T. With the
    # coupling along -t it adds to the drag: lambda_T comes out far too large (by more than 10 % at
    # segment 5, where v_T is smallest), which is why the paper subtracts it; the method records it,
    # and says so in a warning.
    bent = [synthetic_case(truth["lambda_N"], truth["lambda_T"], cfg, w, kappa=-truth["kappa"])
            for cfg, w in (("concave", 1.0), ("convex", 1.0))]
    with pytest.warns(SuspectResultWarning, match=r"lambda_T of concave-1rad segments \[.*include the "
                                                  "normal-to-tangential coupling"):
        result = identify(bent, n_boot=20, tangential_threshold=0.3)
    assert result.table.method["coupling_subtracted"] is False
    assert result.table.lambda_T[4] / truth["lambda_T"][4] - 1 > 0.1
    assert "include the normal-to-tangential coupling" in result.table.method["warnings"][0]
    # with the coupling along +t it outweighs the drag at segment 5: the fit cannot be done there,
    # and the error names the segment and the case
    with pytest.raises(FitError, match="segment 5, cases concave-1rad: mean lambda~_T"):
        identify(paper_cases[1:], n_boot=20, tangential_threshold=0.3)


def test_fit_errors_name_segment_and_case(truth):
    ds = synthetic_case(truth["lambda_N"], truth["lambda_T"], "straight", 1.0)
    with pytest.raises(FitError, match="case straight-1rad: no samples after the transient window 5 s"):
        identify([ds], transient_window=5.0)
    pushed = ds.copy(deep=True)
    pushed["force"].values[:, 2, :] *= -1.0  # segment 3 pushed forward by the fluid
    with pytest.raises(FitError, match="segment 3, case straight-1rad: mean lambda_N"):
        identify([pushed])


def test_cases_of_different_arms_are_rejected(truth):
    a = synthetic_case(truth["lambda_N"], truth["lambda_T"], "straight", 1.0)
    b = synthetic_case(truth["lambda_N"], truth["lambda_T"], "concave", 1.0,
                       params=ArmParameters(D=0.03), case="thick")
    with pytest.raises(InputError, match="case thick: arm parameter D"):
        identify([a, b])
    with pytest.raises(InputError, match="repeat"):
        identify([a, a])


@pytest.mark.parametrize("kwargs, field", [({"transient_window": -1.0}, "transient window"),
                                           ({"tangential_threshold": 1.5}, "tangential threshold"),
                                           ({"n_boot": 3}, "n_boot")])
def test_bad_options_are_rejected(truth, kwargs, field):
    ds = synthetic_case(truth["lambda_N"], truth["lambda_T"], "straight", 1.0)
    with pytest.raises(InputError, match=field):
        identify([ds], **kwargs)


def test_disagreement_between_the_estimators_is_reported(truth):
    # Data that break law (1) at segment 6: of four straight cases, the 3 rad/s one has 50 % more
    # force there. The per-angle method averages the cases alike (1.125 x the truth), least squares
    # weights by m v^4 (81:1 per sample), so the fast case dominates it (about 1.47 x). The spread
    # of the four case values (1, 1, 1, 1.5) gives a combined 95 % interval of 1.125 -+ 0.245 x:
    # least squares falls outside it at segment 6 and nowhere else (the rest follows the law exactly).
    cases = [synthetic_case(truth["lambda_N"], truth["lambda_T"], "straight", w, case=f"straight-{k}")
             for k, w in enumerate((1.0, 1.0, 1.0, 3.0))]
    cases[3]["force"].values[:, 5, :] *= 1.5
    result = identify(cases, n_boot=50)
    assert [(d["segment"], d["coefficient"]) for d in result.disagreements] == [(6, "lambda_N_norm")]
    m = np.array([c["samples_used"] for c in result.table.method["cases"]])
    w = m * np.array([1.0, 1.0, 1.0, 81.0])
    assert result.disagreements[0]["least_squares"] == pytest.approx(
        (w[:3].sum() + 1.5 * w[3]) / w.sum() * truth["lambda_N"][5] / result.table.c[5], rel=1e-9)
    assert result.disagreements[0]["per_angle"] == pytest.approx(1.125 * truth["lambda_N"][5] / result.table.c[5],
                                                                 rel=1e-9)
    assert result.table.method["disagreements"] == result.disagreements
    # two cases (1 and 1.5 x): any weighted mean lies inside the combined interval, nothing is flagged
    assert identify([cases[0], cases[3]], n_boot=50).disagreements == []


def test_block_bootstrap_keeps_case_sizes_and_the_standard_error_of_a_mean():
    # Reference: the standard error sigma / sqrt(m) of the mean of iid samples. Circular blocks of
    # m^(1/3) bias the variance low by about block / m (3 % here); averaged over 200 data sets the
    # bootstrap standard error must land within 6 % of the analytic one.
    from dragfit.identify import block_bootstrap_weights

    rng = np.random.default_rng(0)
    W = block_bootstrap_weights([300, 50], 40, rng)
    np.testing.assert_array_equal(W[:, :300].sum(axis=1), 300)
    np.testing.assert_array_equal(W[:, 300:].sum(axis=1), 50)
    ratios = []
    for _ in range(200):
        y = rng.standard_normal(300)
        ratios.append(np.std(block_bootstrap_weights([300], 200, rng) @ y / 300) * np.sqrt(300))
    assert np.mean(ratios) == pytest.approx(1.0, abs=0.06)


def test_per_angle_coefficients_follow_the_forces_sample_by_sample(truth):
    # Fig. 6 plots lambda_N(theta): each value must be -F_N / v_N^2 of the same time and segment.
    # Reference: the kinematics' own F_N and v_N, recombined by hand; a force ramping with time
    # makes any mix-up of time and segment visible. Exact up to rounding.
    ds = synthetic_case(truth["lambda_N"], truth["lambda_T"], "straight", 1.0)
    ds["force"] = ds["force"] * (1.0 + ds["time"])
    result = identify([ds], n_boot=10)
    lam = result.cases[0].lambda_N
    assert lam.dims == ("time", "segment")
    kin = result.cases[0].kinematics.sel(time=lam["time"])
    np.testing.assert_allclose(lam.values, -kin["F_N"].values / kin["v_N"].values[None, :] ** 2, rtol=1e-12)
    np.testing.assert_allclose(lam.values, truth["lambda_N"][None, :] * (1.0 + lam["time"].values[:, None]),
                               rtol=1e-9)


@settings(max_examples=15, deadline=None)
@given(lam=st.lists(st.floats(0.005, 1.0), min_size=10, max_size=10), ratio=st.floats(1.5, 5.0),
       coupling=st.floats(-0.2, 0.2), omega=st.sampled_from([-2.0, -0.7, 0.5, 1.0, 3.0]))
def test_any_table_is_recovered_at_any_rotation_rate(lam, ratio, coupling, omega):
    # Property: for every positive table, coupling and rotation sense and rate, exact data give the
    # table back (rounding only, 1e-6) and r = lambda~_N / lambda~_T is measured as the true ratio.
    lam_N = np.asarray(lam)
    cases = [synthetic_case(lam_N, lam_N / ratio, cfg, omega, kappa=coupling * lam_N, time=np.linspace(0.0, 1.0, 41))
             for cfg in ("straight", "concave", "convex")]
    result = identify(cases, n_boot=10)
    np.testing.assert_allclose(result.table.lambda_N, lam_N, rtol=1e-6)
    np.testing.assert_allclose(result.table.lambda_T, lam_N / ratio, rtol=1e-6)
    assert result.ratio == pytest.approx(ratio, rel=1e-6)
