"""Checkpoints and the resume point (dragfit.cfd.checkpoints; docs/cfd.md, "Checkpoints and resuming").

Time folders are written here as OpenFOAM v1912 writes them (the header, the closing line), then
damaged as a stopped solver leaves them: a file cut off mid-write, an empty one, one missing.
"""

from __future__ import annotations

import pytest

from dragfit.cfd import checkpoints as ck
from dragfit.cfd import openfoam_case as oc
from dragfit.geometry import ArmParameters

HEADER = """/*--------------------------------*- C++ -*----------------------------------*\\
FoamFile
{{
    version     2.0;
    format      binary;
    class       {cls};
    location    "{time}";
    object      {name};
}}
// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //
"""
FIELDS = ("U", "U_0", "p", "phi", "meshPhi", "polyMesh/points", "uniform/time")


def foam_file(path, time, body=b"\x00\x01binary\x00"):
    path.parent.mkdir(parents=True, exist_ok=True)
    head = HEADER.format(cls="volVectorField", time=time, name=path.name).encode()
    index = b"" if path.name != "time" else f"index {int(float(time) * 1000)};\n".encode()
    path.write_bytes(head + index + body + b"\n" + ck.TRAILER + b"\n")


def write_time(root, time, fields=FIELDS):
    for rel in fields:
        foam_file(root / time / rel, time)


@pytest.fixture
def case(tmp_path):
    spec = oc.make_spec("straight", 1.0, params=ArmParameters(n_sucker_pairs=0), resolution="smoke")
    folder = oc.write_case(spec, tmp_path / "case")
    (folder / "constant" / "polyMesh").mkdir()
    (folder / "constant" / "polyMesh" / "faces").write_text("meshed")
    (folder / "0").mkdir()
    for name in ("U", "p"):
        foam_file(folder / "0" / name, "0")
    return folder, oc.read_manifest(folder)


def test_the_latest_whole_time_is_the_resume_point(case):
    folder, manifest = case
    write_time(folder, "0.02")
    write_time(folder, "0.04")
    point = ck.resume_point(folder, manifest)
    assert (point.name, point.time_s, point.step, point.skipped) == ("0.04", 0.04, 40, ())


@pytest.mark.parametrize("damage, reason", [
    (lambda p: p.write_bytes(p.read_bytes()[:-60]), "U is cut off"),
    (lambda p: p.write_bytes(b""), "U is empty"),
    (lambda p: p.unlink(), "U missing"),
    (lambda p: p.write_bytes(p.read_bytes().replace(b"object      U;", b"object      p;")), "names object 'p'"),
])
def test_a_time_cut_off_mid_write_falls_back_to_the_one_before(case, damage, reason):
    folder, manifest = case
    write_time(folder, "0.02")
    write_time(folder, "0.04")
    damage(folder / "0.04" / "U")
    point = ck.resume_point(folder, manifest)
    assert point.name == "0.02"
    assert point.skipped[0][0] == "0.04" and reason in point.skipped[0][1]


def test_an_old_time_field_cut_off_counts_too(case):
    # U_0 is not set up in 0.orig, but the solver reads it on restart (the backward scheme's old time)
    folder, manifest = case
    write_time(folder, "0.02")
    write_time(folder, "0.04")
    (folder / "0.04" / "U_0").write_bytes(b"FoamFile {")
    assert ck.resume_point(folder, manifest).name == "0.02"


def test_no_whole_time_but_the_start_resumes_from_zero(case):
    folder, manifest = case
    write_time(folder, "0.02", fields=("U", "p"))  # no points, no uniform/time: stopped while writing
    point = ck.resume_point(folder, manifest)
    assert (point.name, point.step) == ("0", 0)
    assert point.skipped[0][1] == "polyMesh/points missing"  # the first defect, in name order


def test_a_case_without_checkpoints_or_mesh_is_refused_clearly(case):
    folder, manifest = case
    legacy = {k: v for k, v in manifest.items() if k != "checkpoint_interval_s"}
    with pytest.raises(ck.NoCheckpointError, match="set up without checkpoints"):
        ck.resume_point(folder, legacy)
    (folder / "constant" / "polyMesh" / "faces").unlink()
    with pytest.raises(ck.NoCheckpointError, match="no mesh"):
        ck.resume_point(folder, manifest)


def test_no_whole_time_at_all_names_each_defect(case):
    folder, manifest = case
    (folder / "0" / "U").write_bytes(b"")
    with pytest.raises(ck.NoCheckpointError, match=r"no whole written time to resume from \(0: U is empty\)"):
        ck.resume_point(folder, manifest)


def test_parallel_times_must_be_whole_on_every_rank(case):
    folder, manifest = case
    for rank in (0, 1):
        write_time(folder / f"processor{rank}", "0")
        write_time(folder / f"processor{rank}", "0.02")
    write_time(folder / "processor0", "0.04")  # rank 1 was stopped before it wrote 0.04
    assert ck.resume_point(folder, manifest, n_ranks=2).name == "0.02"
    (folder / "processor1" / "0.02" / "p").write_bytes(b"")
    point = ck.resume_point(folder, manifest, n_ranks=2)
    assert point.name == "0" and "1 of 2 ranks: p is empty" in point.skipped[0][1]
    with pytest.raises(ck.NoCheckpointError, match="no processor2"):
        ck.resume_point(folder, manifest, n_ranks=3)


def test_a_resume_removes_what_it_computes_again(case):
    folder, manifest = case
    for t in ("0.02", "0.04", "0.06"):
        write_time(folder, t)
    (folder / "0.08").mkdir()  # cut off: the resume point is 0.06
    post = folder / "postProcessing" / "forces_seg01"
    for start in ("0", "0.06", "0.07"):
        (post / start).mkdir(parents=True)
        (post / start / "force.dat").write_text("# Time\n")
    point = ck.resume_point(folder, manifest)
    removed = ck.prune_for_resume(folder, manifest, point, 1)
    # kept: the start, the resume point and the one before it (the last two, as purgeWrite 2); the
    # restart folders of the attempts from 0.06 on go (their rows are computed again)
    assert sorted(removed) == ["0.02", "0.08", "postProcessing/forces_seg01/0.06", "postProcessing/forces_seg01/0.07"]
    assert sorted(p.name for p in post.iterdir()) == ["0"]
    assert (folder / "0.04").is_dir() and (folder / "0.06").is_dir()


def test_control_dict_switches_between_start_and_latest_time(case):
    folder, _ = case
    before = (folder / "system" / "controlDict").read_text()
    ck.set_start_from(folder, "latestTime")
    assert "startFrom       latestTime;" in (folder / "system" / "controlDict").read_text()
    ck.set_start_from(folder, "startTime")
    assert (folder / "system" / "controlDict").read_text() == before  # byte for byte as set up


def test_every_attempt_has_a_log_of_its_own(tmp_path):
    assert ck.next_solver_log(tmp_path) == "log.pimpleFoam"
    for name in ("log.pimpleFoam", "log.pimpleFoam.1", "log.pimpleFoam.10", "log.pimpleFoam.2", "log.checkMesh"):
        (tmp_path / name).write_text("")
    assert [p.name for p in ck.solver_logs(tmp_path)] == ["log.pimpleFoam", "log.pimpleFoam.1", "log.pimpleFoam.2",
                                                         "log.pimpleFoam.10"]
    assert ck.next_solver_log(tmp_path) == "log.pimpleFoam.11"
