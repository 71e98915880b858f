"""Surface-field ingest re-segmented by dragfit (issue 12, item 2).

- An analytic pressure p = a y on a straight polygonal tapered tube, written in Fluent's ASCII
  surface export layout: each segment's F_y = -a V_i (divergence theorem on the closed band; the
  end caps have n_y = 0), V_i the band's polygonal volume, exact for planar faces with a linear p:
  round-off tolerance. A uniform shear tau0 gives F_v,i = tau0 A_i.
- The legacy VTK POLYDATA reader on a hand-written file in v1912's layout: a unit quad and a
  triangle, area vectors and centroids by hand.
- Each of N/2 segments equals the sum of its two halves (the same faces: exact, round-off).
"""

import numpy as np
import pytest

from dragfit.cfd import read_forces, surface_fields as sf, surface_fluent, surface_vtk
from dragfit.cli import main
from dragfit.errors import FormatError
from dragfit.geometry.export import export_arm
from dragfit.geometry.imported import check_surface, import_arm
from tests.geometry.tubes import polygon_factor, tapered_tube
from tests.roundoff import ulps

L, R0, TIP, A = 0.2, 0.01, 0.1, 3.0  # [m], [m], [-], [Pa/m]


def _fluent_export(mesh, path, pressure, shear):
    centres = mesh.triangles_center
    areas = -mesh.face_normals * mesh.area_faces[:, None]  # out of the fluid = into the arm
    header = ("cellnumber,    x-coordinate,    y-coordinate,    z-coordinate,     x-face-area,     y-face-area,"
              "     z-face-area,        pressure,    x-wall-shear,    y-wall-shear,    z-wall-shear\n")
    rows = np.column_stack([centres, areas, pressure, shear])
    body = "".join(f"{i + 1:10d}," + ",".join(f"{v:16.9E}" for v in row) + "\n" for i, row in enumerate(rows))
    path.write_text(header + body)


@pytest.fixture(scope="module")
def tube():
    return tapered_tube(L, R0, TIP, None, n_theta=48, n_rings=81)


def _band_volume(n, i):
    """Return the polygonal band's volume [m^3]: pi * the polygon factor * integral of r(s)^2 ds (r linear)."""
    s0, s1 = i * L / n, (i + 1) * L / n
    r0, r1 = (R0 * (1 - (1 - TIP) * s / L) for s in (s0, s1))
    return np.pi * polygon_factor(48) * (s1 - s0) * (r0**2 + r0 * r1 + r1**2) / 3


@pytest.mark.parametrize("n", [10, 5])
def test_analytic_pressure_integrates_to_the_band_volume(tube, tmp_path, n):
    tau0 = np.array([0.2, -0.1, 0.05])
    files = []
    for t in (0.01, 0.02):
        path = tmp_path / f"arm-{t:.6f}"
        _fluent_export(tube, path, A * tube.triangles_center[:, 1], np.tile(tau0, (len(tube.faces), 1)))
        files.append(path)
    line = np.array([[0.0, 0, 0], [L, 0, 0]])
    raw = sf.surface_forces(sf.FLUENT, files, line, n, 1.0, "rotating", None)
    for i in range(n):
        zone = f"seg{i + 1:02d}"
        f_y = raw.table[(zone, "force_pressure", "y")].to_numpy()
        np.testing.assert_allclose(f_y, -A * _band_volume(n, i), rtol=1e-7)  # 10 digits in the file
        band = (np.floor(tube.triangles_center[:, 0] / (L / n)).clip(0, n - 1) == i) & (tube.face_normals[:, 0] > -0.99)
        f_v = np.column_stack([raw.table[(zone, "force_viscous", c)] for c in "xyz"])
        np.testing.assert_allclose(f_v, np.tile(tau0 * tube.area_faces[band].sum(), (2, 1)), rtol=1e-7)


def test_halves_sum_to_the_coarser_segments(tube, tmp_path):
    path = tmp_path / "arm-0.01"
    rng = np.random.default_rng(3)
    pressure, shear = rng.normal(size=len(tube.faces)), rng.normal(size=(len(tube.faces), 3))
    _fluent_export(tube, path, pressure, shear)
    line = np.array([[0.0, 0, 0], [L, 0, 0]])
    fine = sf.integrate_frames(surface_fluent.frames([path]), line, 10, 1.0, "rotating",
                               rho_pressure=1, rho_shear=1, shear_sign=1)
    coarse = sf.integrate_frames(surface_fluent.frames([path]), line, 5, 1.0, "rotating",
                                 rho_pressure=1, rho_shear=1, shear_sign=1)
    # two sums of the same face forces in another order, with cancellation (random signs): they differ
    # by at most about one rounding per face of the sum of |p| dA + |tau| dA (tests/roundoff.py)
    tol = ulps(len(tube.faces), (tube.area_faces * (np.abs(pressure) + np.abs(shear).sum(axis=1))).sum())
    for f, c in zip(fine[1:], coarse[1:]):
        np.testing.assert_allclose(f[:, 0::2] + f[:, 1::2], c, rtol=0, atol=tol)


VTK = """# vtk DataFile Version 2.0
time='0.5'
ASCII
DATASET POLYDATA
FIELD FieldData 1
TimeValue 1 1 float
0.5

POINTS 5 float
0 0 0 1 0 0 1 1 0 0 1 0
2 0 0

POLYGONS 2 9
4 0 1 2 3
3 1 4 2

CELL_DATA 2
FIELD FieldData 2
p 1 2 float
1.5 -2
wallShearStress 3 2 float
1 2 3 4 5 6
"""


def test_vtk_polydata_reader_on_v1912_layout(tmp_path):
    path = tmp_path / "0.5" / "arm.vtk"
    path.parent.mkdir()
    path.write_text(VTK)
    (frame,) = list(surface_vtk.frames(tmp_path))
    assert frame.time == 0.5
    # cross products, halvings and an area-weighted mean of coordinates <= 2: a few roundings (tests/roundoff.py)
    np.testing.assert_allclose(frame.areas, [[0, 0, 1], [0, 0, 0.5]], atol=ulps(8, 2))
    np.testing.assert_allclose(frame.centres, [[0.5, 0.5, 0], [4 / 3, 1 / 3, 0]], atol=ulps(8, 2))
    np.testing.assert_array_equal(frame.pressure, [1.5, -2])
    np.testing.assert_array_equal(frame.shear, [[1, 2, 3], [4, 5, 6]])


@pytest.mark.parametrize("text, message", [
    (VTK.replace("ASCII", "BINARY"), "binary legacy VTK"),
    (VTK.replace("wallShearStress 3 2", "wss 3 2"), "CELL_DATA lacks ['wallShearStress']"),
    (VTK.replace("4 0 1 2 3", "4 0 1 2"), "POLYGONS holds"),
    ("hello", "not a legacy VTK POLYDATA file"),
])
def test_bad_vtk_names_file_and_section(tmp_path, text, message):
    path = tmp_path / "arm.vtk"
    path.write_text(text)
    with pytest.raises(FormatError, match=None) as info:
        surface_vtk.read_vtk_polydata(path)
    assert message in str(info.value) and str(path) in str(info.value)


def test_fluent_export_without_flow_time_or_columns(tmp_path):
    path = tmp_path / "arm.asc"
    path.write_text("cellnumber, x-coordinate\n1, 0.0\n")
    with pytest.raises(Exception, match="no flow time"):
        surface_fluent.flow_time(path)
    path = tmp_path / "arm-0.1"
    path.write_text("cellnumber, x-coordinate\n1, 0.0\n")
    with pytest.raises(FormatError, match="columns .* missing"):
        surface_fluent.read(path)


def test_area_vectors_pointing_into_the_fluid_are_refused(tube, tmp_path):
    """A closed surface's vectors must point into the arm: flipped ones give one clear error."""
    path = tmp_path / "arm-0.01"
    _fluent_export(tube, path, np.zeros(len(tube.faces)), np.zeros((len(tube.faces), 3)))
    text = path.read_text().splitlines()
    header, rows = text[0], [r.split(",") for r in text[1:]]
    flipped = [r[:4] + [f"{-float(v):16.9E}" for v in r[4:7]] + r[7:] for r in rows]
    path.write_text("\n".join([header] + [",".join(r) for r in flipped]) + "\n")
    with pytest.raises(FormatError, match="point out of the arm"):
        sf.surface_forces(sf.FLUENT, [path], np.array([[0.0, 0, 0], [L, 0, 0]]), 5, 1.0, "rotating", None)


def test_fluent_exports_through_ingest_with_an_imported_arm(tube, tmp_path):
    """``dragfit ingest FILES --surfaces --geometry ARM.json`` (no case folder), and ``--segments 5``
    re-cut from the STL beside the manifest: the same analytic band forces, halves summing exactly."""
    arm = import_arm(check_surface(tube.copy(), "tube"), np.array([[0.0, 0, 0], [L, 0, 0]]), 10, name="tube")
    export_arm(arm, tmp_path / "arm")
    files = []
    for t in (0.01, 0.02):
        files.append(tmp_path / f"arm-{t:.6f}")
        _fluent_export(tube, files[-1], A * tube.triangles_center[:, 1], np.zeros((len(tube.faces), 3)))
    common = ["--surfaces", "--geometry", str(tmp_path / "arm" / "tube.json"), "--omega", "1", "--frame", "rotating"]
    assert main(["ingest", *map(str, files), *common, "--out", str(tmp_path / "ten.nc")]) == 0
    assert main(["ingest", *map(str, files), *common, "--segments", "5", "--out", str(tmp_path / "five.nc")]) == 0
    ten, five = read_forces(tmp_path / "ten.nc"), read_forces(tmp_path / "five.nc")
    f_y = ten.force_pressure.sel(component="y").values
    np.testing.assert_allclose(f_y, np.tile([-A * _band_volume(10, i) for i in range(10)], (2, 1)), rtol=1e-7)
    # the halves and the coarse segment sum the same face forces in another order (x and z cancel to
    # zero): about one rounding per face of the sum of |p| dA (tests/roundoff.py)
    tol = ulps(len(tube.faces), (np.abs(A * tube.triangles_center[:, 1]) * tube.area_faces).sum())
    np.testing.assert_allclose(ten.force.values[:, 0::2] + ten.force.values[:, 1::2], five.force.values,
                               rtol=0, atol=tol)
