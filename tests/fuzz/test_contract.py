"""Issue 13's hostile inputs and faults, one case each, through every subcommand, in process.

Each case must be refused with the contract of docs/cli.md: exit 2, exactly one line
``dragfit: error: ...`` naming what was wrong, nothing on stdout, and the workspace (all
inputs, hidden files included) unchanged: no input replaced, no output or temporary file left.
The expected fragment of each message is the field or the remedy a user needs.
"""

from __future__ import annotations

import json

import pytest

from tests.fuzz.harness import assert_refused, run_inprocess, snapshot

SIM = ["--amplitude", "20", "--offset", "30", "--omega", "40deg/s"]
REPORT = ["{ws}/report.out", "--config", "straight", "--omega", "1", "--geometry", "{ws}/geometry.json"]

#: (name, argv with {ws} for the workspace, a fragment the error line must hold)
CASES = [
    # data loss: outputs onto inputs, onto each other, onto what dragfit did not write
    ("setup-force-dot", ["cfd", "setup", "straight", "--omega", "1", "--out", ".", "--force"], "current folder"),
    ("setup-force-user-folder", ["cfd", "setup", "straight", "--omega", "1", "--out", "{ws}/folder", "--force"],
     "did not write it"),
    ("setup-force-symlink", ["cfd", "setup", "straight", "--omega", "1", "--out", "{ws}/link-to-case", "--force"],
     "symbolic link"),
    ("setup-force-onto-input-case", ["cfd", "setup", "straight", "--omega", "1", "--out", "{ws}/straight", "--force"],
     "results of a run"),  # a bundled case: its postProcessing took an hour to compute
    ("ingest-out-is-input", ["ingest", *REPORT, "--out", "{ws}/report.out"], "is the input"),
    ("ingest-out-in-input-case", ["ingest", "{ws}/straight", "--out", "{ws}/straight/postProcessing/forces_seg01/0/"
                                  "force.dat"], "inside the input folder"),
    ("identify-netcdf-is-input", ["identify", "{ws}/straight.nc", "--out", "{ws}/c.json", "--netcdf", "{ws}/straight.nc"],
     "is the input"),
    ("identify-csv-is-out", ["identify", "{ws}/straight.nc", "--out", "{ws}/c.json", "--csv", "{ws}/c.json"],
     "is also --out"),
    ("simulate-out-device", ["simulate", *SIM, "--out", "/dev/full"], "not a regular file"),
    ("simulate-out-is-table", ["simulate", *SIM, "--coefficients", "{ws}/table.json", "--out", "{ws}/table.json"],
     "is the input"),
    ("sweep-out-is-folder", ["sweep", *SIM, "--out", "{ws}/folder"], "is a folder"),
    ("ingest-out-parent-is-file", ["ingest", *REPORT, "--out", "{ws}/notes.txt/forces.nc"], "is a file, not a folder"),
    ("ingest-out-symlink", ["ingest", *REPORT, "--out", "{ws}/link-to-case"], "symbolic link"),
    ("mesh-out-is-file", ["mesh", "straight", "--out", "{ws}/notes.txt"], "not a folder"),
    # user mistakes that were tracebacks
    ("ingest-symlink-loop", ["ingest", "{ws}/loop-a.out", "--config", "straight", "--omega", "1",
                             "--out", "{ws}/x.nc"], "loop-a.out"),
    ("mesh-out-symlink-loop", ["mesh", "straight", "--out", "{ws}/loop-a.out"], "broken symbolic link or a loop"),
    ("run-symlink-loop", ["cfd", "run", "{ws}/loop-a.out"], "a symbolic link loop"),
    ("setup-out-symlink-loop", ["cfd", "setup", "straight", "--omega", "1", "--out", "{ws}/loop-a.out"], "loop"),
    ("identify-symlink-loop", ["identify", "{ws}/loop-a.out", "--out", "{ws}/c.json"], "loop-a.out"),
    ("simulate-amplitude-250", ["simulate", "--amplitude", "250", "--offset", "30", "--omega", "40deg/s"], "into the body"),
    ("simulate-amplitude-360", ["simulate", "--amplitude", "360", "--offset", "180", "--omega", "40deg/s"], "into the body"),
    ("simulate-forward-past-180", ["simulate", "--amplitude", "100", "--offset", "85", "--omega", "40deg/s"], "185 deg"),
    ("simulate-amplitude-1e9", ["simulate", "--amplitude", "1e9", "--offset", "30", "--omega", "40deg/s"], "--amplitude"),
    ("simulate-offset-200", ["simulate", "--amplitude", "20", "--offset", "200", "--omega", "40deg/s"], "+-180 deg"),
    ("simulate-undulation-wound", ["simulate", *SIM, "--gait", "undulation", "--B", "60", "--k", "0"], "--B 60"),
    ("simulate-huge-lambda", ["simulate", *SIM, "--coefficients", "{ws}/huge-lambda.json"], "lambda_N"),
    ("validate-huge-lambda", ["validate", "{ws}/straight.nc", "--coefficients", "{ws}/huge-lambda.json",
                              "--out", "{ws}/report"], "below 10000 kg/m"),
    ("simulate-deep-json", ["simulate", *SIM, "--coefficients", "{ws}/deep.json"], "DRAGFIT_MAX_JSON_DEPTH"),
    ("validate-nine-segments", ["validate", "{ws}/straight.nc", "--coefficients", "{ws}/nine-segments.json"],
     "10 segments, but the table"),
    ("sweep-step-underflow", ["sweep", "--amplitude", "1:2:1e-320", "--offset", "30", "--omega", "40deg/s",
                              "--out", "{ws}/s.nc"], "--amplitude"),
    ("sweep-grid-product", ["sweep", "--amplitude", "1:100:1", "--offset", "1:100:1", "--omega", "1:1000:1deg/s",
                            "--out", "{ws}/s.nc"], "--max-runs"),
    ("sweep-into-body", ["sweep", "--amplitude", "10,100", "--offset", "0", "--omega", "40deg/s", "--out", "{ws}/s.nc"],
     "into the body"),
    ("simulate-cycles", ["simulate", *SIM, "--max-cycles", "1000000000", "--rtol", "0"], "--max-cycles"),
    ("simulate-steps", ["simulate", *SIM, "--steps", "7000000"], "DRAGFIT_MAX_STEPS"),
    ("mesh-segments", ["mesh", "straight", "--set", "n_segments=10000", "--out", "{ws}/mesh"], "DRAGFIT_MAX_SEGMENTS"),
    ("setup-huge-arm", ["cfd", "setup", "straight", "--omega", "1", "--set", "D=1e300", "--out", "{ws}/c"],
     "expected an arm size"),
    ("setup-segments", ["cfd", "setup", "straight", "--omega", "1", "--set", "n_segments=10000", "--out", "{ws}/c"],
     "n_segments"),
    # silent wrong answers
    ("ingest-omega-contradicts", ["ingest", "{ws}/straight", "--omega", "2", "--out", "{ws}/x.nc"],
     "omega_rad_s is 1.0"),
    ("ingest-config-contradicts", ["ingest", "{ws}/straight", "--config", "concave", "--out", "{ws}/x.nc"],
     "configuration is 'straight'"),
    ("ingest-frame-contradicts", ["ingest", "{ws}/straight", "--frame", "rotating", "--out", "{ws}/x.nc"],
     "frame is 'inertial'"),
    ("ingest-map-matches-nothing", ["ingest", *REPORT, "--map", "wall99=1", "--out", "{ws}/x.nc"], "zones found"),
    ("ingest-omega-zero", ["ingest", *REPORT[:3], "--omega", "0", *REPORT[5:], "--out", "{ws}/x.nc"], "positive"),
    ("ingest-same-content-twice", ["ingest", "{ws}/report.out", "{ws}/report-copy.out", "--config", "straight", "--omega",
                                "1", "--geometry", "{ws}/geometry.json", "--out", "{ws}/x.nc"], "report.out"),
    ("identify-same-run-twice", ["identify", "{ws}/straight.nc", "{ws}/renamed.nc", "--out", "{ws}/c.json"],
     "the same run as"),
    ("identify-incomplete", ["identify", "{ws}/stopped.nc", "--out", "{ws}/c.json"], "--allow-incomplete"),
    ("setup-omega-zero", ["cfd", "setup", "straight", "--omega", "0", "--out", "{ws}/c"], "--omega"),
    ("simulate-omega-zero", ["simulate", "--amplitude", "20", "--offset", "30", "--omega", "0"], "--omega"),
    # the other subcommands with hostile paths
    ("run-not-a-case", ["cfd", "run", "{ws}/folder"], "dragfit-case.json"),
    ("demo-data-not-cases", ["demo", "--cfd-data", "{ws}/folder", "--out", "{ws}/demo"], "folder"),
    ("demo-out-dot", ["demo", "--out", "."], "current folder"),
    ("demo-out-is-file", ["demo", "--out", "{ws}/notes.txt"], "not a folder"),
    # issue 22: every path written or removed under one rule
    ("collect-out-parent-of-case", ["cfd", "collect", "{ws}/straight", "--out", "{ws}"], "holds the input"),
    ("collect-out-user-folder", ["cfd", "collect", "{ws}/straight", "--out", "{ws}/folder"], "dragfit-written.json"),
    ("collect-out-dot", ["cfd", "collect", "{ws}/straight", "--out", "."], "holds the input"),  # . holds the case
    ("demo-out-user-folder", ["demo", "--out", "{ws}/folder"], "dragfit-written.json"),
    ("demo-out-holds-its-data", ["demo", "--out", "{ws}", "--cfd-data", "{ws}/folder"], "holds the input"),
    ("identify-exponent-is-input", ["identify", "{ws}/straight.nc", "--out", "{ws}/c.json", "--exponent",
                                    "{ws}/straight.nc"], "is the input"),
    ("identify-exponent-device", ["identify", "{ws}/straight.nc", "--out", "{ws}/c.json", "--exponent", "/dev/null"],
     "not a regular file"),
    ("convergence-out-in-input", ["cfd", "convergence", "{ws}/straight", "--out", "{ws}/straight/dragfit-case.json"],
     "inside the input folder"),
    ("convergence-out-symlink", ["cfd", "convergence", "{ws}/straight", "--out", "{ws}/link-to-case"],
     "is the input"),  # the link's target is the input case
    ("run-user-time-folder", ["cfd", "run", "{ws}/folder"], "dragfit-case.json"),
    # issue 22: silent wrong answers, unbounded inputs, what a new user trips on
    ("simulate-omega-denormal", ["simulate", "--amplitude", "20", "--offset", "30", "--omega", "1e-320"],
     "expected 1e-06 to 1e+04 rad/s"),  # refused by the rate range now, before its period overflows
    ("simulate-mistyped-option", ["simulate", "--amplitude", "20", "--ofset", "30", "--omega", "1"],
     "did you mean --offset?"),
    ("ingest-not-a-force-file", ["ingest", "{ws}/notes.txt", "--out", "{ws}/x.nc"], "not a force file"),
    ("setup-cycles-1e9", ["cfd", "setup", "straight", "--motion", "sculling", "--amplitude", "20", "--omega", "1",
                          "--cycles", "1000000000", "--out", "{ws}/c"], "DRAGFIT_MAX_MOTION_ROWS"),
    ("setup-ramp-1e-12", ["cfd", "setup", "straight", "--motion", "sculling", "--amplitude", "20", "--omega", "1",
                          "--ramp", "1e-12", "--out", "{ws}/c"], "DRAGFIT_MAX_MOTION_ROWS"),
    ("ingest-surfaces-negative-rho", ["ingest", "{ws}/straight", "--surfaces", "--rho", "-1000", "--out", "{ws}/x.nc"],
     "--rho"),
    ("setup-np-zero", ["cfd", "setup", "straight", "--omega", "1", "--np", "0", "--out", "{ws}/c"], "--np"),
]


@pytest.mark.parametrize("name, argv, expect", CASES, ids=[c[0] for c in CASES])
def test_hostile_input_is_refused_with_one_line(workspace, name, argv, expect):
    before = snapshot(workspace)
    outcome = run_inprocess([a.format(ws=workspace) for a in argv], cwd=workspace)
    assert_refused(outcome, before, snapshot(workspace), expect=expect)
    assert outcome.seconds < 20, f"{name}: {outcome.seconds:.1f} s to refuse"


def test_dev_full_stays_a_device():
    """As root, --out /dev/full once replaced the device node with a regular file (issue 13)."""
    import stat
    from pathlib import Path

    run_inprocess(["simulate", *SIM, "--out", "/dev/full"])
    assert stat.S_ISCHR(Path("/dev/full").stat().st_mode)


def test_incomplete_run_is_recorded_and_accepted_on_request(workspace, tmp_path):
    """A run stopped at 7 % of its end time: ingest warns on stderr and records complete = 0; identify
    accepts it only with --allow-incomplete (the straight run alone gives no lambda_T: that is fine here)."""
    out = tmp_path / "stopped.nc"
    outcome = run_inprocess(["ingest", workspace / "stopped", "--out", out, "--json"])
    assert outcome.code == 0, outcome.err
    assert "warning:" in outcome.err and "of the manifest's end time" in outcome.err
    assert json.loads(outcome.out)["complete"] is False
    outcome = run_inprocess(["identify", out, "--out", tmp_path / "c.json", "--transient-window", "0.01"])
    assert outcome.code == 2 and "--allow-incomplete" in outcome.err
    outcome = run_inprocess(["identify", out, "--out", tmp_path / "c.json", "--transient-window", "0.01",
                             "--allow-incomplete"])
    assert outcome.code == 0, outcome.err
    complete = run_inprocess(["ingest", workspace / "straight", "--out", tmp_path / "full.nc", "--json"])
    assert json.loads(complete.out)["complete"] is True
