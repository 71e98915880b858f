"""The compact CFD data inside the package (``dragfit.cfd_data``) against the raw runs of ``cfd_data/``.

Reference: a fresh ``ingest`` of every raw case folder, which the compact copy must equal bit for
bit (the kept variables, the motion variables the reader derives, the coordinates, every attribute
but the three the copy changes on purpose: no creation time, paths relative to the source tree, the
folder it came from). New runs keep arriving in ``cfd_data/``: a case that the compact data lack
fails here, naming the folder and the command that adds it.
"""

from __future__ import annotations

import contextlib
import io
import json
import re
import shutil
import time
import warnings
from pathlib import Path

import h5netcdf
import h5py
import numpy as np
import pytest

from dragfit import cfd_data
from dragfit.cfd import UnmappedZoneWarning, ingest, read_forces
from dragfit.cfd.case_manifest import COLLECTED_SUMMARY, MANIFEST
from dragfit.cfd.dataset import MOTION_VARIABLES
from dragfit.cli import main
from dragfit.errors import InputError
from tools.bundle_cfd_data import COMMAND, RAW, analyses, apply, cases, compact, demo_reads, plan, to_bytes

REPO = RAW.parent
RAW_CASES = cases(RAW)
HINT = f"run `{COMMAND}` from the source tree and commit dragfit/cfd_data/"


def test_every_raw_case_is_bundled_and_nothing_else():
    missing = sorted(set(RAW_CASES) - set(cfd_data.names()))
    gone = sorted(set(cfd_data.names()) - set(RAW_CASES))
    assert not missing, f"cfd_data/ has cases the package's compact data lack: {', '.join(missing)}; {HINT}"
    assert not gone, f"dragfit/cfd_data/ has cases with no raw folder in cfd_data/: {', '.join(gone)}; {HINT}"
    assert len(RAW_CASES) >= 27  # the four paper cases, the prescribed motions, the series, MRF


def _fresh(name: str):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnmappedZoneWarning)  # the base cap: kept apart, as ingest does
        return ingest([RAW / name])


def _bits(a) -> bytes:
    return np.ascontiguousarray(a).tobytes()


@pytest.mark.parametrize("name", RAW_CASES)
def test_compact_case_equals_a_fresh_ingest(name):
    if name not in cfd_data.names():
        pytest.fail(f"cfd_data/{name}: a case the package's compact data lack; {HINT}")
    fresh, stored = _fresh(name), cfd_data.load(name)
    stale = f"dragfit/cfd_data/{name} differs from a fresh ingest of cfd_data/{name}; {HINT}"
    for var in (*cfd_data.KEPT, *MOTION_VARIABLES, *fresh[list(cfd_data.KEPT)].coords):
        if var not in fresh:
            continue
        assert stored[var].dims == fresh[var].dims and stored[var].attrs == fresh[var].attrs, (var, stale)
        if stored[var].dtype.kind == "O":
            assert stored[var].values.tolist() == fresh[var].values.tolist(), (var, stale)
        else:  # bit for bit, -0.0 and NaN patterns included
            assert stored[var].dtype == fresh[var].dtype and _bits(stored[var].values) == _bits(fresh[var].values), \
                (var, stale)
    assert set(stored.data_vars) == {v for v in (*cfd_data.KEPT, *MOTION_VARIABLES) if v in fresh}
    # the attributes: the same, but for the creation time and the paths (relative to the source tree)
    expected = {k: v for k, v in fresh.attrs.items() if k != "created"}
    expected["inputs"] = json.dumps([{**i, "path": Path(i["path"]).resolve().relative_to(REPO).as_posix()}
                                     for i in json.loads(fresh.attrs["inputs"])])
    expected["case_manifest"] = f"cfd_data/{name}/{MANIFEST}"
    expected[cfd_data.SOURCE] = f"cfd_data/{name}"
    assert stored.attrs == expected, stale
    for kept in (MANIFEST, COLLECTED_SUMMARY):
        assert (cfd_data.ROOT / name / kept).read_bytes() == (RAW / name / kept).read_bytes(), (kept, stale)
    assert cfd_data.manifest(name) == json.loads((RAW / name / MANIFEST).read_text())


def test_convergence_analyses_are_bundled_byte_for_byte():
    assert "convergence/convergence.json" in analyses()
    for relative in analyses():
        assert cfd_data.analysis(relative).read_bytes() == (RAW / relative).read_bytes(), f"{relative}; {HINT}"


def test_the_ingest_parse_is_correctly_rounded():
    # What makes the compact numbers the same on any CPU: each is the correctly rounded double of
    # the decimal the solver wrote (a correctly rounded conversion has one answer on every
    # IEEE-754 machine), and no arithmetic touches it before it is stored. Reference: Python's
    # float(), correctly rounded by specification, token by token of one whole force file.
    path = RAW / "sculling-A10" / "postProcessing" / "forces_seg03" / "0" / "force.dat"
    rows = [line.replace("(", " ").replace(")", " ").split() for line in path.read_text().splitlines()
            if line.strip() and not line.startswith("#")]
    text = np.array([[float(token) for token in row] for row in rows])
    ds = cfd_data.load("sculling-A10")
    assert _bits(ds["time"].values) == _bits(text[:, 0])
    assert _bits(ds["force"].sel(segment=3).values) == _bits(text[:, 1:4])


def test_compact_files_hold_no_machine_path_and_no_time():
    for name in cfd_data.names():
        with h5py.File(cfd_data.ROOT / name / cfd_data.FORCES, "r") as f:
            attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
        assert "created" not in attrs
        paths = [i["path"] for i in json.loads(attrs["inputs"])] + [attrs["case_manifest"], attrs[cfd_data.SOURCE]]
        assert all(p.startswith(f"cfd_data/{name}") for p in paths), name
        assert not re.search(r"(^|[\s\"'])/(work|home|tmp|root|usr)/", " ".join(map(str, attrs.values()))), name


def _versions() -> str:
    return f"version=2,h5netcdf={h5netcdf.__version__},hdf5={h5py.version.hdf5_version},h5py={h5py.__version__}"


def test_a_regeneration_is_the_same_bytes_from_anywhere_at_any_time(tmp_path):
    # Two checkouts at different places, one second apart (HDF5 stamps times in seconds where it
    # does): the same bytes. With the HDF5 stack that wrote the committed file, the bytes must be
    # the committed ones too: on another CPU (ARM, AMD) with the same h5py wheel this compares
    # files across machines.
    name = "oscillation-2"
    copies = []
    for where in ("a", "b/deeper"):
        shutil.copytree(RAW / name, tmp_path / where / "cfd_data" / name)
        copies.append(tmp_path / where / "cfd_data")
    first = to_bytes(compact(ingest([copies[0] / name]), copies[0], name))
    time.sleep(1.1)
    second = to_bytes(compact(ingest([copies[1] / name]), copies[1], name))
    assert first == second
    committed = cfd_data.ROOT / name / cfd_data.FORCES
    with h5py.File(committed, "r") as f:
        written_by = f.attrs["_NCProperties"]
    written_by = written_by.decode() if isinstance(written_by, bytes) else written_by
    if written_by != _versions():
        pytest.skip(f"committed by {written_by}, this machine has {_versions()}: content checked, bytes not")
    assert first == committed.read_bytes(), f"same HDF5 stack, other bytes; {HINT}"


def test_the_tool_adds_a_new_run_and_drops_a_removed_one(tmp_path):
    # One command after a new run: the plan names the new case's files, applying it makes a
    # compact case that reads back as the fresh ingest, and a second plan has nothing to do.
    raw, out = tmp_path / "cfd_data", tmp_path / "compact"
    shutil.copytree(RAW / "oscillation-2", raw / "oscillation-2")
    (raw / "convergence").mkdir()
    shutil.copy(RAW / "convergence" / "convergence.json", raw / "convergence")
    todo = plan(raw, out)
    assert {path for _, path, _ in todo} == {"convergence/convergence.json", f"oscillation-2/{COLLECTED_SUMMARY}",
                                             f"oscillation-2/{MANIFEST}", f"oscillation-2/{cfd_data.FORCES}"}
    apply(todo, out)
    assert plan(raw, out) == [] and cases(out, cfd_data.FORCES) == ["oscillation-2"]
    assert (out / "oscillation-2" / cfd_data.FORCES).read_bytes() == \
        to_bytes(compact(ingest([raw / "oscillation-2"]), raw, "oscillation-2"))
    shutil.rmtree(raw / "oscillation-2")
    apply(plan(raw, out), out)
    assert not (out / "oscillation-2").exists()


def test_the_demo_is_rerun_only_for_what_it_reads():
    # the cases of dragfit.demo.GROUPS, the mesh errors, the sculling series (its band and the levels the
    # memories are refitted on for the model-form band); another convergence or MRF run is not its input
    assert all(map(demo_reads, ["sculling-A20/forces.nc", "rates/straight-2rad/dragfit-case.json",
                                "high-kc/oscillation-20/run-summary.json", "convergence/convergence.json",
                                "held-out/sculling-A15-w2/forces.nc", "towed/towed-A20-psi30-U0.05/forces.nc",
                                "convergence/sculling.json", "convergence/sculling/sculling-A10-k-3/forces.nc"]))
    assert not any(map(demo_reads, ["convergence/no-layers.json", "convergence/straight-k-2/forces.nc",
                                    "mrf/straight-k-2-mrf/forces.nc"]))


def test_unknown_names_list_the_known_ones():
    with pytest.raises(InputError, match="bundled CFD case 'straight-k-1': unknown; expected one of concave-1rad"):
        cfd_data.load("straight-k-1")  # a case name, not the folder: straight-1rad
    with pytest.raises(InputError, match="convergence/convergence.json"):
        cfd_data.analysis("convergence/nope.json")
    assert cfd_data.names("rates") == ["rates/straight-2rad"]
    assert {"straight-1rad", "sculling-A20", "oscillation-2"} <= set(cfd_data.names(""))


def _cli(args):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(args)
    return code, out.getvalue(), err.getvalue()


def test_ingest_bundled_writes_the_case_as_ingest_of_the_raw_folder(tmp_path):
    code, out, err = _cli(["ingest", "--bundled", "sculling-A10", "--out", str(tmp_path / "a.nc"), "--json"])
    assert code == 0, err
    assert json.loads(out)["case"] == "sculling-A10"
    _cli(["ingest", str(RAW / "sculling-A10"), "--out", str(tmp_path / "b.nc")])
    a, b = read_forces(tmp_path / "a.nc"), read_forces(tmp_path / "b.nc")
    for var in (*cfd_data.KEPT, *MOTION_VARIABLES, "time"):
        assert _bits(a[var].values) == _bits(b[var].values), var
    assert a.attrs[cfd_data.SOURCE] == "cfd_data/sculling-A10"


def test_list_bundled_names_every_case():
    code, out, _ = _cli(["ingest", "--list-bundled"])
    assert code == 0
    lines = out.splitlines()
    assert lines[0].split()[:3] == ["name", "case", "set_up_as"]
    assert [line.split()[0] for line in lines[1:]] == cfd_data.names()
    code, out, _ = _cli(["ingest", "--list-bundled", "--json"])
    rows = json.loads(out)["bundled"]
    assert [r["name"] for r in rows] == cfd_data.names()
    # the case is the name the dataset carries, its folder's (the listing once showed the set-up name,
    # so folder concave-1rad read "concave-k-1" and convergence/concave-k-2 "concave-1rad")
    for name in ("straight-1rad", "convergence/concave-k-2"):
        row = next(r for r in rows if r["name"] == name)
        assert row["case"] == cfd_data.load(name).attrs["case"] == name.rsplit("/", 1)[-1]
    assert next(r for r in rows if r["name"] == "straight-1rad")["set_up_as"] == "straight-k-1"


@pytest.mark.parametrize("args, expected", [
    (["--bundled", "nope", "--out", "x.nc"], "--bundled nope: unknown bundled case; expected one of concave-1rad"),
    (["--bundled", "oscillation-2", "--omega", "1", "--out", "x.nc"], "--bundled: takes only --out and --json, not --omega"),
    (["--bundled", "oscillation-2", "cfd_data/oscillation-2", "--out", "x.nc"], "not PATH"),
    (["--bundled", "oscillation-2"], "--out: missing"),
    ([], "PATH: missing; expected force files or an OpenFOAM case folder, or --bundled NAME"),
])
def test_ingest_bundled_misuse_is_one_line(args, expected, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _, err = _cli(["ingest", *args])
    assert code == 2 and expected in err and err.count("\n") == 1, err
    assert not (tmp_path / "x.nc").exists()
