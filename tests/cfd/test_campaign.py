"""Campaigns of CFD cases (dragfit.cfd.campaign): the file, the resumable state, the Dask run on a
LocalCluster, and the batch-scheduler job scripts of dask-jobqueue (checked without a scheduler).

The orchestration tests run a stand-in solver (``fake_run``: writes the run summary a finished
``dragfit cfd run`` writes) so they say what the campaign does, not what OpenFOAM does; the test
marked ``openfoam`` runs a real two-case campaign of the smoke case."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from dragfit.cfd import campaign as cp
from dragfit.cli import main
from dragfit.errors import InputError

SMOKE = "straight --set n_sucker_pairs=0 --resolution smoke --no-layers --sweep 5 --omega 1"


def write(tmp_path, text):
    path = tmp_path / "campaign.toml"
    path.write_text(text)
    return path


def test_a_campaign_file_reads_its_cases(tmp_path):
    path = write(tmp_path, f'[defaults]\nnp = 2\n[[case]]\nname = "a"\nsetup = "{SMOKE}"\n'
                           f'[[case]]\nname = "b"\nsetup = "{SMOKE} --omega 2"\nnp = 1\n')
    a, b = cp.read_campaign(path)
    assert (a.name, a.n_ranks, a.setup[:2]) == ("a", 2, ("straight", "--set"))
    assert (b.name, b.n_ranks, b.setup[-1]) == ("b", 1, "2")


@pytest.mark.parametrize("text, message", [
    ('[[case]]\nname = "a"\n', "expected the fields name, setup"),
    (f'[[case]]\nname = "a/b"\nsetup = "{SMOKE}"\n', "expected a folder name"),
    (f'[[case]]\nname = "a"\nsetup = "{SMOKE}"\n[[case]]\nname = "a"\nsetup = "{SMOKE}"\n', "appears twice"),
    (f'[[case]]\nname = "a"\nsetup = "{SMOKE} --out x"\n', "leave out --out"),
    (f'[[case]]\nname = "a"\nsetup = "{SMOKE}"\nnp = 0\n', "np 0"),
    ('[defaults]\nworkers = 3\n', "expected only 'np'"),
    ("[cases]\n", "unknown tables"),
    ("[[case]\n", "not a TOML"),
    ("", "no [[case]] entries"),
])
def test_a_bad_campaign_file_is_refused_naming_the_case(tmp_path, text, message):
    with pytest.raises(InputError, match=message.replace("[", r"\[")):
        cp.read_campaign(write(tmp_path, text))


def fake_setup(case, folder):
    """Stand-in for ``dragfit cfd setup``: a folder with the case's arguments."""
    Path(folder).mkdir(parents=True)
    (Path(folder) / "setup.txt").write_text(" ".join(case.setup))


def fake_run(folder, n_ranks=1):
    """Stand-in for ``dragfit cfd run``: fails on a case whose arguments say so, else a finished summary."""
    folder = Path(folder)
    if "--fail" in (folder / "setup.txt").read_text() and not (folder.parent / "fixed").exists():
        raise RuntimeError(f"{folder.name}: the solver stopped")
    summary = {"complete": True, "cells": 100, "steps": 10, "cpu_s": 1.0, "wall_total_s": 1.0, "n_ranks": n_ranks}
    (folder / "dragfit-run.json").write_text(json.dumps(summary))
    runs = folder / "runs.txt"  # how often the case ran: once, whatever the resumptions
    runs.write_text(str(int(runs.read_text()) + 1 if runs.exists() else 1))
    return summary


@pytest.fixture(scope="module")
def client():
    distributed = pytest.importorskip("dask.distributed")
    cluster = cp.make_cluster("local", workers=2, cores=1, dashboard_address=None)
    with cluster, distributed.Client(cluster) as c:
        yield c


def test_a_stopped_campaign_started_again_runs_only_the_rest(tmp_path, client):
    cases = [cp.CampaignCase("a", ("x",)), cp.CampaignCase("b", ("x", "--fail")), cp.CampaignCase("c", ("y",))]
    lines = []
    with pytest.raises(RuntimeError, match="1 of 3 cases failed; first b: b: the solver stopped"):
        cp.run_campaign(cases, tmp_path / "out", client, fake_setup, report=lines.append, poll=0.05,
                        runner=fake_run)
    assert lines[0] == "campaign: 3 cases, 0 done already, 3 to run"
    assert any(line.startswith("campaign: b failed") for line in lines)
    assert [cp.case_state(tmp_path / "out" / c.name, c) for c in cases] == ["done", "set-up", "done"]
    (tmp_path / "out" / "fixed").touch()  # the user mends what stopped b, and starts the campaign again
    lines.clear()
    results = cp.run_campaign(cases, tmp_path / "out", client, fake_setup, report=lines.append, poll=0.05,
                              runner=fake_run)
    assert lines[0] == "campaign: 3 cases, 2 done already, 1 to run"
    assert "3 of 3 done" in lines[-1]
    assert results["a"] == "done" and results["b"]["complete"] is True
    assert [(tmp_path / "out" / c.name / "runs.txt").read_text() for c in cases] == ["1", "1", "1"]


def test_a_case_set_up_with_other_arguments_is_refused(tmp_path):
    case = cp.CampaignCase("a", ("x",), 1)
    folder = tmp_path / "a"
    fake_setup(case, folder)
    (folder / cp.CASE_RECORD).write_text(json.dumps(cp.CampaignCase("a", ("y",), 1).record()))
    with pytest.raises(InputError, match="the campaign now asks for"):
        cp.case_state(folder, case)
    stray = tmp_path / "b"
    stray.mkdir()
    (stray / "notes.txt").write_text("mine")
    with pytest.raises(InputError, match="not a campaign case"):
        cp.case_state(stray, cp.CampaignCase("b", ("x",)))


@pytest.mark.parametrize("kind, lines", [
    ("slurm", ["#SBATCH -p short", "#SBATCH -A proj1", "#SBATCH --cpus-per-task=8", "#SBATCH -t 04:00:00",
               "#SBATCH --mem=15G"]),  # dask-jobqueue writes 16 GB as 15 GiB
    ("pbs", ["#PBS -q short", "#PBS -A proj1", "#PBS -l select=1:ncpus=8:mem=16GB", "#PBS -l walltime=04:00:00"]),
])
def test_the_batch_job_script_holds_one_case_and_its_ranks(tmp_path, capsys, kind, lines):
    pytest.importorskip("dask_jobqueue")
    path = write(tmp_path, f'[defaults]\nnp = 8\n[[case]]\nname = "a"\nsetup = "{SMOKE}"\n')
    code = main(["cfd", "campaign", str(path), "--out", str(tmp_path / "out"), "--cluster", kind,
                 "--queue", "short", "--account", "proj1", "--walltime", "04:00:00", "--memory", "16GB",
                 "--job-script"])
    script = capsys.readouterr().out
    assert code == 0
    for line in lines:
        assert line in script.splitlines()
    # one worker of one thread: one case at a time, its 8 ranks are MPI processes of its own
    assert "distributed.cli.dask_worker" in script and "--nthreads 1" in script
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("argv, message", [
    (["--queue", "q"], "--queue: applies to --cluster slurm or pbs"),
    (["--job-script"], "--job-script: applies to --cluster slurm or pbs"),
    (["--workers", "0"], "--workers"),
])
def test_the_command_line_checks_its_options(tmp_path, capsys, argv, message):
    path = write(tmp_path, f'[[case]]\nname = "a"\nsetup = "{SMOKE}"\n')
    code = main(["cfd", "campaign", str(path), "--out", str(tmp_path / "out"), *argv])
    assert code == 2 and message in capsys.readouterr().err


def test_a_typo_in_a_setup_fails_before_any_case_runs(tmp_path, capsys):
    path = write(tmp_path, f'[[case]]\nname = "a"\nsetup = "{SMOKE}"\n[[case]]\nname = "b"\nsetup = "straight --omgea 1"\n')
    code = main(["cfd", "campaign", str(path), "--out", str(tmp_path / "out")])
    assert code == 2 and "campaign case b: setup:" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


@pytest.mark.openfoam
def test_a_real_campaign_runs_and_collects_its_cases(tmp_path, capsys):
    path = write(tmp_path, f'[[case]]\nname = "w1"\nsetup = "{SMOKE}"\n[[case]]\nname = "w2"\nsetup = "{SMOKE} --omega 2"\n')
    argv = ["cfd", "campaign", str(path), "--out", str(tmp_path / "out"), "--collect", str(tmp_path / "data"),
            "--poll", "2"]
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert "campaign: 2 cases, 0 done already, 2 to run" in err and "2 of 2 done" in err
    for name in ("w1", "w2"):
        summary = json.loads((tmp_path / "data" / name / "run-summary.json").read_text())
        assert summary["complete"] is True and summary["steps"] > 0
    assert main(argv) == 0  # started again: nothing to run
    assert "2 done already, 0 to run" in capsys.readouterr().err


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_a_case_process_is_stopped_when_the_thread_that_started_it_ends():
    # a worker that dies (a stopped campaign) must not leave its case's solver running: the case's
    # process asks Linux for SIGTERM when the thread that started it ends (a Dask worker's thread)
    started = {}

    def start():
        started["proc"] = subprocess.Popen(["sleep", "60"], preexec_fn=cp._die_with_parent)

    thread = threading.Thread(target=start)
    thread.start()
    thread.join()
    assert started["proc"].wait(timeout=10) == -signal.SIGTERM
