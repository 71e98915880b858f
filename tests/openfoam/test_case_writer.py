"""Unit tests of the OpenFOAM case writer (dragfit.cfd.openfoam_case) and of the CLI's bad-input paths."""

from __future__ import annotations

import json
import math
import re
import subprocess

import numpy as np
import pytest

from dragfit.cfd import foam_dict
from dragfit.cfd import openfoam_case as oc
from dragfit.cfd.openfoam_run import openfoam_env, run_case
from dragfit.cli import main
from dragfit.errors import InputError, SolverNotFoundError
from dragfit.geometry import ArmParameters, build_arm, read_geometry
from tests.roundoff import ulps

PLAIN = ArmParameters(n_sucker_pairs=0)  # no suckers: the writer's output does not depend on them


@pytest.fixture(scope="module")
def case(tmp_path_factory):
    spec = oc.make_spec("convex", 2.0, params=PLAIN, resolution="smoke", name="convex-2rad")
    return oc.write_case(spec, tmp_path_factory.mktemp("cases") / "convex-2rad")


@pytest.fixture(scope="module")
def mrf_case(tmp_path_factory):
    spec = oc.make_spec("straight", 1.0, params=PLAIN, resolution="smoke", motion="mrf", name="mrf")
    return oc.write_case(spec, tmp_path_factory.mktemp("cases") / "mrf")


def foam_dictionary(path, *args) -> subprocess.CompletedProcess:
    return subprocess.run(["foamDictionary", *args, str(path)], capture_output=True, text=True,
                          env=openfoam_env(), timeout=60)


def dictionaries(case_dir):
    return sorted(p for p in case_dir.rglob("*") if p.is_file() and p.parent.name in ("system", "constant", "0.orig"))


@pytest.mark.openfoam
def test_every_dictionary_parses_with_foamDictionary(case, mrf_case):
    files = dictionaries(case) + dictionaries(mrf_case)
    assert {p.name for p in files} >= {"controlDict", "fvSchemes", "fvSolution", "blockMeshDict", "snappyHexMeshDict",
                                       "surfaceFeatureExtractDict", "decomposeParDict", "dynamicMeshDict",
                                       "transportProperties", "turbulenceProperties", "U", "p",
                                       "MRFProperties", "topoSetDict"}
    for path in files:
        result = foam_dictionary(path)
        assert result.returncode == 0, f"{path}: {result.stdout[-500:]} {result.stderr[-500:]}"


def stl_solids(path) -> list[str]:
    return re.findall(r"^solid (\S+)", path.read_text(), re.M)


@pytest.mark.openfoam
def test_patch_names_match_the_segments(case):
    # the segments' names come from the geometry (patch_name), the STL is what snappyHexMesh reads,
    # and foamDictionary reads back what snappyHexMesh will see: all four must agree
    arm = build_arm("convex", PLAIN)
    expected = [f"seg{i:02d}" for i in range(1, 11)] + ["base"]
    assert arm.patch_names == expected
    assert stl_solids(case / "constant/triSurface/arm.stl") == expected
    regions = foam_dictionary(case / "system/snappyHexMeshDict", "-entry", "geometry/arm.stl/regions", "-keywords")
    assert regions.stdout.split() == expected
    manifest = json.loads((case / oc.MANIFEST).read_text())
    assert manifest["patches"] == {**{f"seg{i:02d}": i for i in range(1, 11)}, "base": None}
    assert manifest["function_objects"] == {f"forces_{n}": n for n in expected}
    for name in expected:
        fo = foam_dictionary(case / "system/controlDict", "-entry", f"functions/forces_{name}/patches", "-value")
        assert fo.stdout.strip().strip("()").split() == [name]
    tip = foam_dictionary(case / "system/snappyHexMeshDict", "-entry",
                          "castellatedMeshControls/refinementSurfaces/arm/regions/seg10/level", "-value")
    assert vector(tip.stdout).tolist() == [5, 5]  # thin tip segments get one level more


def vector(text: str) -> np.ndarray:
    return np.array([float(v) for v in text.strip().strip("()").split()])


@pytest.mark.openfoam
def test_rotation_axis_passes_through_the_base_centre(case, mrf_case):
    # reference: the geometry itself, the area-weighted centroid of the STL's base cap and the arm's
    # first tangent; the axis must go through the former and be normal to it and to the oral side (+y)
    arm = build_arm("convex", PLAIN)
    base = arm.face_segment == 0
    centre = (arm.mesh.triangles_center[base] * arm.mesh.area_faces[base, None]).sum(0) / arm.mesh.area_faces[base].sum()
    for path, entry in ((case / "constant/dynamicMeshDict", ""), (mrf_case / "constant/MRFProperties", "MRF1/")):
        origin = vector(foam_dictionary(path, "-entry", entry + "origin", "-value").stdout)
        axis = vector(foam_dictionary(path, "-entry", entry + "axis", "-value").stdout)
        axis = axis / np.linalg.norm(axis)
        offset = centre - origin
        assert np.linalg.norm(offset - offset.dot(axis) * axis) < 1e-9  # 1e-9 m: round-off of the cap vertices
        assert abs(axis @ arm.segments[["tangent_x", "tangent_y", "tangent_z"]].to_numpy()[0]) < 1e-12
        assert abs(axis @ [0.0, 1.0, 0.0]) < 1e-12
    omega = float(foam_dictionary(case / "constant/dynamicMeshDict", "-entry", "omega", "-value").stdout)
    assert omega == 2.0


def test_manifest_follows_the_data_model(case):
    manifest = json.loads((case / oc.MANIFEST).read_text())
    # the key set of docs/data-model.md section 2, exactly ("layers": the default set-up grows prism layers)
    assert set(manifest) == {"schema", "case", "configuration", "omega_rad_s", "frame", "motion", "rotation_axis",
                             "density_kg_m3", "kinematic_viscosity_m2_s", "end_time_s", "resolution", "patches",
                             "function_objects", "geometry", "dragfit_version", "openfoam", "layers",
                             "checkpoint_interval_s"}
    assert set(manifest["layers"]) == {"n", "expansion_ratio", "final_thickness_rel", "per_segment"}
    assert manifest["schema"] == "dragfit.case/1" and manifest["case"] == "convex-2rad"
    assert (manifest["frame"], manifest["motion"]) == ("inertial", "mesh-rotation")
    # 90 deg at 2 rad/s: radians and a division, against pi / 2 / 2: a few roundings (tests/roundoff.py)
    assert manifest["end_time_s"] == pytest.approx(math.pi / 2 / 2.0, rel=ulps(4))
    configuration, params, bend = read_geometry(case / oc.MANIFEST)
    assert (configuration, params) == ("convex", PLAIN) and bend.angle == pytest.approx(math.radians(-60))


def test_mrf_case_is_rotating_frame(mrf_case):
    manifest = json.loads((mrf_case / oc.MANIFEST).read_text())
    assert (manifest["frame"], manifest["motion"]) == ("rotating", "mrf")
    assert "staticFvMesh" in (mrf_case / "constant/dynamicMeshDict").read_text()


def test_resolution_ladder_has_a_constant_ratio():
    # the convergence study needs one refinement ratio, 2^(1/3) = 1.26 in cell size (Richardson's h ratio)
    sizes = [oc.resolution_mesh(name).background_D for name in ("coarse", "medium", "fine")]
    assert sizes[0] / sizes[1] == pytest.approx(2 ** (1 / 3), rel=1e-12)
    assert sizes[1] / sizes[2] == pytest.approx(2 ** (1 / 3), rel=1e-12)
    assert oc.resolution_mesh("smoke").background_D == pytest.approx(2.0, rel=1e-12)
    assert oc.resolution_mesh("-1").k == -1
    assert oc.resolution_mesh(oc.resolution_name(oc.Mesh(-2))).k == -2  # the manifest's "k-2" reads back
    with pytest.raises(InputError, match="resolution"):
        oc.resolution_mesh("ultra")


def test_domain_holds_the_swept_quarter_disc():
    # the paper: 46 D x 31 D x 20 D, base 15 D from the upstream and lateral edges (docs/model.md section 2)
    d = oc.Domain()
    assert (d.x_max - d.x_min, d.y_max - d.y_min, d.z_max - d.z_min) == (46, 31, 20)
    assert -d.x_min == 15 and -d.y_min == 15
    assert d.x_max > 10 and d.y_max > 10  # the arm (10 D) at 90 deg lies along +y


def test_foam_value_formats():
    assert foam_dict.foam_value([1, 2.5, "a"]) == "(1 2.5 a)"
    text = foam_dict.foam_entries({"a": 1, "sub": {"b": "Gauss linear"}})
    assert re.fullmatch(r"a\s+1;\nsub\n\{\n    b\s+Gauss linear;\n\}\n", text)


@pytest.mark.parametrize("argv, message", [
    (["cfd", "setup", "wavy", "--omega", "1", "--out", "X"], "invalid choice: 'wavy'"),
    (["cfd", "setup", "straight", "--omega", "0", "--out", "X"], "--omega: expected a positive"),
    (["cfd", "setup", "straight", "--omega", "-1", "--out", "X"], "--omega: expected a positive"),
    (["cfd", "setup", "straight", "--omega", "fast", "--out", "X"], "--omega: expected a number"),
    (["cfd", "setup", "straight", "--omega", "1", "--out", "X", "--resolution", "ultra"], "--resolution"),
])
def test_bad_setup_input_is_one_line_exit_2(argv, message, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("dragfit: error: ") and message in err and err.count("\n") == 1
    assert not (tmp_path / "X").exists()


def test_unknown_configuration_in_the_api():
    with pytest.raises(InputError, match="configuration: expected one of straight, concave, convex"):
        oc.make_spec("wavy", 1.0)


def test_non_empty_case_folder_is_refused_without_force(tmp_path, capsys):
    out = tmp_path / "case"
    out.mkdir()
    (out / "notes.txt").write_text("keep me")
    argv = ["cfd", "setup", "straight", "--omega", "1", "--out", str(out), "--resolution", "smoke",
            "--set", "n_sucker_pairs=0"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "folder exists and is not empty; use --force" in err
    assert [p.name for p in out.iterdir()] == ["notes.txt"]  # untouched
    # issue 13: --force replaces only a folder dragfit wrote; notes.txt is the user's
    assert main(argv + ["--force"]) == 2
    assert "has no dragfit-written.json, so dragfit did not write it" in capsys.readouterr().err
    assert [p.name for p in out.iterdir()] == ["notes.txt"]
    (out / "notes.txt").unlink()
    assert main(argv) == 0
    assert main(argv + ["--force"]) == 0  # a case dragfit wrote is replaced
    (out / "notes.txt").write_text("keep me")
    assert main(argv + ["--force"]) == 2
    assert "holds 'notes.txt', which dragfit did not write" in capsys.readouterr().err
    assert (out / oc.MANIFEST).is_file() and (out / "notes.txt").read_text() == "keep me"


def test_run_without_openfoam_names_the_install_command(case, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("PATH", str(tmp_path))  # an empty folder: no OpenFOAM tool on PATH
    with pytest.raises(SolverNotFoundError, match="apt-get install -y --no-install-recommends openfoam"):
        run_case(case)
    assert main(["cfd", "run", str(case)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("dragfit: error: OpenFOAM not found") and err.count("\n") == 1
    assert not (case / "log.blockMesh").exists()


def test_run_of_a_folder_without_manifest(tmp_path, capsys):
    assert main(["cfd", "run", str(tmp_path)]) == 2
    assert "dragfit-case.json: no such file" in capsys.readouterr().err


def test_a_folder_of_dragfit_mesh_sets_up_the_case_its_set_flags_made(tmp_path, capsys):
    # docs/cfd.md: only 'mesh import' folders went to cfd setup; a folder of 'dragfit mesh convex --set ...'
    # was refused without saying to repeat the --set flags. Now its manifest is the case's geometry, the
    # same case as the configuration with those flags
    flags = ["--set", "n_sucker_pairs=0", "--set", "D=0.03", "--set", "bend_angle_deg=-45"]
    assert main(["mesh", "convex", *flags, "--out", str(tmp_path / "arm")]) == 0
    common = ["--omega", "1", "--resolution", "smoke"]
    assert main(["cfd", "setup", str(tmp_path / "arm"), *common, "--out", str(tmp_path / "from-folder")]) == 0
    assert main(["cfd", "setup", "convex", *flags, *common, "--out", str(tmp_path / "from-flags")]) == 0
    a, b = (json.loads((tmp_path / c / oc.MANIFEST).read_text()) for c in ("from-folder", "from-flags"))
    assert a["geometry"] == b["geometry"] and a["configuration"] == "convex"
    assert a["geometry"]["parameters"]["D"] == 0.03 and a["geometry"]["bend"]["angle"] == pytest.approx(-math.pi / 4)
    assert (tmp_path / "from-folder" / "constant/triSurface/arm.stl").read_bytes() == \
        (tmp_path / "from-flags" / "constant/triSurface/arm.stl").read_bytes()
    capsys.readouterr()
    assert main(["cfd", "setup", str(tmp_path / "arm"), "--set", "D=0.04", *common, "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "expected 'dragfit cfd setup convex' with every --set" in err


@pytest.mark.parametrize("mesh_only, ends", [(True, "the mesh only (no solver run, no forces); next: dragfit cfd run"),
                                             (False, "forces in")])
def test_the_run_line_says_what_a_mesh_only_run_made(tmp_path, capsys, monkeypatch, mesh_only, ends):
    # `cfd run --mesh-only` once ended "forces in .../postProcessing", where it wrote none (the runner is
    # stood in for: this is the command's last line, not OpenFOAM)
    import dragfit.cfd.openfoam_run as runner

    def summary(case, n_ranks=None, report=None, mesh_only=False, resume=False):
        return {"cells": 31000, "wall_total_s": 12.0, **({} if mesh_only else {"steps": 40})}

    monkeypatch.setattr(runner, "run_case", summary)
    assert main(["cfd", "run", str(tmp_path), *(["--mesh-only"] if mesh_only else [])]) == 0
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert last.startswith(f"dragfit cfd run: {tmp_path}: 31000 cells") and ends in last
