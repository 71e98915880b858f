"""Export formats of the segmented arm: round trips through independent readers (issue 2)."""

import dataclasses
import json
import re
from types import SimpleNamespace

import meshio
import numpy as np
import pandas as pd
import pytest
import scipy.spatial
import trimesh

from dragfit.geometry import build_arm, read_geometry
from dragfit.geometry.export import export_arm, stl_digest, write_stl

# STL and OBJ carry 10 significant digits (%.9e): 1e-9 relative of the 0.2 m arm is 2e-10 m.
COORD_TOL = 1e-11 + 1e-9 * 0.2


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    arm = build_arm("concave")
    files = export_arm(arm, tmp_path_factory.mktemp("mesh"), formats=("stl", "vtu", "msh", "obj"))
    return arm, files


def assert_same_triangles(a, b, tol=COORD_TOL):
    """Every triangle of ``a`` has one of ``b`` within ``tol`` on each coordinate, one to one."""
    a, b = np.asarray(a).reshape(-1, 9), np.asarray(b).reshape(-1, 9)
    assert a.shape == b.shape
    dist, index = scipy.spatial.cKDTree(b).query(a, p=np.inf)
    assert dist.max() <= tol
    assert len(np.unique(index)) == len(b)


def test_stl_has_eleven_named_solids_whose_union_is_the_mesh(written):
    # Read back by trimesh's own STL parser (not ours): 11 regions named seg01..seg10 and base,
    # each region's faces are exactly the faces carrying that label, and together they are the mesh.
    arm, files = written
    scene = trimesh.load(files["stl"], force="scene")
    assert sorted(scene.geometry) == sorted([f"seg{i:02d}" for i in range(1, 11)] + ["base"])
    labels = arm.patch_labels()
    total = 0
    for name, region in scene.geometry.items():
        mine = arm.mesh.triangles[arm.face_segment == labels[name]]
        assert len(region.faces) == len(mine)
        assert_same_triangles(region.triangles, mine)
        total += len(region.faces)
    assert total == len(arm.mesh.faces)
    # merging the regions gives back a closed volume of the same size
    merged = trimesh.util.concatenate(list(scene.geometry.values()))
    merged.merge_vertices()
    assert merged.is_volume
    assert merged.volume == pytest.approx(arm.mesh.volume, rel=1e-8)


def test_stl_solid_lines_are_plain_ascii(written):
    _, files = written
    text = files["stl"].read_text(encoding="ascii")
    assert re.findall(r"^solid (\S+)$", text, flags=re.M) == [f"seg{i:02d}" for i in range(1, 11)] + ["base"]
    assert len(re.findall(r"^endsolid ", text, flags=re.M)) == 11


def test_stl_is_the_same_bytes_for_normals_that_differ_by_round_off(written, tmp_path):
    # Issue 19: on an AMD machine trimesh's facet normals differed from an Intel machine's at
    # 1e-15 (2.000264457e-15 against 1.823770534e-15 where the exact component is 0), and the
    # STL's SHA-256 with them. Normals perturbed by 1e-15 (two CPUs' round-off, with margin:
    # an ulp of a unit component is 1.1e-16) must write the very same file.
    arm, files = written
    rng = np.random.default_rng(19)
    noise = rng.uniform(-1e-15, 1e-15, arm.mesh.face_normals.shape)
    mesh = SimpleNamespace(face_normals=arm.mesh.face_normals + noise, triangles=arm.mesh.triangles)
    perturbed = write_stl(dataclasses.replace(arm, mesh=mesh), tmp_path / "perturbed.stl")
    assert perturbed.read_bytes() == files["stl"].read_bytes()
    # and no component is written as round-off: every one is 0 or at least 1e-6 in size
    normals = np.array([ln.split()[2:] for ln in files["stl"].read_text().splitlines()
                        if ln.startswith(" facet normal")], dtype=float)
    assert np.all((normals == 0) | (np.abs(normals) >= 1e-6))
    assert not re.search(r"facet normal.*-0\.0+e\+00", files["stl"].read_text())  # no negative zero


def test_stl_digest_is_the_geometry_not_the_normals(written, tmp_path):
    # The digest the bundled runs are checked by (tests/openfoam/test_bundled_data.py): an STL
    # whose normals an older writer wrote at 10 digits with round-off has today's digest; a
    # vertex moved by one unit in its last digit has another. (It is no check that holds for
    # any input: the second half fails for a digest that ignored the vertices.)
    _, files = written
    text = files["stl"].read_text()
    old = re.sub(r"facet normal (\S+) (\S+) (\S+)",
                 lambda m: "facet normal " + " ".join(f"{float(v) + 1.8e-15:.9e}" for v in m.groups()), text)
    assert old != text
    (tmp_path / "old.stl").write_text(old)
    assert stl_digest(tmp_path / "old.stl") == stl_digest(files["stl"])
    first_vertex = re.search(r"vertex (\S+)", text)
    value = first_vertex.group(1)
    mantissa, exponent = value.split("e")
    moved = f"{mantissa[:-1]}{(int(mantissa[-1]) + 1) % 10}e{exponent}"
    (tmp_path / "moved.stl").write_text(text.replace(value, moved, 1))
    assert stl_digest(tmp_path / "moved.stl") != stl_digest(files["stl"])


def test_vtu_segment_field_round_trip(written):
    arm, files = written
    mesh = meshio.read(files["vtu"])
    np.testing.assert_array_equal(mesh.points, arm.mesh.vertices)  # exact: float64 in binary in the file
    np.testing.assert_array_equal(mesh.cells_dict["triangle"], arm.mesh.faces)
    np.testing.assert_array_equal(mesh.cell_data["segment"][0], arm.face_segment)


def test_gmsh_physical_groups(written):
    arm, files = written
    mesh = meshio.read(files["msh"])
    names = {name: int(tag) for name, (tag, dim) in mesh.field_data.items()}
    assert names == {**{f"seg{i:02d}": i for i in range(1, 11)}, "base": 11}
    physical = mesh.cell_data["gmsh:physical"][0]
    expected = np.where(arm.face_segment == 0, 11, arm.face_segment)
    np.testing.assert_array_equal(physical, expected)


def test_obj_groups(written):
    arm, files = written
    groups, counts, current = [], {}, None
    for line in files["obj"].read_text().splitlines():
        if line.startswith("g "):
            current = line[2:]
            groups.append(current)
        elif line.startswith("f "):
            counts[current] = counts.get(current, 0) + 1
    assert groups == arm.patch_names
    labels = arm.patch_labels()
    assert counts == {name: int(np.sum(arm.face_segment == label)) for name, label in labels.items()}
    loaded = trimesh.load(files["obj"], force="mesh", process=False)
    assert len(loaded.faces) == len(arm.mesh.faces)


def test_manifest_and_csv(written):
    arm, files = written
    record = json.loads(files["json"].read_text())
    assert record["configuration"] == "concave"
    assert record["parameters"]["D"] == arm.params.D
    assert record["files"]["stl"] == "concave.stl"
    # the manifest reads back into the same geometry, and its table equals the CSV
    configuration, params, bend = read_geometry(files["json"])
    assert (configuration, params, bend) == (arm.configuration, arm.params, arm.bend)
    csv = pd.read_csv(files["csv"])
    assert list(csv.columns) == list(arm.segments.columns)
    pd.testing.assert_frame_equal(csv, pd.DataFrame(record["segments"]), check_exact=False, check_dtype=False, rtol=1e-11)
    # the CSV holds 12 significant digits (float_format %.12g): 5e-13 relative, also for the components
    # that are zero to round-off (written as themselves, not as 0)
    pd.testing.assert_frame_equal(csv, arm.segments, check_exact=False, check_dtype=False, rtol=1e-11, atol=0)
