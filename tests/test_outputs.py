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


def test_an_output_name_of_250_characters_gets_a_temporary_that_fits(tmp_path):
    # NAME_MAX is 255 bytes: a 248-251 character name was refused, because its temporary (a dot, the
    # name, mkstemp's 8 characters, ".tmp" and the suffix) passed 255, and the error named that temporary
    for length in (248, 251, 255):
        path = tmp_path / ("a" * (length - 3) + ".nc")
        with atomic.atomic_write(path) as handle:
            handle.write("x")
        assert path.read_text() == "x"
    folder = tmp_path / ("f" * 255)
    with atomic.atomic_folder(folder, "--out", "dragfit test") as tmp:
        (tmp / "a.txt").write_text("y")
    assert (folder / "a.txt").read_text() == "y"
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []  # nothing left behind


def test_the_temporary_folder_stays_the_owners_under_any_umask(tmp_path):
    # under `umask 777` the temporary folder was made 000: nothing could be written into it, nor could it be
    # removed (as any user but root). It is the owner's while it is filled and gets the umask's mode at the end
    old = os.umask(0o777)
    try:
        with atomic.atomic_folder(tmp_path / "out", "--out", "dragfit test") as tmp:
            assert stat.S_IMODE(tmp.stat().st_mode) == 0o700
            (tmp / "a.txt").write_text("y")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "out").stat().st_mode) == 0o000
    (tmp_path / "out").chmod(0o700)


def test_a_signal_during_a_clean_up_waits_for_it(tmp_path):
    # SIGTERM during cfd setup could leave .CASE.XXXX: the clean-up of a temporary runs with the signals held,
    # and the signal unwinds after it (the handler here stands in for dragfit's, which raises Terminated)
    import signal

    seen = []
    previous = signal.signal(signal.SIGTERM, lambda number, frame: seen.append(number))
    try:
        with atomic._held():
            os.kill(os.getpid(), signal.SIGTERM)
            assert seen == []  # held
        assert seen == [signal.SIGTERM]  # delivered at the end of the block
    finally:
        signal.signal(signal.SIGTERM, previous)


@pytest.mark.parametrize("target, files", [("elastica", ("table.json", "arm_forcing.py", "sculling_arm.py",
                                                         "README.md")),
                                           ("mujoco", ("swimmer.xml", "simulate.py", "dragfit_formulas.py",
                                                       "dragfit_stroke.py"))])
def test_an_export_writes_all_its_files_or_none(tmp_path, target, files):
    # docs/limits.md section 4: an export wrote file by file, so a refusal of one output (here a pipe in
    # the place of each file in turn) left the others behind; now nothing appears
    for blocked in files:
        out = tmp_path / f"{target}-{blocked}"
        out.mkdir()
        os.mkfifo(out / blocked)
        before = snapshot(tmp_path)
        outcome = run_inprocess(["export", target, "--coefficients", "bundled", "--out", str(out)])
        assert_refused(outcome, before, snapshot(tmp_path), expect=blocked)
    # a refused export into a new folder leaves no folder (here the model is unknown, found after the checks)
    outcome = run_inprocess(["export", target, "--coefficients", "bundled", "--out", str(tmp_path / "new")]
                            + (["--law", "nope"] if target == "mujoco" else ["--coefficients", "nope"]))
    assert outcome.code == 2 and not (tmp_path / "new").exists()
    # and a complete one has every file, the script runnable
    outcome = run_inprocess(["export", target, "--coefficients", "bundled", "--out", str(tmp_path / "ok")])
    assert outcome.code == 0 and sorted(p.name for p in (tmp_path / "ok").iterdir()) == sorted(files)
    script = tmp_path / "ok" / ("sculling_arm.py" if target == "elastica" else "simulate.py")
    assert os.access(script, os.X_OK)


def test_export_elastica_does_not_replace_its_own_input_table(tmp_path):
    # the table a user passed as --coefficients, inside --out, was replaced by the export's copy, exit 0
    shutil.copy(ROOT / "dragfit" / "coefficients" / "data" / "bundled.json", tmp_path / "table.json")
    before = snapshot(tmp_path)
    outcome = run_inprocess(["export", "elastica", "--coefficients", str(tmp_path / "table.json"),
                             "--out", str(tmp_path)])
    assert_refused(outcome, before, snapshot(tmp_path), expect="is the input")


def test_no_command_writes_onto_the_data_of_the_installed_package(tmp_path):
    # `ingest --bundled NAME --out` onto a bundled case's forces.nc or onto coefficients/data/bundled.json
    # replaced it, exit 0; the package's data are every command's inputs now (dragfit.outputs.package_data)
    package = ROOT / "dragfit"
    targets = [package / "cfd_data" / "straight-1rad" / "forces.nc", package / "cfd_data" / "straight-1rad" /
               "dragfit-case.json", package / "coefficients" / "data" / "bundled.json"]
    before = {path: path.read_bytes() for path in targets}
    for path in targets:
        outcome = run_inprocess(["ingest", "--bundled", "sculling-A10", "--out", str(path)])
        assert outcome.code == 2 and "inside the input folder" in outcome.err and outcome.err.count("\n") == 1
    outcome = run_inprocess(["simulate", *SIM, "--coefficients", "strip", "--out", str(targets[0])])
    assert outcome.code == 2 and "is an input of this command" in outcome.lines[-1]
    assert {path: path.read_bytes() for path in targets} == before
    assert not [p for p in (package / "cfd_data" / "straight-1rad").iterdir() if p.name.startswith(".")]


def test_a_signal_between_two_renames_of_a_command_waits_for_the_last(tmp_path, monkeypatch):
    # SIGTERM between the files of `mesh --format ...` or `identify --csv --netcdf` left some new, some old:
    # the renames of all_or_nothing run with the signals held, and the signal arrives after the last
    import signal

    seen, renamed, real = [], [], os.replace

    def replace(source, target):
        real(source, target)
        renamed.append(Path(target).name)
        if len(renamed) == 1:
            os.kill(os.getpid(), signal.SIGTERM)
            assert seen == []  # held

    previous = signal.signal(signal.SIGTERM, lambda number, frame: seen.append(number))
    monkeypatch.setattr(os, "replace", replace)
    try:
        with atomic.all_or_nothing():
            for name in ("a.txt", "b.txt"):
                with atomic.atomic_write(tmp_path / name) as handle:
                    handle.write(name)
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert renamed == ["a.txt", "b.txt"] and seen == [signal.SIGTERM]
    assert [(tmp_path / n).read_text() for n in ("a.txt", "b.txt")] == ["a.txt", "b.txt"]
