"""A real single-node SLURM for the tests: munge, slurmctld and slurmd started in a temporary folder.

Debian's slurm-wlm (22.05) and munge (``apt-get install -y --no-install-recommends slurm-wlm munge``):
one node ``localhost`` with this machine's CPUs, ``select/cons_tres``, ``proctrack/linuxproc``,
``task/none``, no accounting, every state, spool, socket and log file in the folder, on ports
chosen free on the loopback. :func:`start` skips the test, with the reason and the daemons' last
log lines, where the packages are missing or the daemons cannot start; :func:`stop` cancels every
job and stops each daemon it started, by its pid.
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import time
from pathlib import Path

import pytest

TOOLS = ("munged", "munge", "slurmctld", "slurmd", "sbatch", "squeue", "scontrol", "scancel", "sinfo")
INSTALL = "apt-get install -y --no-install-recommends slurm-wlm munge"

CONF = """ClusterName=dragfittest
SlurmctldHost=localhost
SlurmUser=root
SlurmdUser=root
SlurmctldPort={ctld_port}
SlurmdPort={slurmd_port}
AuthType=auth/munge
AuthInfo=socket={root}/munge/munge.socket
CredType=cred/munge
StateSaveLocation={root}/state
SlurmdSpoolDir={root}/spool
SlurmctldPidFile={root}/slurmctld.pid
SlurmdPidFile={root}/slurmd.pid
SlurmctldLogFile={root}/log/slurmctld.log
SlurmdLogFile={root}/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
KillWait=10
MinJobAge=30
InactiveLimit=0
SchedulerType=sched/backfill
NodeName=localhost CPUs={cpus} RealMemory={memory_mb} State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
"""


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _memory_mb() -> int:
    for line in Path("/proc/meminfo").read_text().splitlines():
        if line.startswith("MemTotal:"):
            return int(line.split()[1]) // 1024 // 2  # half the machine: the jobs ask for a few GB
    return 4000


def _tail(path: Path, lines: int = 5) -> str:
    return " | ".join(path.read_text(errors="replace").splitlines()[-lines:]) if path.exists() else "(no log)"


def start(root: Path) -> dict:
    """Start munge, slurmctld and slurmd in ``root``; return the environment that reaches them (``SLURM_CONF``)."""
    missing = [t for t in TOOLS if shutil.which(t) is None]
    if missing:
        pytest.skip(f"SLURM not installed ({', '.join(missing)} not on PATH); install with `{INSTALL}`")
    if os.geteuid() != 0:
        pytest.skip("the test's slurmd runs as root (SlurmdUser=root); run the tests as root")
    for name in ("munge", "state", "spool", "log"):
        (root / name).mkdir(mode=0o700, parents=True)
    key = root / "munge" / "munge.key"
    key.write_bytes(os.urandom(1024))
    key.chmod(0o400)
    sock = root / "munge" / "munge.socket"
    subprocess.run(["munged", "-f", f"--socket={sock}", f"--key-file={key}", f"--pid-file={root}/munge/munged.pid",
                    f"--log-file={root}/log/munged.log", f"--seed-file={root}/munge/munged.seed"],
                   check=False, capture_output=True, timeout=30)
    conf = root / "slurm.conf"
    conf.write_text(CONF.format(root=root, ctld_port=_free_port(), slurmd_port=_free_port(), cpus=os.cpu_count() or 1,
                                memory_mb=_memory_mb()))
    env = {**os.environ, "SLURM_CONF": str(conf)}
    subprocess.run(["slurmctld", "-c", "-i"], env=env, check=False, capture_output=True, timeout=30)
    subprocess.run(["slurmd", "-N", "localhost"], env=env, check=False, capture_output=True, timeout=30)
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        state = subprocess.run(["sinfo", "-h", "-o", "%T"], env=env, capture_output=True, text=True, timeout=30)
        if state.stdout.strip() == "idle":
            return env
        time.sleep(0.5)
    stop(root, env)
    pytest.skip(f"SLURM did not start: munged: {_tail(root / 'log' / 'munged.log', 2)}; slurmctld: "
                f"{_tail(root / 'log' / 'slurmctld.log')}; slurmd: {_tail(root / 'log' / 'slurmd.log')}")


def stop(root: Path, env: dict) -> None:
    """Cancel every job of the test's SLURM, then stop slurmd, slurmctld and munged (each by its pid file)."""
    subprocess.run(["scancel", "--user", str(os.geteuid())], env=env, check=False, capture_output=True, timeout=30)
    for pid_file in (root / "slurmd.pid", root / "slurmctld.pid", root / "munge" / "munged.pid"):
        try:
            pid = int(pid_file.read_text().split()[0])
        except (OSError, ValueError, IndexError):
            continue
        try:
            os.kill(pid, signal.SIGTERM)
        except ProcessLookupError:
            continue
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline:
            try:
                os.kill(pid, 0)
            except ProcessLookupError:
                break
            time.sleep(0.2)
        else:
            os.kill(pid, signal.SIGKILL)


def jobs(env: dict) -> list[tuple[str, str]]:
    """Return ``(job id, state)`` of the jobs SLURM lists (pending, running, finishing)."""
    out = subprocess.run(["squeue", "-h", "-o", "%i %T"], env=env, capture_output=True, text=True, timeout=30).stdout
    return [tuple(line.split()[:2]) for line in out.splitlines() if line.strip()]


def job_state(env: dict, job: str) -> str:
    """Return SLURM's state of a job (``RUNNING``, ``TIMEOUT``, ``CANCELLED``, ...), while it still knows it."""
    out = subprocess.run(["scontrol", "show", "job", job], env=env, capture_output=True, text=True, timeout=30).stdout
    for word in out.split():
        if word.startswith("JobState="):
            return word.split("=", 1)[1]
    return "UNKNOWN"
