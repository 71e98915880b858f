"""A user's arm through a real smoke run with surface output (issue 12, items 1-2, "done when").

An STL (the analytic tapered tube on an arc of tests/geometry/tubes.py) and its centreline go
through ``mesh import``, ``cfd setup --surface-output``, ``cfd run`` (smoke level, 4 deg, about
35 steps, about 30 s on one rank), ``ingest --surfaces`` and ``identify``.

Cross-check: the surface-integrated forces against the per-patch ``forces`` function objects of
the same run. Both integrate the same face values (``interpolate false``), so they agree to the
10 digits of the VTK files: measured 2e-9 to 7e-8 of the largest segment force; tolerance 1e-6.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from dragfit.cfd import ingest, read_forces
from dragfit.cli import main
from tests.geometry.tubes import arc, tapered_tube

pytestmark = pytest.mark.openfoam


@pytest.fixture(scope="module")
def user_case(tmp_path_factory):
    root = tmp_path_factory.mktemp("user-arm")
    tapered_tube(0.2, 0.01, 0.1, 0.15).export(root / "arm.stl")
    line, _ = arc(np.linspace(0, 0.2, 101), 0.15)
    pd.DataFrame(line, columns=["x_m", "y_m", "z_m"]).to_csv(root / "line.csv", index=False)
    assert main(["mesh", "import", str(root / "arm.stl"), "--centreline", str(root / "line.csv"),
                 "--segments", "10", "--out", str(root / "arm")]) == 0
    case = root / "case"
    assert main(["cfd", "setup", str(root / "arm"), "--omega", "1", "--resolution", "smoke", "--sweep", "4",
                 "--surface-output", "--no-layers", "--out", str(case)]) == 0
    assert main(["cfd", "run", str(case)]) == 0
    return root, case


def test_surface_forces_match_the_patch_forces(user_case):
    _, case = user_case
    surf = ingest(case, surfaces=True)
    patch = ingest(case)  # the base cap's forces object maps to no segment by the manifest: no warning
    assert surf.force.shape == patch.force.shape and np.array_equal(surf.time, patch.time)
    scale = float(np.abs(patch.force).max())
    for part in ("force_pressure", "force_viscous", "force"):
        np.testing.assert_allclose(surf[part], patch[part], rtol=0, atol=1e-6 * scale)


def test_resegmenting_needs_no_new_run(user_case, tmp_path):
    _, case = user_case
    ten = ingest(case, surfaces=True).force.values
    out = tmp_path / "five.nc"
    assert main(["ingest", str(case), "--surfaces", "--segments", "5", "--out", str(out)]) == 0
    five = read_forces(out)
    # the same face forces summed in another order; atol: the same 1e-12 of the largest force, for the
    # components near zero
    np.testing.assert_allclose(ten[:, 0::2] + ten[:, 1::2], five.force.values, rtol=1e-12,
                               atol=1e-12 * np.abs(five.force.values).max())
    assert len(json.loads(five.attrs["arm_geometry"])["segments"]) == 5


def test_identification_of_the_imported_arm(user_case, tmp_path):
    _, case = user_case
    forces = tmp_path / "forces.nc"
    assert main(["ingest", str(case), "--surfaces", "--out", str(forces)]) == 0
    table = tmp_path / "table.json"
    assert main(["identify", str(forces), "--transient-window", "0.05", "--out", str(table)]) == 0
    record = json.loads(table.read_text())
    assert record["arm"]["n_segments"] == 10
    lam_N = np.array([row["lambda_N"] for row in record["segments"]])
    assert np.all(np.isfinite(lam_N)) and np.all(lam_N > 0)  # a rotating arm's normal drag opposes its motion
