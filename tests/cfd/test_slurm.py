"""`dragfit cfd campaign --cluster slurm` on a real single-node SLURM started by the fixture (tests/slurm.py).

Skipped, with the reason, where slurm-wlm and munge are not installed or their daemons cannot start.
The scheduler and the workers talk on the loopback (``[cluster] interface = "lo"``).

- a job killed at its wall time mid-case: the campaign's job (10 min asked) gets its limit cut to
  1 min by ``scontrol`` once the solver runs, so SLURM itself kills it (state TIMEOUT) mid-case; the
  campaign replaces the job (adapt), the case resumes from its latest checkpoint and finishes.
  About 2-3 min, most of it the smoke case's 15 deg sweep (147 steps) and SLURM's minute.
- Ctrl-C of the campaign: exit 130, its job cancelled, no tool left running. About 20 s.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests import slurm
from tests.cfd.test_campaign import ROOT, processes_in
from tests.signals import default_signals

pytestmark = pytest.mark.openfoam  # and slow (tests/conftest.py, SLOW)

#: A case that outlives a one-minute wall time on an idle machine: 45 deg of the smoke case, about 120 s
#: of solver on 2 idle cores (15 deg ran in 40 s and finished before SLURM's limit took effect)
LONG_SMOKE = "straight --set n_sucker_pairs=0 --resolution smoke --no-layers --sweep 45 --omega 1"


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    pytest.importorskip("dask_jobqueue")
    root = tmp_path_factory.mktemp("slurm")
    env = slurm.start(root)
    try:
        yield env | {"PYTHONPATH": str(ROOT)}
    finally:
        slurm.stop(root, env)


def campaign(tmp_path, env, setup, *argv):
    path = tmp_path / "campaign.toml"
    path.write_text(f'[cluster]\ninterface = "lo"\n[[case]]\nname = "w"\nsetup = "{setup}"\n')
    return subprocess.Popen([sys.executable, "-m", "dragfit", "cfd", "campaign", str(path), "--out",
                             str(tmp_path / "out"), "--cluster", "slurm", "--poll", "2", *argv],
                            env=env, stderr=subprocess.PIPE, text=True, preexec_fn=default_signals, cwd=tmp_path)


def wait_for(condition, seconds: float, what: str):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        found = condition()
        if found:
            return found
        time.sleep(0.5)
    raise AssertionError(f"waited {seconds} s for {what}")


def solver_running(case: Path) -> bool:
    log = case / "log.pimpleFoam"
    return log.exists() and "\nTime = " in log.read_text(errors="replace")


def test_a_job_killed_at_its_wall_time_is_replaced_and_its_case_resumes(tmp_path, cluster):
    proc = campaign(tmp_path, cluster, LONG_SMOKE, "--walltime", "00:10:00")
    case = tmp_path / "out" / "w"
    try:
        wait_for(lambda: solver_running(case), 240, "the solver to start in the first job")
        (job, _), = slurm.jobs(cluster)
        subprocess.run(["scontrol", "update", f"JobId={job}", "TimeLimit=00:01:00"], env=cluster, check=True,
                       timeout=30)
        wait_for(lambda: slurm.job_state(cluster, job) == "TIMEOUT", 180, "SLURM to kill the job at its wall time")
        killed_at = json.loads((case / "dragfit-run.json").read_text())
        err = proc.communicate(timeout=600)[1]
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert "Traceback" not in err and "Compute Failed" not in err
    summary = json.loads((case / "dragfit-run.json").read_text())
    first, *rest = summary["attempts"]
    assert summary["complete"] is True and rest, summary["attempts"]
    # killed mid-case (not finished, not before the solver) and resumed from a checkpoint, not from t = 0
    assert 0 < first["end_time_s"] < summary["target_end_time_s"]
    assert first["outcome"] in ("interrupted", "lost") and killed_at["complete"] is False
    assert rest[-1]["start_time_s"] > 0 and rest[-1]["outcome"] == "complete"
    assert rest[-1]["start_step"] + rest[-1]["steps"] == summary["steps"]
    attempts = json.loads((case / "campaign-attempts.json").read_text())["attempts"]
    assert len(attempts) >= 2 and attempts[-1]["resume"] is True and attempts[-1]["outcome"] == "complete"
    assert all((case / a["log"]).is_file() for a in attempts)  # every attempt kept its own log
    assert list((tmp_path / "out" / ".dragfit-jobs").glob("*.out"))  # the jobs' own output, in the campaign's folder
    assert "submitted again, to resume" in err
    assert slurm.jobs(cluster) == [] or all(state != "RUNNING" for _, state in slurm.jobs(cluster))


def test_ctrl_c_of_a_slurm_campaign_exits_130_and_cancels_its_job(tmp_path, cluster):
    proc = campaign(tmp_path, cluster, LONG_SMOKE)
    try:
        wait_for(lambda: (tmp_path / "out" / "w" / "log.blockMesh").exists(), 180, "the case to start meshing")
        proc.send_signal(signal.SIGINT)
        err = proc.communicate(timeout=120)[1]
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    wait_for(lambda: not [j for j in slurm.jobs(cluster) if j[1] in ("RUNNING", "PENDING")], 60, "the job to end")
    wait_for(lambda: processes_in(tmp_path / "out") == [], 60, "the case's tools to stop")
