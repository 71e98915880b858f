"""Issue 22's hostile inputs, by class: the one loader's limits, the time axis of a force series,
contradictory tables, fields of the wrong type, outputs onto what dragfit may not replace.

Every case is refused with the contract of docs/limits.md (exit 2, one line naming the file or
field, the workspace unchanged). Readers that once blocked on a pipe or read /dev/zero whole run
in a subprocess with an alarm (harness.run_limited), so a regression is a timeout, not a hung suite.
"""

from __future__ import annotations

import copy
import json
import os
import random
import shutil
from pathlib import Path

import pytest

from tests.fuzz.harness import ROOT, assert_refused, run_inprocess, run_limited, snapshot

FIXTURES = ROOT / "tests" / "fixtures" / "cfd"
SIM = ["simulate", "--amplitude", "20", "--offset", "30", "--omega", "40deg/s", "--tethered"]


@pytest.fixture(scope="module")
def inputs(workspace, tmp_path_factory):
    """Hostile files beside the workspace: a pipe, JSON with duplicate keys, NaN, deep nesting."""
    folder = tmp_path_factory.mktemp("inputs")
    os.mkfifo(folder / "pipe.json")
    os.mkfifo(folder / "pipe.csv")
    (folder / "duplicate.json").write_text('{"schema": "dragfit.exponent/1", "F_N": {}, "F_N": {"segments": []}}')
    (folder / "nan.json").write_text('{"schema": "dragfit.exponent/1", "F_N": {"segments": [{"segment": 1, "n": NaN, '
                                     '"lambda_n": 0.1}]}}')
    (folder / "deep.json").write_text("[" * 100_000 + "]" * 100_000)
    (folder / "folder.json").mkdir()
    os.mkfifo(folder / "arm-0.0125")  # a Fluent surface export's name, flow time at its end
    from dragfit.geometry import ArmParameters, build_arm
    from dragfit.geometry.export import export_arm

    export_arm(build_arm("straight", ArmParameters(n_sucker_pairs=0)), folder / "arm")
    return folder


# --- the loader: regular files only, within the limits, no duplicate keys, no NaN ---------------

#: (name, argv with {ws} and {in}, a fragment of the error line). The pipes would block a reader
#: that opened them as files; /dev/zero would be read to gigabytes.
LOADER = [
    ("exponent-pipe", [*SIM, "--exponent", "{in}/pipe.json"], "not a regular file"),
    ("exponent-dev-zero", [*SIM, "--exponent", "/dev/zero"], "not a regular file"),
    ("exponent-folder", [*SIM, "--exponent", "{in}/folder.json"], "is a folder"),
    ("exponent-duplicate-key", [*SIM, "--exponent", "{in}/duplicate.json"], "key 'F_N' appears twice"),
    ("exponent-nan", [*SIM, "--exponent", "{in}/nan.json"], "NaN or Infinity"),
    ("exponent-deep", [*SIM, "--exponent", "{in}/deep.json"], "DRAGFIT_MAX_JSON_DEPTH"),
    ("convergence-pipe", ["identify", "{ws}/straight.nc", "--out", "{in}/c.json", "--convergence", "{in}/pipe.json"],
     "not a regular file"),
    ("convergence-deep", ["identify", "{ws}/straight.nc", "--out", "{in}/c.json", "--convergence", "{in}/deep.json"],
     "DRAGFIT_MAX_JSON_DEPTH"),
    ("centreline-pipe", ["mesh", "import", "{in}/arm/straight.stl", "--centreline", "{in}/pipe.csv",
                         "--out", "{in}/m"], "not a regular file"),
    ("geometry-pipe", ["ingest", "{ws}/report.out", "--config", "straight", "--omega", "1", "--geometry",
                       "{in}/pipe.json", "--out", "{in}/x.nc"], "not a regular file"),
    ("geometry-dev-zero", ["ingest", "{ws}/report.out", "--config", "straight", "--omega", "1", "--geometry",
                           "/dev/zero", "--out", "{in}/x.nc"], "not a regular file"),
    ("force-file-pipe", ["ingest", "{in}/pipe.csv", "--config", "straight", "--omega", "1", "--out", "{in}/x.nc"],
     "not a regular file"),
    ("table-dev-zero", [*SIM, "--coefficients", "/dev/zero"], "/dev/zero"),
    ("table-pipe", [*SIM, "--coefficients", "{in}/pipe.json"], "not a regular file"),
    ("surfaces-pipe", ["ingest", "{in}/arm-0.0125", "--surfaces", "--config", "straight", "--omega", "1",
                       "--geometry", "{ws}/geometry.json", "--out", "{in}/x.nc"], "not a regular file"),
    ("lowered-json-limit", [*SIM, "--coefficients", "{ws}/table.json"], "DRAGFIT_MAX_JSON_BYTES"),
]


def test_the_loader_refuses_pipes_devices_and_oversized_or_malformed_json(workspace, inputs):
    before = snapshot(workspace)
    cases = [{"argv": [a.format(ws=workspace, **{"in": inputs}) for a in argv], "cwd": workspace,
              "env": {"DRAGFIT_MAX_JSON_BYTES": "1000"} if name == "lowered-json-limit" else {}}
             for name, argv, _ in LOADER]
    for (name, _, expect), outcome in zip(LOADER, run_limited(cases)):
        assert_refused(outcome, before, snapshot(workspace), expect=expect)
        assert outcome.seconds < 20, f"{name}: {outcome.seconds:.1f} s (a reader blocked?)"


# --- one check of a force series' time axis --------------------------------------------------

def _openfoam_case(tmp_path) -> Path:
    case = tmp_path / "of"
    shutil.copytree(FIXTURES / "openfoam_v1912", case)
    return case


def _force_file(case: Path) -> Path:
    return case / "postProcessing" / "forces_seg01" / "0" / "force.dat"


def _rows(path: Path) -> tuple[list[str], list[str]]:
    lines = path.read_text().splitlines(keepends=True)
    return [ln for ln in lines if ln.startswith("#")], [ln for ln in lines if not ln.startswith("#")]


def _restart(case: Path, folder: str, rows_from: int = 0, shift: float = 0.0) -> None:
    """Write seg01's files again into a restart folder ``folder``: rows from ``rows_from`` on, shifted in
    time by ``shift`` [s], as a run restarted there would (or, with other values, would not) write them."""
    target = case / "postProcessing" / "forces_seg01" / folder
    target.mkdir()
    for source in sorted(_force_file(case).parent.glob("*.dat")):
        header, rows = _rows(source)
        out = []
        for row in rows[rows_from:]:
            time, rest = row.split(maxsplit=1)
            out.append(f"{float(time) + shift!r}\t{rest}")
        (target / source.name).write_text("".join(header + out))


def _edit_rows(case: Path, edit) -> None:
    """Apply ``edit`` to the data rows of seg01's force and moment files alike (they share their times)."""
    for path in sorted(_force_file(case).parent.glob("*.dat")):
        header, rows = _rows(path)
        path.write_text("".join(header + edit(rows)))


TIME_AXIS = {
    "unsorted": (lambda c: _edit_rows(c, lambda r: [r[1], r[0], *r[2:]]), "does not exceed"),
    "repeated-other-values": (lambda c: _edit_rows(c, lambda r: [r[0], r[0].replace("(1.1", "(9.9"), *r[1:]]),
                              "does not exceed"),
    "negative-time": (lambda c: _edit_rows(c, lambda r: [r[0].replace("0.01", "-0.01", 1), *r[1:]]), ">= 0"),
    "restart-before-its-start": (lambda c: _restart(c, "0.025"), "before its start time"),
    "restart-0-and-0.0": (lambda c: _restart(c, "0.0", shift=0.0005), "starts at t = 0.0 s like"),
    "folder-nan": (lambda c: _restart(c, "nan"), "is no start time"),
    "folder-negative": (lambda c: _restart(c, "-1"), "is no start time"),
    "vector-regrouped": (lambda c: _edit_rows(c, lambda r: [r[0].replace("(1.1 -11 0.5)\t(1 -10 0.5)",
                                                                       "(1.1 -11 0.5 1)\t(-10 0.5)"), *r[1:]]),
                         "a vector of 4 numbers"),
}


@pytest.mark.parametrize("name", sorted(TIME_AXIS))
def test_a_bad_time_axis_is_refused_naming_the_file(tmp_path, name):
    make, expect = TIME_AXIS[name]
    case = _openfoam_case(tmp_path)
    make(case)
    before = snapshot(tmp_path)
    outcome = run_inprocess(["ingest", case, "--config", "straight", "--omega", "1", "--geometry",
                             FIXTURES / "geometry_two_segments.json", "--out", tmp_path / "x.nc"])
    assert_refused(outcome, before, snapshot(tmp_path), expect=expect)


def test_a_restart_at_its_start_time_and_the_same_run_twice_are_read(tmp_path):
    """The controls: a genuine restart (rows from its start on) replaces the earlier rows; folders 0 and
    0.0 holding the same data are one run."""
    case = _openfoam_case(tmp_path)
    _restart(case, "0.02", rows_from=1)
    assert run_inprocess(["ingest", case, "--config", "straight", "--omega", "1", "--geometry",
                          FIXTURES / "geometry_two_segments.json", "--out", tmp_path / "x.nc"]).code == 0
    case = _openfoam_case(tmp_path / "second")
    _restart(case, "0.0")
    assert run_inprocess(["ingest", case, "--config", "straight", "--omega", "1", "--geometry",
                          FIXTURES / "geometry_two_segments.json", "--out", tmp_path / "y.nc"]).code == 0


# --- fields of the wrong type: one line, never an internal error ------------------------------

HOSTILE = ["9.0", -1, 0, None, [], {}, True, 1e308, "", [1, 2], {"a": 1}]


def _leaves(doc, path=()):
    yield path
    if isinstance(doc, dict):
        for key, value in doc.items():
            yield from _leaves(value, (*path, key))
    elif isinstance(doc, list):
        for k, value in enumerate(doc[:2]):
            yield from _leaves(value, (*path, k))


def _replace(doc, path, value):
    doc = copy.deepcopy(doc)
    node = doc
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return doc


def _mutants(doc, count: int, seed: int):
    """Yield ``count`` documents with one field (at any depth) set to a value of the wrong type or range."""
    rng = random.Random(seed)
    paths = [p for p in _leaves(doc) if p]
    for _ in range(count):
        path, value = rng.choice(paths), rng.choice(HOSTILE)
        yield ".".join(map(str, path)), _replace(doc, path, value)


def _exponent_doc() -> dict:
    row = {"segment": 1, "n": 1.9, "n_ci": [1.8, 2.0], "lambda_n": 0.5, "quadratic": True,
           "speed_range_m_s": [0.01, 0.02], "samples": 100}
    return {"schema": "dragfit.exponent/1", "F_N": {"segments": [row, {**row, "segment": 2}]},
            "F_T": {"error": "no tangential velocity"}}


#: (input, the JSON document, where it goes, the command that reads it)
TYPED = {
    "case manifest": (lambda ws: json.loads((ws / "straight" / "dragfit-case.json").read_text()), "case/dragfit-case.json",
                      lambda d: ["ingest", d / "case", "--out", d / "x.nc"]),
    "run summary": (lambda ws: {"schema": "dragfit.run/1", "complete": False, "interrupted_at_s": 0.5,
                                "target_end_time_s": 1.57, "steps": 10}, "case/dragfit-run.json",
                    lambda d: ["ingest", d / "case", "--out", d / "x.nc"]),
    "exponent": (lambda ws: _exponent_doc(), "e.json", lambda d: [*SIM, "--exponent", d / "e.json"]),
    "convergence": (lambda ws: {"shipped": json.loads((ROOT / "cfd_data/convergence/convergence.json").read_text())
                                ["shipped"]}, "conv.json",
                    lambda d: ["identify", d / "straight.nc", "--out", d / "c.json", "--convergence", d / "conv.json"]),
    "coefficient table": (lambda ws: json.loads((ws / "table.json").read_text()), "t.json",
                          lambda d: [*SIM, "--coefficients", d / "t.json"]),
}


@pytest.mark.parametrize("kind", sorted(TYPED))
def test_a_field_of_the_wrong_type_is_one_line_never_an_internal_error(workspace, tmp_path, kind):
    """The 35 inputs of issue 22 that ended in exit 1 'internal error' came from unvalidated types: each
    document here gets 12 fields (any depth) replaced by values of the wrong type or range."""
    make, where, argv = TYPED[kind]
    shutil.copytree(workspace / "straight", tmp_path / "case")
    shutil.copy(workspace / "straight.nc", tmp_path / "straight.nc")
    doc = make(workspace)
    for field, mutant in _mutants(doc, 12, seed=sum(map(ord, kind))):
        (tmp_path / where).write_text(json.dumps(mutant))
        outcome = run_inprocess(argv(tmp_path), cwd=tmp_path)
        assert outcome.code in (0, 2), f"{kind} {field}: exit {outcome.code}: {outcome.err[-300:]}"
        if outcome.code == 2:
            assert len(outcome.lines) == 1 and outcome.lines[0].startswith("dragfit: error: "), outcome.err


def test_a_dataset_attribute_of_the_wrong_type_is_refused(workspace, tmp_path):
    """NetCDF attributes are read by schema too: complete = "0" once bypassed the incomplete-run guard."""
    from dragfit.cfd import read_forces

    ds = read_forces(workspace / "straight.nc")
    for key, value in (("complete", "0"), ("complete", 2), ("density_kg_m3", "998"), ("density_kg_m3", -1.0),
                       ("arm_geometry", 0), ("omega_rad_s", "1"), ("case", 5)):
        bad = ds.copy()
        bad.attrs[key] = value
        bad.to_netcdf(tmp_path / "bad.nc", engine="h5netcdf")
        before = snapshot(tmp_path)
        outcome = run_inprocess(["identify", tmp_path / "bad.nc", "--out", tmp_path / "c.json"])
        assert_refused(outcome, before, snapshot(tmp_path), expect=f"attribute '{key}'")


# --- what a run's manifest promises: the incomplete-run guard and the motion's size ------------

@pytest.mark.parametrize("end_time, expect", [("Infinity", "NaN or Infinity"), ('"9.0"', "field 'end_time_s'"),
                                              ("-1", "field 'end_time_s'")])
def test_the_incomplete_run_guard_cannot_be_bypassed(workspace, tmp_path, end_time, expect):
    case = tmp_path / "case"
    shutil.copytree(workspace / "stopped", case)
    text = (case / "dragfit-case.json").read_text()
    doc = json.loads(text)
    (case / "dragfit-case.json").write_text(text.replace(f'"end_time_s": {json.dumps(doc["end_time_s"])}',
                                                         f'"end_time_s": {end_time}'))
    before = snapshot(tmp_path)
    assert_refused(run_inprocess(["ingest", case, "--out", tmp_path / "x.nc"]), before, snapshot(tmp_path),
                   expect=expect)


@pytest.mark.parametrize("extra, expect", [(["--cycles", "1000000000"], "DRAGFIT_MAX_MOTION_ROWS"),
                                           (["--ramp", "1e-12"], "DRAGFIT_MAX_MOTION_ROWS")])
def test_the_motion_table_is_bounded_by_the_limits(tmp_path, extra, expect):
    before = snapshot(tmp_path)
    outcome = run_inprocess(["cfd", "setup", "straight", "--motion", "sculling", "--amplitude", "20", "--omega", "1",
                             *extra, "--out", tmp_path / "c"])
    assert_refused(outcome, before, snapshot(tmp_path), expect=expect)
    assert outcome.seconds < 10


@pytest.mark.parametrize("rho", ["-1000", "0", "nan"])
def test_ingest_surfaces_refuses_a_density_that_flips_or_erases_the_forces(workspace, tmp_path, rho):
    before = snapshot(tmp_path)
    outcome = run_inprocess(["ingest", workspace / "straight", "--surfaces", "--rho", rho, "--out", tmp_path / "x.nc"])
    assert_refused(outcome, before, snapshot(tmp_path), expect="--rho")
