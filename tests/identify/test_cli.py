"""``dragfit identify`` end to end (docs/cli.md): files in, the coefficient table and Figs. 5-8 out.

Reference: the known table behind the synthetic cases (conftest.py), and docs/cli.md's error contract
(exit 2, one line, no output file).
"""

from __future__ import annotations

import contextlib
import io
import json

import numpy as np
import pytest

from dragfit.atomic import sha256_file
from dragfit.cfd import write_forces
from dragfit.cli import main
from dragfit.coefficients import read_csv, read_netcdf, read_table


@pytest.fixture(scope="module")
def forces_files(paper_cases, tmp_path_factory):
    folder = tmp_path_factory.mktemp("forces")
    return [str(write_forces(ds, folder / f"{ds.attrs['case']}.nc")) for ds in paper_cases]


@pytest.fixture(scope="module")
def cli_run(forces_files, tmp_path_factory):
    """One full ``dragfit identify`` run: exit code, stdout, stderr and the output folder."""
    folder = tmp_path_factory.mktemp("identify")
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = main(["identify", *forces_files, "--out", str(folder / "coefficients.json"),
                     "--csv", str(folder / "t.csv"), "--netcdf", str(folder / "t.nc"),
                     "--plots", str(folder / "plots"), "--json"])
    return code, stdout.getvalue(), stderr.getvalue(), folder


def test_identify_writes_table_and_exports(cli_run, forces_files, truth):
    code, stdout, stderr, folder = cli_run
    assert code == 0, stderr
    out = folder / "coefficients.json"
    summary = json.loads(stdout)  # exactly one JSON object on stdout (docs/cli.md)
    assert summary["coefficients"] == str(out) and len(summary["segments"]) == 10
    table = read_table(out)
    # the known table back to 1e-6 (rounding only, as in test_identify)
    np.testing.assert_allclose(table.lambda_N, truth["lambda_N"], rtol=1e-6)
    np.testing.assert_allclose(table.lambda_T, truth["lambda_T"], rtol=1e-6)
    assert read_csv(folder / "t.csv").to_dict() == table.to_dict()
    assert read_netcdf(folder / "t.nc").to_dict() == table.to_dict()
    inputs = table.provenance["inputs"]
    assert [i["sha256"] for i in inputs] == [sha256_file(p) for p in forces_files]
    assert {i["case"] for i in inputs} == {"straight-1rad", "concave-1rad", "convex-1rad", "convex-2rad"}
    # and the solver files behind each forces file, as ingest hashed them
    for item in inputs:
        assert item["upstream"] and all(sha256_file(u["path"]) == u["sha256"] for u in item["upstream"])
    assert table.method["transient_window_s"] == 0.2
    assert "r = 2.5" in stderr  # the measured ratio is reported on stderr


def test_figures_are_print_resolution_pngs(cli_run):
    from PIL import Image

    plots = cli_run[3] / "plots"
    names = sorted(p.name for p in plots.iterdir())
    # Figs. 5 and 6 per case, 7 and 8 once
    assert len(names) == 10 and "fig7_lambda_N_norm.png" in names and "fig8_lambda_T_norm.png" in names
    assert "fig5_forces_straight-1rad.png" in names and "fig6_lambda_N_convex-2rad.png" in names
    for name in names:
        with Image.open(plots / name) as image:
            assert image.format == "PNG"
            # PNG stores pixels per metre: 300 dpi comes back as 299.9994
            assert image.info["dpi"] == pytest.approx((300, 300), abs=0.01)
            assert min(image.size) >= 1000  # 300 dpi on a figure several inches wide


def test_segment_lists_threshold_estimator_and_convergence_options(forces_files, tmp_path, capsys):
    # --tangential-segments by configuration and by case, --ratio-estimator and --convergence reach
    # the table's method; a convergence series with lambda_N errors of 10 % gives each lambda_N a
    # discretisation component of 0.1 lambda_N (the formula of dragfit.identify.uncertainty).
    series = tmp_path / "convergence.json"
    series.write_text(json.dumps({"shipped": {"level": "k-2", "reference": ["finest"] * 10,
                                              "lambda_N_rel_error": [0.1] * 10, "lambda_T_rel_error": None,
                                              "arm_F_N_rel_error": 0.1, "arm_F_T_rel_error": None,
                                              "r_rel_error": None}}))
    out = tmp_path / "c.json"
    assert main(["identify", *forces_files, "--out", str(out), "--tangential-segments", "convex=9,10",
                 "--tangential-segments", "concave-1rad=7-10", "--ratio-estimator", "mean_of_ratios",
                 "--convergence", str(series)]) == 0
    method = read_table(out).method
    used = {c["case"]: c["tangential_segments"] for c in method["cases"]}
    assert used == {"straight-1rad": [], "concave-1rad": [7, 8, 9, 10], "convex-1rad": [9, 10], "convex-2rad": [9, 10]}
    assert method["tangential_ratio_estimator"] == "mean_of_ratios"
    lam = read_table(out).lambda_N
    disc = [s["lambda_N"]["discretisation"] for s in method["uncertainty"]["segments"]]
    np.testing.assert_allclose(disc, 0.1 * lam, rtol=1e-12)
    assert "mean_of_ratios 2.5" in capsys.readouterr().err
    assert main(["identify", *forces_files, "--out", str(tmp_path / "t.json"), "--tangential-threshold", "0.3"]) == 0
    used = {c["case"]: c["tangential_segments"] for c in read_table(tmp_path / "t.json").method["cases"]}
    assert used["concave-1rad"] == [5, 6, 7, 8, 9, 10]


@pytest.mark.parametrize("extra, message", [(["--transient-window", "abc"], "--transient-window"),
                                            (["--transient-window", "9"], "no samples after the transient window"),
                                            (["--tangential-segments", "concave"], "expected CASE=LIST"),
                                            (["--tangential-segments", "concave=6-x"], "got '6-x'"),
                                            (["--convergence", "absent.json"], "absent.json: no such file; expected a mesh-convergence series")])
def test_bad_input_exits_2_with_one_line_and_no_output(forces_files, tmp_path, capsys, extra, message):
    out = tmp_path / "c.json"
    assert main(["identify", *forces_files, "--out", str(out), *extra]) == 2
    err = capsys.readouterr().err
    assert err.startswith("dragfit: error: ") and message in err and err.count("\n") == 1
    assert not out.exists()


def test_missing_forces_file_exits_2(tmp_path, capsys):
    out = tmp_path / "c.json"
    assert main(["identify", str(tmp_path / "absent.nc"), "--out", str(out)]) == 2
    assert "absent.nc" in capsys.readouterr().err
    assert not out.exists()


@pytest.fixture(scope="module")
def convex_2rad(tmp_path_factory):
    """The bundled convex-2rad case alone, as ``dragfit ingest --bundled`` gives it."""
    out = tmp_path_factory.mktemp("bundled") / "convex-2rad.nc"
    with contextlib.redirect_stderr(io.StringIO()):
        assert main(["ingest", "--bundled", "convex-2rad", "--out", str(out)]) == 0
    return out


def _identify(argv, capsys):
    code = main(["identify", *argv])
    err = capsys.readouterr().err
    return code, [line for line in err.splitlines() if line.startswith("dragfit: warning: ")]


def test_one_bent_case_alone_gives_no_tangential_data_and_says_why(convex_2rad, tmp_path, capsys):
    # docs/coefficients.md: the bundled convex-2rad alone once gave r = 0.35 and lambda_T = 2.9 lambda_N on
    # segments 1-7 (its F_T still holds the straight arm's coupling); now lambda_T = lambda~_N c / 3.2
    code, warned = _identify([str(convex_2rad), "--out", str(tmp_path / "t.json")], capsys)
    assert code == 0 and len(warned) == 1 and "no straight-arm case given" in warned[0]
    table = read_table(tmp_path / "t.json")
    assert table.method["tangential_ratio"] == 3.2 and np.all(table.lambda_T < table.lambda_N)
    assert table.method["warnings"] == [warned[0].removeprefix("dragfit: warning: ")]


def test_named_segments_without_the_straight_arm_warn_of_the_coupling_and_of_r_below_one(convex_2rad, tmp_path,
                                                                                         capsys):
    code, warned = _identify([str(convex_2rad), "--tangential-segments", "convex=8-10",
                              "--out", str(tmp_path / "t.json")], capsys)
    assert code == 0 and len(warned) == 2
    assert "convex-2rad segments [8, 9, 10] include the normal-to-tangential coupling" in warned[0]
    assert "r = lambda~_N / lambda~_T = 0.3489 < 1" in warned[1]  # the bundled data's value
    assert len(read_table(tmp_path / "t.json").method["warnings"]) == 2
