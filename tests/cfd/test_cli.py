"""``dragfit ingest`` in-process: exit codes, the one-line error, and no output file after a failure."""

import json

import numpy as np
import pytest

from dragfit.atomic import sha256_file
from dragfit.cfd import FORMATS, openfoam_forces, read_forces
from dragfit.cli import main
from dragfit.cli.ingest import FORMAT_CHOICES


def test_format_choices_are_the_registry_layouts():
    assert FORMAT_CHOICES == FORMATS

GOOD = [
    "fluent_transient_step0.out", "fluent_restart_repeated_steps.out", "fluent_repeated_header.out",
    "fluent_crlf.out", "fluent_timestep_change.out", "fluent_numbered_siblings/report.out",
    "fluent_column_order_names.out", "fluent_number_formats.out", "fluent_xy_unsorted_unequal.xy",
    "fluent_force_report_axes.txt", "fluent_force_report_vectors.txt", "fluent_steady.out", "csv_segment_columns.csv",
    "openfoam_v1912", "openfoam_v1912/postProcessing", "openfoam_v2206_flat", "openfoam_foundation8_porous",
    "openfoam_foundation9_restart", "openfoam_v1912_restarts", "openfoam_v1912_quirks",
]


@pytest.mark.parametrize("name", GOOD)
def test_each_fixture_ingests(fixtures, geometry, tmp_path, capsys, name):
    out = tmp_path / "forces.nc"
    code = main(["ingest", str(fixtures / name), "--config", "straight", "--omega", "1.0", "--geometry",
                 str(geometry), "--out", str(out), "--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    summary = json.loads(captured.out)  # exactly one JSON object on stdout
    ds = read_forces(out)
    assert summary["n_time"] == ds.sizes["time"] and summary["n_segments"] == 2 == ds.sizes["segment"]
    for entry in json.loads(ds.attrs["inputs"]):  # hashed from the bytes read: the same as a second read
        assert entry["sha256"] == sha256_file(entry["path"])


def test_case_manifest_needs_no_options(fixtures, tmp_path, capsys):
    out = tmp_path / "mrf.nc"
    assert main(["ingest", str(fixtures / "openfoam_case_manifest"), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "warning: " not in err  # the manifest maps the base cap to no segment: no note (issue 14)
    ds = read_forces(out)
    assert "capForces" in ds["unmapped_force"].coords["zone"].values  # the base cap is kept, not dropped
    assert (ds.attrs["configuration"], ds.attrs["omega_rad_s"], ds.attrs["frame"]) == ("concave", 2.0, "rotating")


def test_binned_and_kinematic_options(fixtures, geometry, tmp_path, capsys):
    out = tmp_path / "binned.nc"
    assert main(["ingest", str(fixtures / "openfoam_v1912_binned_cumulative"), "--config", "straight", "--omega",
                 "1", "--geometry", str(geometry), "--cumulative-bins", "--kinematic", "--rho", "998",
                 "--out", str(out)]) == 0
    ds = read_forces(out)
    assert ds.attrs["density_kg_m3"] == 998.0
    assert ds["force"].sel(segment=2, component="x").values[0] == pytest.approx(998 * 2.1, rel=1e-12)


BAD = [
    (["bad_empty.out"], "bad_empty.out: empty file"),
    (["bad_binary.out"], "bad_binary.out: binary data"),
    (["bad_header_no_data.out"], "header but no data rows"),
    (["bad_truncated_last_row.out"], "line 6: truncated last row"),
    (["bad_text_in_column.out"], "line 6: 'oops' is not a number"),
    (["bad_nan_value.out"], "line 6: 'nan': expected a finite number"),
    (["bad_inf_value.out"], "line 6: 'inf': expected a finite number"),
    (["bad_duplicate_columns.out"], "duplicate column names"),
    (["bad_time_backwards.out"], "line 7: flow time 0.015 at step 3 does not exceed 0.02"),
    (["bad_missing_segment.out"], "missing segment/component 2x, 2y, 2z"),
    (["bad_duplicate_segment.out"], "segment 1 force x appears twice"),
    (["bad_no_component.out"], "gives no force component"),
    (["bad_unknown_layout.txt"], "unknown force-file layout"),
    (["bad_openfoam_truncated"], "line 6: truncated last row"),
    (["bad_empty_folder"], "folder without OpenFOAM force files"),
    (["bad_csv_duplicate_columns.csv"], "duplicate column names"),
    (["no-such-file.out"], "no-such-file.out: no such file or folder"),
    (["openfoam_v1912", "--map", "forces_seg01"], "--map 'forces_seg01': expected ZONE=SEGMENT"),
    (["openfoam_v1912", "--map", "forces_seg01=3"], "maps to segment 3; the arm has segments 1..2"),
    (["openfoam_v1912", "--rho", "998"], "--rho: given without --kinematic"),
    (["openfoam_v1912", "--omega", "fast"], "--omega: expected a number"),
    (["openfoam_v1912", "--frame", "body"], "invalid choice: 'body'"),
]


@pytest.mark.parametrize("args, message", BAD, ids=[b[0][0] + ("+" + b[0][1] if len(b[0]) > 1 else "") for b in BAD])
def test_bad_input_exit_2_one_line_no_file(fixtures, geometry, tmp_path, capsys, args, message):
    out = tmp_path / "out" / "forces.nc"
    argv = ["ingest", str(fixtures / args[0]), *args[1:], "--config", "straight", "--geometry", str(geometry),
            "--out", str(out)]
    if "--omega" not in args:
        argv += ["--omega", "1.0"]
    code = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and err[0].startswith("dragfit: error: ") and message in err[0], err
    assert not out.exists() and not (out.parent.exists() and any(out.parent.iterdir()))  # nothing half-written


def test_map_pattern_option(tmp_path, geometry, capsys):
    report = tmp_path / "walls.out"
    names = [f"f{c}-wall{s}" for s in (1, 2) for c in "xyz"]
    report.write_text('"t"\n"Time Step" "fx-wall1 etc.."\n(' + " ".join(f'"{n}"' for n in ["Time Step", *names, "flow-time"])
                      + ")\n0 0 0 0 0 0 0 0\n1 1 2 3 4 5 6 0.1\n")
    out = tmp_path / "walls.nc"
    assert main(["ingest", str(report), "--config", "straight", "--omega", "1", "--geometry", str(geometry),
                 "--map-pattern", r"(?P<component>f[xyz])-wall(?P<segment>\d+)", "--out", str(out)]) == 0
    assert read_forces(out)["force"].values.tolist() == [[[1, 2, 3], [4, 5, 6]]]
    assert main(["ingest", str(report), "--config", "straight", "--omega", "1", "--geometry", str(geometry),
                 "--out", str(tmp_path / "no.nc")]) == 2
    assert "no column maps to a segment; zones found: fx-wall1" in capsys.readouterr().err
    assert not (tmp_path / "no.nc").exists()


def test_missing_config_and_omega_are_named(fixtures, tmp_path, capsys):
    out = tmp_path / "f.nc"
    assert main(["ingest", str(fixtures / "openfoam_v1912"), "--config", "straight", "--out", str(out)]) == 2
    assert "--omega: missing" in capsys.readouterr().err
    assert main(["ingest", str(fixtures / "openfoam_v1912"), "--omega", "1", "--out", str(out)]) == 2
    assert "--config: missing" in capsys.readouterr().err
    assert not out.exists()



def test_without_a_geometry_the_default_arm_is_named_and_a_bare_postprocessing_takes_its_case_name(
        geometry, tmp_path, capsys):
    # docs/formats.md: with no manifest and no --geometry the c_i come from the default arm, which a warning
    # names (a 20 mm arm's c_i for a user's 40 mm arm, silently, was the old behaviour); a bare
    # postProcessing folder takes its case folder's name, not "postProcessing"
    time = np.arange(1, 4) * 0.01
    openfoam_forces.write(tmp_path / "myof", time, {f"seg{i:02d}": np.full((3, 3), 0.1 * i) for i in range(1, 11)})
    argv = ["ingest", str(tmp_path / "myof" / "postProcessing"), "--config", "straight", "--omega", "1",
            "--out", str(tmp_path / "myof.nc")]
    assert main(argv) == 0
    warned = [line for line in capsys.readouterr().err.splitlines() if "warning: " in line]
    assert len(warned) == 1 and "the default straight arm (D = 20 mm, L = 10 D, 10 segments)" in warned[0]
    assert read_forces(tmp_path / "myof.nc").attrs["case"] == "myof"
    # with the arm's manifest: no warning (the 2-segment fixture arm against 10 segments is refused, so the
    # geometry is read)
    assert main([*argv, "--geometry", str(geometry)]) == 2
    assert "no geometry" not in capsys.readouterr().err
