"""Ctrl-C on `dragfit cfd run`: a real smoke case on 2 ranks, interrupted by SIGINT mid-solve (issue 14).

What a user expects, checked on the real solver: exit code 130, "interrupted at t = ... of ..."
on stderr, no solver or rank left running, the forces written so far kept, the run summary
marked incomplete, and `dragfit ingest` of the case warning that it stops early. About 40 s:
the smoke mesh (plain frustum) plus a few seconds of pimpleFoam.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import pytest

from dragfit.cfd import ingest
from dragfit.cfd.ingest import IncompleteRunWarning
from dragfit.cfd.openfoam_run import SolverProgress, duration
from dragfit.cli import main
from tests.signals import default_signals

pytestmark = pytest.mark.openfoam


def processes_in(folder: Path) -> list[int]:
    """Return the pids whose working directory is ``folder`` (the tools run in the case folder)."""
    pids = []
    for entry in Path("/proc").iterdir():
        try:
            if entry.name.isdigit() and Path(os.readlink(entry / "cwd")).resolve() == folder.resolve():
                pids.append(int(entry.name))
        except OSError:  # gone, or not ours to read
            continue
    return pids


def test_ctrl_c_stops_solver_and_ranks_and_keeps_the_case(tmp_path):
    case = tmp_path / "straight-smoke"
    assert main(["cfd", "setup", "straight", "--omega", "1", "--out", str(case), "--resolution", "smoke",
                 "--set", "n_sucker_pairs=0", "--np", "2", "--no-layers"]) == 0
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])}
    proc = subprocess.Popen([sys.executable, "-m", "dragfit", "cfd", "run", str(case), "--np", "2"],
                            stderr=subprocess.PIPE, text=True, env=env, preexec_fn=default_signals)
    lines = []
    deadline = time.monotonic() + 240
    for line in proc.stderr:  # wait for the solver's second progress line: steps written, ETA known
        lines.append(line)
        if len([ln for ln in lines if ln.startswith("pimpleFoam: t = ")]) >= 2 or time.monotonic() > deadline:
            break
    progress = [ln for ln in lines if ln.startswith("pimpleFoam: t = ")]
    assert progress, "".join(lines)
    assert re.search(r", ETA \d+ (s|min)", progress[-1]), progress[-1]
    assert processes_in(case), "the solver should be running in the case folder"
    proc.send_signal(signal.SIGINT)
    rest = proc.stderr.read()
    proc.stderr.close()
    code = proc.wait(timeout=60)
    assert code == 130, rest
    m = re.search(r"^dragfit: straight-smoke: interrupted at t = (\S+) s of (\S+) s", rest, re.M)
    assert m, rest
    assert "mpirun failed" not in rest and "Traceback" not in rest
    time.sleep(1.0)
    assert processes_in(case) == []  # mpirun and both pimpleFoam ranks are gone

    summary = json.loads((case / "dragfit-run.json").read_text())
    assert summary["complete"] is False
    assert summary["interrupted_at_s"] == pytest.approx(float(m.group(1)), rel=1e-4)
    assert summary["target_end_time_s"] == pytest.approx(float(m.group(2)), rel=1e-4)
    assert 0 < summary["interrupted_at_s"] < summary["target_end_time_s"]
    force = case / "postProcessing" / "forces_seg05" / "0" / "force.dat"
    assert force.stat().st_size > 0  # what the solver wrote is kept

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ds = ingest([case])
    messages = [str(w.message) for w in caught if issubclass(w.category, IncompleteRunWarning)]
    assert messages and "interrupted at t =" in messages[0]
    # the forces stop where the solver stopped (within the steps written after the last report)
    assert 0 < float(ds["time"].values[-1]) <= summary["target_end_time_s"]
    # dragfit's own base cap is mapped to no segment by the manifest: no note about it
    assert not any("zones mapped to no segment" in str(w.message) for w in caught)


def test_eta_is_the_remaining_time_at_the_mean_rate():
    # 0.1 s of simulated time in 10 s of wall time, 0.9 s to go: 90 s (exact arithmetic)
    p = SolverProgress(end_time=1.0)
    p._start = (100.0, 0.0)
    p.time = 0.1
    assert p.eta(now=110.0) == pytest.approx(90.0, rel=1e-12)
    assert duration(90.0) == "1 min 30 s" and duration(45.2) == "45 s" and duration(3900) == "1 h 05 min"


FAKE_SOLVER = """#!/bin/sh
sleep 60 &
i=0
while true; do
    i=$((i + 1))
    echo "Courant Number mean: 0.1 max: 0.5"; echo "deltaT = 0.001"; echo "Time = 0.00$i"
    sleep 0.2
done
"""


def test_sigterm_also_stops_the_tools_process_group(tmp_path):
    """A stand-in solver with a child of its own (as mpirun has ranks): SIGTERM to dragfit must not
    leave either running, since the tools run in a process group of their own; same report and
    exit code as Ctrl-C. No OpenFOAM needed, a few seconds."""
    from dragfit.cfd import openfoam_case as oc
    from dragfit.geometry import ArmParameters
    from tests.openfoam.test_runner import CHECK_OK, fake_tools

    case = oc.write_case(oc.make_spec("straight", 1.0, params=ArmParameters(n_sucker_pairs=0), resolution="smoke"),
                         tmp_path / "case")
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    fake_tools(bin_dir, CHECK_OK)
    (bin_dir / "pimpleFoam").write_text(FAKE_SOLVER)
    env = {**os.environ, "PATH": f"{bin_dir}:/usr/bin:/bin", "PYTHONPATH": str(Path(__file__).resolve().parents[2])}
    proc = subprocess.Popen([sys.executable, "-m", "dragfit", "cfd", "run", str(case)], stderr=subprocess.PIPE,
                            text=True, env=env)
    for line in proc.stderr:
        if line.startswith("pimpleFoam: t = "):
            break
    time.sleep(0.5)
    assert len(processes_in(case)) >= 2  # the stand-in solver and its child
    proc.send_signal(signal.SIGTERM)
    rest = proc.stderr.read()
    proc.stderr.close()
    assert proc.wait(timeout=30) == 130, rest
    assert re.search(r"^dragfit: case: interrupted at t = \S+ s of 1.5708 s", rest, re.M), rest
    time.sleep(0.5)
    assert processes_in(case) == []
    assert json.loads((case / "dragfit-run.json").read_text())["complete"] is False
