"""One smoke case end to end: dragfit cfd setup, dragfit cfd run (mesh, checkMesh, 2 ranks), forces.

About 30 s on 2 cores: the smoke level (background 2 D, about 31k cells, plain frustum) run
through 8 deg of the rotation at 1 rad/s, about 50 time steps.
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from dragfit.cli import main
from dragfit.geometry import ArmParameters, build_arm
from dragfit.water import DENSITY

OMEGA = 1.0  # [rad/s]
RHO = DENSITY  # [kg/m^3] water
PATCHES = [f"seg{i:02d}" for i in range(1, 11)] + ["base"]


@pytest.fixture(scope="module")
def smoke_case(tmp_path_factory):
    case = tmp_path_factory.mktemp("smoke") / "straight-smoke"
    # without layers: their thin cells shrink the Courant-limited step several times (the layered
    # mesh is tested below, mesh only)
    assert main(["cfd", "setup", "straight", "--omega", str(OMEGA), "--out", str(case), "--resolution", "smoke",
                 "--sweep", "8", "--set", "n_sucker_pairs=0", "--no-layers"]) == 0
    assert main(["cfd", "run", str(case), "--np", "2"]) == 0
    return case


@pytest.fixture(scope="module")
def layered_mesh(tmp_path_factory):
    case = tmp_path_factory.mktemp("layers") / "straight-layers"
    assert main(["cfd", "setup", "straight", "--omega", str(OMEGA), "--out", str(case), "--resolution", "smoke",
                 "--sweep", "8", "--set", "n_sucker_pairs=0"]) == 0
    assert main(["cfd", "run", str(case), "--mesh-only"]) == 0
    return case


def read_force_dat(path) -> np.ndarray:
    """Return (n_rows, 10) float: time, total, pressure, viscous (v1912 layout of docs/formats.md)."""
    rows = []
    for line in path.read_text().splitlines():
        if line.startswith("#") or not line.strip():
            continue
        rows.append([float(v) for v in re.sub(r"[()]", " ", line).split()])
    return np.array(rows)


def boundary_patches(case) -> list[str]:
    text = (case / "constant/polyMesh/boundary").read_text(errors="replace")
    return re.findall(r"^    (\w+)\s*\n    \{", text, re.M)


@pytest.mark.openfoam
def test_smoke_mesh_has_one_wall_patch_per_segment(smoke_case):
    summary = json.loads((smoke_case / "dragfit-run.json").read_text())
    assert summary["check_mesh"]["ok"] and summary["cells"] > 10_000
    assert boundary_patches(smoke_case) == ["farfield", *PATCHES]
    for log in ("log.blockMesh", "log.snappyHexMesh", "log.checkMesh", "log.decomposePar", "log.pimpleFoam"):
        assert (smoke_case / log).stat().st_size > 0


@pytest.mark.openfoam
def test_smoke_mesh_grows_prism_layers_and_reports_them(layered_mesh):
    # the default set-up asks for 3 layers on every arm patch; snappyHexMesh's own report lands in
    # the run summary and the manifest (coverage = layers grown / requested, face-weighted)
    summary = json.loads((layered_mesh / "dragfit-run.json").read_text())
    manifest = json.loads((layered_mesh / "dragfit-case.json").read_text())
    layers = summary["layers"]
    assert layers["requested"] == 3 and list(layers["patches"]) == PATCHES
    assert manifest["mesh_report"]["layers"] == layers and manifest["layers"]["n"] == 3
    assert 0.3 < layers["arm_coverage"] <= 1.0
    assert all(0 < v["layers"] <= 3 and v["thickness_m"] > 0 for v in layers["patches"].values())


@pytest.mark.openfoam
def test_smoke_force_files_have_one_row_per_step(smoke_case):
    summary = json.loads((smoke_case / "dragfit-run.json").read_text())
    steps = len(re.findall(r"^Time = ", (smoke_case / "log.pimpleFoam").read_text(), re.M))
    assert summary["steps"] == steps and 30 <= steps <= 120
    end = math.radians(8) / OMEGA
    for name in PATCHES:
        for kind in ("force", "moment"):
            data = read_force_dat(smoke_case / "postProcessing" / f"forces_{name}" / "0" / f"{kind}.dat")
            assert data.shape == (steps, 10)  # every time step writes one row of 3 vectors
            assert np.all(np.diff(data[:, 0]) > 0) and data[-1, 0] == pytest.approx(end, rel=1e-6)
            # total = pressure + viscous, to the 9 digits the file keeps
            np.testing.assert_allclose(data[:, 1:4], data[:, 4:7] + data[:, 7:10], rtol=0, atol=1e-7)


@pytest.mark.openfoam
def test_smoke_drag_has_the_sign_and_size_of_strip_theory(smoke_case):
    # reference: strip theory F_N,i = -1/2 rho C_d d_i l_i (omega z_c,i)^2 with C_d in 0.4-2.5 (the
    # issue's band: a circular cylinder at Re 200-2000 has C_d ~1, finite length and the impulsive
    # start move it within the band). Mean over the second half of the run, after the start-up
    # added-mass spike; segment 1 barely moves (Re ~ 200, viscous) and is held to the sign only.
    arm = build_arm("straight", ArmParameters(n_sucker_pairs=0))
    seg = arm.segments
    for i in range(1, 11):
        data = read_force_dat(smoke_case / "postProcessing" / f"forces_seg{i:02d}" / "0" / "force.dat")
        t, F = data[:, 0], data[:, 1:4]
        theta = OMEGA * t  # moving-mesh run: global components, the arm's normal is (-sin, cos, 0)
        F_N = -F[:, 0] * np.sin(theta) + F[:, 1] * np.cos(theta)
        late = t > 0.5 * t[-1]
        mean_F_N = F_N[late].mean()
        q = 0.5 * RHO * seg.d_m[i - 1] * seg.l_m[i - 1] * (OMEGA * seg.centre_x_m[i - 1]) ** 2
        assert mean_F_N < 0, f"segment {i}: the drag must oppose the motion (+n)"
        if i >= 2:
            assert 0.4 <= -mean_F_N / q <= 2.5, f"segment {i}: C_d = {-mean_F_N / q:.3g}"


@pytest.mark.openfoam
def test_smoke_case_ingests_from_its_manifest(smoke_case, tmp_path):
    # the ingest reader (dragfit ingest) takes configuration, omega and frame from dragfit-case.json;
    # its arm-frame normal force must equal the projection computed above from the raw file
    import xarray as xr

    from dragfit.cfd import to_arm_frame

    out = tmp_path / "smoke.nc"
    assert main(["ingest", str(smoke_case), "--out", str(out)]) == 0
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        assert (ds.attrs["configuration"], ds.attrs["omega_rad_s"], ds.attrs["frame"]) == ("straight", OMEGA, "inertial")
        assert ds.sizes["segment"] == 10
        arm_force = to_arm_frame(ds).sel(component="y").values  # (n_time, n_segment), along the normal at theta=0
        raw = read_force_dat(smoke_case / "postProcessing" / "forces_seg07" / "0" / "force.dat")
        theta = OMEGA * raw[:, 0]
        expected = -raw[:, 1] * np.sin(theta) + raw[:, 2] * np.cos(theta)
        np.testing.assert_allclose(ds["time"].values, raw[:, 0], rtol=1e-12)
        np.testing.assert_allclose(arm_force[:, 6], expected, rtol=1e-9, atol=1e-12)  # float64 round-off


@pytest.mark.openfoam
def test_mrf_variant_agrees_with_the_moving_mesh(smoke_case, tmp_path):
    # second method: the MRF case (static mesh, rotating frame) on the same mesh settings gives the
    # same drag as the moving mesh within 20 % (this project measured 1-12 % on the 114k mesh; the
    # smoke mesh and the 8 deg start-up, where the frames' far fields differ most, widen that)
    case = tmp_path / "straight-smoke-mrf"
    assert main(["cfd", "setup", "straight", "--omega", str(OMEGA), "--out", str(case), "--resolution", "smoke",
                 "--sweep", "8", "--set", "n_sucker_pairs=0", "--mrf", "--no-layers"]) == 0
    assert main(["cfd", "run", str(case), "--np", "1"]) == 0
    assert "creating MRF zone: MRF1" in (case / "log.pimpleFoam").read_text()
    for i in range(2, 11):
        moving = read_force_dat(smoke_case / "postProcessing" / f"forces_seg{i:02d}" / "0" / "force.dat")
        mrf = read_force_dat(case / "postProcessing" / f"forces_seg{i:02d}" / "0" / "force.dat")
        theta = OMEGA * moving[:, 0]
        f_moving = -moving[:, 1] * np.sin(theta) + moving[:, 2] * np.cos(theta)
        f_mrf = mrf[:, 2]  # MRF: already the arm frame, the normal is +y
        late_moving, late_mrf = moving[:, 0] > 0.5 * moving[-1, 0], mrf[:, 0] > 0.5 * mrf[-1, 0]
        assert f_mrf[late_mrf].mean() == pytest.approx(f_moving[late_moving].mean(), rel=0.2), f"segment {i}"


@pytest.mark.openfoam
def test_collect_keeps_the_force_files_byte_for_byte_and_ingests_the_same(smoke_case, tmp_path):
    # `dragfit cfd collect` on a real finished run: every force file identical (sha256) to the run's,
    # no mesh or fields copied, the run summary carries the solver's own facts, and ingesting the
    # collected copy gives the same forces as ingesting the run (exactly: the same bytes).
    import xarray as xr

    from dragfit.atomic import sha256_file

    dest = tmp_path / "cfd_data" / "straight-smoke"
    assert main(["cfd", "collect", str(smoke_case), "--out", str(dest)]) == 0
    for name in PATCHES:
        for kind in ("force.dat", "moment.dat"):
            rel = f"postProcessing/forces_{name}/0/{kind}"
            assert sha256_file(dest / rel) == sha256_file(smoke_case / rel)
    assert not (dest / "constant" / "polyMesh").exists() and not (dest / "processor0").exists()
    summary = json.loads((dest / "run-summary.json").read_text())
    assert summary["solver_finished"] and summary["steps"] == json.loads((smoke_case / "dragfit-run.json").read_text())["steps"]
    assert summary["stl_sha256"] == sha256_file(smoke_case / "constant" / "triSurface" / "arm.stl")
    outs = []
    for folder in (smoke_case, dest):
        outs.append(tmp_path / f"{folder.name}-{len(outs)}.nc")
        assert main(["ingest", str(folder), "--out", str(outs[-1])]) == 0
    with xr.open_dataset(outs[0], engine="h5netcdf") as a, xr.open_dataset(outs[1], engine="h5netcdf") as b:
        np.testing.assert_array_equal(a["force"].values, b["force"].values)
