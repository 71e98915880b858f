"""Running a campaign on Dask until every case is done, resumed across stops (docs/cfd.md, "Campaigns").

:func:`run_campaign` submits every case not yet done, one case per Dask worker, and watches them:
a case whose attempt ends without finishing it (its job's wall time, a lost worker, a Ctrl-C of
the worker, a solver that failed) is submitted again, and :func:`execute` resumes it from its
latest whole checkpoint (:mod:`dragfit.cfd.checkpoints`); a case whose latest
``max_attempts`` attempts made no progress fails with the reason of the last. Every attempt is
recorded in the case's folder (:mod:`dragfit.cfd.campaign`), with a log of its own.
"""

from __future__ import annotations

import logging
import subprocess
import sys
import time
import uuid
from pathlib import Path

from dragfit.cfd import checkpoints, openfoam_run
from dragfit.cfd.campaign import (DEFAULT_MAX_ATTEMPTS, begin_attempt, case_state, end_attempt, read_attempts,
                                  simulated_time, stalled, write_record)
from dragfit.cfd.case_manifest import COLLECTED_SUMMARY, RUN_SUMMARY, load_run_summary, read_case_manifest
from dragfit.cfd.collect import collect
from dragfit.errors import DragfitError, InputError
from dragfit.inputs import read_text


class CaseFailed(DragfitError, RuntimeError):
    """A campaign case that cannot finish: its set-up failed, or attempts in a row made no progress."""


class CaseStopped(DragfitError, RuntimeError):
    """A case's attempt that ended before the case (a signal, a failed solver): the campaign tries again.

    code : the exit code of its ``dragfit cfd run`` (130: stopped by a signal, with its state written).
    """

    def __init__(self, message: str, code: int | None = None):
        super().__init__(message)
        self.code = code


class CampaignFailed(DragfitError, RuntimeError):
    """A campaign that ended with cases failed; the message names each case and its log."""


class _QuietComputeFailed(logging.Filter):
    """Drop distributed's records of a failed case: the worker's "Compute Failed" (a traceback a case) and the
    scheduler's "marked as failed because ... workers died"; the campaign says each in one line."""

    def filter(self, record: logging.LogRecord) -> bool:
        text = str(record.msg)
        return not (text.startswith("Compute Failed") or "marked as failed because" in text)


def quiet_worker_logs(name: str = "distributed.worker") -> None:
    """Install :class:`_QuietComputeFailed` on a logger of distributed (once per process)."""
    logger = logging.getLogger(name)
    if not any(isinstance(f, _QuietComputeFailed) for f in logger.filters):
        logger.addFilter(_QuietComputeFailed())


def execute(case, folder: str, setup, collect_to: str | None = None, runner=None,
            max_attempts: int = DEFAULT_MAX_ATTEMPTS) -> dict:
    """Set up (if needed), run or resume one case in ``folder``; return its run summary (runs in a worker).

    setup : callable(case, folder) that writes the case (the CLI's ``dragfit cfd setup``).
    collect_to : a folder to :func:`dragfit.cfd.collect.collect` the finished run into, or None.
    runner : callable(folder, n_ranks=, resume=, log=) -> run summary; default :func:`run_in_process_group`.
    Raises :class:`CaseFailed` (do not try again) or :class:`CaseStopped` (try again).
    """
    quiet_worker_logs()
    folder = Path(folder)
    run = runner or run_in_process_group
    state = case_state(folder, case)
    if state == "new":
        try:
            setup(case, folder)
        except InputError as exc:
            raise CaseFailed(f"{case.name}: set-up failed: {exc}") from None
        write_record(folder, case)
    elif state == "done":
        return _collected(load_run_summary(folder / RUN_SUMMARY), folder, case, collect_to)
    earlier = read_attempts(folder)
    if stalled(earlier) >= max_attempts:
        raise CaseFailed(_stall_message(case.name, folder, earlier))
    resume = resumable(folder)
    attempts, attempt = begin_attempt(folder, resume)
    try:
        summary = run(folder, n_ranks=case.n_ranks, resume=resume, log=folder / attempt["log"])
    except BaseException as exc:
        stopped = isinstance(exc, KeyboardInterrupt) or getattr(exc, "code", None) == 130
        outcome = "interrupted" if stopped else "failed"
        end_attempt(folder, attempts, attempt, outcome, " ".join(str(exc).split()) or type(exc).__name__)
        if stalled(attempts) >= max_attempts:
            raise CaseFailed(_stall_message(case.name, folder, attempts)) from None
        raise
    end_attempt(folder, attempts, attempt, "complete" if summary.get("complete") else "interrupted")
    return _collected(summary, folder, case, collect_to)


def _collected(summary: dict, folder: Path, case, collect_to) -> dict:
    if collect_to is not None:
        collect(folder, Path(collect_to) / case.name)
    return summary


def _stall_message(name: str, folder: Path, attempts: list[dict]) -> str:
    last = attempts[-1]
    error = last.get("error") or last.get("outcome")
    return (f"{name}: {stalled(attempts)} attempts in a row without progress (the latest checkpoint stayed at "
            f"t = {last.get('progress_to_s', 0):.5g} s); last: {error}"
            + ("" if "(see " in error else f" (see {folder / last.get('log', '')})"))


def resumable(folder: Path) -> bool:
    """Return True if the case can continue from a checkpoint (else it runs from the start, meshing first)."""
    summary_path = folder / RUN_SUMMARY
    summary = load_run_summary(summary_path) if summary_path.exists() else {}
    try:
        checkpoints.resume_point(folder, read_case_manifest(folder / "dragfit-case.json"),
                                 int(summary.get("n_ranks", 1)))
    except InputError:
        return False
    return True


def run_in_process_group(folder, n_ranks: int = 1, resume: bool = False, log=None) -> dict:
    """Run ``dragfit cfd run FOLDER --np N [--resume]`` as a process of its own; return its run summary.

    A process of its own, not :func:`dragfit.cfd.openfoam_run.run_case` in the worker's thread:
    there it gets the signal handling of a main thread (SIGTERM stops the solver's ranks and marks
    the case incomplete), and on Linux it is sent SIGTERM when the worker dies (PR_SET_PDEATHSIG),
    so a stopped campaign leaves no solver running. Its progress goes to ``log``. Raises
    :class:`CaseStopped` with the log's last line if it ends before the case.
    """
    folder = Path(folder)
    log = Path(log) if log is not None else folder / "campaign-run.log"
    argv = [sys.executable, "-m", "dragfit", "cfd", "run", str(folder), "--np", str(int(n_ranks))]
    with open(log, "w", encoding="utf-8") as handle:
        code = subprocess.run(argv + (["--resume"] if resume else []), stdout=subprocess.DEVNULL, stderr=handle,
                              stdin=subprocess.DEVNULL, preexec_fn=openfoam_run.die_with_parent,
                              check=False).returncode
    if code != 0:
        lines = read_text(log, "a campaign attempt's log", error=InputError).strip().splitlines()
        last = lines[-1] if lines else "no output"
        raise CaseStopped(f"{folder.name}: dragfit cfd run exited {code}: {last}"
                          + ("" if "(see " in last else f" (see {log})"), code)
    return load_run_summary(folder / RUN_SUMMARY)


def run_campaign(cases, out, clients, setup, report=None, collect_to=None, poll: float = 30.0, runner=None,
                 max_attempts: int = DEFAULT_MAX_ATTEMPTS) -> dict:
    """Run every case of a campaign until each is done or failed; return ``{name: "done" or its summary}``.

    cases : list of :class:`dragfit.cfd.campaign.CampaignCase`;  out : the folder of the case folders.
    clients : a ``dask.distributed.Client``, or ``{resources: client}`` (one cluster per job shape,
        :attr:`CampaignCase.resources`); workers of one thread: one case per worker.
    setup : callable(case, folder), picklable (a module-level function), that writes a case.
    report : callable(str) for progress lines (the CLI prints them on stderr).
    poll : seconds between progress reports of the running cases. [s]
    runner : the solver run of :func:`execute` (default ``dragfit cfd run`` in a process of its own).
    Raises :class:`CampaignFailed` naming every failed case once the others have finished.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    quiet_worker_logs("distributed.scheduler")
    say = report or (lambda message: None)
    states = {case.name: case_state(out / case.name, case) for case in cases}
    todo = [case for case in cases if states[case.name] != "done"]
    say(f"campaign: {len(cases)} cases, {len(cases) - len(todo)} done already, {len(todo)} to run")
    results = {name: state for name, state in states.items() if state == "done"}
    if collect_to is not None:  # the cases done before: collected now if not yet
        for case in cases:
            if states[case.name] == "done" and not (Path(collect_to) / case.name / COLLECTED_SUMMARY).exists():
                collect(out / case.name, Path(collect_to) / case.name)
                say(f"campaign: {case.name} collected into {Path(collect_to) / case.name}")
    pick = clients if isinstance(clients, dict) else None

    def submit(case):
        client = clients if pick is None else pick[case.resources]
        # a fresh key per submission: the scheduler would hand back an earlier, failed run of the same key
        return client.submit(execute, case, str(out / case.name), setup, collect_to, runner, max_attempts,
                             key=f"case-{case.name}-{uuid.uuid4().hex[:8]}", pure=False)

    futures = {submit(case): case for case in todo}
    begun = {case.name: len(read_attempts(out / case.name)) if states[case.name] != "new" else 0 for case in todo}
    lost = {case.name: 0 for case in todo}  # submissions in a row that left no attempt (the worker died first)
    started, last_report, failures = time.monotonic(), time.monotonic(), []
    while futures:
        for future in [f for f in futures if f.done()]:
            case = futures.pop(future)
            outcome = _outcome(future)
            if isinstance(outcome, dict):
                results[case.name] = outcome
                done = len(results)
                say(f"campaign: {case.name} done ({outcome.get('cells')} cells, {outcome.get('steps')} steps, "
                    f"{len(outcome.get('attempts') or [1])} solver run(s), {outcome.get('cpu_s', 0):.0f} s CPU); "
                    f"{done} of {len(cases)} done, {time.monotonic() - started:.0f} s since the start")
                continue
            attempts = read_attempts(out / case.name) if (out / case.name).exists() else []
            lost[case.name] = lost[case.name] + 1 if len(attempts) == begun[case.name] else 0
            begun[case.name] = len(attempts)
            if lost[case.name] >= max_attempts:
                outcome = CaseFailed(f"{case.name}: {lost[case.name]} submissions in a row lost before the case "
                                     f"started ({outcome})")
            if isinstance(outcome, CaseFailed):
                failures.append((case.name, str(outcome)))
                say(f"campaign: {case.name} failed: {outcome}")
                continue
            say(f"campaign: {case.name}: attempt {len(attempts)} ended ({' '.join(str(outcome).split())}); "
                "submitted again, to resume")
            futures[submit(case)] = case
        if time.monotonic() - last_report >= poll:
            last_report = time.monotonic()
            active = [f"{c.name} t = {t:.4g} s" for c in futures.values()
                      if (t := simulated_time(out / c.name)) is not None]
            if active:
                say("campaign: running " + ", ".join(active))
        time.sleep(min(poll, 0.5))
    if failures:
        raise CampaignFailed(f"campaign: {len(failures)} of {len(cases)} cases failed: "
                             + "; ".join(why for _, why in failures))
    return results


class _WorkerLost(DragfitError, RuntimeError):
    """A case's task that ended without an answer from its worker (the worker died or its job ended)."""


def _outcome(future):
    """Return a finished future's run summary, or the error that ended it (never raised, never a traceback)."""
    try:
        return future.result()
    except (CaseFailed, CaseStopped) as exc:
        return exc
    except InputError as exc:  # a folder or a record that cannot be used: the user's to mend
        return CaseFailed(str(exc))
    except Exception as exc:  # noqa: BLE001 - KilledWorker, CommClosedError, a cancelled task: the worker is gone
        return _WorkerLost(f"its worker was lost ({type(exc).__name__}: {' '.join(str(exc).split())[:200]})")
