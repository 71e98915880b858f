"""`run_case(resume=True)`'s control flow with stand-in tools on PATH (no OpenFOAM, a few seconds).

The stand-in solver writes what pimpleFoam writes at a checkpoint (the fields with their header and
closing line, uniform/time with its index, the mesh's points turned by omega t about +z) and a
progress line per step; it records the controlDict and fvSolution it was started with.
tests/openfoam/test_resume.py runs the real solver.
"""

from __future__ import annotations

import json
import math
import sys

import pytest

from dragfit.cfd import checkpoints as ck
from dragfit.cfd import openfoam_case as oc
from dragfit.cfd.openfoam_run import SolverRunError, run_case
from dragfit.cli import main
from dragfit.errors import ParameterError
from dragfit.geometry import ArmParameters
from tests.openfoam.test_runner import CHECK_OK, fake_tools
from tests.roundoff import ulps

SOLVER = '''#!{python}
"""Stand-in pimpleFoam: steps of 0.01 s from the latest time (startFrom latestTime) or 0; writes every 0.03 s."""
import math, os, re, shutil, sys
from pathlib import Path
case = Path.cwd()
control = (case / "system" / "controlDict").read_text()
start_from = re.search(r"startFrom\\s+(\\S+);", control).group(1)
times = sorted(float(p.name) for p in case.iterdir() if p.is_dir() and re.fullmatch(r"[0-9.]+", p.name))
t0 = times[-1] if start_from == "latestTime" else 0.0
index0 = int(re.search(r"index (\\d+);", (case / f"{{t0:g}}" / "uniform" / "time").read_text()).group(1)) if t0 else 0
with open(case / "started-with.txt", "a") as handle:
    handle.write(start_from + " " + re.search(r"pRefPoint\\s+\\(([^)]*)\\)", (case / "system" / "fvSolution").read_text()).group(1) + "\\n")
points = [(0.5, 0.1, 0.0), (0.1, 0.4, 0.2), (-0.3, 0.2, 0.1)]
stop = float(os.environ.get("STOP_AT", "1e9"))
TRAILER = "// " + "*" * 73 + " //"
def write(path, name, body):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(f"FoamFile\\n{{{{\\n    format ascii;\\n    object {{name}};\\n}}}}\\n{{body}}\\n{{TRAILER}}\\n")
def pts(angle):
    c, s = math.cos(angle), math.sin(angle)
    return f"{{len(points)}}\\n(\\n" + "\\n".join(f"({{c*x - s*y!r}} {{s*x + c*y!r}} {{z!r}})" for x, y, z in points) + "\\n)"
write(case / "constant" / "polyMesh" / "points", "points", pts(0.0))
step, t = index0, t0
while t < 0.1 - 1e-9:
    step += 1
    t = round(t + 0.01, 10)
    print(f"Courant Number mean: 0.1 max: 0.5\\ndeltaT = 0.01\\nTime = {{t:g}}", flush=True)
    if abs(t / 0.03 - round(t / 0.03)) < 1e-6 or abs(t - 0.1) < 1e-9:
        for name in ("U", "p", "U_0"):
            write(case / f"{{t:g}}" / name, name, "")
        write(case / f"{{t:g}}" / "uniform" / "time", "time", f"index {{step}};")
        write(case / f"{{t:g}}" / "polyMesh" / "points", "points", pts(2.0 * t))
    if t >= stop - 1e-9:
        print("--> FOAM FATAL ERROR: stand-in stop")
        sys.exit(1)
'''


@pytest.fixture
def case(tmp_path, monkeypatch):
    spec = oc.make_spec("straight", 2.0, params=ArmParameters(n_sucker_pairs=0), resolution="smoke",
                        sweep=0.2, checkpoint_s=0.03)  # end time 0.1 s
    folder = oc.write_case(spec, tmp_path / "case")
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    fake_tools(bin_dir, CHECK_OK)
    (bin_dir / "snappyHexMesh").write_text("#!/bin/sh\nmkdir -p constant/polyMesh && echo mesh > constant/polyMesh/faces\n")
    (bin_dir / "pimpleFoam").write_text(SOLVER.format(python=sys.executable))
    monkeypatch.setenv("PATH", f"{bin_dir}:/usr/bin:/bin")
    return folder


def test_a_failed_run_resumes_from_its_latest_checkpoint_with_a_log_of_its_own(case, monkeypatch):
    monkeypatch.setenv("STOP_AT", "0.07")  # the solver fails at t = 0.07 s, after the checkpoint at 0.06 s
    set_up = {name: (case / "system" / name).read_bytes() for name in ("controlDict", "fvSolution")}
    with pytest.raises(SolverRunError, match="pimpleFoam failed"):
        run_case(case)
    (case / "0.09").mkdir()  # a time cut off mid-write: skipped
    (case / "0.09" / "U").write_text("FoamFile {")
    monkeypatch.delenv("STOP_AT")
    lines = []
    summary = run_case(case, resume=True, report=lines.append)
    assert any("0.09 is incomplete" in line for line in lines)
    assert not (case / "log.snappyHexMesh.1").exists() and "snappyHexMesh" not in " ".join(lines)
    first, second = summary["attempts"]
    assert (first["outcome"], first["steps"], first["end_time_s"]) == ("failed", 7, 0.07)
    assert (second["log"], second["start_time_s"], second["start_step"], second["steps"]) == (
        "log.pimpleFoam.1", 0.06, 6, 4)
    assert summary["complete"] is True and summary["steps"] == 10 and summary["solver_steps_run"] == 11
    assert "FOAM FATAL" in (case / "log.pimpleFoam").read_text()  # the first attempt's log kept
    # the second attempt started from the latest time, its reference point turned with the mesh (2 t about +z)
    starts = (case / "started-with.txt").read_text().splitlines()
    assert starts[0].split()[0] == "startTime" and starts[1].split()[0] == "latestTime"
    x, y, z = (float(v) for v in starts[1].split()[1:])
    x0, y0, z0 = ck.reference_point(case)
    angle = 2.0 * 0.06
    assert (x, y, z) == pytest.approx((x0 * math.cos(angle) - y0 * math.sin(angle),
                                       x0 * math.sin(angle) + y0 * math.cos(angle), z0), rel=1e-12, abs=ulps(8, 1.0))
    # and both dictionaries set back as set up, byte for byte (collect's provenance)
    assert {name: (case / "system" / name).read_bytes() for name in set_up} == set_up
    assert run_case(case, resume=True)["attempts"] == summary["attempts"]  # done: left as it is


def test_a_killed_attempt_is_found_lost_and_its_steps_read_from_its_log(case, monkeypatch):
    monkeypatch.setenv("STOP_AT", "0.05")
    with pytest.raises(SolverRunError):
        run_case(case)
    summary = json.loads((case / "dragfit-run.json").read_text())
    summary["attempts"][-1]["outcome"] = "running"  # as a SIGKILL leaves it: written at the start, never ended
    (case / "dragfit-run.json").write_text(json.dumps(summary))
    monkeypatch.delenv("STOP_AT")
    with pytest.raises(ParameterError, match=r"ran on 1 rank\(s\); resume it on the same, got 2"):
        run_case(case, n_ranks=2, resume=True)  # its checkpoints are in the case, not in processor*/
    lost, done = run_case(case, resume=True)["attempts"]
    assert (lost["outcome"], lost["steps"], lost["end_time_s"]) == ("lost", 5, 0.05)
    assert (done["start_time_s"], done["outcome"]) == (0.03, "complete")


def test_resume_is_refused_clearly_where_it_cannot_be(tmp_path, capsys):
    spec = oc.make_spec("straight", 1.0, params=ArmParameters(n_sucker_pairs=0), resolution="smoke",
                        checkpoint_s=None)
    legacy = oc.write_case(spec, tmp_path / "legacy")
    assert main(["cfd", "run", str(legacy), "--resume"]) == 2
    err = capsys.readouterr().err
    assert "set up without checkpoints" in err and err.count("\n") == 1
    fresh = oc.write_case(oc.make_spec("straight", 1.0, params=ArmParameters(n_sucker_pairs=0), resolution="smoke"),
                          tmp_path / "fresh")
    assert main(["cfd", "run", str(fresh), "--resume"]) == 2
    assert "no mesh (constant/polyMesh)" in capsys.readouterr().err
    assert main(["cfd", "run", str(fresh), "--resume", "--mesh-only"]) == 2
    assert "--resume: a resume runs the solver; not with --mesh-only" in capsys.readouterr().err


def test_ascii_and_binary_points_read_alike(tmp_path):
    points = [(0.5, 0.1, 0.0), (0.1, 0.4, 0.2)]
    ascii_file, binary_file = tmp_path / "a" / "points", tmp_path / "b" / "points"
    ascii_file.parent.mkdir()
    binary_file.parent.mkdir()
    ascii_file.write_text("FoamFile\n{\n    format      ascii;\n    object points;\n}\n2\n(\n(0.5 0.1 0)\n(0.1 0.4 0.2)\n)\n")
    import numpy as np

    binary_file.write_bytes(b"FoamFile\n{\n    format      binary;\n    object points;\n}\n\n2\n("
                            + np.array(points, dtype="<f8").tobytes() + b")\n")
    assert ck.read_points(ascii_file).tolist() == ck.read_points(binary_file).tolist() == [list(p) for p in points]
    turned = ck.read_points(ascii_file) @ np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    assert ck.turn_about_z(ck.read_points(ascii_file), turned) == pytest.approx(math.pi / 2, abs=ulps(8, math.pi))
