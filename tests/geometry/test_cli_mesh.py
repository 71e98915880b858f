"""``dragfit mesh`` on the command line, and the committed meshes/ folder (issue 2, docs/cli.md)."""

import json
from pathlib import Path

import pandas as pd
import pytest
import trimesh

from dragfit.cli import main
from tests.geometry.test_export import assert_same_triangles
from tests.roundoff import ulps

MESHES = Path(__file__).resolve().parents[2] / "meshes"


@pytest.mark.parametrize("configuration", ["straight", "concave", "convex"])
def test_mesh_writes_stl_csv_json(configuration, tmp_path, capsys):
    assert main(["mesh", configuration, "--out", str(tmp_path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["files"]) == {"stl", "csv", "json"}
    assert len(out["segments"]) == 10
    for path in out["files"].values():
        assert Path(path).is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        [f"{configuration}.stl", f"{configuration}.segments.csv", f"{configuration}.json"])


def test_mesh_extra_formats_and_overrides(tmp_path):
    assert main(["mesh", "convex", "--out", str(tmp_path), "--format", "vtu,msh,obj",
                 "--set", "D=0.03", "--set", "bend_angle_deg=-45", "--set", "n_segments=8"]) == 0
    record = json.loads((tmp_path / "convex.json").read_text())
    assert record["parameters"]["D"] == 0.03
    assert record["parameters"]["n_segments"] == 8
    # -45 deg in radians: a product and a division, maybe in another order (tests/roundoff.py)
    assert record["bend"]["angle"] == pytest.approx(-0.7853981633974483, rel=ulps(2))
    assert len(pd.read_csv(tmp_path / "convex.segments.csv")) == 8
    assert {p.suffix for p in tmp_path.iterdir()} == {".stl", ".csv", ".json", ".vtu", ".msh", ".obj"}


@pytest.mark.parametrize("args, message", [
    (["--set", "D=abc"], "--set D: expected a number, got 'abc'"),
    (["--set", "D=-0.02"], "D: expected a positive value"),
    (["--set", "colour=3"], "--set colour: unknown parameter"),
    (["--set", "n_segments=2.5"], "--set n_segments: expected a whole number"),
    (["--set", "D"], "expected KEY=VALUE"),
    (["--format", "stl,ply"], "--format: unknown ply"),
])
def test_bad_input_one_line_exit_2_no_files(args, message, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["mesh", "straight", "--out", str(out), *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("dragfit: error: ") and err.count("\n") == 1
    assert message in err
    assert not out.exists() or not any(out.iterdir())


def test_unknown_configuration(capsys):
    assert main(["mesh", "wavy"]) == 2
    err = capsys.readouterr().err
    assert "invalid choice: 'wavy'" in err and err.count("\n") == 1


@pytest.mark.parametrize("configuration", ["straight", "concave", "convex"])
def test_committed_meshes_are_reproduced(configuration, tmp_path):
    # meshes/ holds what `dragfit mesh` writes with the defaults: regenerating gives the same
    # regions with the same triangles (to the 10 digits the STL carries), the same segment table
    # and the same manifest apart from the version stamp.
    assert main(["mesh", configuration, "--out", str(tmp_path)]) == 0
    committed = trimesh.load(MESHES / f"{configuration}.stl", force="scene")
    fresh = trimesh.load(tmp_path / f"{configuration}.stl", force="scene")
    assert list(committed.geometry) == list(fresh.geometry)
    for name in committed.geometry:
        assert_same_triangles(fresh.geometry[name].triangles, committed.geometry[name].triangles)
    pd.testing.assert_frame_equal(pd.read_csv(MESHES / f"{configuration}.segments.csv"),
                                  pd.read_csv(tmp_path / f"{configuration}.segments.csv"), rtol=1e-11)
    old, new = (json.loads((d / f"{configuration}.json").read_text()) for d in (MESHES, tmp_path))
    for record in (old, new):
        record.pop("dragfit_version")
    assert old["mesh"]["volume_m3"] == pytest.approx(new["mesh"].pop("volume_m3"), rel=1e-12)
    old["mesh"].pop("volume_m3")
    assert old["mesh"]["area_m2"] == pytest.approx(new["mesh"].pop("area_m2"), rel=1e-12)
    old["mesh"].pop("area_m2")
    assert old.keys() == new.keys()
    for key in old:
        if key != "segments":
            assert old[key] == new[key], key
