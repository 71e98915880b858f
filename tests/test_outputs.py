"""The output policy, subcommand by subcommand (issue 22, section 1; docs/limits.md "Outputs").

One rule for every path dragfit writes or removes: never an input, a symbolic link, a device or a
pipe, never a folder dragfit cannot show it wrote (its marker lists every file, unchanged), and
nothing removed before the new output is complete. Each test runs the real command line on real
files and compares every byte of the folder it watches before and after (tests/fuzz/harness.py).
"""

from __future__ import annotations

import json
import os
import shutil
import stat
from pathlib import Path

import pytest

from dragfit import atomic, outputs
from dragfit.cfd.openfoam_case import make_spec, write_case
from dragfit.errors import InputError
from dragfit.geometry import ArmParameters
from tests.fuzz.harness import assert_refused, run_inprocess, snapshot

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ["straight", "--omega", "1", "--resolution", "smoke", "--set", "n_sucker_pairs=0"]
SIM = ["--amplitude", "20", "--offset", "30", "--omega", "40deg/s"]


def _setup(folder: Path) -> Path:
    return write_case(make_spec("straight", 1.0, params=ArmParameters(n_sucker_pairs=0), resolution="smoke"), folder)


def _finished_run(folder: Path) -> Path:
    """A case as `dragfit cfd run` leaves it, from a real set-up and the bundled run's force files and logs."""
    case = _setup(folder)
    bundled = ROOT / "cfd_data" / "straight-1rad"
    shutil.copytree(bundled / "postProcessing", case / "postProcessing")
    summary = json.loads((bundled / "run-summary.json").read_text())
    (case / "dragfit-run.json").write_text(json.dumps({k: v for k, v in summary.items()
                                                      if not k.startswith(("solver_", "openfoam", "stl", "snappy"))}))
    (case / "log.pimpleFoam").write_text("Build  : v1912\nnProcs : 1\nEnd\n")
    (case / "log.snappyHexMesh").write_text("Finished meshing in = 12.5 s.\n")
    return case


@pytest.fixture
def ws(tmp_path):
    (tmp_path / "notes.txt").write_text("the user's own notes\n")
    (tmp_path / "mydata").mkdir()
    (tmp_path / "mydata" / "results.csv").write_text("1,2,3\n")
    return tmp_path


def _refused(argv, watched: Path, expect: str):
    """Run ``argv`` from the folder ``watched/cwd``; it must be refused with ``watched`` unchanged."""
    (watched / "cwd").mkdir(exist_ok=True)
    before = snapshot(watched)
    outcome = run_inprocess([str(a) for a in argv], cwd=watched / "cwd")
    assert_refused(outcome, before, snapshot(watched), expect=expect)


# --- cfd collect --out ------------------------------------------------------------------------

@pytest.mark.parametrize("dest, expect", [("{ws}", "holds the input"),           # the parent of the case
                                          ("{ws}/mydata", "has no dragfit-written.json"),  # a user's folder
                                          (".", "current folder"),
                                          ("{ws}/notes.txt", "not a folder"),
                                          ("{ws}/runs/case/out", "inside the case")])
def test_collect_never_replaces_what_it_did_not_write(ws, dest, expect):
    case = _finished_run(ws / "runs" / "case")
    _refused(["cfd", "collect", case, "--out", dest.format(ws=ws)], ws, expect)


def test_collect_replaces_its_own_earlier_copy_and_nothing_else(ws):
    case = _finished_run(ws / "runs" / "case")
    dest = ws / "cfd_data" / "case"
    assert run_inprocess(["cfd", "collect", case, "--out", dest]).code == 0
    assert (dest / outputs.MARKER).is_file() and (dest / "run-summary.json").is_file()
    assert run_inprocess(["cfd", "collect", case, "--out", dest]).code == 0  # its own copy: replaced
    # a folder dragfit wrote is replaced only with what the same command writes: never a collected run's
    # results by a fresh set-up
    _refused(["cfd", "setup", *SMOKE, "--out", dest, "--force"], ws, "written by 'dragfit cfd collect'")
    (dest / "my-plot.png").write_bytes(b"png")  # now the folder holds a file collect did not write
    _refused(["cfd", "collect", case, "--out", dest], ws, "holds 'my-plot.png', which dragfit did not write")


# --- demo --out -------------------------------------------------------------------------------

def test_demo_never_replaces_a_user_folder_or_its_own_input(ws):
    (ws / "proj").mkdir()
    (ws / "proj" / "summary.json").write_text("{}")  # once enough to be taken for a report
    _refused(["demo", "--out", ws / "proj"], ws, "has no dragfit-written.json")
    shutil.copytree(ROOT / "cfd_data" / "straight-1rad", ws / "report" / "cfd" / "straight-1rad")
    _refused(["demo", "--out", ws / "report", "--cfd-data", ws / "report" / "cfd"], ws, "holds the input")


# --- cfd setup --force ------------------------------------------------------------------------

def test_setup_force_needs_a_marker_that_matches(ws):
    """A fresh set-up is replaced by a second; an empty-object manifest, a changed dictionary or a
    run's log make the folder someone else's."""
    case = _setup(ws / "case")
    assert run_inprocess(["cfd", "setup", *SMOKE, "--out", case, "--force"]).code == 0
    fake = ws / "fake"
    fake.mkdir()
    (fake / "dragfit-case.json").write_text("{}")
    (fake / "thesis.tex").write_text("chapter 1\n")
    _refused(["cfd", "setup", *SMOKE, "--out", fake, "--force"], ws, "has no dragfit-written.json")
    with open(case / "system" / "controlDict", "a") as handle:
        handle.write("// my edit\n")
    _refused(["cfd", "setup", *SMOKE, "--out", case, "--force"], ws, "'system/controlDict', which was changed")
    other = _setup(ws / "other")
    (other / "log.blockMesh").write_text("a run began\n")
    _refused(["cfd", "setup", *SMOKE, "--out", other, "--force"], ws, "results of a run")


# --- files onto inputs, links, pipes, devices -------------------------------------------------

@pytest.fixture
def forces(ws):
    from dragfit.cfd import ingest, write_forces

    shutil.copytree(ROOT / "cfd_data" / "straight-1rad", ws / "straight")
    write_forces(ingest([ws / "straight"]), ws / "straight.nc")
    os.symlink("notes.txt", ws / "link.json")
    os.mkfifo(ws / "pipe.json")
    return ws / "straight.nc"


@pytest.mark.parametrize("target, expect", [("{ws}/straight.nc", "is the input"),
                                            ("{ws}/straight/postProcessing/forces_seg01/0/force.dat", "is the input"),
                                            ("{ws}/link.json", "symbolic link"),
                                            ("{ws}/pipe.json", "not a regular file"),
                                            ("/dev/null", "not a regular file")])
def test_identify_exponent_is_an_output_like_any_other(ws, forces, target, expect):
    _refused(["identify", forces, "--out", ws / "c.json", "--exponent", target.format(ws=ws)], ws, expect)


@pytest.mark.parametrize("target, expect", [("{ws}/straight/dragfit-case.json", "inside the input folder"),
                                            ("{ws}/pipe.json", "not a regular file"),
                                            ("{ws}/link.json", "symbolic link")])
def test_convergence_out_is_an_output_like_any_other(ws, forces, target, expect):
    _refused(["cfd", "convergence", ws / "straight", "--out", target.format(ws=ws)], ws, expect)


def test_mesh_import_never_writes_over_its_input(ws):
    """`mesh import arm.stl` writes arm.stl into --out (default: here): its own input."""
    assert run_inprocess(["mesh", "straight", "--out", ws]).code == 0
    (ws / "cwd").mkdir()
    (ws / "straight.stl").rename(ws / "cwd" / "arm.stl")
    _refused(["mesh", "import", "arm.stl", "--axis", "straight"], ws, "is the input arm.stl")


def test_failed_mesh_write_leaves_the_earlier_files(ws, monkeypatch):
    """The third file of `mesh` fails: the first two are not replaced, no temporary file is left."""
    import dragfit.geometry.export as export

    assert run_inprocess(["mesh", "straight", "--out", ws, "--format", "obj"]).code == 0

    def broken(arm, path):
        raise InputError(f"{path}: cannot write (a stand-in failure)")

    monkeypatch.setattr(export, "write_segments_csv", broken)
    _refused(["mesh", "straight", "--out", ws, "--format", "obj", "--set", "D=0.03"], ws, "stand-in failure")


def test_the_last_check_guards_every_writer(tmp_path):
    """A writer that skipped the command's checks still cannot rename onto an input, a link or a pipe."""
    (tmp_path / "input.json").write_text("{}")
    os.symlink("input.json", tmp_path / "link")
    os.mkfifo(tmp_path / "pipe")
    with outputs.protecting_inputs():
        outputs.protect([tmp_path / "input.json"])
        for name, expect in (("input.json", "is an input"), ("link", "symbolic link"), ("pipe", "not a regular")):
            with pytest.raises(InputError, match=expect):
                with atomic.atomic_write(tmp_path / name) as handle:
                    handle.write("x")
    assert (tmp_path / "input.json").read_text() == "{}" and stat.S_ISFIFO(os.lstat(tmp_path / "pipe").st_mode)
    assert sorted(os.listdir(tmp_path)) == ["input.json", "link", "pipe"]


def test_all_or_nothing_renames_together(tmp_path):
    (tmp_path / "a").write_text("old a")
    with pytest.raises(RuntimeError):
        with atomic.all_or_nothing():
            with atomic.atomic_write(tmp_path / "a") as handle:
                handle.write("new a")
            raise RuntimeError("the second file failed")
    assert (tmp_path / "a").read_text() == "old a" and os.listdir(tmp_path) == ["a"]
    with atomic.all_or_nothing():
        for name in ("a", "b"):
            with atomic.atomic_write(tmp_path / name) as handle:
                handle.write(f"new {name}")
        assert (tmp_path / "a").read_text() == "old a"  # nothing in place before the end
    assert (tmp_path / "a").read_text() == "new a" and (tmp_path / "b").read_text() == "new b"
