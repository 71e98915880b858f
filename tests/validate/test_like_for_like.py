"""Law (1) against the sculling CFD like for like (dragfit.validate.like_for_like), on synthetic arm variants.

Each variant's "CFD" is law (1) itself: its impulsive run from a table lambda_N, its sculling run from
that table scaled by a known factor s (a stand-in for what the real flow does beyond law (1)). Law (1)
is linear in lambda_N, so the ratio CFD / law (1) must be s exactly for every quantity: a bookkeeping
check (that the arm's own lambda_N are identified from its impulsive run and that each quantity is
taken from the same cycles of CFD and model), which holds by that linearity and is no evidence about
real flows; the real variants are in cfd_data/plain-arm/ (cfd_data/README.md).
"""

from __future__ import annotations

import numpy as np
import pytest

from dragfit.cfd import ingest
from dragfit.cfd.motion import Impulsive, Sculling
from dragfit.coefficients import load_table
from dragfit.errors import InputError
from dragfit.identify.synthetic import motion_forces
from dragfit.validate.like_for_like import QUANTITIES, compare, markdown, shares, study, variant
from tests.motion_cases import write_motion_case

SCULLING = Sculling(20.0, 1.0, cycles=2)
#: Relative: on noise-free law (1) data the identification returns the generating lambda_N to float
#: round-off (a mean of exact ratios), so every ratio is s to far better than 1e-9.
TOLERANCE = 1e-9


def arm(folder, factor: float, sculling_factor: float):
    """Return (impulsive, sculling) datasets of a variant whose lambda_N is ``factor`` times strip
    theory's, and whose sculling forces are ``sculling_factor`` times law (1)'s with them."""
    strip = load_table("strip")
    lam_N, lam_T = factor * strip.lambda_N, factor * strip.lambda_T
    folder.mkdir()
    t_imp = np.linspace(0.0, 1.5, 1501)[1:]
    impulsive = ingest([write_motion_case(folder / "straight-1rad", Impulsive(1.0),
                                          motion_forces(Impulsive(1.0), t_imp, lam_N, lam_T), time=t_imp)])
    t = np.linspace(0.0, SCULLING.end_time, 8001)[1:]
    sculling = ingest([write_motion_case(folder / "sculling-A20", SCULLING,
                                         sculling_factor * motion_forces(SCULLING, t, lam_N, lam_T), time=t)])
    return impulsive, sculling


@pytest.fixture(scope="module")
def variants(tmp_path_factory):
    root = tmp_path_factory.mktemp("variants")
    suckered = compare("suckered arm, layered", *((ds,) for ds in arm(root / "s", 1.0, 0.8)))
    plain = compare("plain arm, layered", *((ds,) for ds in arm(root / "p", 0.9, 0.6)))
    bare = compare("plain arm, no layers", *((ds,) for ds in arm(root / "n", 0.9, 0.3)))
    return suckered, plain, bare


def test_each_variant_is_held_against_its_own_lambda_N(variants):
    suckered, plain, _ = variants
    strip = load_table("strip").lambda_N
    assert np.allclose(suckered["lambda_N_kg_m"], strip, rtol=TOLERANCE)
    assert np.allclose(plain["lambda_N_kg_m"], 0.9 * strip, rtol=TOLERANCE)
    for result, s in zip(variants, (0.8, 0.6, 0.3)):
        (row,) = result["sculling"]
        assert row["amplitude_deg"] == 20.0 and row["cycles_compared"] == [2]
        for k in QUANTITIES:
            assert row["cfd_over_law1"][k] == pytest.approx(s, rel=TOLERANCE), (result["variant"], k)


def test_the_suckers_and_the_layers_share(variants):
    moved = {m["share"]: m for m in shares(list(variants))}
    assert set(moved) == {"suckers", "layers"}
    # suckers: ratio 0.6 / 0.8; the CFD's thrust 0.9 * 0.6 / 0.8; law (1)'s 0.9 (the lambda_N)
    assert moved["suckers"]["ratio_change"]["thrust_30deg_N"] == pytest.approx(0.75, rel=TOLERANCE)
    assert moved["suckers"]["cfd_change"]["thrust_30deg_N"] == pytest.approx(0.675, rel=TOLERANCE)
    assert moved["suckers"]["law1_change"]["thrust_30deg_N"] == pytest.approx(0.9, rel=TOLERANCE)
    # layers: the same lambda_N, the CFD halved
    assert moved["layers"]["ratio_change"]["force_magnitude_N"] == pytest.approx(0.5, rel=TOLERANCE)
    assert moved["layers"]["law1_change"]["power_impulse_N_s"] == pytest.approx(1.0, rel=TOLERANCE)
    lines = markdown(list(variants), shares(list(variants)))
    assert sum(line.startswith("| suckered arm, layered | sculling-A20 | 20 |") for line in lines) == 1
    assert any(line.startswith("| layers | 20 | plain arm, layered → plain arm, no layers | 0.500 |") for line in lines)


def test_a_variant_without_an_impulsive_run_is_refused(variants, tmp_path):
    _, sculling = arm(tmp_path / "x", 1.0, 1.0)
    with pytest.raises(InputError, match="expected one or more impulsive cases"):
        compare("plain arm, layered", [sculling], [sculling])


def test_variant_of_a_manifest():
    geometry = {"parameters": {"n_sucker_pairs": 0}}
    assert variant({"geometry": geometry, "layers": {"n": 3}})["label"] == "plain arm, layered"
    assert variant({"geometry": {"parameters": {"n_sucker_pairs": 12}}})["label"] == "suckered arm, no layers"
    with pytest.raises(InputError, match="n_sucker_pairs missing"):
        variant({"case": "x", "geometry": {}})


def test_a_study_groups_the_cases_by_variant(tmp_path):
    layered = {"geometry": {"parameters": {"n_sucker_pairs": 0}}, "layers": {"n": 3}}
    bare = {"geometry": {"parameters": {"n_sucker_pairs": 0}}}
    a_imp, a_scull = arm(tmp_path / "a", 1.0, 0.5)
    b_imp, b_scull = arm(tmp_path / "b", 1.0, 0.25)
    result = study([(a_scull, layered), (b_imp, bare), (a_imp, layered), (b_scull, bare)])
    assert [c["variant"] for c in result["comparisons"]] == ["plain arm, layered", "plain arm, no layers"]
    assert [c["sculling"][0]["cfd_over_law1"]["thrust_30deg_N"] for c in result["comparisons"]] == \
        pytest.approx([0.5, 0.25], rel=TOLERANCE)
    (layers,) = result["shares"]
    assert layers["share"] == "layers" and layers["ratio_change"]["thrust_30deg_N"] == pytest.approx(0.5, rel=TOLERANCE)
    # a variant with no impulsive run of its own is left out, not compared against another's lambda_N
    assert [c["variant"] for c in study([(a_scull, layered), (b_imp, bare)])["comparisons"]] == []
