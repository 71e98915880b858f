"""``dragfit demo`` end to end on cases with a known answer (issue 7).

The four paper cases are written as OpenFOAM v1912 files from a known table, with 1 % noise;
the demo must write every file of its report, and its summary numbers must be those that
direct API calls on the same data give.
"""

import json
import warnings

import numpy as np
import pytest

from dragfit.cli import main
from dragfit.coefficients import read_table, strip_theory_table
from dragfit.identify import identify
from dragfit.sim.gaits import FIG9
from dragfit.sim.swim import swim
from tests.demo.synthetic_cases import PAPER_CASES, write_cases
from tools.expected_results import (COMMAND, EXPECTED, README, REPO, RESULTS, SUMMARY_BEGIN, SUMMARY_END,
                                    expected_results, mismatches, readme_section, readme_summary, section)

REPORT_FILES = ["report.md", "summary.json", "coefficients/coefficients.json", "coefficients/coefficients.csv",
                "coefficients/coefficients.nc", "validation/validation.json", "validation/validation.md",
                "validation/validation_errors.png", "figures/fig7_lambda_N_norm.png", "figures/fig8_lambda_T_norm.png",
                "figures/fig09a_snapshots.png", "figures/fig09b_velocity.png", "figures/fig10_sculling_sweep.png",
                "figures/fig11_undulation_sweep.png", "figures/fig12_snapshots.png", "figures/fig14_tethered_force.png",
                *[f"meshes/{c}.{ext}" for c in ("straight", "concave", "convex") for ext in ("stl", "vtu", "json")]]


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    root = tmp_path_factory.mktemp("cfd")
    truth = strip_theory_table()
    write_cases(root, truth, noise=0.01, kappa=truth.lambda_N / 9)
    out = tmp_path_factory.mktemp("demo")
    assert main(["demo", "--out", str(out), "--cfd-data", str(root), "--json"]) == 0
    return truth, root, out


def test_every_report_file_exists(demo):
    _, _, out = demo
    for name in REPORT_FILES:
        assert (out / name).stat().st_size > 0, name
    for configuration, omega in PAPER_CASES:
        case = f"{configuration}-{omega:g}rad"
        assert (out / "forces" / f"{case}.nc").is_file()
        assert (out / "figures" / f"fig5_forces_{case}.png").is_file()
    report = (out / "report.md").read_text()
    for image in report.split("](")[1:]:
        target = image.split(")")[0]
        if target.endswith(".png"):
            assert (out / target).is_file(), target


def test_summary_numbers_equal_direct_api_calls(demo, capsys):
    truth, root, out = demo
    summary = json.loads((out / "summary.json").read_text())
    table = read_table(out / "coefficients" / "coefficients.json")
    np.testing.assert_allclose(summary["coefficients"]["lambda_N"], table.lambda_N, rtol=1e-12)
    # the identified table recovers the truth within the 1 % noise (the coupling is subtracted)
    np.testing.assert_allclose(table.lambda_N, truth.lambda_N, rtol=0.01)
    np.testing.assert_allclose(table.lambda_T[5:], truth.lambda_T[5:], rtol=0.05)
    # the Fig. 9 figures are those of a direct simulation with the same table
    direct = swim(FIG9, coefficients=table)
    assert summary["fig9"]["V_over_L"] == pytest.approx(direct.V_over_L, rel=1e-12)
    assert summary["fig9"]["cycles"] == direct.cycles
    # and the Fig. 5 ratio finding reads the coupling put into the data: F_N / F_T = 9 everywhere
    ratio = next(f for f in summary["findings"] if f["id"] == "fig5-ratio")
    assert ratio["reproduced"]
    assert float(ratio["measured"].split("=")[-1]) == pytest.approx(9.0, rel=0.05)  # 1 % noise on F_T


@pytest.fixture(scope="module")
def bundled_demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("bundled") / "report"
    assert main(["demo", "--out", str(out)]) == 0
    return out


def test_demo_on_the_bundled_data(bundled_demo):
    # The README's main job: the real OpenFOAM cases of cfd_data/. Every file of the report is
    # there, and the summary's numbers are those of direct API calls on the same files.
    # The demo reads the compact copy inside the package (dragfit.cfd_data); this second path
    # ingests the raw folders of the checkout.
    from dragfit.cfd import UnmappedZoneWarning, ingest
    from dragfit.demo import find_cases

    out = bundled_demo
    for name in REPORT_FILES:
        assert (out / name).stat().st_size > 0, name
    summary = json.loads((out / "summary.json").read_text())
    cases = find_cases(REPO / "cfd_data")
    assert sorted(c["case"] for c in summary["cases"]) == sorted(c.name for c in cases)  # named by their folders
    datasets = []
    for case in cases:
        with warnings.catch_warnings():  # the manifests map the base cap to no segment: no note about it
            warnings.simplefilter("error", UnmappedZoneWarning)
            datasets.append(ingest([case]))
        assert "unmapped_force" in datasets[-1]  # and it is still kept
    # the table comes from the impulsive cases and the oscillation; the sculling cases validate it
    from dragfit.identify.bundle import carry_and_choose, level_cases, motion_kind, table_cases, wake_cases
    from dragfit.identify.pipeline import identify_added_mass
    from dragfit.validate.sculling import validate_sculling

    # and the models it carries are fitted on the two sculling runs alone, their band on the series' other
    # levels, their best chosen on the training runs (a second path: the raw folders, ingested here)
    identified = table_cases(datasets)
    direct = carry_and_choose(identify(identified).table, identified, wake_cases(datasets), (),
                              level_cases(REPO / "cfd_data"))
    assert not any(motion_kind(ds) == "sculling" for ds in identified)
    oscillations = [ds for ds in datasets if motion_kind(ds) == "oscillation"]
    beyond = summary["beyond_quasi_steady"]
    if oscillations:  # the table's added mass is the oscillation's Morison fit alone (a second path)
        alone = identify_added_mass(oscillations)
        np.testing.assert_allclose(direct.added_mass_N, alone.added_mass_N, rtol=1e-12)
        np.testing.assert_allclose([r["C_a_N"] for r in beyond["added_mass"]["segments"]], alone.C_a_N, rtol=1e-12)
    for ds, case in zip([ds for ds in datasets if motion_kind(ds) == "sculling"], beyond["sculling"]):
        peaks = validate_sculling(ds, direct)["thrust_peak_offset_deg"]
        assert {k: case["thrust_peak_offset_deg"][k] for k in peaks} == peaks
    np.testing.assert_allclose(summary["coefficients"]["lambda_N"], direct.lambda_N, rtol=1e-12)
    np.testing.assert_allclose(summary["coefficients"]["lambda_T"], direct.lambda_T, rtol=1e-12)
    assert summary["fig9"]["V_over_L"] == pytest.approx(swim(FIG9, coefficients=direct).V_over_L, rel=1e-12)
    models = summary["models"]
    assert models["fig9"]["law"] == direct.laws["best"] == models["best"]
    assert models["fig9"]["law1_V_over_L"] == pytest.approx(swim(FIG9, coefficients=direct, law="law1").V_over_L,
                                                             rel=1e-12)
    for key in ("alpha", "kappa", "alpha_ci", "kappa_ci"):
        assert [r[key] for r in models["fits"]["inflow"]["segments"]] == \
            [r[key] for r in direct.laws["fits"]["inflow"]["segments"]]
    assert models["choice"]["best"] == direct.laws["choice"]["best"]
    assert all(isinstance(f["reproduced"], bool) for f in summary["findings"])
    assert summary["fig9"]["V_over_L_ci"][0] < summary["fig9"]["V_over_L"] < summary["fig9"]["V_over_L_ci"][1]


def test_bundled_numbers_are_the_committed_expected_results_and_the_docs_quote_them(bundled_demo):
    # Every number of docs/results.md and of README.md's summary comes from tests/demo/expected_results.json
    # (both are rendered from it), and that file is what the demo gives today. All change only with
    # cfd_data/ or the method: regenerate with `python3 -m tools.expected_results`.
    summary = json.loads((bundled_demo / "summary.json").read_text())
    committed = json.loads(EXPECTED.read_text())
    assert not mismatches(expected_results(summary), committed), f"stale: {COMMAND}"
    assert_the_docs_quote(committed)


def assert_the_docs_quote(committed: dict) -> None:
    assert section(RESULTS.read_text(encoding="utf-8")) == readme_section(committed).strip(), f"stale: {COMMAND}"
    readme = README.read_text(encoding="utf-8")
    assert section(readme, SUMMARY_BEGIN, SUMMARY_END) == readme_summary(committed).strip(), f"stale: {COMMAND}"


def test_the_docs_quote_the_committed_expected_results():
    # the half of the check above that needs no demo run: a hand edit of the page or
    # of the README's summary fails here; the numbers themselves quote the committed file
    committed = json.loads(EXPECTED.read_text())
    assert_the_docs_quote(committed)
    assert f"{committed['fig9']['V_over_L']:.3f} 1/s" in section(README.read_text(encoding="utf-8"), SUMMARY_BEGIN,
                                                                SUMMARY_END)


def test_demo_without_cases_is_a_clear_error(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path / "out"), "--cfd-data", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "no CFD case folders" in err and err.count("\n") == 1
    assert not (tmp_path / "out" / "report.md").exists()


def test_structural_checks_come_out_the_same_for_any_table(demo, bundled_demo):
    # A structural check holds or fails by the model's symmetry or scaling, whatever the table: the
    # synthetic demo (the strip table) and the bundled one (the CFD table) must agree on every one,
    # and the demo reports the data findings' score apart from them.
    _, _, out = demo
    synthetic, bundled = (json.loads((o / "summary.json").read_text()) for o in (out, bundled_demo))
    structural = [{f["id"]: f["reproduced"] for f in s["findings"] if f["kind"] == "structural"}
                  for s in (synthetic, bundled)]
    assert structural[0] == structural[1] and set(structural[0]) == {"fig9-straight", "fig10-omega", "fig14-A10",
                                                                     "fig14-A20"}
    data = [f for f in bundled["findings"] if f["kind"] == "data"]
    assert bundled["data_findings_reproduced"] == f"{sum(f['reproduced'] for f in data)} of {len(data)}"


def test_report_captions_every_figure_and_embeds_it_in_html(bundled_demo):
    """Issue 14: each figure of report.md is numbered as the paper's and captioned; report.html
    beside it parses and carries every one of them as a data: URI (byte for byte); the folder
    is readable by others (mode from the umask, not mkdtemp's 0700)."""
    import base64
    import os
    import re

    from tests.validate.test_html import parse

    out = bundled_demo
    report = (out / "report.md").read_text()
    # the paper's numbers, and two figures of no paper's (the water velocity behind the wake model, the
    # towed arm's thrust over the tow speed)
    images = re.findall(r"^!\[(Fig\. [0-9]+[ab]?|Wake|Towed): [^\]]+\]\(([^)]+)\)$", report, re.M)
    assert len(images) == len(list((out / "figures").glob("*.png"))) == 19
    for number, target in images:
        assert f"![{number}: " in report and f"*{number}.* " in report.split(target, 1)[1].split("###")[0]
    html = (out / "report.html").read_text()
    assert "beside this file" not in html  # the page once told its reader to open itself
    page = parse(html)
    assert [base64.b64decode(src.split(",", 1)[1]) for src in page.images] == \
        [(out / target).read_bytes() for _, target in images]
    assert len(page.captions) == len(images) and all(c.startswith(("Fig. ", "Wake", "Towed")) for c in page.captions)
    assert "validation/validation.html" in page.links and (out / "validation" / "validation.html").is_file()
    mask = os.umask(0)
    os.umask(mask)
    assert (out.stat().st_mode & 0o777) == 0o777 & ~mask


def test_anchored_exponent_law_equals_the_table_at_the_reference_speed():
    # by construction (labelled so): lambda_n v_ref^n = lambda v_ref^2 at v_ref, the geometric mean
    # of the fitted speeds, so the demo's fitted variant differs from the table by its exponent only
    from dragfit.coefficients import load_table
    from dragfit.demo import anchored

    table = load_table("bundled")
    doc = {"schema": "dragfit.exponent/1",
           "F_N": {"segments": [{"segment": 3, "n": 1.7, "lambda_n": 9.0, "speed_range_m_s": [0.01, 0.04]}]},
           "F_T": {"error": "no tangential velocity"}}
    row = anchored(doc, table)["F_N"]["segments"][0]
    assert row["lambda_n"] * 0.02 ** 1.7 == pytest.approx(table.lambda_N[2] * 0.02 ** 2, rel=1e-12)
    assert anchored(doc, table)["F_T"] == doc["F_T"] and doc["F_N"]["segments"][0]["lambda_n"] == 9.0
