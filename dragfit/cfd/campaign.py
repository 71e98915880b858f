"""A campaign of CFD cases: a set of set-ups, each run once, resumable, on a Dask cluster.

A campaign file (TOML) names the cases and the ``dragfit cfd setup`` arguments of each
(docs/cfd.md, "Campaigns")::

    [defaults]
    np = 1                                  # MPI ranks of each case (inside its worker)
    [[case]]
    name = "A10-psi30"
    setup = "straight --arms 2 --offset 30 --motion sculling --amplitude 10 --omega 1 --cycles 2 --resolution=-2"

:func:`run_campaign` sets up every case not yet set up into ``OUT/<name>`` and runs every case
not yet finished, one case per Dask worker (a worker of one thread, so a case's MPI ranks run
inside it), and reports progress (cases done, each running case's simulated time) through a
callback. A case is done when its ``dragfit-run.json`` says ``"complete": true``; a campaign
stopped at any point and started again runs the rest (a case stopped mid-run is run again
from its start: the solver restarts from the case's initial state). Each case folder keeps the
arguments it was set up with (``campaign-case.json``); a campaign file whose arguments for a
case changed is refused for that case rather than mixing two set-ups.

Clusters (:func:`make_cluster`): ``local`` (a ``LocalCluster`` on this machine, the default),
``slurm`` and ``pbs`` (``dask_jobqueue``'s ``SLURMCluster`` / ``PBSCluster``: one batch job per
worker, ``cores`` = the cases' ranks, so a job holds one case and its ranks).
"""

from __future__ import annotations

import ctypes
import json
import re
import shlex
import signal
import subprocess
import sys
import time
import tomllib
import uuid
from dataclasses import dataclass
from pathlib import Path

from dragfit.atomic import atomic_write
from dragfit.cfd import openfoam_run
from dragfit.cfd.case_manifest import RUN_SUMMARY
from dragfit.cfd.collect import collect
from dragfit.errors import InputError

CASE_RECORD = "campaign-case.json"
CLUSTERS = ("local", "slurm", "pbs")
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*$")
_SIM_TIME = re.compile(r"^Time = (\S+)\s*$", re.M)


@dataclass(frozen=True)
class CampaignCase:
    """One case of a campaign.

    name : str               Folder name under the campaign's output folder.
    setup : tuple of str     ``dragfit cfd setup`` arguments, without ``--out`` and ``--np``.
    n_ranks : int            MPI ranks of the case's solver, inside its worker. [-]
    """

    name: str
    setup: tuple[str, ...]
    n_ranks: int = 1

    def record(self) -> dict:
        """Return the ``campaign-case.json`` record of the case."""
        return {"name": self.name, "setup": list(self.setup), "np": self.n_ranks}


def read_campaign(path) -> list[CampaignCase]:
    """Return the cases of a campaign file; :class:`InputError` naming the file and the field if malformed."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"{path}: no such campaign file") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not a TOML campaign file ({exc})") from None
    unknown = set(data) - {"defaults", "case"}
    if unknown:
        raise InputError(f"{path}: unknown tables {sorted(unknown)}; expected [defaults] and [[case]]")
    defaults = data.get("defaults", {})
    if not isinstance(defaults, dict) or set(defaults) - {"np"}:
        raise InputError(f"{path}: [defaults]: expected only 'np', got {sorted(defaults) if isinstance(defaults, dict) else defaults!r}")
    entries = data.get("case", [])
    if not isinstance(entries, list) or not entries:
        raise InputError(f"{path}: no [[case]] entries; expected one per set-up")
    cases, seen = [], set()
    for i, entry in enumerate(entries, 1):
        where = f"{path}: case {i}"
        if not isinstance(entry, dict) or set(entry) - {"name", "setup", "np"} or not {"name", "setup"} <= set(entry):
            raise InputError(f"{where}: expected the fields name, setup and optionally np, got "
                             f"{sorted(entry) if isinstance(entry, dict) else entry!r}")
        name, setup = entry["name"], entry["setup"]
        if not isinstance(name, str) or not _NAME.match(name):
            raise InputError(f"{where}: name {name!r}; expected a folder name of letters, digits, '.', '_', '-'")
        if name in seen:
            raise InputError(f"{where}: name {name!r} appears twice; expected one case per name")
        seen.add(name)
        if not isinstance(setup, str) or not setup.strip():
            raise InputError(f"{where} ({name}): setup: expected the 'dragfit cfd setup' arguments as a string")
        args = tuple(shlex.split(setup))
        if any(a == flag or a.startswith(flag + "=") for a in args for flag in ("--out", "--np", "--force")):
            raise InputError(f"{where} ({name}): setup: leave out --out, --np and --force; the campaign sets them")
        ranks = entry.get("np", defaults.get("np", 1))
        if isinstance(ranks, bool) or not isinstance(ranks, int) or ranks < 1:
            raise InputError(f"{where} ({name}): np {ranks!r}; expected a whole number >= 1")
        cases.append(CampaignCase(name, args, ranks))
    return cases


def case_state(folder: Path, case: CampaignCase) -> str:
    """Return ``"done"``, ``"set-up"`` (set up, not finished) or ``"new"`` for a case's folder.

    Raises :class:`InputError` if the folder was set up with other arguments than ``case``'s.
    """
    record = folder / CASE_RECORD
    if not record.is_file():
        if folder.exists() and any(folder.iterdir()):
            raise InputError(f"{folder}: not empty and not a campaign case (no {CASE_RECORD}); expected a new "
                             f"or a campaign's folder")
        return "new"
    found = json.loads(record.read_text(encoding="utf-8"))
    if found != case.record():
        raise InputError(f"{record}: set up as {found['setup']} with np {found.get('np')}; the campaign now asks "
                         f"for {list(case.setup)} with np {case.n_ranks}; expected the same (or a new name)")
    summary = folder / RUN_SUMMARY
    if summary.is_file() and json.loads(summary.read_text(encoding="utf-8")).get("complete") is True:
        return "done"
    return "set-up"


def execute(case: CampaignCase, folder: str, setup, collect_to: str | None = None, runner=None) -> dict:
    """Set up (if needed) and run one case in ``folder``; return its run summary (runs in a worker).

    setup : callable(case, folder) that writes the case (the CLI's ``dragfit cfd setup``).
    collect_to : a folder to :func:`dragfit.cfd.collect.collect` the finished run into, or None.
    runner : callable(folder, n_ranks=...) -> run summary; default :func:`run_in_process_group`
        (``dragfit cfd run`` in a process of its own).
    """
    folder = Path(folder)
    run_case = runner or run_in_process_group
    if case_state(folder, case) == "new":
        setup(case, folder)
        with atomic_write(folder / CASE_RECORD) as handle:
            json.dump(case.record(), handle, indent=1)
            handle.write("\n")
    summary = run_case(folder, n_ranks=case.n_ranks)
    if collect_to is not None:
        collect(folder, Path(collect_to) / case.name)
    return summary


RUN_LOG = "campaign-run.log"  # a case's `dragfit cfd run` progress, in its folder


def run_in_process_group(folder, n_ranks: int = 1) -> dict:
    """Run ``dragfit cfd run FOLDER --np N`` as a process of its own; return its run summary.

    A process of its own, not :func:`dragfit.cfd.openfoam_run.run_case` in the worker's thread:
    there it gets the signal handling of a main thread (SIGTERM stops the solver's ranks and marks
    the case incomplete), and on Linux it is sent SIGTERM when the worker dies (prctl
    PR_SET_PDEATHSIG), so a stopped campaign leaves no solver running. Its progress goes to
    ``FOLDER/campaign-run.log``. Raises :class:`openfoam_run.SolverRunError` with the log's last
    line if it fails.
    """
    folder = Path(folder)
    argv = [sys.executable, "-m", "dragfit", "cfd", "run", str(folder), "--np", str(int(n_ranks))]
    with open(folder / RUN_LOG, "w", encoding="utf-8") as log:
        code = subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=log, preexec_fn=_die_with_parent,
                              check=False).returncode
    if code != 0:
        lines = (folder / RUN_LOG).read_text(encoding="utf-8", errors="replace").strip().splitlines()
        raise openfoam_run.SolverRunError(f"{folder.name}: dragfit cfd run exited {code}: "
                                          f"{lines[-1] if lines else 'no output'} (see {folder / RUN_LOG})")
    return json.loads((folder / RUN_SUMMARY).read_text(encoding="utf-8"))


def _die_with_parent() -> None:
    """In the child before exec: ask Linux for SIGTERM when the parent thread dies (elsewhere: nothing)."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG = 1
    except (OSError, AttributeError):
        pass


def simulated_time(folder: Path) -> float | None:
    """Return the last simulated time in a case's solver log, or None before the solver starts. [s]"""
    log = folder / "log.pimpleFoam"
    if not log.is_file():
        return None
    with open(log, "rb") as handle:  # the tail is enough: the log grows by a few lines a step
        handle.seek(0, 2)
        handle.seek(max(handle.tell() - 20000, 0))
        times = _SIM_TIME.findall(handle.read().decode(errors="replace"))
    return float(times[-1]) if times else None


def run_campaign(cases, out, client, setup, report=None, collect_to=None, poll: float = 30.0,
                 runner=None) -> dict:
    """Run every case of a campaign not yet done on ``client``; return ``{name: state or summary}``.

    cases : list of :class:`CampaignCase`;  out : the folder of the case folders.
    client : a ``dask.distributed.Client`` (one case per worker: workers of one thread).
    setup : callable(case, folder), picklable (a module-level function), that writes a case.
    report : callable(str) for progress lines (the CLI prints them on stderr).
    poll : seconds between progress reports of the running cases. [s]
    runner : the solver run of :func:`execute` (default OpenFOAM's).
    Raises the first case's error after the others have finished (a failed case stops only itself).
    """
    from dask.distributed import as_completed  # noqa: PLC0415 - dask is an optional dependency

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    say = report or (lambda message: None)
    states = {case.name: case_state(out / case.name, case) for case in cases}
    todo = [case for case in cases if states[case.name] != "done"]
    say(f"campaign: {len(cases)} cases, {len(cases) - len(todo)} done already, {len(todo)} to run")
    # a fresh key per submission: the scheduler would hand back an earlier, failed run of the same key
    futures = {client.submit(execute, case, str(out / case.name), setup, collect_to, runner,
                             key=f"case-{case.name}-{uuid.uuid4().hex[:8]}"): case for case in todo}
    started, results, failures = time.monotonic(), dict(states), []
    pending = as_completed(futures)
    while not pending.is_empty():
        batch = pending.next_batch(block=False) if pending.has_ready() else []
        for future in batch:
            case = futures[future]
            try:
                summary = future.result()
            except Exception as exc:  # noqa: BLE001 - reported per case, re-raised at the end
                failures.append((case.name, exc))
                results[case.name] = f"failed: {exc}"
                say(f"campaign: {case.name} failed: {exc}")
                continue
            results[case.name] = summary
            done = sum(1 for v in results.values() if v == "done" or isinstance(v, dict))
            say(f"campaign: {case.name} done ({summary.get('cells')} cells, {summary.get('steps')} steps, "
                f"{summary.get('cpu_s', 0):.0f} s CPU, {summary.get('wall_total_s', 0):.0f} s wall); "
                f"{done} of {len(cases)} done, {time.monotonic() - started:.0f} s since the start")
        if batch:
            continue
        running = [(futures[f].name, simulated_time(out / futures[f].name)) for f in futures if f.status == "pending"]
        active = [f"{name} t = {t:.4g} s" for name, t in running if t is not None]
        if active:
            say("campaign: running " + ", ".join(active))
        time.sleep(poll)
    if failures:
        name, exc = failures[0]
        raise exc.__class__(f"campaign: {len(failures)} of {len(todo)} cases failed; first {name}: {exc}") from exc
    return results


def make_cluster(kind: str = "local", workers: int = 1, cores: int = 1, **options):
    """Return a Dask cluster of ``workers`` one-case workers: ``local``, ``slurm`` or ``pbs``.

    cores : CPU cores a worker holds (the cases' MPI ranks). [-]
    options : for ``slurm`` / ``pbs``, passed to ``dask_jobqueue`` (``queue``, ``account``,
        ``walltime``, ``memory``, ``job_extra_directives``, ``job_script_prologue``, ...); the
        worker is one process of one thread (one case at a time), ``cores`` cores reserved for
        its ranks. The cluster is not scaled: the caller scales it (``cluster.scale(jobs=N)``).
    """
    if kind not in CLUSTERS:
        raise InputError(f"cluster: expected one of {', '.join(CLUSTERS)}, got {kind!r}")
    if kind == "local":
        from dask.distributed import LocalCluster  # noqa: PLC0415 - optional dependency

        # one thread per worker: one case at a time; the case's ranks are processes of their own
        return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, **options)
    try:
        import dask_jobqueue  # noqa: PLC0415 - optional dependency
    except ImportError:
        raise InputError(f"cluster {kind}: needs dask-jobqueue (pip install 'dragfit[cluster]')") from None
    memory = options.pop("memory", f"{2 * cores}GB")
    # a job holds one worker of one thread (one case at a time) and reserves `cores` cores for its ranks
    if kind == "slurm":
        return dask_jobqueue.SLURMCluster(cores=1, processes=1, memory=memory, job_cpu=cores, **options)
    return dask_jobqueue.PBSCluster(cores=1, processes=1, memory=memory,
                                    resource_spec=f"select=1:ncpus={cores}:mem={memory}", **options)
