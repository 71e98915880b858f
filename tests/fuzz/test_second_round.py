"""The hostile inputs of a second round (docs/limits.md): the table's laws field, rates and sizes beyond
any arm, inputs that contradict each other, streams and names.

Every case is refused with the contract of docs/limits.md (exit 2, one line naming the file, field or
option, the workspace unchanged); each once ran with exit 0 to a wrong answer, or ended in an internal
error, a hang or gigabytes.
"""

from __future__ import annotations

import copy
import json
import os
import shutil
import subprocess
import sys

import pytest
import xarray as xr

from tests.fuzz.harness import ROOT, assert_refused, run_inprocess, snapshot

SIM = ["simulate", "--amplitude", "20", "--offset", "30", "--omega", "40deg/s", "--tethered"]
BUNDLED = json.loads((ROOT / "dragfit" / "coefficients" / "data" / "bundled.json").read_text())


def _laws(edit):
    doc = copy.deepcopy(BUNDLED)
    edit(doc)
    return doc


def _set(path, value):
    """Return an edit that sets ``doc[path...]`` to ``value``."""
    def edit(doc):
        node = doc
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value
    return edit


#: The memory term of the table's best model (the one simulate runs): its fields are the ones edited
_BEST = next(i for i, m in enumerate(BUNDLED["laws"]["models"]) if m["name"] == BUNDLED["laws"]["best"])
WAKE = ("laws", "models", _BEST, "laws",
        next(j for j, law in enumerate(BUNDLED["laws"]["models"][_BEST]["laws"]) if "alpha" in law))

#: (name, the table's edit, a fragment of the error line)
TABLES = [
    ("carried-law1", _set(("laws", "models", 0, "name"), "law1"), "'law1' is a name every table gives"),
    ("duplicate-name", _set(("laws", "models", 0, "name"), "wake"), "'wake' is another model's"),
    ("lambda-cap", _set((*WAKE, "lambda_N", 0), 1e6), "expected a drag coefficient below 10000 kg/m"),
    ("other-units", _set((*WAKE, "units", "lambda_N"), "g/cm"), "field 'units'"),
    ("number-as-text", _set((*WAKE, "alpha", 0), "0.2"), "field 'alpha': expected numbers"),
    ("number-as-flag", _set((*WAKE, "alpha", 0), True), "field 'alpha': expected numbers"),
    ("laws-a-list", _set(("laws",), []), "field 'laws': expected an object"),
    ("laws-a-string", _set(("laws",), "wake"), "field 'laws': expected an object"),
    ("laws-a-number", _set(("laws",), 3), "field 'laws': expected an object"),
    ("models-a-string", _set(("laws", "models"), "wake"), "field 'laws.models': expected a list"),
    ("unknown-best", _set(("laws", "best"), "nope"), "field 'laws.best': 'nope'"),
    ("kappa-near-zero", _set((*WAKE, "kappa", 0), 1e-9), "DRAGFIT_MAX_STEPS"),
    ("n-segments-float", _set(("arm", "n_segments"), 10.0), "field 'arm.n_segments': 10.0"),
    ("another-arm", lambda d: d["arm"].update(D=0.04), "expected them to agree"),
    ("segments-twice-the-arm", lambda d: d["arm"].update(L=0.4), "expected them to agree"),
]


@pytest.mark.parametrize("name, edit, expect", TABLES, ids=[t[0] for t in TABLES])
def test_a_hostile_table_is_one_line(tmp_path, name, edit, expect):
    (tmp_path / "t.json").write_text(json.dumps(_laws(edit)))
    before = snapshot(tmp_path)
    outcome = run_inprocess([*SIM, "--coefficients", tmp_path / "t.json"])
    assert_refused(outcome, before, snapshot(tmp_path), expect=expect)


def test_a_table_of_another_arm_is_refused_where_its_numbers_agree(tmp_path):
    # a 0.4 m arm's table, consistent in itself (l, c and lambda~ scaled with it), ran on the 0.2 m swimmer
    doc = copy.deepcopy(BUNDLED)
    doc["arm"].update(D=0.04, L=0.4)
    for row in doc["segments"]:
        row.update(l=2 * row["l"], d=2 * row["d"])
    doc.pop("laws")  # the wake's own steady lambda stay the table's
    (tmp_path / "t.json").write_text(json.dumps(doc))
    before = snapshot(tmp_path)
    for argv in ([*SIM, "--coefficients", tmp_path / "t.json"],
                 ["export", "mujoco", "--coefficients", tmp_path / "t.json", "--out", tmp_path / "mj"]):
        assert_refused(run_inprocess(argv), before, snapshot(tmp_path),
                       expect="is of an arm with D = 0.04 m, the swimmer's arms have D = 0.02 m")


@pytest.mark.parametrize("argv, expect", [
    ([*SIM[:-1], "--law", ""], "argument --law: empty"),
    (["simulate", "--amplitude", "20", "--offset", "30", "--omega", "1e-300"], "--omega: 1e-300 rad/s; expected 1e-06"),
    (["sweep", "--amplitude", "20", "--offset", "30", "--omega", "1e9", "--out", "s.nc"], "--omega: 1e+09 rad/s"),
    (["cfd", "setup", "straight", "--omega", "1e300", "--out", "c"], "--omega: 1e+300 rad/s"),
    (["cfd", "setup", "straight", "--motion", "oscillation", "--amplitude", "2", "--frequency", "1e300", "--out", "c"],
     "--frequency: 1e+300 Hz"),
    (["cfd", "setup", "straight", "--motion", "sculling", "--amplitude", "10", "--omega", "1", "--arms", "2",
      "--offset", "30", "--spacing", "1e6", "--out", "c"], "000 cells exceeds the limit of 20,000,000"),
    (["cfd", "setup", "straight", "--motion", "sculling", "--amplitude", "10", "--omega", "1", "--arms", "2",
      "--offset", "30", "--spacing", "1e308", "--out", "c"], "inf cells exceeds the limit"),
    (["cfd", "setup", "straight", "--motion", "sculling", "--amplitude", "10", "--omega", "1", "--arms", "2",
      "--offset", "30", "--tank", "1e308x1x1", "--out", "c"], "inf cells exceeds the limit"),
    (["identify", "{ws}/straight.nc", "--tangential-segments", "concave=1-100000000000", "--out", "t.json"],
     "expected segments from 1 to at most 100"),
    (["ingest", "{ws}/straight", "--rho", "1.2", "--kinematic", "--out", "x.nc"],
     "--rho 1.2 contradicts the case manifest"),
    (["ingest", "{ws}/straight", "--surfaces", "--rho", "1e300", "--out", "x.nc"], "--rho: expected a density"),
    (["sweep", "--amplitude", "20", "--offset", "30", "--omega", "1", "--scheduler", "not a url", "--out", "s.nc"],
     "--scheduler 'not a url': expected a Dask scheduler's address"),
    (["sweep", "--amplitude", "20", "--offset", "30", "--omega", "1", "--scheduler", "tcp://127.0.0.1:1",
      "--out", "s.nc"], "cannot connect"),
])
def test_values_beyond_any_run_are_one_line(workspace, tmp_path, argv, expect):
    before = snapshot(workspace)
    outcome = run_inprocess([a.format(ws=workspace) for a in argv], cwd=tmp_path)
    assert_refused(outcome, before, snapshot(workspace), expect=expect)
    assert list(tmp_path.iterdir()) == []
    assert outcome.seconds < 20  # the closed port: at once, not Dask's 30 s


def test_a_limit_set_to_infinity_is_one_line(workspace, tmp_path, monkeypatch):
    monkeypatch.setenv("DRAGFIT_MAX_SAMPLES", "inf")  # a free run checks its time series against it
    before = snapshot(workspace)
    outcome = run_inprocess([*SIM[:-1], "--coefficients", "strip"], cwd=tmp_path)
    assert_refused(outcome, before, snapshot(workspace), expect="DRAGFIT_MAX_SAMPLES='inf': expected a whole number")


def _dataset(workspace, tmp_path, name, edit):
    ds = xr.open_dataset(workspace / "straight.nc", engine="h5netcdf").load()
    edit(ds)
    inputs = [{**i, "sha256": f"{abs(hash(name)):064d}"[:64]} for i in json.loads(ds.attrs["inputs"])]
    ds.attrs.update(case=name, inputs=json.dumps(inputs))  # another run, for the duplicate-run guard
    ds.to_netcdf(tmp_path / f"{name}.nc", engine="h5netcdf")
    return tmp_path / f"{name}.nc"


def test_datasets_that_contradict_their_motion_or_each_other_are_refused(workspace, tmp_path):
    # an omega_rad_s of 5 on a 1 rad/s run validated (R^2 -767); air and water pooled into one table
    fast = _dataset(workspace, tmp_path, "fast", lambda ds: ds.attrs.update(omega_rad_s=5.0))
    rates = _dataset(workspace, tmp_path, "rates", lambda ds: ds.__setitem__("omega", ds["omega"] * 3))
    air = _dataset(workspace, tmp_path, "air", lambda ds: ds.attrs.update(density_kg_m3=1.2))
    before = snapshot(tmp_path)
    for argv, expect in ((["validate", fast, "--coefficients", "bundled", "--out", tmp_path / "v"],
                          "attribute 'omega_rad_s' is 5 rad/s, but attribute 'motion' turns at 1 rad/s"),
                         (["identify", rates, "--out", tmp_path / "t.json"], "variable 'omega' differs"),
                         (["identify", workspace / "straight.nc", air, "--out", tmp_path / "t.json"],
                          "expected cases in one fluid")):
        assert_refused(run_inprocess(argv), before, snapshot(tmp_path), expect=expect)


def test_a_file_name_that_is_not_utf8_is_one_line(workspace, tmp_path):
    # it ended in an internal UnicodeEncodeError when its name went into the provenance
    name = os.fsdecode(b"case\xff")
    shutil.copytree(workspace / "straight", tmp_path / name)
    before = snapshot(tmp_path)
    outcome = run_inprocess(["ingest", tmp_path / name, "--out", tmp_path / "x.nc"])
    assert_refused(outcome, before, snapshot(tmp_path), expect="not UTF-8")


def _shell(command: str, tmp_path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run(["bash", "-c", command], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)


def test_stdout_on_a_full_device_and_a_closed_stderr(tmp_path):
    # stdout on /dev/full ended in an internal error; with stderr closed, progress and error lines went to
    # stdout (so --json was no longer one object)
    dragfit = f"{sys.executable} -m dragfit"
    run = [*SIM, "--coefficients", "strip", "--json"]
    full = _shell(f"{dragfit} {' '.join(run)} > /dev/full", tmp_path)
    assert full.returncode == 2 and full.stderr.splitlines()[-1] == (
        "dragfit: error: stdout: No space left on device; the command's output could not be written")
    listing = _shell(f"{dragfit} ingest --list-bundled > /dev/full", tmp_path)
    assert listing.returncode == 2 and "Exception ignored" not in listing.stderr
    closed = _shell(f"{dragfit} {' '.join(run)} 2>&-", tmp_path)
    assert closed.returncode == 0 and json.loads(closed.stdout)["tethered"] is True  # one object, nothing else
    refused = _shell(f"{dragfit} {' '.join(run[:-1])} --omega x --json 2>&-", tmp_path)
    assert refused.returncode == 2 and refused.stdout == ""


# --- the readers: inputs of the previous round that still read, silently wrong --------------------

FIXTURES = ROOT / "tests" / "fixtures" / "cfd"
GEOMETRY = ["--config", "straight", "--omega", "1", "--geometry", str(FIXTURES / "geometry_two_segments.json")]


def _csv(path, header, rows=3):
    """Write a plain CSV force file: ``time`` and the columns ``header``, segment k's values k."""
    lines = [",".join(["time", *header])] + [",".join([f"{0.01 * (i + 1):g}", *("1" for _ in header)])
                                             for i in range(rows)]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_a_step_column_spelled_timestep_drops_its_initial_row(tmp_path):
    # "Timestep" was no step column: the file read as a history, the step-0 row of initial values a sample
    text = (FIXTURES / "fluent_transient_step0.out").read_text().replace('"Time Step"', '"Timestep"')
    (tmp_path / "ts.out").write_text(text)
    for name, path in (("ts", tmp_path / "ts.out"), ("t0", FIXTURES / "fluent_transient_step0.out")):
        assert run_inprocess(["ingest", path, *GEOMETRY, "--out", tmp_path / f"{name}.nc"]).code == 0
    a, b = (xr.open_dataset(tmp_path / f"{n}.nc", engine="h5netcdf") for n in ("ts", "t0"))
    assert a["time"].values.tolist() == b["time"].values.tolist() and (a["force"] == b["force"]).all()


@pytest.mark.parametrize("name, make, expect", [
    ("sibling-repeats-a-step-earlier",
     lambda d: (shutil.copy(FIXTURES / "fluent_numbered_siblings" / "report.out", d / "report.out"),
                (d / "report_2.out").write_text((FIXTURES / "fluent_numbered_siblings" / "report_2.out").read_text()
                                                .replace("1 0.02\n", "1 0.015\n", 1)))[0],
     "step 2 at flow time 0.015, but"),
    ("legacy-unsorted", lambda d: _legacy_swapped(d / "h"), "expected a history without a step column to increase"),
    ("non-ascii-digits", lambda d: _csv(d / "n.csv", ["seg01_x", "seg01_y", "seg01_z", "seg\u0660\u0662_x",
                                                      "seg\u0660\u0662_y", "seg\u0660\u0662_z"]),
     "missing segment/component 2x"),
])
def test_a_restart_a_shuffle_and_foreign_digits_are_refused(tmp_path, name, make, expect):
    path = make(tmp_path)
    before = snapshot(tmp_path)
    argv = ["ingest", path, *GEOMETRY, *(["--map", "cd=1:x"] if name.startswith("legacy") else []),
            "--out", tmp_path / "x.nc"]
    assert_refused(run_inprocess(argv), before, snapshot(tmp_path), expect=expect)


def _legacy_swapped(path):
    """Write the legacy force-monitor history with its first two data rows swapped; return the path."""
    lines = (FIXTURES / "legacy_cd-1-history").read_text().splitlines(keepends=True)
    lines[2], lines[3] = lines[3], lines[2]
    path.write_text("".join(lines))
    return path


@pytest.mark.parametrize("pattern, expect", [
    (r"wall(?P<segment>\d*)_(?P<component>[xyz])", "gives segment ''; expected a number in ASCII digits"),
    (r"(?P<segment>(\d+)+)x", "a repeat inside a repeat"),
])
def test_a_map_pattern_that_can_match_nothing_or_backtrack_forever_is_one_line(tmp_path, pattern, expect):
    path = _csv(tmp_path / "w.csv", ["wall1_x", "wall1_y", "wall1_z", "wall2_x", "wall2_y", "wall2_z", "wall_x",
                                     "1" * 30 + "y"])
    before = snapshot(tmp_path)
    outcome = run_inprocess(["ingest", path, *GEOMETRY, "--map-pattern", pattern, "--out", tmp_path / "x.nc"])
    assert_refused(outcome, before, snapshot(tmp_path), expect=expect)
    assert outcome.seconds < 20


def test_a_cumulative_bin_file_with_a_bin_missing_is_one_line(tmp_path):
    # each bin is its running sum less the one before: without bin 0 that was a ValueError
    case = tmp_path / "bins"
    shutil.copytree(FIXTURES / "openfoam_v1912_binned_cumulative", case)
    path = case / "postProcessing" / "forces_arm" / "0" / "forceBin.dat"
    lines = []
    for line in path.read_text().splitlines():
        parts = line.split("\t")
        lines.append("\t".join(parts if line.startswith("#") and not line.startswith("# Time") else
                               [parts[0], *parts[4:]]))  # bin 0's three vectors gone
    path.write_text("\n".join(lines) + "\n")
    before = snapshot(tmp_path)
    outcome = run_inprocess(["ingest", case, *GEOMETRY, "--cumulative-bins", "--kinematic", "--rho", "998",
                             "--out", tmp_path / "x.nc"])
    assert_refused(outcome, before, snapshot(tmp_path), expect="cumulative bins 0..1 lack bins [0]")


def test_a_manifest_whose_frame_contradicts_its_motion_is_one_line(workspace, tmp_path):
    shutil.copytree(workspace / "straight", tmp_path / "case")
    manifest = tmp_path / "case" / "dragfit-case.json"
    manifest.write_text(json.dumps({**json.loads(manifest.read_text()), "frame": "rotating"}))
    before = snapshot(tmp_path)
    outcome = run_inprocess(["ingest", tmp_path / "case", "--out", tmp_path / "x.nc"])
    assert_refused(outcome, before, snapshot(tmp_path),
                   expect="field 'frame': 'rotating', but its motion is an impulsive run on a moving mesh")


def test_a_case_manifest_of_only_its_schema_is_one_line_for_cfd_run(tmp_path):
    (tmp_path / "case").mkdir()
    (tmp_path / "case" / "dragfit-case.json").write_text('{"schema": "dragfit.case/1"}')
    before = snapshot(tmp_path)
    assert_refused(run_inprocess(["cfd", "run", tmp_path / "case"]), before, snapshot(tmp_path),
                   expect="fields ['configuration', 'motion', 'omega_rad_s', 'frame', 'end_time_s'] missing")


@pytest.mark.parametrize("motion, expect", [
    ('{"kind": "sculling", "amplitude_deg": 20, "omega_rad_s": 1, "cycles": 1e999, "ramp_s": 0.01}',
     "field 'cycles': NaN or Infinity"),
    ('{"kind": "impulsive", "omega_rad_s": 1, "x": ' + "[" * 50_000 + "]" * 50_000 + "}", "DRAGFIT_MAX_JSON_DEPTH"),
], ids=["cycles-1e999", "50000-levels-deep"])
def test_a_dataset_motion_beyond_the_loaders_limits_is_one_line(workspace, tmp_path, motion, expect):
    path = _dataset(workspace, tmp_path, "m", lambda ds: ds.attrs.update(motion=motion))
    before = snapshot(tmp_path)
    assert_refused(run_inprocess(["identify", path, "--out", tmp_path / "t.json"]), before, snapshot(tmp_path),
                   expect=expect)


def _centreline(path, points):
    path.write_text("x_m,y_m,z_m\n" + "".join(f"{x!r},{y!r},0.0\n" for x, y in points))
    return path


@pytest.mark.parametrize("name, points, expect", [
    ("loop", [(0.2 * k / 49, 0.0) for k in range(50)] + [(0.2 * k / 49, 0.0) for k in range(48, 0, -1)],
     "turns back by 180 deg"),
    ("zigzag", [(0.2 * k / 49, 0.0005 * (-1) ** k) for k in range(50)], "turns by 1322 deg in all"),
    ("too-many", [(0.2 * k / 100_000, 0.0) for k in range(100_001)], "DRAGFIT_MAX_CENTRELINE_POINTS"),
])
def test_a_centreline_that_loops_zigzags_or_is_too_long_is_one_line(tmp_path, name, points, expect):
    from dragfit.geometry import ArmParameters, build_arm
    from dragfit.geometry.export import export_arm

    export_arm(build_arm("straight", ArmParameters(n_sucker_pairs=0)), tmp_path / "cad")
    line = _centreline(tmp_path / "line.csv", points)
    before = snapshot(tmp_path)
    outcome = run_inprocess(["mesh", "import", tmp_path / "cad" / "straight.stl", "--centreline", line,
                             "--out", tmp_path / "arm"])
    assert_refused(outcome, before, snapshot(tmp_path), expect=expect)
    assert outcome.seconds < 30


@pytest.mark.parametrize("field, value, expect", [
    (("shipped", "thrust_30deg_N", "error_bound"), "0.05", "expected a finite number"),
    (("shipped", "thrust_30deg_N", "error_bound"), True, "expected a finite number"),
    (("shipped", "thrust_30deg_N", "error_bound"), -0.1, "expected a bound >= 0"),
    (("shipped", "level"), ["k-1"], "field 'shipped.level'"),
])
def test_a_cfd_band_of_the_wrong_type_or_sign_is_one_line(workspace, tmp_path, field, value, expect):
    # --cfd-band took text, flags and negative bounds (a max() with the GCI hid the sign) and a list as its level
    doc = json.loads((ROOT / "cfd_data" / "convergence" / "sculling.json").read_text())
    _set(field, value)(doc)
    (tmp_path / "band.json").write_text(json.dumps(doc))
    before = snapshot(tmp_path)
    outcome = run_inprocess(["validate", workspace / "straight.nc", "--coefficients", "bundled", "--cfd-band",
                             tmp_path / "band.json", "--out", tmp_path / "v"])
    assert_refused(outcome, before, snapshot(tmp_path), expect=expect)
