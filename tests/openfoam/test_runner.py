"""The runner's control flow with stand-in tools on PATH: checkMesh verdicts, tool failures, progress."""

from __future__ import annotations

import pytest

from dragfit.cfd import openfoam_case as oc
from dragfit.cfd.openfoam_run import SolverProgress, SolverRunError, parse_check_mesh, run_case
from dragfit.cli import main
from dragfit.geometry import ArmParameters

CHECK_OK = """    cells:            31000
    Mesh non-orthogonality Max: 49.585596 average: 11.656984
    Max skewness = 3.6281056 OK.

Mesh OK.
"""
CHECK_FAILED = """    cells:            125169
    Mesh non-orthogonality Max: 64.491702 average: 10.310418
 ***Max skewness = 4.2325922, 1 highly skew faces detected which may impair the quality of the results

Failed 1 mesh checks.
"""


def fake_tools(folder, check_text: str, fail: str | None = None):
    """Write stand-ins for the OpenFOAM tools: each prints a line; checkMesh prints ``check_text``."""
    for name in ("blockMesh", "surfaceFeatureExtract", "snappyHexMesh", "checkMesh", "topoSet",
                 "decomposePar", "pimpleFoam", "mpirun"):
        body = f"echo {name} ran\n"
        if name == "checkMesh":
            body = f"cat <<'EOF'\n{check_text}EOF\n"
        if name == fail:
            body = "echo '--> FOAM FATAL ERROR:'; echo 'cannot open file'; exit 1\n"
        path = folder / name
        path.write_text("#!/bin/sh\n" + body)
        path.chmod(0o755)


@pytest.fixture
def case(tmp_path):
    spec = oc.make_spec("straight", 1.0, params=ArmParameters(n_sucker_pairs=0), resolution="smoke")
    return oc.write_case(spec, tmp_path / "case")


def test_parse_check_mesh_reads_the_verdict():
    # the two texts are checkMesh v1912 output from this project's smoke and first coarse meshes
    assert parse_check_mesh(CHECK_OK) == {"cells": 31000, "ok": True, "failed_checks": 0,
                                          "max_non_orthogonality": 49.585596, "max_skewness": 3.6281056}
    failed = parse_check_mesh(CHECK_FAILED)
    assert (failed["ok"], failed["failed_checks"], failed["cells"]) == (False, 1, 125169)


def test_failed_mesh_check_stops_the_run(case, tmp_path, monkeypatch, capsys):
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    fake_tools(bin_dir, CHECK_FAILED)
    monkeypatch.setenv("PATH", f"{bin_dir}:/usr/bin:/bin")
    with pytest.raises(SolverRunError, match=r"checkMesh: the mesh failed 1 mesh checks \(125169 cells\)"):
        run_case(case)
    assert (case / "log.checkMesh").read_text() == CHECK_FAILED  # the log is kept
    assert not (case / "log.pimpleFoam").exists()  # the solver never started
    assert main(["cfd", "run", str(case)]) == 2
    err = capsys.readouterr().err
    assert "dragfit: error: checkMesh: the mesh failed 1 mesh checks" in err


def test_failed_tool_names_its_log_and_fatal_message(case, tmp_path, monkeypatch):
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    fake_tools(bin_dir, CHECK_OK, fail="snappyHexMesh")
    monkeypatch.setenv("PATH", f"{bin_dir}:/usr/bin:/bin")
    with pytest.raises(SolverRunError, match=r"snappyHexMesh failed \(exit 1\): --> FOAM FATAL ERROR: cannot open "
                                             r"file .*log\.snappyHexMesh"):
        run_case(case)


def test_parallel_run_goes_through_decomposePar_and_mpirun(case, tmp_path, monkeypatch):
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    fake_tools(bin_dir, CHECK_OK)
    monkeypatch.setenv("PATH", f"{bin_dir}:/usr/bin:/bin")
    summary = run_case(case, n_ranks=3)
    assert (case / "log.decomposePar").read_text() == "decomposePar ran\n"
    assert (case / "log.pimpleFoam").read_text() == "mpirun ran\n"
    assert summary["cells"] == 31000 and summary["n_ranks"] == 3 and summary["steps"] == 0
    assert "numberOfSubdomains 3;" in " ".join((case / "system/decomposeParDict").read_text().split())
    assert (case / "0" / "U").read_text() == (case / "0.orig" / "U").read_text()


def test_progress_reports_time_step_and_courant():
    lines = []
    progress = SolverProgress(end_time=1.0, report=lines.append, interval=0.0)
    for line in ["Courant Number mean: 0.01 max: 0.5", "deltaT = 0.002", "Time = 0.002", "",
                 "Courant Number mean: 0.02 max: 0.9", "deltaT = 0.004", "Time = 0.006"]:
        progress.feed(line)
    assert progress.steps == 2 and progress.time == 0.006 and progress.courant_max == 0.9
    assert lines[-1].startswith("pimpleFoam: t = 0.006 s of 1 s (1%), step 2, Courant max 0.9, deltaT 0.004 s, ETA ")


def _steps(deltas, t0=0.0):
    """Return pimpleFoam's log lines of steps of the given lengths [s]."""
    lines, t = [], t0
    for dt in deltas:
        t += dt
        lines += ["Courant Number mean: 0.001 max: 0.9", f"deltaT = {dt!r}", f"Time = {t!r}"]
    return lines


def test_a_collapsing_time_step_stops_the_run_as_diverging():
    # docs/cfd.md "Checkpoints and resuming": measured on the two-arm rig at k = -3 (psi = 20 deg), the step
    # fell from 4.7e-4 s to 1e-9..2e-7 s at t = 0.069 s and the run would have held its core for ever.
    # A sculling stroke's own range of steps (its power stroke 6x the recovery's speed, and a first step
    # 100x below the later ones) never stops a run; a step below 0.02 of the longest for 200 in a row does.
    from dragfit.cfd.openfoam_run import COLLAPSE_FRACTION, COLLAPSE_STEPS

    healthy = SolverProgress(end_time=10.0)
    for line in _steps([1e-6] * 50 + [4.7e-4] * 300 + [4.7e-4 / 6.5] * 1000 + [4.7e-4] * 300):
        healthy.feed(line)
    assert healthy.collapsed_steps == 0 and healthy.delta_t_max == 4.7e-4
    dying = SolverProgress(end_time=10.0)
    lines = _steps([4.7e-4] * 100 + [0.99 * COLLAPSE_FRACTION * 4.7e-4] * COLLAPSE_STEPS)
    for line in lines[:-2]:
        dying.feed(line)  # one step short of the limit: still running
    with pytest.raises(SolverRunError, match=r"pimpleFoam diverges: its time step collapsed to 9.3\de-06 s, below "
                                             r"0.02 of its longest \(0.00047 s\), for 200 steps in a row"):
        for line in lines[-2:]:
            dying.feed(line)
    # a log read after the fact reports, never raises
    recorded = SolverProgress(end_time=10.0, watch_collapse=False)
    for line in lines:
        recorded.feed(line)
    assert recorded.collapsed_steps == COLLAPSE_STEPS


# --- earlier results: set aside, restored on failure, removed once the new mesh stands (issue 22) --

#: What the stand-in tools write, as the real ones do: blockMesh and snappyHexMesh a mesh, pimpleFoam
#: a time folder (with uniform/time) and the forces of the case's function object.
_WRITES = {"blockMesh": "mkdir -p constant/polyMesh && echo new > constant/polyMesh/points",
           "pimpleFoam": "mkdir -p 0.5/uniform postProcessing/forces_seg01/0 && echo t > 0.5/uniform/time "
                         "&& echo new > postProcessing/forces_seg01/0/force.dat"}


def writing_tools(folder, fail: str | None = None):
    fake_tools(folder, CHECK_OK, fail=fail)
    for name, command in _WRITES.items():
        if name != fail:
            (folder / name).write_text(f"#!/bin/sh\n{command}\necho {name} ran\n")


def _tree(case):
    """Every file below ``case`` but the logs, with its bytes: what a restored case must give back."""
    return {str(p.relative_to(case)): p.read_bytes() for p in sorted(case.rglob("*"))
            if p.is_file() and not p.name.startswith("log.")}


def test_failed_run_restores_the_earlier_results(case, tmp_path, monkeypatch):
    """A first run (stand-ins) leaves results; a second whose snappyHexMesh fails gives them back
    byte for byte, with the failing tool's log in place; nothing is left set aside."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    writing_tools(bin_dir)
    monkeypatch.setenv("PATH", f"{bin_dir}:/usr/bin:/bin")
    first = run_case(case)
    assert {"0", "0.5", "postProcessing", "dragfit-run.json"} <= set(first["written"])
    before = _tree(case)
    writing_tools(bin_dir, fail="snappyHexMesh")
    with pytest.raises(SolverRunError, match="snappyHexMesh failed"):
        run_case(case)
    assert _tree(case) == before
    assert "FOAM FATAL" in (case / "log.snappyHexMesh").read_text()
    assert not (case / ".dragfit-earlier").exists()


def test_run_replaces_the_earlier_results_once_the_mesh_stands(case, tmp_path, monkeypatch):
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    writing_tools(bin_dir)
    monkeypatch.setenv("PATH", f"{bin_dir}:/usr/bin:/bin")
    run_case(case)
    (case / "postProcessing" / "forces_seg01" / "0" / "force.dat").write_text("earlier\n")
    run_case(case)
    assert (case / "postProcessing" / "forces_seg01" / "0" / "force.dat").read_text() == "new\n"
    assert not (case / ".dragfit-earlier").exists()


@pytest.mark.parametrize("name, make", [("2024", lambda p: (p / "photo.jpg").write_text("mine")),
                                        ("processor0", lambda p: (p / "notes.txt").write_text("mine")),
                                        ("postProcessing", lambda p: (p / "myProbes").mkdir())])
def test_run_refuses_a_folder_no_run_wrote(case, tmp_path, monkeypatch, capsys, name, make):
    """A user's folder that OpenFOAM would read as results is neither deleted nor run over."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    writing_tools(bin_dir)
    monkeypatch.setenv("PATH", f"{bin_dir}:/usr/bin:/bin")
    (case / name).mkdir()
    make(case / name)
    before = _tree(case)
    assert main(["cfd", "run", str(case)]) == 2
    err = capsys.readouterr().err
    assert f"{case / name}: no run of dragfit wrote it" in err and err.count("\n") == 1
    assert _tree(case) == before and not (case / "log.blockMesh").exists()
