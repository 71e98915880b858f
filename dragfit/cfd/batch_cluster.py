"""The Dask clusters a campaign runs on: a LocalCluster, or batch jobs through dask-jobqueue (docs/cfd.md, "Campaigns").

``local``: a ``LocalCluster`` of one-thread workers on this machine. ``slurm`` / ``pbs``: one batch
job per worker (``SLURMCluster`` / ``PBSCluster``), the job shaped for one case: one worker of one
thread, ``np`` cores for the case's MPI ranks, its wall time and memory. Cases whose resources
differ get a cluster each (:func:`job_cluster`), so no job books the largest ``np`` of the campaign.

A job ends at its wall time, and dask-jobqueue does not replace a job that ended under
``cluster.scale``; as its documentation advises for wall times, the workers get a ``--lifetime``
a margin short of the wall time (:func:`worker_lifetime`: they leave on their own, their case
stopped cleanly and resumed elsewhere) and the cluster is ``adapt``-ed to the cases left, which
submits a new job whenever one ends.
"""

from __future__ import annotations

import shutil
import signal

from dragfit.cfd.campaign import memory_bytes, plain, walltime_seconds
from dragfit.errors import InputError, ParameterError

CLUSTERS = ("local", "slurm", "pbs")
#: the wall-time limit of a job when neither the command line nor the campaign file gives one
DEFAULT_WALLTIME = "01:00:00"
#: the submit command each batch cluster needs on PATH
SUBMIT = {"slurm": "sbatch", "pbs": "qsub"}
MEMORY_PER_RANK = 2 * 1000 ** 3  # [B] a job's memory when none is given: 2 GB a rank
#: the folder, in the campaign's output folder, of the batch jobs' own output (no case name starts with '.')
JOB_LOGS = ".dragfit-jobs"


def worker_lifetime(walltime_s: int) -> int:
    """Return a worker's ``--lifetime`` for a job of ``walltime_s``: 20 % short of it, 10 s to 5 min. [s]

    The margin lets the worker stop its case's solver (SIGTERM: the ranks stopped, the summary
    written) and leave before the scheduler kills the job.
    """
    margin = min(300, max(10, walltime_s // 5))
    return max(walltime_s - margin, 1)


def check_submit(kind: str, which=shutil.which) -> None:
    """Raise :class:`InputError` if the batch cluster's submit command is not on PATH (the campaign would wait forever)."""
    command = SUBMIT.get(kind)
    if command and which(command) is None:
        raise ParameterError("cluster", f" {kind}: {command} not found on PATH; run the campaign where {command} works "
                             "(a login node of the cluster), or on the local one")


def import_jobqueue():
    """Return the ``dask_jobqueue`` module, this process's SIGINT handler kept (its import replaces it)."""
    handler = signal.getsignal(signal.SIGINT)
    try:
        import dask_jobqueue  # noqa: PLC0415 - an optional dependency
    except ImportError:
        raise InputError("cluster slurm|pbs: needs dask-jobqueue (pip install 'dragfit[cluster]')") from None
    finally:
        if handler is not None and signal.getsignal(signal.SIGINT) is not handler:
            signal.signal(signal.SIGINT, handler)  # Ctrl-C stays a KeyboardInterrupt: exit 130
    return dask_jobqueue


def make_cluster(kind: str = "local", workers: int = 1, **options):
    """Return a ``LocalCluster`` of ``workers`` one-thread workers (``kind`` ``local``); see :func:`job_cluster`."""
    if kind != "local":
        raise InputError(f"cluster: expected local here, got {kind!r}; batch clusters come from job_cluster")
    from dask.distributed import LocalCluster  # noqa: PLC0415 - an optional dependency

    # one thread per worker: one case at a time; the case's ranks are processes of their own
    return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, **options)


def job_cluster(kind: str, n_ranks: int, walltime: str | None = None, memory: str | None = None, *,
                queue: str | None = None, account: str | None = None, prologue=(), directives=(),
                **options):
    """Return a dask-jobqueue cluster whose jobs each hold one case of ``n_ranks`` ranks (not scaled yet).

    walltime : ``HH:MM:SS`` [-]; default :data:`DEFAULT_WALLTIME`. memory : ``8GB``; default 2 GB a rank.
    prologue : shell lines before the worker starts; directives : extra scheduler directives.
    options : passed to the cluster (``scheduler_options``, ...).
    """
    if kind not in SUBMIT:
        raise InputError(f"cluster: expected one of {', '.join(SUBMIT)}, got {kind!r}")
    jobqueue = import_jobqueue()
    walltime = walltime or DEFAULT_WALLTIME
    seconds = walltime_seconds(walltime, "walltime")
    memory = memory or f"{MEMORY_PER_RANK * n_ranks // 1000 ** 3}GB"
    memory_bytes(memory, "memory")
    for name, value in (("queue", queue), ("account", account)):
        if value is not None and any(c.isspace() for c in plain(value, name)):
            raise InputError(f"{name}: {value!r} holds white space; expected one name")
    common = {"cores": 1, "processes": 1, "memory": memory, "walltime": walltime, "queue": queue, "account": account,
              "job_script_prologue": [plain(line, "prologue") for line in prologue],
              "job_extra_directives": [plain(line, "directives") for line in directives],
              "worker_extra_args": ["--lifetime", f"{worker_lifetime(seconds)}s"], "job_name": "dragfit-case"}
    # a job holds one worker of one thread (one case at a time) and reserves n_ranks cores for its ranks
    if kind == "slurm":
        return jobqueue.SLURMCluster(job_cpu=n_ranks, **common, **options)
    return jobqueue.PBSCluster(resource_spec=f"select=1:ncpus={n_ranks}:mem={memory}", **common, **options)
