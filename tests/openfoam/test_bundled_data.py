"""The bundled OpenFOAM runs in cfd_data/: complete, reproducible from their manifests, and physical."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from dragfit.geometry.export import stl_digest
from dragfit.cfd import ingest, to_arm_frame
from dragfit.cfd import openfoam_case as oc
from dragfit.geometry import parse_geometry_record

DATA = Path(__file__).resolve().parents[2] / "cfd_data"
#: every run in cfd_data/: the bundled four and the prescribed motions at the top, rates/, the mesh series in convergence/ (with the
#: layer-less rung in convergence/no-layers/), the MRF variants in mrf/
CASES = sorted(p.parent for p in DATA.rglob("dragfit-case.json"))
BUNDLED = [p for p in CASES if p.parent == DATA]
MANIFESTS = {p: json.loads((p / "dragfit-case.json").read_text()) for p in CASES}
STRAIGHT = [p for p in CASES if MANIFESTS[p]["configuration"] == "straight" and isinstance(MANIFESTS[p]["motion"], str)]
PAPER_CASES = {"straight-1rad": ("straight", 1.0), "convex-1rad": ("convex", 1.0), "convex-2rad": ("convex", 2.0),
               "concave-1rad": ("concave", 1.0)}
#: impulsive runs at further rates (cfd_data/rates/, the speed-exponent fit only)
RATE_CASES = {"straight-2rad": ("straight", 2.0)}
#: the prescribed motions of the straight arm (issue 15): folder -> the manifest's motion object
MOTION_CASES = {"sculling-A10": {"kind": "sculling", "amplitude_deg": 10.0, "omega_rad_s": 1.0, "cycles": 3},
                "sculling-A20": {"kind": "sculling", "amplitude_deg": 20.0, "omega_rad_s": 1.0, "cycles": 3},
                "oscillation-2": {"kind": "oscillation", "amplitude_deg": 2.0, "frequency_hz": 0.5, "cycles": 2}}
#: the large-amplitude oscillation, beside the bundled cases in high-kc/ (reported, not in the table)
HIGH_KC = {"oscillation-20": {"kind": "oscillation", "amplitude_deg": 20.0, "frequency_hz": 0.5, "cycles": 2}}


def test_bundled_cases_are_the_papers_and_the_prescribed_motions():
    assert {p.name for p in BUNDLED} <= set(PAPER_CASES) | set(MOTION_CASES)
    assert STRAIGHT, "cfd_data/ holds no straight-arm run"
    resolutions = {MANIFESTS[p]["resolution"] for p in BUNDLED}
    assert len(resolutions) <= 1  # one mesh level for all of them, so their coefficients compare
    for p in BUNDLED:
        if p.name in MOTION_CASES:
            motion = MANIFESTS[p]["motion"]
            assert MANIFESTS[p]["configuration"] == "straight"
            assert {k: motion[k] for k in MOTION_CASES[p.name]} == MOTION_CASES[p.name]
    for name, expected in HIGH_KC.items():
        motion = MANIFESTS[DATA / "high-kc" / name]["motion"]
        assert {k: motion[k] for k in expected} == expected


@pytest.mark.parametrize("case", CASES, ids=lambda p: p.name)
def test_bundled_case_is_complete(case):
    manifest = json.loads((case / "dragfit-case.json").read_text())
    summary = json.loads((case / "run-summary.json").read_text())
    if isinstance(manifest["motion"], str):  # an impulsive run: one of the paper's four cases, at some level
        assert (manifest["configuration"], manifest["omega_rad_s"]) in [*PAPER_CASES.values(), *RATE_CASES.values()]
        assert manifest["configuration"] in case.name  # straight-1rad, plain-straight-1rad
    assert summary["check_mesh"]["ok"] and summary["solver_finished"]
    for fo in manifest["function_objects"]:
        for kind in ("force.dat", "moment.dat"):
            # a resumed run (docs/cfd.md "Checkpoints and resuming") has a folder per start: a later start
            # replaces the earlier rows from its first time on, and the merged rows are one per time step
            rows = []
            starts = sorted((p for p in (case / "postProcessing" / fo).iterdir() if p.is_dir()),
                            key=lambda p: float(p.name))
            for start in starts:
                text = (start / kind).read_text()
                new = [ln for ln in text.splitlines() if ln and not ln.startswith("#")]
                first = float(new[0].split()[0])
                rows = [ln for ln in rows if float(ln.split()[0]) < first] + new
            assert len(rows) == summary["steps"]  # one row per time step, as OpenFOAM wrote them
            last = float(rows[-1].split()[0])
            assert last == pytest.approx(manifest["end_time_s"], rel=1e-6)  # the full 90 deg


@pytest.mark.parametrize("case", CASES, ids=lambda p: p.name)
def test_bundled_case_is_reproduced_by_setup(case, tmp_path):
    # reproducibility: `dragfit cfd setup` with the manifest's inputs writes the same dictionaries
    # byte for byte, and the same STL geometry: every vertex line byte for byte, by the digest that
    # leaves out the facet normals (a function of the vertices, whose round-off differs between
    # CPUs; today's writer rounds them, tests/geometry/test_export.py)
    manifest = json.loads((case / "dragfit-case.json").read_text())
    summary = json.loads((case / "run-summary.json").read_text())
    spec = oc.spec_from_manifest(manifest, summary["n_ranks"])
    fresh = oc.write_case(spec, tmp_path / case.name)
    for path in sorted(case.rglob("*")):
        rel = path.relative_to(case)
        if path.is_file() and rel.parts[0] in ("system", "constant", "0.orig"):
            assert path.read_text() == (fresh / rel).read_text(), rel
    # the run adds snappyHexMesh's layer report (mesh_report) to the manifest; the rest is the set-up's
    as_set_up = {key: value for key, value in manifest.items() if key != "mesh_report"}
    assert json.loads((fresh / "dragfit-case.json").read_text()) | {"dragfit_version": None} == \
        as_set_up | {"dragfit_version": None}
    assert stl_digest(fresh / "constant/triSurface/arm.stl") == summary["stl_geometry_sha256"]


@pytest.mark.filterwarnings("ignore::dragfit.cfd.UnmappedZoneWarning")  # the base cap, no segment by design
@pytest.mark.parametrize("case", STRAIGHT, ids=lambda p: p.name)
def test_straight_arm_forces_match_the_papers_figure_5(case):
    # Fig. 5 of the paper (straight arm, 1 rad/s): the normal force peaks about one third from the
    # tip (segments 6-8) and is about 9 times the tangential force there; lambda_N falls from base
    # to tip (Fig. 6). Tolerances: 6..14 for the ratio, since the paper reads "about 9" from a
    # plot and our suckers are dragfit's choice of size (docs/model.md section 1).
    ds = ingest([case])
    late = ds["time"].values >= 0.2  # after the impulsive-start transient (identify's default)
    arm = to_arm_frame(ds).values[late].mean(axis=0)  # (n_segment, 3) [N]
    f_n, f_t = arm[:, 1], arm[:, 0]
    assert np.all(f_n < 0)  # drag opposes the motion (+y in the arm frame)
    peak = int(np.argmax(np.abs(f_n))) + 1
    assert 6 <= peak <= 8
    assert 6 <= np.abs(f_n).max() / np.abs(f_t).max() <= 14
    _, params, bend = parse_geometry_record(json.loads(ds.attrs["arm_geometry"]))
    z_c = (np.arange(params.n_segments) + 0.5) * params.segment_length
    lam = np.abs(f_n) / (1.0 * z_c) ** 2
    assert np.all(np.diff(lam) < 0)
