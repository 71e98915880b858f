"""Campaigns of CFD cases (dragfit.cfd.campaign, campaign_run, batch_cluster): the file and its hostile inputs,
the state on disk, the attempts, the Dask run on a LocalCluster, and the job scripts of dask-jobqueue.

The orchestration tests run a stand-in solver (``fake_run``: writes checkpoints and the run summary
a ``dragfit cfd run`` writes) so they say what the campaign does, not what OpenFOAM does; the tests
marked ``openfoam`` run real smoke cases (tests/openfoam/test_resume.py proves the resume itself,
tests/cfd/test_slurm.py the campaign on a real SLURM)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from dragfit.cfd import batch_cluster as bc
from dragfit.cfd import campaign as cp
from dragfit.cfd import campaign_run as cr
from dragfit.cfd import openfoam_run
from dragfit.cli import main
from dragfit.errors import InputError
from dragfit.outputs import is_time_name
from tests.cfd.test_checkpoints import write_time
from tests.signals import default_signals

SMOKE = "straight --set n_sucker_pairs=0 --resolution smoke --no-layers --sweep 5 --omega 1"
ROOT = Path(__file__).resolve().parents[2]


def write(tmp_path, text):
    path = tmp_path / "campaign.toml"
    path.write_text(text)
    return path


def test_a_campaign_file_reads_its_cases_and_job_shapes(tmp_path):
    path = write(tmp_path, f'[defaults]\nnp = 2\nwalltime = "02:00:00"\n[cluster]\nprologue = ["module load of"]\n'
                           f'directives = ["--qos=low"]\nmax_attempts = 5\n[[case]]\nname = "a"\nsetup = "{SMOKE}"\n'
                           f'[[case]]\nname = "b"\nsetup = "{SMOKE} --omega 2"\nnp = 1\nmemory = "3GB"\n')
    plan = cp.read_campaign(path)
    a, b = plan.cases
    assert (a.name, a.n_ranks, a.setup[:2], a.resources) == ("a", 2, ("straight", "--set"), (2, "02:00:00", None))
    assert (b.name, b.n_ranks, b.setup[-1], b.resources) == ("b", 1, "2", (1, "02:00:00", "3GB"))
    assert (plan.prologue, plan.directives, plan.max_attempts) == (("module load of",), ("--qos=low",), 5)


@pytest.mark.parametrize("text, message", [
    ('[[case]]\nname = "a"\n', "expected the fields name, setup"),
    (f'[[case]]\nname = "a/b"\nsetup = "{SMOKE}"\n', "expected a folder name"),
    (f'[[case]]\nname = "a\\n"\nsetup = "{SMOKE}"\n', "expected a folder name"),  # re.match with $ took it
    (f'[[case]]\nname = "a"\nsetup = "{SMOKE}"\n[[case]]\nname = "a"\nsetup = "{SMOKE}"\n', "appears twice"),
    (f'[[case]]\nname = "a"\nsetup = "{SMOKE} --out x"\n', "leave out --out"),
    (f'[[case]]\nname = "a"\nsetup = "{SMOKE}"\nnp = 0\n', "np 0"),
    (f'[[case]]\nname = "a"\nsetup = "{SMOKE}"\nnp = 1000000000\n', "exceeds the limit of 4,096"),
    (f'[[case]]\nname = "a"\nsetup = "{SMOKE} --set \'D=1"\n', r"case 1 \(a\): setup: No closing quotation"),
    ('[[case]]\nname = "a"\nsetup = "--help"\n', "--help sets up no case"),
    (f'[[case]]\nname = "a"\nsetup = "{SMOKE}"\nwalltime = "1h"\n', "expected a wall time HH:MM:SS"),
    (f'[[case]]\nname = "a"\nsetup = "{SMOKE}"\nmemory = "lots"\n', "expected a memory size"),
    (f'[cluster]\nprologue = ["ok", "x\\nrm -rf $HOME"]\n[[case]]\nname = "a"\nsetup = "{SMOKE}"\n',
     "holds a control character"),
    (f'[cluster]\nmax_attempts = 0\n[[case]]\nname = "a"\nsetup = "{SMOKE}"\n', "max_attempts 0"),
    ('[defaults]\nworkers = 3\n', "expected only memory, np, walltime"),
    ("[cases]\n", "unknown tables"),
    ("[[case]\n", "not a TOML"),
    ("", "no [[case]] entries"),
])
def test_a_bad_campaign_file_is_refused_naming_the_case(tmp_path, text, message):
    with pytest.raises(InputError, match=message.replace("[", r"\[")):
        cp.read_campaign(write(tmp_path, text))


@pytest.mark.parametrize("make", [lambda p: os.mkfifo(p), lambda p: p.symlink_to("/dev/zero")])
def test_a_campaign_file_that_would_block_is_refused_at_once(tmp_path, make):
    # a FIFO blocks a reader forever and /dev/zero never ends: only a regular file is read
    path = tmp_path / "campaign.toml"
    make(path)
    with pytest.raises(InputError, match="not a regular file"):
        cp.read_campaign(path)


# --- the stand-in solver ---------------------------------------------------------------------------

MANIFEST = {"schema": "dragfit.case/1", "case": "x", "motion": "mesh-rotation", "end_time_s": 1.0,
            "checkpoint_interval_s": 0.25}


def fake_setup(case, folder):
    """Stand-in for ``dragfit cfd setup``: a case folder with a manifest (end time 1 s) and the case's arguments."""
    folder = Path(folder)
    (folder / "0.orig").mkdir(parents=True)
    (folder / "setup.txt").write_text(" ".join(case.setup))
    (folder / "dragfit-case.json").write_text(json.dumps(MANIFEST))
    for name in ("U", "p"):
        (folder / "0.orig" / name).write_text("")


def fake_run(folder, n_ranks=1, resume=False, log=None):
    """Stand-in for ``dragfit cfd run``: one checkpoint (0.25 s) an attempt; what the setup says decides how the
    attempt ends: ``--stop-once`` stops the first attempt after its checkpoint, ``--stuck`` every attempt
    before any, ``--die-once`` kills its worker in the first attempt."""
    folder = Path(folder)
    args = (folder / "setup.txt").read_text()
    Path(log).write_text(f"resume={resume}\n")
    with open(folder / "calls.txt", "a") as handle:
        handle.write(f"{int(resume)}")
    calls = (folder / "calls.txt").read_text()
    if "--die-once" in args and len(calls) == 1:
        os._exit(1)  # the worker process dies mid-case (a lost node)
    if "--stuck" in args:
        raise cr.CaseStopped(f"{folder.name}: dragfit cfd run exited 2: FOAM FATAL ERROR (see {log})", 2)
    (folder / "constant" / "polyMesh").mkdir(parents=True, exist_ok=True)
    (folder / "constant" / "polyMesh" / "faces").write_text("meshed")
    write_time(folder, "0", fields=("U", "p"))
    done = sorted(float(p.name) for p in folder.iterdir() if is_time_name(p.name) and p.is_dir())
    write_time(folder, f"{done[-1] + 0.25:g}", fields=("U", "p", "polyMesh/points", "uniform/time"))
    if "--stop-once" in args and len(calls) == 1:
        raise cr.CaseStopped(f"{folder.name}: dragfit cfd run exited 130: interrupted (see {log})", 130)
    summary = {"complete": True, "cells": 100, "steps": 10, "cpu_s": 1.0, "wall_total_s": 1.0, "n_ranks": n_ranks,
               "end_time_s": 1.0}
    (folder / "dragfit-run.json").write_text(json.dumps(summary))
    return summary


@pytest.fixture(scope="module")
def client():
    distributed = pytest.importorskip("dask.distributed")
    import dask

    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):  # as the command line sets it
        cluster = bc.make_cluster("local", workers=2, dashboard_address=None)
    with cluster, distributed.Client(cluster) as c:
        yield c


def test_a_stopped_campaign_started_again_runs_only_the_rest(tmp_path, client):
    cases = [cp.CampaignCase("a", ("x",)), cp.CampaignCase("b", ("x", "--stuck")), cp.CampaignCase("c", ("y",))]
    lines = []
    with pytest.raises(cr.CampaignFailed, match=r"1 of 3 cases failed: b: 2 attempts in a row without progress "
                                                r".*last: b: dragfit cfd run exited 2: FOAM FATAL ERROR"):
        cr.run_campaign(cases, tmp_path / "out", client, fake_setup, report=lines.append, poll=0.05,
                        runner=fake_run, max_attempts=2)
    assert lines[0] == "campaign: 3 cases, 0 done already, 3 to run"
    assert any(line.startswith("campaign: b: attempt 1 ended") for line in lines)  # tried again once
    assert [cp.case_state(tmp_path / "out" / c.name, c) for c in cases] == ["done", "set-up", "done"]
    attempts = cp.read_attempts(tmp_path / "out" / "b")
    assert [a["outcome"] for a in attempts] == ["failed", "failed"]
    assert [a["log"] for a in attempts] == ["campaign-run.1.log", "campaign-run.2.log"]  # a log per attempt
    row = cp.case_status(tmp_path / "out" / "b", cases[1], max_attempts=2)
    assert (row["state"], row["attempts"]) == ("stalled", 2) and "FOAM FATAL" in row["last_error"]
    lines.clear()
    results = cr.run_campaign(cases[::2], tmp_path / "out", client, fake_setup, report=lines.append, poll=0.05,
                              runner=fake_run)
    assert lines[0] == "campaign: 2 cases, 2 done already, 0 to run"
    assert results == {"a": "done", "c": "done"}
    assert [(tmp_path / "out" / c.name / "calls.txt").read_text() for c in cases[::2]] == ["0", "0"]


def test_a_stopped_case_is_resumed_and_a_lost_worker_replaced(tmp_path, client):
    cases = [cp.CampaignCase("s", ("x", "--stop-once")), cp.CampaignCase("d", ("x", "--die-once"))]
    lines = []
    results = cr.run_campaign(cases, tmp_path / "out", client, fake_setup, report=lines.append, poll=0.05,
                              runner=fake_run)
    assert results["s"]["complete"] and results["d"]["complete"]
    # s: stopped after its first checkpoint, resumed from it; d: its worker died before any checkpoint, its
    # case submitted again and run from the start
    assert (tmp_path / "out" / "s" / "calls.txt").read_text() == "01"
    assert (tmp_path / "out" / "d" / "calls.txt").read_text() == "00"
    s, d = cp.read_attempts(tmp_path / "out" / "s"), cp.read_attempts(tmp_path / "out" / "d")
    assert [(a["outcome"], a["resume"]) for a in s] == [("interrupted", False), ("complete", True)]
    assert s[0]["progress_to_s"] == 0.25 and s[1]["progress_from_s"] == 0.25
    assert [a["outcome"] for a in d] == ["lost", "complete"] and "ended before the case" in d[0]["error"]
    assert any(line.startswith("campaign: d: attempt 1 ended (its worker was lost") for line in lines)
    table = cp.status_table([cp.case_status(tmp_path / "out" / c.name, c) for c in cases])
    assert table.splitlines()[0].split() == ["case", "state", "t", "[s]", "done", "CPU", "[s]", "attempts", "last",
                                             "error"]
    assert table.splitlines()[1].split()[:6] == ["s", "done", "1", "100", "%", "1"]


def test_a_case_set_up_with_other_arguments_is_refused(tmp_path):
    case = cp.CampaignCase("a", ("x",), 1)
    folder = tmp_path / "a"
    fake_setup(case, folder)
    (folder / cp.CASE_RECORD).write_text(json.dumps(cp.CampaignCase("a", ("y",), 1).record()))
    with pytest.raises(InputError, match="the campaign now asks for"):
        cp.case_state(folder, case)
    (folder / cp.CASE_RECORD).write_text("{not json")  # read by the input loader: one line naming the file
    with pytest.raises(InputError, match=f"{cp.CASE_RECORD}"):
        cp.case_state(folder, case)
    stray = tmp_path / "b"
    stray.mkdir()
    (stray / "notes.txt").write_text("mine")
    with pytest.raises(InputError, match="not a campaign case"):
        cp.case_state(stray, cp.CampaignCase("b", ("x",)))


def test_a_malformed_run_summary_is_one_line_naming_it(tmp_path, capsys):
    path = write(tmp_path, f'[[case]]\nname = "a"\nsetup = "{SMOKE}"\n')
    folder = tmp_path / "out" / "a"
    folder.mkdir(parents=True)
    (folder / cp.CASE_RECORD).write_text(json.dumps(cp.read_campaign(path).cases[0].record()))
    (folder / "dragfit-run.json").write_text('{"complete": "yes"}')
    assert main(["cfd", "campaign", str(path), "--out", str(tmp_path / "out"), "--status"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "dragfit-run.json: field 'complete'" in err


@pytest.mark.parametrize("kind, lines", [
    ("slurm", ["#SBATCH -p short", "#SBATCH -A proj1", "#SBATCH --cpus-per-task=8", "#SBATCH -t 04:00:00",
               "#SBATCH --mem=15G", "#SBATCH --qos=low", "module load openfoam"]),  # dask-jobqueue: 16 GB as 15 GiB
    ("pbs", ["#PBS -q short", "#PBS -A proj1", "#PBS -l select=1:ncpus=8:mem=16GB", "#PBS -l walltime=04:00:00",
             "#PBS --qos=low", "module load openfoam"]),
])
def test_the_batch_job_script_holds_one_case_and_its_ranks(tmp_path, capsys, kind, lines):
    pytest.importorskip("dask_jobqueue")
    path = write(tmp_path, f'[defaults]\nnp = 8\n[cluster]\nprologue = ["module load openfoam"]\n'
                           f'directives = ["--qos=low"]\n[[case]]\nname = "a"\nsetup = "{SMOKE}"\n'
                           f'[[case]]\nname = "b"\nsetup = "{SMOKE}"\nnp = 2\nwalltime = "00:10:00"\n')
    code = main(["cfd", "campaign", str(path), "--out", str(tmp_path / "out"), "--cluster", kind,
                 "--queue", "short", "--account", "proj1", "--walltime", "04:00:00", "--memory", "16GB",
                 "--job-script"])
    script = capsys.readouterr().out
    assert code == 0
    first, second = script.split("# b: ")
    for line in lines:
        assert line in first.splitlines()
    # one worker of one thread: one case at a time, its 8 ranks are MPI processes of its own; it leaves
    # 5 min before its wall time (the margin of batch_cluster.worker_lifetime) to stop its case cleanly
    assert "distributed.cli.dask_worker" in first and "--nthreads 1" in first and "--lifetime 14100s" in first
    # the case of np 2 gets a job of its own shape: 2 cores, its own wall time, 2 GB a rank
    if kind == "slurm":
        assert {"#SBATCH --cpus-per-task=2", "#SBATCH -t 00:10:00", "#SBATCH --mem=15G"} <= set(second.splitlines())
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("argv, message", [
    (["--queue", "q"], "--queue: applies to --cluster slurm or pbs"),
    (["--job-script"], "--job-script: applies to --cluster slurm or pbs"),
    (["--workers", "0"], "--workers"),
    (["--poll", "1e6"], "--poll: expected seconds in [0.05, 3600]"),
    (["--poll", "-1"], "--poll: expected seconds in [0.05, 3600]"),
    (["--cluster", "slurm", "--account", "a\n#SBATCH --uid=0"], "--account: 'a\\n#SBATCH --uid=0' holds a control"),
    (["--cluster", "slurm", "--queue", "q\nrm -rf $HOME"], "--queue: 'q\\nrm -rf $HOME' holds a control"),
    (["--cluster", "slurm", "--walltime", "01:00:00\n#SBATCH --uid=0"], "--walltime: '01:00:00\\n#SBATCH"),
    (["--cluster", "slurm", "--walltime", "forever"], "--walltime: 'forever'; expected a wall time"),
    (["--cluster", "slurm", "--memory", "lots"], "--memory: 'lots'; expected a memory size"),
    (["--status", "--dry-run"], "one at a time"),
])
def test_the_command_line_checks_its_options(tmp_path, capsys, argv, message):
    path = write(tmp_path, f'[[case]]\nname = "a"\nsetup = "{SMOKE}"\n')
    code = main(["cfd", "campaign", str(path), "--out", str(tmp_path / "out"), *argv])
    err = capsys.readouterr().err
    assert code == 2 and message in err and err.count("\n") == 1
    assert not (tmp_path / "out").exists()


def test_a_batch_cluster_without_its_submit_command_says_so(tmp_path, capsys, monkeypatch):
    # without sbatch dask-jobqueue's jobs never start and the campaign would wait forever
    pytest.importorskip("dask_jobqueue")
    path = write(tmp_path, f'[[case]]\nname = "a"\nsetup = "{SMOKE}"\n')
    monkeypatch.setenv("PATH", str(tmp_path))
    assert main(["cfd", "campaign", str(path), "--out", str(tmp_path / "out"), "--cluster", "slurm"]) == 2
    assert "--cluster slurm: sbatch not found on PATH" in capsys.readouterr().err


def test_importing_dask_jobqueue_keeps_ctrl_c(monkeypatch):
    pytest.importorskip("dask_jobqueue")
    monkeypatch.delitem(sys.modules, "dask_jobqueue", raising=False)
    before = signal.getsignal(signal.SIGINT)
    bc.import_jobqueue()
    assert signal.getsignal(signal.SIGINT) is before  # Ctrl-C still raises KeyboardInterrupt: exit 130


def test_status_and_dry_run_print_one_table(tmp_path, capsys):
    path = write(tmp_path, f'[[case]]\nname = "a"\nsetup = "{SMOKE}"\n[[case]]\nname = "b"\nsetup = "{SMOKE}"\n')
    plan = cp.read_campaign(path)
    folder = tmp_path / "out" / "b"
    fake_setup(plan.cases[1], folder)
    cp.write_record(folder, plan.cases[1])
    fake_run(folder, log=folder / "x.log", resume=False)
    (folder / "dragfit-run.json").write_text(json.dumps({"complete": False, "end_time_s": 0.3, "cpu_s": 12.0}))
    assert main(["cfd", "campaign", str(path), "--out", str(tmp_path / "out"), "--status"]) == 0
    rows = [line.split() for line in capsys.readouterr().out.splitlines()]
    assert rows[1] == ["a", "new", "-", "-", "-", "0", "-"]
    assert rows[2] == ["b", "set-up", "0.3", "30", "%", "12", "0", "-"]
    assert main(["cfd", "campaign", str(path), "--out", str(tmp_path / "out"), "--dry-run", "--cluster", "slurm"]) == 0
    out = capsys.readouterr().out
    assert "set up, run (np 1, 01:00:00, 2GB)" in out and "resume from 0.25 s (np 1, 01:00:00, 2GB)" in out


def test_a_typo_in_a_setup_fails_before_any_case_runs(tmp_path, capsys):
    path = write(tmp_path, f'[[case]]\nname = "a"\nsetup = "{SMOKE}"\n[[case]]\nname = "b"\nsetup = "straight --omgea 1"\n')
    code = main(["cfd", "campaign", str(path), "--out", str(tmp_path / "out")])
    assert code == 2 and "campaign case b: setup:" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_a_worker_failure_stays_typed_and_quiet():
    # distributed logs a "Compute Failed" block with a traceback per failed task: filtered out in the worker
    import logging

    cr.quiet_worker_logs()
    cr.quiet_worker_logs()  # once, however often a worker runs a case
    logger = logging.getLogger("distributed.worker")
    assert sum(isinstance(f, cr._QuietComputeFailed) for f in logger.filters) == 1
    record = logging.LogRecord("distributed.worker", logging.WARNING, "", 0, "Compute Failed\nKey: x", (), None)
    assert not logger.filters[-1].filter(record)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_a_case_process_is_stopped_when_the_thread_that_started_it_ends():
    # a worker that dies (a stopped campaign) must not leave its case's solver running: the case's
    # process asks Linux for SIGTERM when the thread that started it ends (a Dask worker's thread)
    started = {}

    def start():
        started["proc"] = subprocess.Popen(["sleep", "60"], preexec_fn=openfoam_run.die_with_parent)

    thread = threading.Thread(target=start)
    thread.start()
    thread.join()
    assert started["proc"].wait(timeout=10) == -signal.SIGTERM


@pytest.mark.openfoam
def test_a_real_campaign_runs_and_collects_its_cases(tmp_path, capsys):
    path = write(tmp_path, f'[[case]]\nname = "w1"\nsetup = "{SMOKE}"\n[[case]]\nname = "w2"\nsetup = "{SMOKE} --omega 2"\n')
    argv = ["cfd", "campaign", str(path), "--out", str(tmp_path / "out"), "--poll", "2"]
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert "campaign: 2 cases, 0 done already, 2 to run" in err and "2 of 2 done" in err
    # --collect added on a later run collects the cases done before
    assert main(argv + ["--collect", str(tmp_path / "data")]) == 0
    assert "2 done already, 0 to run" in capsys.readouterr().err
    for name in ("w1", "w2"):
        summary = json.loads((tmp_path / "data" / name / "run-summary.json").read_text())
        assert summary["complete"] is True and summary["steps"] > 0


def processes_in(folder: Path) -> list[int]:
    """Return the pids whose working directory is inside ``folder`` (the tools run in the case folders)."""
    pids = []
    for entry in Path("/proc").iterdir():
        try:
            if entry.name.isdigit() and Path(os.readlink(entry / "cwd")).resolve().is_relative_to(folder.resolve()):
                pids.append(int(entry.name))
        except OSError:  # gone, or not ours to read
            continue
    return pids


@pytest.mark.openfoam
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
@pytest.mark.parametrize("signum, code", [(signal.SIGKILL, -signal.SIGKILL), (signal.SIGINT, 130),
                                          (signal.SIGTERM, 143)])
def test_a_stopped_local_campaign_leaves_no_tool_running(tmp_path, signum, code):
    """The campaign on the local cluster stopped while its case meshes: Ctrl-C exits 130 and SIGTERM 143 (the
    cluster closed, the case's run stopped); after SIGKILL the worker dies with the campaign, its
    `dragfit cfd run` with the worker and snappyHexMesh with that (each by PR_SET_PDEATHSIG). About 10 s each:
    the signal comes in snappyHexMesh."""
    path = write(tmp_path, f'[[case]]\nname = "k"\nsetup = "{SMOKE}"\n')
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "dragfit", "cfd", "campaign", str(path), "--out", str(out),
                             "--poll", "1"], env={**os.environ, "PYTHONPATH": str(ROOT)}, stderr=subprocess.PIPE,
                            text=True, preexec_fn=default_signals)
    deadline = time.monotonic() + 120
    while not (out / "k" / "log.snappyHexMesh").exists() and time.monotonic() < deadline:
        time.sleep(0.2)
    assert processes_in(out), "the case should be meshing"
    proc.send_signal(signum)
    err = proc.communicate(timeout=60)[1]
    assert proc.returncode == code, err
    assert "Traceback" not in err
    deadline = time.monotonic() + 30
    while processes_in(out) and time.monotonic() < deadline:
        time.sleep(0.5)
    assert processes_in(out) == []
