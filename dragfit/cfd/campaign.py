"""A campaign of CFD cases: the campaign file, each case's state on disk and its attempts (docs/cfd.md, "Campaigns").

A campaign file (TOML) names the cases, the ``dragfit cfd setup`` arguments of each and the
resources of its batch job::

    [defaults]
    np = 1                     # MPI ranks of each case (inside its worker) [-]
    walltime = "02:00:00"      # slurm, pbs: each job's wall-time limit (HH:MM:SS or D-HH:MM:SS)
    memory = "4GB"             # slurm, pbs: each job's memory
    [cluster]
    prologue = ["module load openfoam/v1912"]   # slurm, pbs: shell lines before the worker starts
    directives = ["--qos=normal"]               # slurm, pbs: extra scheduler directives
    max_attempts = 3                            # attempts without progress before a case fails
    interface = "ib0"                           # slurm, pbs: the network interface of the scheduler and workers
    [[case]]
    name = "A10-psi30"
    setup = "straight --arms 2 --offset 30 --motion sculling --amplitude 10 --omega 1 --cycles 2"
    np = 2                     # the case's own np, walltime, memory override the defaults

Everything a case is is in its folder ``OUT/<name>``: the arguments it was set up with
(``campaign-case.json``), the run summary of ``dragfit cfd run`` (``dragfit-run.json``), and the
campaign's attempts (``campaign-attempts.json``: one record per attempt, each with its own log
``campaign-run.<k>.log``). :func:`case_status` reads them into one row of ``--status``.
"""

from __future__ import annotations

import json
import os
import re
import shlex
import socket
import time
import tomllib
from dataclasses import dataclass, replace
from pathlib import Path

from dragfit.atomic import atomic_write
from dragfit.cfd import checkpoints
from dragfit.cfd.case_manifest import MANIFEST, RUN_SUMMARY, load_run_summary, read_case_manifest
from dragfit.errors import InputError
from dragfit.inputs import read_json_object, read_text
from dragfit.limits import check

CASE_RECORD = "campaign-case.json"
ATTEMPTS = "campaign-attempts.json"
#: attempts in a row that may end without the case's latest checkpoint moving on, before it fails
DEFAULT_MAX_ATTEMPTS = 3
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")
_WALLTIME = re.compile(r"(?:(\d+)-)?(\d{1,3}):([0-5]\d):([0-5]\d)")
_MEMORY = re.compile(r"(\d+(?:\.\d+)?)\s*([KMGT]i?B)", re.I)
_CONTROL = re.compile(r"[\x00-\x1f\x7f]")
#: arguments a case's setup may not hold: the campaign sets them, or they would not set up a case
_RESERVED = ("--out", "--np", "--force")
_NOT_SETUP = ("-h", "--help", "--json")


@dataclass(frozen=True)
class CampaignCase:
    """One case of a campaign.

    name : str               Folder name under the campaign's output folder.
    setup : tuple of str     ``dragfit cfd setup`` arguments, without ``--out`` and ``--np``.
    n_ranks : int            MPI ranks of the case's solver, inside its worker. [-]
    walltime : str or None   The wall-time limit of its batch job (``HH:MM:SS``); None: the campaign's.
    memory : str or None     The memory of its batch job (``8GB``); None: 2 GB a rank.
    """

    name: str
    setup: tuple[str, ...]
    n_ranks: int = 1
    walltime: str | None = None
    memory: str | None = None

    def record(self) -> dict:
        """Return the ``campaign-case.json`` record of the case (what it was set up with; not its job's limits)."""
        return {"name": self.name, "setup": list(self.setup), "np": self.n_ranks}

    @property
    def resources(self) -> tuple[int, str | None, str | None]:
        """Return ``(ranks, walltime, memory)``: the cases of one campaign that share a batch job's shape."""
        return self.n_ranks, self.walltime, self.memory


@dataclass(frozen=True)
class Campaign:
    """A campaign file: its cases and what its batch jobs run before the worker.

    prologue : tuple of str     Shell lines of each job before its worker starts (``module load ...``).
    directives : tuple of str   Extra scheduler directives of each job (``--qos=normal``: ``#SBATCH --qos=normal``).
    max_attempts : int          Attempts in a row without progress before a case fails. [-]
    interface : str or None     The network interface the scheduler and the workers talk on (``ib0``, ``lo``).
    """

    cases: tuple[CampaignCase, ...]
    prologue: tuple[str, ...] = ()
    directives: tuple[str, ...] = ()
    max_attempts: int = DEFAULT_MAX_ATTEMPTS
    interface: str | None = None


def plain(value, where: str) -> str:
    """Return ``value`` if it is a string without control characters (a newline would add lines to a job script)."""
    if not isinstance(value, str) or not value.strip():
        raise InputError(f"{where}: expected a non-empty string, got {value!r}")
    if _CONTROL.search(value):
        raise InputError(f"{where}: {value!r} holds a control character (a newline would add lines to the job "
                         "script); expected one line of text")
    return value


def walltime_seconds(text: str, where: str) -> int:
    """Return a wall-time limit ``HH:MM:SS`` or ``D-HH:MM:SS`` in seconds (> 0). [s]"""
    found = _WALLTIME.fullmatch(plain(text, where))
    if found is None:
        raise InputError(f"{where}: {text!r}; expected a wall time HH:MM:SS or D-HH:MM:SS, e.g. 04:00:00")
    days, hours, minutes, seconds = (int(v or 0) for v in found.groups())
    total = ((days * 24 + hours) * 60 + minutes) * 60 + seconds
    if total <= 0:
        raise InputError(f"{where}: {text!r}; expected a wall time > 0")
    return total


def memory_bytes(text: str, where: str) -> int:
    """Return a job's memory ``8GB``, ``512MiB`` in bytes (> 0). [B]"""
    found = _MEMORY.fullmatch(plain(text, where).strip())
    if found is None or float(found.group(1)) <= 0:
        raise InputError(f"{where}: {text!r}; expected a memory size such as 8GB or 512MiB")
    unit = found.group(2).upper()
    power = "KMGT".index(unit[0]) + 1
    return int(float(found.group(1)) * (1024 if "I" in unit else 1000) ** power)


def read_campaign(path) -> Campaign:
    """Return the campaign of a campaign file; :class:`InputError` naming the file and the field if malformed."""
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such campaign file")
    text = read_text(path, "a campaign file (TOML)", "campaign_bytes", error=InputError)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not a TOML campaign file ({exc})") from None
    unknown = set(data) - {"defaults", "cluster", "case"}
    if unknown:
        raise InputError(f"{path}: unknown tables {sorted(unknown)}; expected [defaults], [cluster] and [[case]]")
    defaults = _table(data, "defaults", {"np", "walltime", "memory"}, path)
    cluster = _table(data, "cluster", {"prologue", "directives", "max_attempts", "interface"}, path)
    entries = data.get("case", [])
    if not isinstance(entries, list) or not entries:
        raise InputError(f"{path}: no [[case]] entries; expected one per set-up")
    cases, seen = [], set()
    for i, entry in enumerate(entries, 1):
        case = _case(entry, defaults, f"{path}: case {i}")
        if case.name in seen:
            raise InputError(f"{path}: case {i}: name {case.name!r} appears twice; expected one case per name")
        seen.add(case.name)
        cases.append(case)
    lines = {key: tuple(plain(v, f"{path}: [cluster] {key}") for v in _strings(cluster.get(key, []), f"{path}: [cluster] {key}"))
             for key in ("prologue", "directives")}
    attempts = cluster.get("max_attempts", DEFAULT_MAX_ATTEMPTS)
    if isinstance(attempts, bool) or not isinstance(attempts, int) or not 1 <= attempts <= 100:
        raise InputError(f"{path}: [cluster] max_attempts {attempts!r}; expected a whole number in [1, 100]")
    interface = cluster.get("interface")
    if interface is not None and any(c.isspace() for c in plain(interface, f"{path}: [cluster] interface")):
        raise InputError(f"{path}: [cluster] interface {interface!r}; expected one interface name, e.g. ib0")
    return Campaign(tuple(cases), lines["prologue"], lines["directives"], attempts, interface)


def _table(data: dict, name: str, allowed: set, path: Path) -> dict:
    table = data.get(name, {})
    if not isinstance(table, dict) or set(table) - allowed:
        found = sorted(table) if isinstance(table, dict) else table
        raise InputError(f"{path}: [{name}]: expected only {', '.join(sorted(allowed))}, got {found!r}")
    return table


def _strings(value, where: str) -> list:
    if not isinstance(value, list):
        raise InputError(f"{where}: expected a list of strings, got {value!r}")
    return value


def _case(entry, defaults: dict, where: str) -> CampaignCase:
    """Return one ``[[case]]`` entry checked: its name, set-up arguments, ranks, wall time and memory."""
    fields = {"name", "setup", "np", "walltime", "memory"}
    if not isinstance(entry, dict) or set(entry) - fields or not {"name", "setup"} <= set(entry):
        raise InputError(f"{where}: expected the fields name, setup and optionally np, walltime, memory, got "
                         f"{sorted(entry) if isinstance(entry, dict) else entry!r}")
    name, setup = entry["name"], entry["setup"]
    if not isinstance(name, str) or not _NAME.fullmatch(name):
        raise InputError(f"{where}: name {name!r}; expected a folder name of letters, digits, '.', '_', '-'")
    where = f"{where} ({name})"
    if not isinstance(setup, str) or not setup.strip():
        raise InputError(f"{where}: setup: expected the 'dragfit cfd setup' arguments as a string")
    try:
        args = tuple(shlex.split(setup))
    except ValueError as exc:  # an unclosed quote
        raise InputError(f"{where}: setup: {exc}; expected arguments as a shell would split them") from None
    if any(a == flag or a.startswith(flag + "=") for a in args for flag in _RESERVED):
        raise InputError(f"{where}: setup: leave out --out, --np and --force; the campaign sets them")
    if any(a in _NOT_SETUP for a in args):
        raise InputError(f"{where}: setup: {', '.join(a for a in args if a in _NOT_SETUP)} sets up no case; expected "
                         "the arguments of a set-up")
    ranks = entry.get("np", defaults.get("np", 1))
    if isinstance(ranks, bool) or not isinstance(ranks, int) or ranks < 1:
        raise InputError(f"{where}: np {ranks!r}; expected a whole number >= 1")
    check("ranks", ranks, f"{where}: np")
    walltime, memory = entry.get("walltime", defaults.get("walltime")), entry.get("memory", defaults.get("memory"))
    if walltime is not None:
        walltime_seconds(walltime, f"{where}: walltime")
    if memory is not None:
        memory_bytes(memory, f"{where}: memory")
    return CampaignCase(name, args, ranks, walltime, memory)


def with_defaults(campaign: Campaign, walltime: str | None, memory: str | None) -> Campaign:
    """Return the campaign with ``walltime`` / ``memory`` for the cases whose file gives none (the command line's)."""
    cases = tuple(replace(c, walltime=c.walltime or walltime, memory=c.memory or memory) for c in campaign.cases)
    return replace(campaign, cases=cases)


# --- a case on disk ---------------------------------------------------------------------------

def case_state(folder: Path, case: CampaignCase) -> str:
    """Return ``"done"``, ``"set-up"`` (set up, not finished) or ``"new"`` for a case's folder.

    Raises :class:`InputError` if the folder was set up with other arguments than ``case``'s
    (the whole campaign is refused: it would mix two set-ups under one name).
    """
    folder = Path(folder)
    record = folder / CASE_RECORD
    if not record.exists():
        if folder.exists() and any(folder.iterdir()):
            raise InputError(f"{folder}: not empty and not a campaign case (no {CASE_RECORD}); expected a new "
                             f"or a campaign's folder")
        return "new"
    found = read_json_object(record, "the record of a campaign case")
    if found != case.record():
        raise InputError(f"{record}: set up as {found.get('setup')} with np {found.get('np')}; the campaign now asks "
                         f"for {list(case.setup)} with np {case.n_ranks}; expected the same (or a new name)")
    summary = folder / RUN_SUMMARY
    if summary.exists() and load_run_summary(summary).get("complete") is True:
        return "done"
    return "set-up"


def write_record(folder: Path, case: CampaignCase) -> None:
    """Write ``campaign-case.json``, the arguments the case was set up with."""
    with atomic_write(Path(folder) / CASE_RECORD) as handle:
        json.dump(case.record(), handle, indent=1)
        handle.write("\n")


def read_attempts(folder: Path) -> list[dict]:
    """Return the campaign's attempts of a case (``campaign-attempts.json``), oldest first; [] before the first."""
    path = Path(folder) / ATTEMPTS
    if not path.exists():
        return []
    doc = read_json_object(path, "the attempts of a campaign case")
    attempts = doc.get("attempts")
    if not isinstance(attempts, list) or not all(isinstance(a, dict) for a in attempts):
        raise InputError(f"{path}: field 'attempts': expected a list of attempt records")
    return attempts


def write_attempts(folder: Path, attempts: list[dict]) -> None:
    """Write ``campaign-attempts.json`` atomically (a Ctrl-C mid-write leaves the previous record)."""
    with atomic_write(Path(folder) / ATTEMPTS) as handle:
        json.dump({"schema": "dragfit.campaign-attempts/1", "attempts": attempts}, handle, indent=1)
        handle.write("\n")


def attempt_log(number: int) -> str:
    """Return the log name of a case's campaign attempt ``number`` (1, 2, ...): ``campaign-run.<k>.log``."""
    return f"campaign-run.{number}.log"


def progress_s(folder: Path) -> float:
    """Return how far a case is: the time of its latest whole checkpoint, its end time when done, else 0. [s]"""
    folder = Path(folder)
    manifest_path = folder / MANIFEST
    if not manifest_path.exists():
        return 0.0
    manifest = read_case_manifest(manifest_path)
    summary_path = folder / RUN_SUMMARY
    summary = load_run_summary(summary_path) if summary_path.exists() else {}
    if summary.get("complete") is True:
        return float(manifest["end_time_s"])
    try:
        return checkpoints.resume_point(folder, manifest, int(summary.get("n_ranks", 1))).time_s
    except InputError:
        return 0.0


def stalled(attempts: list[dict]) -> int:
    """Return how many of the latest finished attempts in a row ended without progress. [-]"""
    count = 0
    for attempt in reversed(attempts):
        if attempt.get("outcome") in ("running", None):
            continue
        if attempt.get("progress_to_s", 0.0) > attempt.get("progress_from_s", 0.0):
            break
        count += 1
    return count


def settle(folder: Path, attempts: list[dict]) -> list[dict]:
    """Return the attempts with every one still ``running`` (its worker killed: no record of its end) as ``lost``."""
    now = progress_s(folder)
    return [a | {"outcome": "lost", "progress_to_s": now,
                 "error": a.get("error") or "its worker or job ended before the case did (a wall time, a lost node, "
                                            "a killed worker)"}
            if a.get("outcome") == "running" else a for a in attempts]


def begin_attempt(folder: Path, resume: bool) -> tuple[list[dict], dict]:
    """Record a new attempt of a case (settling stale ones); return ``(attempts, the new attempt)``."""
    attempts = settle(folder, read_attempts(folder))
    attempt = {"attempt": len(attempts) + 1, "log": attempt_log(len(attempts) + 1), "host": socket.gethostname(),
               "pid": os.getpid(), "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "resume": resume,
               "progress_from_s": progress_s(folder), "outcome": "running"}
    attempts.append(attempt)
    write_attempts(folder, attempts)
    return attempts, attempt


def end_attempt(folder: Path, attempts: list[dict], attempt: dict, outcome: str, error: str | None = None) -> None:
    """Record how an attempt ended (``complete``, ``interrupted``, ``failed``) and how far the case got."""
    attempt.update(outcome=outcome, ended=time.strftime("%Y-%m-%dT%H:%M:%S%z"), progress_to_s=progress_s(folder))
    if error:
        attempt["error"] = error
    write_attempts(folder, attempts)


# --- the status table ---------------------------------------------------------------------------

STATUS_COLUMNS = ("case", "state", "t [s]", "done", "CPU [s]", "attempts", "last error")


def case_status(folder: Path, case: CampaignCase, max_attempts: int = DEFAULT_MAX_ATTEMPTS) -> dict:
    """Return a case's row of ``--status``: state, simulated time [s], fraction done [-], CPU [s], attempts, last error.

    state : ``new`` (no folder), ``set-up`` (never run), ``running`` (an attempt under way, or whose
    worker was lost without a trace), ``stopped`` (interrupted, will resume), ``failed`` (its last
    attempt failed), ``stalled`` (``max_attempts`` attempts in a row without progress: the campaign
    gives up on it), ``done``.
    """
    folder = Path(folder)
    state = case_state(folder, case)
    row = {"case": case.name, "state": state, "time_s": None, "fraction": None, "cpu_s": None, "attempts": 0,
           "last_error": None}
    if state == "new":
        return row
    attempts = read_attempts(folder)
    manifest = read_case_manifest(folder / MANIFEST) if (folder / MANIFEST).exists() else {}
    summary = load_run_summary(folder / RUN_SUMMARY) if (folder / RUN_SUMMARY).exists() else {}
    t = summary.get("end_time_s")
    live = simulated_time(folder)
    if attempts and attempts[-1].get("outcome") == "running" and live is not None:
        t = live
    end = manifest.get("end_time_s")
    errors = [a["error"] for a in attempts if a.get("error")]
    row.update(time_s=t, fraction=(t / end if t is not None and end else None), cpu_s=summary.get("cpu_s"),
               attempts=len(attempts), last_error=errors[-1] if errors else None)
    if state == "done":
        return row
    last = attempts[-1].get("outcome") if attempts else None
    if stalled(attempts) >= max_attempts:
        row["state"] = "stalled"
    elif last is not None:
        row["state"] = {"running": "running", "interrupted": "stopped", "lost": "stopped",
                        "failed": "failed"}.get(last, "set-up")
    return row


def status_table(rows: list[dict]) -> str:
    """Return the rows of :func:`case_status` as one aligned text table (a header line, a line per case)."""
    def cell(row: dict) -> list[str]:
        return [row["case"], row["state"], "-" if row["time_s"] is None else f"{row['time_s']:.5g}",
                "-" if row["fraction"] is None else f"{100 * row['fraction']:.0f} %",
                "-" if row["cpu_s"] is None else f"{row['cpu_s']:.0f}", str(row["attempts"]),
                " ".join((row["last_error"] or "-").split())]
    lines = [list(STATUS_COLUMNS)] + [cell(r) for r in rows]
    widths = [max(len(line[i]) for line in lines) for i in range(len(STATUS_COLUMNS) - 1)]
    return "\n".join("  ".join(v.ljust(w) for v, w in zip(line, widths)) + "  " + line[-1] for line in lines) + "\n"


_SIM_TIME = re.compile(r"^Time = (\S+)\s*$", re.M)


def simulated_time(folder: Path) -> float | None:
    """Return the last simulated time in a case's latest solver log, or None before the solver starts. [s]"""
    logs = checkpoints.solver_logs(Path(folder))
    if not logs:
        return None
    with open(logs[-1], "rb") as handle:  # the tail is enough: the log grows by a few lines a step
        handle.seek(0, 2)
        handle.seek(max(handle.tell() - 20000, 0))
        times = _SIM_TIME.findall(handle.read().decode(errors="replace"))
    return float(times[-1]) if times else None
