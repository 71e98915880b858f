"""The bundled table against the real CFD cases of cfd_data/ (OpenFOAM v1912, suckered arm).

References: the force files themselves (the table must be what ``dragfit ingest`` +
``dragfit identify`` make of them today, and name them by sha256), and the paper's Section IV-A
findings on the straight arm (Figs. 5, 6), with tolerances wide enough for a coarse mesh.
"""

from __future__ import annotations

import contextlib
import io
import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from dragfit.atomic import sha256_file
from dragfit.cfd import read_forces
from dragfit.cli import main
from dragfit.coefficients import bundled_path, load_table, read_table
from dragfit.identify.bundle import case_folders, motion_kind
from dragfit.identify import after_window, case_kinematics

REPO = Path(__file__).resolve().parents[2]
CFD_DATA = REPO / "cfd_data"


def bundled_cases() -> list[Path]:
    """Return the case folders of cfd_data/ that the bundled table was made from (its provenance)."""
    # the folder of each input file (cfd_data/<folder>/postProcessing/...): a case's folder name
    # need not be its case name (the k-1 runs are bundled as straight-1rad etc.)
    folders = {Path(item["path"]).parts[1] for item in load_table("bundled").provenance["inputs"]}
    return [CFD_DATA / name for name in sorted(folders)]


@pytest.fixture(scope="module")
def ingested(tmp_path_factory):
    """``dragfit ingest CASE --out CASE.nc`` for every bundled case (as a user would run it)."""
    folder = tmp_path_factory.mktemp("bundled")
    paths = []
    for case in bundled_cases():
        out = folder / f"{case.name}.nc"
        with contextlib.redirect_stderr(io.StringIO()):
            assert main(["ingest", str(case), "--out", str(out)]) == 0
        paths.append(out)
    assert paths, "cfd_data/ holds no case"
    return paths


def test_bundled_table_is_what_identify_makes_of_cfd_data(ingested, tmp_path):
    # End to end (docs/cli.md): ingest every case, identify them together; the bundled table must agree
    # to rounding (1e-12), so it cannot drift from the data or the method without this failing.
    out = tmp_path / "coefficients.json"
    stdout = io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(io.StringIO()):
        assert main(["identify", *map(str, ingested), "--out", str(out), "--json"]) == 0
    fresh, bundled = read_table(out), load_table("bundled")
    assert bundled_path().is_file()
    np.testing.assert_allclose(bundled.lambda_N, fresh.lambda_N, rtol=1e-12)
    np.testing.assert_allclose(bundled.lambda_T, fresh.lambda_T, rtol=1e-12)
    assert list(bundled.segments["lambda_T_source"]) == list(fresh.segments["lambda_T_source"])
    assert bundled.method["tangential_ratio"] == pytest.approx(fresh.method["tangential_ratio"], rel=1e-12)
    assert len(json.loads(stdout.getvalue())["segments"]) == bundled.n_segments


def test_bundled_table_names_the_force_files_it_came_from():
    # Every file the table names is in the repository, byte for byte; a replaced file means the
    # table is stale (regenerate it: python3 -m dragfit.identify.bundle)
    inputs = load_table("bundled").provenance["inputs"]
    assert {c.name for c in bundled_cases()} <= {c.name for c in case_folders(CFD_DATA)}
    for item in inputs:
        assert sha256_file(REPO / item["path"]) == item["sha256"], (
            f"{item['path']} changed since dragfit/coefficients/data/bundled.json was made; "
            "regenerate it with python3 -m dragfit.identify.bundle")


def test_straight_arm_matches_the_papers_section_IV_A(ingested):
    straight = [p for p in ingested if read_forces(p).attrs["configuration"] == "straight"
                and motion_kind(read_forces(p)) == "impulsive"]  # (an oscillation gives the added mass)
    assert straight, "cfd_data/ has no impulsive straight-arm case"
    kin = after_window(case_kinematics(read_forces(straight[0])), 0.2)
    F_N = np.abs(kin["F_N"].mean("time").values)
    F_T = np.abs(kin["F_T"].mean("time").values)
    peak = int(F_N.argmax())
    # Fig. 5: the normal force peaks about one third from the tip (segment 7 of 10); on this coarse
    # mesh it may sit one or two segments either side
    assert 6 <= peak + 1 <= 9
    # Section IV-A: F_N about 9 F_T at the maximum; this project measured 7.7 on a plain arm. A factor
    # of 5-15 keeps the finding (tangential forces an order of magnitude lower) without the mesh noise
    assert 5 < F_N[peak] / F_T[peak] < 15
    # Fig. 6: lambda_N varies little with the angle: spread over angles below 20 % of the mean on
    # segments 3-10 (segments 1-2 barely move and carry the base's flow)
    lam = -np.sign(kin["v_N"]) * kin["F_N"] / kin["v_N"] ** 2
    spread = (lam.std("time") / lam.mean("time")).values
    assert np.all(spread[2:] < 0.2), spread


def test_normalised_normal_coefficients_collapse_over_the_cases(ingested):
    # Fig. 7 / Section IV-B: lambda~_N = lambda_N / c_i of all cases "average independently of the
    # exact arm configuration". Measured on the bundled k = -2 cases: within 10 % of the average on
    # segments 1-8; the tip segments 9-10, where the bends change the flow most, part by up to 55 %.
    # 15 % on segments 1-8 keeps the finding with room for mesh noise.
    from dragfit.identify import identify

    assert len(ingested) >= 2, "Fig. 7 needs several cases"
    result = identify([read_forces(p) for p in ingested], n_boot=10)
    for case in result.cases:
        deviation = case.lambda_N_norm[:8] / result.lambda_N_norm[:8] - 1.0
        assert np.all(np.abs(deviation) < 0.15), (case.case, deviation)
    np.testing.assert_allclose(result.lambda_N_norm, load_table("bundled").segments["lambda_N_norm"], rtol=1e-12)


def test_bundled_added_mass_is_stokes_wangs_oscillating_cylinder():
    # Anchor, independent of the CFD: a cylinder oscillating with small amplitude in a viscous fluid
    # has C_a = 1 + 4 (pi beta)^(-1/2) + (pi beta)^(-3/2), beta = d^2 f / nu (Stokes 1851, Wang 1968).
    # The table's added mass comes from the 2 deg, 0.5 Hz oscillation (KC 0.1-14, beta 4-182):
    # measured within 6.1 % of it on segments 2-10. 8 %: the theory is asymptotic (KC << 1, beta >> 1)
    # and the segments are short, tapered and suckered. Segment 1 (+10 %) meets the base cap and the
    # body's side of the flow, which the theory has no part of.
    from dragfit.laws.added_mass import stokes_wang_added_mass

    table = load_table("bundled")
    assert table.added_mass_N is not None, "the bundled table carries no added mass (cfd_data/oscillation-2)"
    fit = table.method["added_mass"]
    assert fit["cases"] == ["oscillation-2"]
    c_a = np.array([row["C_a_N"] for row in fit["segments"]])
    theory = stokes_wang_added_mass(table.segments["d"].values, 0.5)
    np.testing.assert_allclose(c_a[1:], theory[1:], rtol=0.08)


def test_law_1_predicts_the_sculling_power_stroke_of_the_cfd():
    # The table comes from impulsive quarter turns at 1-2 rad/s; the sculling power stroke runs at
    # 6.3 rad/s. Its impulse along the stroke (y, CFD frame) must be law (1)'s within 15 % (measured:
    # law (1) 94 % and 93 % of the CFD at A = 10 and 20 deg), the recovery's is not (the wake: 2.9-3.2x).
    from dragfit.cfd import ingest
    from dragfit.validate.sculling import validate_sculling

    table = load_table("bundled")
    cases = [c for c in case_folders(CFD_DATA) if c.name.startswith("sculling-")]
    assert cases, "cfd_data/ holds no sculling case"
    for case in cases:
        with contextlib.redirect_stderr(io.StringIO()), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = validate_sculling(ingest([case]), table)
        power = r["impulse_per_stroke_N_s"]["power"]
        assert power["law1"][1] / power["cfd"][1] == pytest.approx(1.0, abs=0.15), case.name
        recovery = r["impulse_per_stroke_N_s"]["recovery"]
        assert recovery["cfd"][1] / recovery["law1"][1] > 2.0, case.name
