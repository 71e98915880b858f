"""Running a case written by :mod:`dragfit.cfd.openfoam_case` with the OpenFOAM v1912 tools.

:func:`run_case` runs blockMesh, surfaceFeatureExtract, snappyHexMesh, (topoSet for MRF),
checkMesh, (decomposePar) and pimpleFoam in the case folder, keeps every tool's output as
``CASE/log.<tool>``, streams the solver's progress (simulated time, step, Courant number) to
a callback (with an ETA), stops with a clear error when checkMesh fails, and writes a summary
``CASE/dragfit-run.json`` (cells, checkMesh result, steps, wall times, ``complete``).

Ctrl-C (SIGINT), SIGTERM or SIGHUP stop the running tool and, for ``mpirun``, every rank: each tool
runs in a process group of its own, which gets SIGINT, then SIGTERM, then SIGKILL. What the solver wrote
stays; the summary says ``"complete": false`` and where it stopped; :class:`RunInterrupted`
(a KeyboardInterrupt, exit code 130 at the command line) says "interrupted at t = ... of ...".
Every tool also gets SIGTERM from Linux if dragfit itself dies (PR_SET_PDEATHSIG), so not even a
SIGKILL of dragfit leaves a solver running.

``run_case(..., resume=True)`` (``dragfit cfd run --resume``) continues a stopped run from its
latest whole checkpoint (:mod:`dragfit.cfd.checkpoints`) without meshing again; the summary's
``attempts`` lists every run of the solver, each with its own log (docs/cfd.md, "Checkpoints and
resuming").

``WM_PROJECT_DIR`` is set to ``/usr/share/openfoam`` (the Debian package) unless the
environment already has one; the package's ``etc/bashrc`` is not needed.
"""

from __future__ import annotations

import contextlib
import ctypes
import json
import os
import re
import resource
import shutil
import signal
import subprocess
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dragfit.atomic import atomic_write, set_aside
from dragfit.cfd import checkpoints
from dragfit.cfd.case_manifest import MANIFEST, RUN_SUMMARY, load_run_summary
from dragfit.cfd.foam_dict import foam_file
from dragfit.cfd.openfoam_case import decompose_dict, read_manifest
from dragfit.cfd.tethered_rig import settle_times
from dragfit.errors import DragfitError, InputError, ParameterError, SolverNotFoundError
from dragfit.inputs import read_text
from dragfit.outputs import guard_replace, is_time_name

INSTALL = "sudo apt-get install -y --no-install-recommends openfoam"
DEBIAN_PROJECT_DIR = "/usr/share/openfoam"
MESH_TOOLS = ("blockMesh", "surfaceFeatureExtract", "snappyHexMesh", "checkMesh")

_TIME = re.compile(r"^Time = (\S+)")
_COURANT = re.compile(r"^Courant Number mean: (\S+) max: (\S+)")
_DELTA_T = re.compile(r"^deltaT = (\S+)")
_CELLS = re.compile(r"^\s*cells:\s+(\d+)", re.M)
_FAILED = re.compile(r"Failed (\d+) mesh checks")
_NON_ORTHO = re.compile(r"Mesh non-orthogonality Max: ([-+0-9.eE]+)")
_SKEW = re.compile(r"Max skewness = ([-+0-9.eE]+)")


class SolverRunError(DragfitError, RuntimeError):
    """An OpenFOAM tool that failed, or a mesh that failed checkMesh; the message names the log."""


class RunInterrupted(KeyboardInterrupt):
    """Ctrl-C during a run: the tools are stopped, the case is kept and marked incomplete."""


def openfoam_env(base: dict | None = None) -> dict:
    """Return the environment for OpenFOAM tools: ``WM_PROJECT_DIR`` set when missing."""
    env = dict(os.environ if base is None else base)
    env.setdefault("WM_PROJECT_DIR", DEBIAN_PROJECT_DIR)
    return env


def require_tools(names, env: dict | None = None) -> dict[str, str]:
    """Return ``{tool: path}``; raise :class:`SolverNotFoundError` with the install command if one is missing."""
    env = openfoam_env(env)
    found = {name: shutil.which(name, path=env.get("PATH")) for name in names}
    missing = [name for name, path in found.items() if path is None]
    if missing:
        raise SolverNotFoundError(
            f"OpenFOAM not found: {', '.join(missing)} not on PATH; install OpenFOAM v1912 (ESI) with "
            f"`{INSTALL}` (Debian/Ubuntu), or source your OpenFOAM installation's etc/bashrc")
    return found


#: A run whose time step stays below COLLAPSE_FRACTION of the largest it took for COLLAPSE_STEPS steps
#: in a row is stopped as diverging (docs/cfd.md "Checkpoints and resuming"): adjustTimeStep holds the
#: Courant number at maxCo, so a step 50 times shorter than the run's longest means a flow 50 times
#: faster somewhere, a few cells at unphysical speed, and a run that would hold its core for ever
#: (a sculling stroke's speed varies by its power ratio, about 6, over a cycle).
COLLAPSE_FRACTION, COLLAPSE_STEPS = 0.02, 200


@dataclass
class SolverProgress:
    """Progress of a pimpleFoam log, fed line by line. Times in s, Courant numbers [-].

    ``feed`` raises :class:`SolverRunError` when the time step collapses (:data:`COLLAPSE_FRACTION`
    of the longest for :data:`COLLAPSE_STEPS` steps; ``watch_collapse`` False for reading a log after
    the fact).
    """

    end_time: float
    report: object = None  # callable(str) or None
    interval: float = 2.0  # [s] wall time between reports
    steps: int = 0
    time: float = 0.0
    courant_mean: float = float("nan")
    courant_max: float = float("nan")
    delta_t: float = float("nan")
    first_step: int = 0  # [-] the time index the run started from (a resume continues it)
    watch_collapse: bool = True
    delta_t_max: float = 0.0  # [s] the longest step so far
    collapsed_steps: int = 0  # [-] steps in a row below COLLAPSE_FRACTION of delta_t_max
    _last: float = field(default=0.0, repr=False)
    _start: tuple | None = field(default=None, repr=False)  # (wall clock [s], simulated time [s]) of step 1

    def feed(self, line: str) -> None:
        """Update from one log line; report at most every ``interval`` seconds."""
        if m := _COURANT.match(line):
            self.courant_mean, self.courant_max = float(m.group(1)), float(m.group(2))
        elif m := _DELTA_T.match(line):
            self.delta_t = float(m.group(1))
            self.delta_t_max = max(self.delta_t_max, self.delta_t)
            self.collapsed_steps = self.collapsed_steps + 1 if self.delta_t < COLLAPSE_FRACTION * self.delta_t_max else 0
            if self.watch_collapse and self.collapsed_steps >= COLLAPSE_STEPS:
                raise SolverRunError(
                    f"pimpleFoam diverges: its time step collapsed to {self.delta_t:.3g} s, below "
                    f"{COLLAPSE_FRACTION:g} of its longest ({self.delta_t_max:.3g} s), for {self.collapsed_steps} steps "
                    f"in a row at t = {self.time:.6g} s (Courant max {self.courant_max:.3g}): a few cells at unphysical "
                    "speed; stopped. Expected a stable run: try another mesh level or a lower maxCo")
        elif m := _TIME.match(line):
            self.time = float(m.group(1))
            self.steps += 1
            now = time.monotonic()
            self._start = self._start or (now, self.time)
            if self.report and now - self._last >= self.interval:
                self._last = now
                self.report(self.line())

    def eta(self, now: float | None = None) -> float | None:
        """Return the wall time to the end time [s] at the mean rate since the first step, or None."""
        if self._start is None or self.time <= self._start[1]:
            return None
        wall0, t0 = self._start
        rate = (self.time - t0) / ((time.monotonic() if now is None else now) - wall0)  # [s simulated per s]
        return max(self.end_time - self.time, 0.0) / rate if rate > 0 else None

    def line(self) -> str:
        """Return the one-line progress message."""
        pct = 100.0 * self.time / self.end_time if self.end_time else float("nan")
        eta = self.eta()
        return (f"pimpleFoam: t = {self.time:.5g} s of {self.end_time:.5g} s ({pct:.0f}%), "
                f"step {self.first_step + self.steps}, Courant max {self.courant_max:.3g}, deltaT {self.delta_t:.3g} s"
                + ("" if eta is None else f", ETA {duration(eta)}"))


def duration(seconds: float) -> str:
    """Return ``seconds`` [s] for a person: ``45 s``, ``3 min 20 s``, ``1 h 05 min``."""
    s = int(round(seconds))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {s % 3600 // 60:02d} min"


def parse_check_mesh(text: str) -> dict:
    """Return checkMesh's verdict: ``cells``, ``ok``, ``failed_checks``, ``max_non_orthogonality`` [deg], ``max_skewness``."""
    cells = _CELLS.search(text)
    failed = _FAILED.search(text)
    non_ortho = _NON_ORTHO.search(text)
    skew = _SKEW.search(text)
    ok = "Mesh OK." in text and failed is None
    return {"cells": int(cells.group(1)) if cells else None, "ok": ok,
            "failed_checks": int(failed.group(1)) if failed else (0 if ok else None),
            "max_non_orthogonality": float(non_ortho.group(1)) if non_ortho else None,
            "max_skewness": float(skew.group(1)) if skew else None}


_LAYER_ROW = re.compile(r"^(\S+)\s+(\d+)\s+(\S+)\s+(\S+)\s+(\S+)\s*$")

#: Below this face-weighted fraction of the requested layers over the arm, a run says loudly that
#: its layers collapsed (the near-wall resolution then is mostly that of the snapped cells).
MIN_LAYER_COVERAGE = 0.5


def parse_layers(text: str, requested: int | None) -> dict | None:
    """Return snappyHexMesh's layer report: per patch faces, mean layers, thickness [m] and coverage.

    text : str
        The log of ``snappyHexMesh``; its last table ``patch faces layers overall thickness``
        is read (one row per patch that asked for layers).
    requested : int or None
        Layers asked for per patch; coverage = mean layers / requested. ``None``: no layers.

    Returns ``None`` when no layers were requested, else ``{"patches": {name: {...}},
    "arm_coverage": face-weighted mean coverage over the segment patches (not the base cap)}``.
    """
    if not requested:
        return None
    start = text.rfind("patch faces    layers")
    patches = {}
    if start >= 0:
        for line in text[start:].splitlines()[3:]:
            m = _LAYER_ROW.match(line)
            if not m:
                break
            name, faces, layers, thickness, percent = m.groups()
            patches[name] = {"faces": int(faces), "layers": float(layers), "thickness_m": float(thickness),
                             "thickness_pct": float(percent), "coverage": round(float(layers) / requested, 4)}
    arm = {n: v for n, v in patches.items() if n != "base"}
    faces = sum(v["faces"] for v in arm.values())
    coverage = sum(v["faces"] * v["coverage"] for v in arm.values()) / faces if faces else 0.0
    return {"requested": requested, "patches": patches, "arm_coverage": round(coverage, 4)}


def run_tool(case: Path, argv: list[str], log: str, env: dict, on_line=None) -> float:
    """Run one tool in ``case`` with output to ``case/log``; return its wall time [s].

    Raises :class:`SolverRunError` naming the log and its fatal message when the tool fails.
    """
    start = time.monotonic()
    guard_replace(case / log)  # streamed as the tool runs, so not atomic; but never through a link or onto a pipe
    with open(case / log, "w", encoding="utf-8") as handle:
        # a process group of its own: Ctrl-C reaches dragfit alone, which then stops the whole
        # group (mpirun and its ranks) and knows that the tool did not fail but was stopped
        # and SIGTERM from Linux when this thread ends (dragfit killed, even by SIGKILL): no tool outlives it
        proc = subprocess.Popen(argv, cwd=case, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                text=True, errors="replace", bufsize=1, start_new_session=True,
                                preexec_fn=die_with_parent)
        try:
            for line in proc.stdout:
                handle.write(line)
                if on_line:
                    on_line(line)
            code = proc.wait()
        except BaseException:
            stop_group(proc)
            raise
    if code != 0:
        raise SolverRunError(f"{argv[0]} failed (exit {code}): {fatal_message(case / log)} (see {case / log})")
    return time.monotonic() - start


def die_with_parent() -> None:
    """In a child before exec: ask Linux for SIGTERM when the thread that started it ends (elsewhere: nothing)."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG = 1
    except (OSError, AttributeError):
        pass


def stop_group(proc: subprocess.Popen, grace: float = 5.0) -> None:
    """Stop ``proc``'s process group: SIGINT, then SIGTERM, then SIGKILL, ``grace`` [s] apart."""
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:  # the group is gone already
            break
        try:
            proc.wait(timeout=grace)
            break
        except subprocess.TimeoutExpired:
            continue
    try:  # ranks that outlived their mpirun
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.wait()


@contextlib.contextmanager
def signals_as_interrupt():
    """Within the block, SIGTERM and SIGHUP raise KeyboardInterrupt as Ctrl-C does: the tools run in
    process groups of their own, which a signal to dragfit alone would leave running."""
    if threading.current_thread() is not threading.main_thread():  # signal handlers: main thread only
        yield
        return

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    previous = {sig: signal.signal(sig, interrupt) for sig in (signal.SIGTERM, signal.SIGHUP)}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def fatal_message(log: Path) -> str:
    """Return the first line of the FOAM FATAL message in a log, or its last non-empty line."""
    lines = [ln.strip() for ln in log.read_text(encoding="utf-8", errors="replace").splitlines() if ln.strip()]
    for i, line in enumerate(lines):
        if "FOAM FATAL" in line:
            return " ".join(lines[i:i + 3])
    return lines[-1] if lines else "no output"


#: What a run adds to its case besides its logs: the solver's output at the top level, and the mesh.
RESULT_NAMES = ("postProcessing", "dynamicCode", "0")
MESH_FOLDERS = ("constant/polyMesh", "constant/extendedFeatureEdgeMesh")


def _made_by_a_run(path: Path, case: Path, manifest: dict) -> bool:
    """Return True if the result entry ``path`` has the form a solver run of this case gives it.

    For a case run before runs recorded what they wrote: a time folder holds the solver's
    ``uniform/time``; ``0`` holds the fields of ``0.orig``; ``processorN`` a decomposed mesh; and
    ``postProcessing`` only the case's own function objects.
    """
    name = path.name
    if name == "0":
        orig = {p.name for p in (case / "0.orig").iterdir()} if (case / "0.orig").is_dir() else set()
        return all(p.name in orig or p.name in ("uniform", "polyMesh") for p in path.iterdir())
    if name.startswith("processor"):
        return (path / "constant").is_dir()
    if name == "postProcessing":
        objects = set(manifest.get("function_objects") or {})
        objects |= {(manifest.get("surface_output") or {}).get("function_object")}
        return all(p.name in objects for p in path.iterdir())
    if is_time_name(name):
        return (path / "uniform" / "time").is_file()
    return False


def earlier_results(case: Path, manifest: dict) -> list[str]:
    """Return the entries of ``case`` (relative paths) that an earlier run wrote: to set aside.

    An entry OpenFOAM would take for a run's result (a time folder, ``processor*``,
    ``postProcessing``, ``0``, ``dynamicCode``) that no run of dragfit can be shown to have
    written (the run summary's ``written``, else :func:`_made_by_a_run`) is refused: a user's
    ``2024/`` is neither deleted nor read as results.
    """
    summary = case / RUN_SUMMARY
    written = set(load_run_summary(summary).get("written") or ()) if summary.exists() else set()
    found = [RUN_SUMMARY] if summary.exists() else []
    for child in sorted(case.iterdir()):
        name = child.name
        if not (name in RESULT_NAMES or name.startswith("processor") or is_time_name(name)):
            continue
        if not child.is_dir() or child.is_symlink() or not (name in written or _made_by_a_run(child, case, manifest)):
            raise InputError(f"{child}: no run of dragfit wrote it, but OpenFOAM would read it as part of this "
                             "case's results; move it out of the case folder")
        found.append(name)
    return found + [rel for rel in MESH_FOLDERS if (case / rel).exists()]


def run_products(case: Path) -> list[str]:
    """Return the top-level entries of ``case`` that a run writes (logs, results, the run summary)."""
    return sorted(p.name for p in case.iterdir() if p.name in (*RESULT_NAMES, RUN_SUMMARY)
                  or p.name.startswith(("processor", "log.")) or is_time_name(p.name))


def record_mesh_report(case: Path, manifest: dict, layers: dict) -> None:
    """Add the layer coverage that snappyHexMesh reported to the case manifest (``mesh_report``)."""
    with atomic_write(case / MANIFEST) as handle:
        json.dump(manifest | {"mesh_report": {"layers": layers}}, handle, indent=1)
        handle.write("\n")


def _quiet(message: str) -> None:
    """The progress callback of a run that reports nothing."""


def set_up_ranks(case: Path) -> int:
    """Return the MPI ranks a case was set up for: ``numberOfSubdomains`` of its decomposeParDict (1 without one)."""
    path = case / "system" / "decomposeParDict"
    if not path.exists():
        return 1
    found = re.search(r"^\s*numberOfSubdomains\s+(\d+)\s*;", read_text(path, "a decomposeParDict", error=InputError), re.M)
    return int(found.group(1)) if found else 1


def run_case(case, n_ranks: int | None = None, report=None, mesh_only: bool = False, resume: bool = False) -> dict:
    """Mesh and run a case, or resume a stopped run; return (and write as ``CASE/dragfit-run.json``) the run summary.

    case : path
        A folder written by ``dragfit cfd setup`` (it holds ``dragfit-case.json``).
    n_ranks : int, optional
        MPI ranks for pimpleFoam (default: the ranks the case was set up for, :func:`set_up_ranks`;
        on resume, the ranks it ran on); above 1 the case is decomposed (hierarchical) and run with
        ``mpirun --allow-run-as-root --oversubscribe -np N``.
    report : callable(str), optional
        Receives progress lines (the CLI prints them on stderr).
    resume : bool
        Continue a stopped run from its latest whole checkpoint
        (:func:`dragfit.cfd.checkpoints.resume_point`) without meshing again: the solver starts
        from that time (``startFrom latestTime``) with a log of its own (``log.pimpleFoam.<k>``),
        its forces in a new ``postProcessing/<object>/<time>/`` folder; the summary's
        ``attempts`` lists every solver run. A finished run is returned as it is.
        :class:`dragfit.cfd.checkpoints.NoCheckpointError` when the case cannot resume.
    """
    case = Path(case).resolve()
    if not case.is_dir():
        raise InputError(f"CASE {case}: no such folder")
    if resume and mesh_only:
        raise ParameterError("resume", "a resume runs the solver; not with mesh_only", also=("mesh_only",))
    manifest = read_manifest(case)
    summary_path = case / RUN_SUMMARY
    previous = load_run_summary(summary_path) if resume and summary_path.exists() else None
    if n_ranks is None:
        n_ranks = int(previous.get("n_ranks", 1)) if previous else set_up_ranks(case)
    if int(n_ranks) != n_ranks or n_ranks < 1:
        raise ParameterError("n_ranks", f"expected a whole number >= 1, got {n_ranks!r}")
    say = report or _quiet
    env = openfoam_env()
    if resume:
        if previous is not None and previous.get("complete") is True:
            say(f"dragfit cfd run: {case.name}: already complete (t = {previous.get('end_time_s', 0):.5g} s); "
                "nothing to resume")
            return previous
        ran_on = int(previous.get("n_ranks", n_ranks)) if previous and previous.get("attempts") else n_ranks
        if ran_on != n_ranks:  # its checkpoints are in the folders of the ranks it ran on
            raise ParameterError("n_ranks", f"the case's solver ran on {ran_on} rank(s); resume it on the same, "
                                 f"got {n_ranks}")
        point = checkpoints.resume_point(case, manifest, int(n_ranks))
        require_tools(["pimpleFoam"] + (["mpirun"] if n_ranks > 1 else []), env)
        with signals_as_interrupt():
            return _resume(case, manifest, int(n_ranks), say, env, point, previous)
    tools = list(MESH_TOOLS) + (["topoSet"] if manifest["motion"] == "mrf" else []) + ["pimpleFoam"]
    if "rig" in manifest:
        tools.append("moveDynamicMesh")
        if n_ranks > 1:  # its start mesh is 0/polyMesh/points: decomposing it is not verified
            raise ParameterError("n_ranks", f"the two-arm rig's morphing mesh runs on one rank (its start mesh in "
                                 f"0/polyMesh is not decomposed); expected 1, got {n_ranks}")
    if n_ranks > 1:
        tools += ["decomposePar", "mpirun"]
    require_tools(tools, env)
    with signals_as_interrupt():
        return _run(case, manifest, n_ranks, say, env, mesh_only)


def _run(case: Path, manifest: dict, n_ranks: int, say, env: dict, mesh_only: bool) -> dict:
    earlier = earlier_results(case, manifest)
    if earlier:
        say(f"dragfit cfd run: the earlier run's results ({', '.join(earlier)}) are set aside until the new mesh "
            "passes checkMesh, and restored if it does not")
    with set_aside(case, earlier) as discard:
        return _mesh_and_solve(case, manifest, n_ranks, say, env, mesh_only, discard)


def _mesh_and_solve(case: Path, manifest: dict, n_ranks: int, say, env: dict, mesh_only: bool, discard) -> dict:
    wall = {}
    started = (time.monotonic(), _children_cpu())  # this run's clock and its children's CPU so far
    for argv in (["blockMesh"], ["surfaceFeatureExtract"], ["snappyHexMesh", "-overwrite"]):
        say(f"{argv[0]}: running (log.{argv[0]})")
        wall[argv[0]] = run_tool(case, argv, f"log.{argv[0]}", env)
    if manifest["motion"] == "mrf":
        wall["topoSet"] = run_tool(case, ["topoSet"], "log.topoSet", env)
    wall["checkMesh"] = run_tool(case, ["checkMesh"], "log.checkMesh", env)
    check = parse_check_mesh((case / "log.checkMesh").read_text(encoding="utf-8", errors="replace"))
    if not check["ok"]:
        raise SolverRunError(f"checkMesh: the mesh failed {check['failed_checks'] or 'some'} mesh checks "
                             f"({check['cells']} cells); see {case / 'log.checkMesh'}; try another mesh resolution "
                             "(docs/cfd.md)")
    say(f"checkMesh: {check['cells']} cells, mesh OK (non-orthogonality {check['max_non_orthogonality']:.3g}, "
        f"skewness {check['max_skewness']:.3g}) in {sum(wall.values()):.0f} s")
    discard()  # the new mesh stands: the earlier results, of another mesh, go
    summary = {"schema": "dragfit.run/1", "case": manifest.get("case"), "resolution": manifest.get("resolution"),
               "motion": manifest.get("motion"), "n_ranks": int(n_ranks), "cells": check["cells"],
               "check_mesh": check}
    layers = parse_layers((case / "log.snappyHexMesh").read_text(encoding="utf-8", errors="replace"),
                          (manifest.get("layers") or {}).get("n"))
    if layers is not None:
        summary["layers"] = layers
        record_mesh_report(case, manifest, layers)
        thin = [n for n, v in layers["patches"].items() if v["coverage"] < MIN_LAYER_COVERAGE]
        say(f"snappyHexMesh: layers cover {100 * layers['arm_coverage']:.0f} % of the {layers['requested']} "
            f"requested over the arm" + (f"; below {100 * MIN_LAYER_COVERAGE:.0f} % on {', '.join(thin)}" if thin else ""))
        if layers["arm_coverage"] < MIN_LAYER_COVERAGE:
            say(f"WARNING: the prism layers collapsed: {100 * layers['arm_coverage']:.0f} % of the requested "
                f"layers over the arm (below {100 * MIN_LAYER_COVERAGE:.0f} %); the near-wall resolution is "
                f"mostly that of the snapped cells (log.snappyHexMesh)")
    if "rig" in manifest:
        summary["check_mesh_extremes"] = premove(case, env, say, wall)
    if mesh_only:
        return _write_summary(case, summary, wall, started)
    shutil.copytree(case / "0.orig", case / "0", dirs_exist_ok=True)  # the rig's 0/polyMesh stays
    if n_ranks > 1:
        with atomic_write(case / "system" / "decomposeParDict") as handle:
            handle.write(foam_file("decomposeParDict", decompose_dict(int(n_ranks))))
        wall["decomposePar"] = run_tool(case, ["decomposePar", "-force"], "log.decomposePar", env)
    summary.update(complete=False, attempts=[])
    checkpoints.set_start_from(case, "startTime")  # a case resumed before, run again from the start
    return _solve(case, manifest, n_ranks, say, env, summary, wall, started, None, None)


def _resume(case: Path, manifest: dict, n_ranks: int, say, env: dict, point, previous: dict | None) -> dict:
    """Run the solver from ``point`` on the mesh that stands; the earlier attempts' record kept."""
    started = (time.monotonic(), _children_cpu())  # this run's clock and its children's CPU so far
    summary = dict(previous) if previous else _summary_from_logs(case, manifest, n_ranks)
    recorded = summary.get("attempts") or []
    attempts = [_settled(case, a) for a in recorded]
    attempts += _unrecorded_attempts(case, attempts)
    lost_cpu = sum(a["cpu_s"] for a in attempts[len(recorded):]) + sum(
        a["cpu_s"] for a, r in zip(attempts, recorded) if r.get("outcome") == "running")
    summary["attempts"] = attempts
    base = {"cpu_s": summary.get("cpu_s", 0.0) + lost_cpu, "wall_total_s": summary.get("wall_total_s", 0.0)}
    for key in ("interrupted_at_s", "error"):
        summary.pop(key, None)
    for name, why in point.skipped:
        say(f"dragfit cfd run: {name} is incomplete ({why}); resuming from the time before")
    removed = checkpoints.prune_for_resume(case, manifest, point, n_ranks)
    if removed:
        say(f"dragfit cfd run: superseded by the resume, removed: {', '.join(removed)}")
    fv_solution = read_text(case / "system" / "fvSolution", "the case's fvSolution", error=InputError)
    turned = checkpoints.turned_reference(case, manifest, point, n_ranks)
    checkpoints.set_start_from(case, "latestTime")
    try:
        if turned is not None:  # the reference cell of the first attempt, where the mesh has turned it
            checkpoints.set_reference_point(case, turned)
        return _solve(case, manifest, n_ranks, say, env, summary, dict(summary.get("wall_s") or {}), started, point,
                      base)
    finally:  # the dictionaries as set up (collect's provenance)
        checkpoints.set_start_from(case, "startTime")
        if turned is not None:
            with atomic_write(case / "system" / "fvSolution") as handle:
                handle.write(fv_solution)


def _solve(case: Path, manifest: dict, n_ranks: int, say, env: dict, summary: dict, wall: dict, started: tuple,
           point, base: dict | None) -> dict:
    """Run pimpleFoam from the start (``point`` None) or from a checkpoint; record the attempt in ``summary``.

    base : the CPU and wall seconds of the earlier attempts (a resume), added to this one's. [s]
    """
    start_t, start_step = (0.0, 0) if point is None else (point.time_s, point.step)
    progress = SolverProgress(float(manifest["end_time_s"]), say, time=start_t, first_step=start_step)
    log = checkpoints.next_solver_log(case)
    argv = ["pimpleFoam"] if n_ranks == 1 else ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np",
                                                str(int(n_ranks)), "pimpleFoam", "-parallel"]
    attempt = {"log": log, "start_time_s": start_t, "start_step": start_step, "outcome": "running"}
    summary["attempts"] = [*summary.get("attempts", []), attempt]
    summary["n_ranks"] = int(n_ranks)
    _write_summary(case, summary, wall, started, base)  # a record of the attempt even if it is killed
    say(f"pimpleFoam: running on {n_ranks} rank(s) " + (f"from t = {start_t:.5g} s (step {start_step}) " if point
                                                        else "") + f"to t = {progress.end_time:.5g} s ({log})")
    solver_start, cpu_start = time.monotonic(), _children_cpu()
    outcome, error = "complete", None
    try:
        run_tool(case, argv, log, env, progress.feed)
    except KeyboardInterrupt:
        outcome = "interrupted"
    except SolverRunError as exc:
        outcome, error = "failed", str(exc) if "(see " in str(exc) else f"{exc} (see {case / log})"
        if error != str(exc):
            raise SolverRunError(error) from None
        raise
    finally:
        elapsed = time.monotonic() - solver_start
        wall["pimpleFoam"] = round(wall.get("pimpleFoam", 0.0) + elapsed, 2) if point is not None else elapsed
        attempt.update(outcome=outcome, steps=progress.steps, end_time_s=progress.time, wall_s=round(elapsed, 2),
                       cpu_s=round(_children_cpu() - cpu_start, 2), **({"error": error} if error else {}))
        summary.update(_solver_fields(progress), complete=outcome == "complete",
                       **({"error": error} if error else {}))
        if outcome == "interrupted":
            summary["interrupted_at_s"] = progress.time
        _write_summary(case, summary, wall, started, base)
    if outcome == "interrupted":
        raise RunInterrupted(f"{case.name}: interrupted at t = {progress.time:.5g} s of {progress.end_time:.5g} s "
                             f"(step {start_step + progress.steps}); the case is kept as written and marked "
                             f"incomplete in {case / RUN_SUMMARY}" + ("" if manifest.get("checkpoint_interval_s") is None
                                                                      else "; resumable from its latest checkpoint"))
    say(progress.line() + f"; done in {attempt['wall_s']:.0f} s")
    return summary


def _children_cpu() -> float:
    """Return the CPU time of every child process this process waited for (tools, ranks). [s]"""
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return children.ru_utime + children.ru_stime


def log_progress(path: Path, end_time: float) -> SolverProgress:
    """Return the progress a solver log records (steps, last simulated time), read after the fact."""
    progress = SolverProgress(end_time, watch_collapse=False)
    for line in read_text(path, "a pimpleFoam log", error=InputError).splitlines():
        progress.feed(line)
    return progress


_EXECUTION = re.compile(r"^ExecutionTime = (\S+) s", re.M)


def _settled(case: Path, attempt: dict) -> dict:
    """Return an attempt record; one still ``running`` (its process killed, e.g. SIGKILL) becomes ``lost``,
    its steps, last time and CPU seconds read from its log."""
    if attempt.get("outcome") != "running":
        return attempt
    return attempt | _lost(case / attempt["log"], attempt.get("start_time_s", 0.0))


def _lost(log: Path, start_t: float) -> dict:
    progress = log_progress(log, 0.0) if log.is_file() else SolverProgress(0.0)
    cpu = _EXECUTION.findall(read_text(log, "a pimpleFoam log", error=InputError)) if log.is_file() else []
    return {"outcome": "lost", "steps": progress.steps, "end_time_s": progress.time if progress.steps else start_t,
            "cpu_s": float(cpu[-1]) if cpu else 0.0, "error": "the solver's process was killed (no record of its end)"}


def _unrecorded_attempts(case: Path, attempts: list[dict]) -> list[dict]:
    """Return ``lost`` records of the solver logs no attempt names (a run killed before its summary)."""
    named = {a.get("log") for a in attempts}
    return [{"log": log.name, "start_time_s": 0.0, "start_step": 0} | _lost(log, 0.0)
            for log in checkpoints.solver_logs(case) if log.name not in named]


def _summary_from_logs(case: Path, manifest: dict, n_ranks: int) -> dict:
    """Return the run summary of a case whose run left none (killed by SIGKILL): the mesh's from log.checkMesh."""
    check = parse_check_mesh(read_text(case / "log.checkMesh", "checkMesh's log", error=InputError)) \
        if (case / "log.checkMesh").is_file() else {"cells": None, "ok": None}
    return {"schema": "dragfit.run/1", "case": manifest.get("case"), "resolution": manifest.get("resolution"),
            "motion": manifest.get("motion"), "n_ranks": int(n_ranks), "cells": check["cells"],
            "check_mesh": check, "complete": False, "attempts": []}


#: checkMesh's verdict of every step of moveDynamicMesh (it checks the mesh after each move)
_STEP = re.compile(r"^Time = (\S+)$(.*?)(?=^Time = |\Z)", re.M | re.S)


def sweep_quality(text: str) -> dict:
    """Return the worst mesh over the steps of a ``moveDynamicMesh`` log: steps, failed steps, max skewness, max non-orthogonality."""
    steps = [(float(m.group(1)), m.group(2)) for m in _STEP.finditer(text)]
    skew = [float(s.group(1)) for _, body in steps if (s := _SKEW.search(body))]
    ortho = [float(s.group(1)) for _, body in steps if (s := _NON_ORTHO.search(body))]
    failed = [time for time, body in steps if "Mesh OK." not in body]
    return {"steps": len(steps), "failed_steps": len(failed), "max_skewness": max(skew, default=None),
            "max_non_orthogonality": max(ortho, default=None)}


def premove(case: Path, env: dict, say, wall: dict) -> dict:
    """Move the rig's mesh from mid-stroke to theta = 2A and 0, check it at both; start it at theta = 0.

    The steps of ``Allrun`` (dragfit.cfd.openfoam_case.PREMOVE) in a sub-case ``premove/``:
    ``moveDynamicMesh`` through the pre-move table (pseudo-time 1: theta = 2A, 3: theta = 0),
    then the settling runs at theta = 0 (:func:`dragfit.cfd.tethered_rig.settle_times`), checkMesh
    at theta = 2A and at the settled theta = 0. The settled points become ``0/polyMesh/points``,
    the mesh the solver starts from; ``constant/polyMesh/points`` stay the generated mesh, the
    reference of both the motion solver and the arm's ``solidBodyMotionDisplacement`` (which reads
    ``constant/polyMesh/points`` whatever ``points0`` says: with the generated mesh in ``points0``
    and the settled one in ``constant``, the arm jumped by theta = 0's displacement twice, 6 mm at
    the tip, in the solver's first step). Raises :class:`SolverRunError` naming the log if either extreme fails
    checkMesh.

    Returns ``{"theta_2A": verdict, "theta_0": verdict, "sweep": worst over every step,
    "settle_max_move_m": the largest point move of the last settling run [m]}``.
    """
    sub = case / "premove"
    shutil.rmtree(sub, ignore_errors=True)
    for folder in ("system", "constant", "0"):
        (sub / folder).mkdir(parents=True)
    shutil.copy2(case / "system" / "controlDict.premove", sub / "system" / "controlDict")
    for name in ("fvSchemes", "fvSolution"):
        shutil.copy2(case / "system" / name, sub / "system" / name)
    shutil.copy2(case / "constant" / "dynamicMeshDict", sub / "constant" / "dynamicMeshDict")
    shutil.copytree(case / "constant" / "polyMesh", sub / "constant" / "polyMesh")
    shutil.copy2(case / "constant" / "premove.dat", sub / "constant" / "motion.dat")
    shutil.copy2(case / "0.orig" / "pointDisplacement", sub / "0" / "pointDisplacement")
    say("moveDynamicMesh: the mesh from mid-stroke to theta = 2A and 0 (log.moveDynamicMesh)")
    move = ["moveDynamicMesh", "-case", str(sub)]
    wall["moveDynamicMesh"] = run_tool(case, move, "log.moveDynamicMesh", env)
    control = sub / "system" / "controlDict"
    text = control.read_text(encoding="utf-8")
    text = re.sub(r"^startFrom\s+\S+;", "startFrom       latestTime;", text, flags=re.M)
    text = re.sub(r"^writeControl\s+\S+;", "writeControl    timeStep;", text, flags=re.M)
    times = settle_times()
    for time_name in times:
        control.write_text(re.sub(r"^endTime\s+\S+;", f"endTime         {time_name};", text, flags=re.M),
                           encoding="utf-8")
        log = f"log.moveDynamicMesh.settle-{time_name}"
        wall[f"moveDynamicMesh settle {time_name}"] = run_tool(case, move, log, env)
    verdicts = {}
    for key, pseudo in (("theta_2A", "1"), ("theta_0", times[-1])):
        log = f"log.checkMesh.{key.replace('_', '-')}"
        wall[f"checkMesh {key}"] = run_tool(case, ["checkMesh", "-case", str(sub), "-time", pseudo], log, env)
        verdicts[key] = parse_check_mesh((case / log).read_text(encoding="utf-8", errors="replace"))
    verdicts["sweep"] = sweep_quality((case / "log.moveDynamicMesh").read_text(encoding="utf-8", errors="replace"))
    before = times[-2] if len(times) > 1 else "3"
    verdicts["settle_max_move_m"] = float(np.max(np.linalg.norm(
        ascii_points(sub / times[-1] / "polyMesh" / "points") - ascii_points(sub / before / "polyMesh" / "points"),
        axis=1)))
    for key in ("theta_2A", "theta_0"):
        v = verdicts[key]
        if not v["ok"]:
            raise SolverRunError(f"checkMesh: the rig's mesh at {key.replace('_', ' = ')} failed {v['failed_checks'] or 'some'} "
                                 f"mesh checks (skewness {v['max_skewness']}, non-orthogonality "
                                 f"{v['max_non_orthogonality']}); see {case / ('log.checkMesh.' + key.replace('_', '-'))}")
    start = case / "0" / "polyMesh"
    start.mkdir(parents=True, exist_ok=True)
    shutil.copy2(sub / times[-1] / "polyMesh" / "points", start / "points")
    shutil.rmtree(sub)
    say(f"checkMesh: mesh OK at theta = 2A (skewness {verdicts['theta_2A']['max_skewness']:.3g}) and theta = 0 "
        f"(skewness {verdicts['theta_0']['max_skewness']:.3g}); worst over {verdicts['sweep']['steps']} moves "
        f"{verdicts['sweep']['max_skewness']:.3g}; the last settling run moved points by at most "
        f"{1e3 * verdicts['settle_max_move_m']:.3g} mm")
    return verdicts


def ascii_points(path: Path) -> np.ndarray:
    """Return the points of an ASCII ``pointField`` file (OpenFOAM's ``polyMesh/points``), (n, 3) float. [m]"""
    text = path.read_text(encoding="utf-8")
    body = text[text.index("(", text.index("}")) + 1:text.rindex(")")]
    return np.array(body.replace("(", " ").replace(")", " ").split(), dtype=float).reshape(-1, 3)


def _solver_fields(progress: SolverProgress) -> dict:
    courant = progress.courant_max
    return {"steps": progress.first_step + progress.steps, "end_time_s": progress.time,
            "target_end_time_s": progress.end_time,
            "courant_max_last": courant if courant == courant else None}  # NaN (no step yet) is no JSON


def _write_summary(case: Path, summary: dict, wall: dict, started: tuple, base: dict | None = None) -> dict:
    """Complete ``summary`` with wall times and logs, write it as ``CASE/dragfit-run.json``; return it.

    started : ``(monotonic clock [s], children's CPU [s])`` when this run began: its CPU is that of
        the tools and ranks it waited for since, not of earlier children of the same process.
    base : the ``cpu_s`` and ``wall_total_s`` of the earlier attempts of a resumed run [s], to which
        this process's are added; None for a run from the start.
    """
    children = resource.getrusage(resource.RUSAGE_CHILDREN)  # every tool and rank this process waited for
    base = base or {}
    summary.update({"wall_s": {k: round(v, 2) for k, v in wall.items()},
                    "wall_total_s": round(base.get("wall_total_s", 0.0) + time.monotonic() - started[0], 2),
                    "cpu_s": round(base.get("cpu_s", 0.0) + _children_cpu() - started[1], 2),
                    "peak_rss_mb": round(max(children.ru_maxrss / 1024.0, summary.get("peak_rss_mb", 0.0)), 1),
                    "logs": sorted(p.name for p in case.glob("log.*")),
                    "written": sorted({*run_products(case), RUN_SUMMARY})})  # what a later run may set aside
    if summary.get("attempts"):
        summary["solver_steps_run"] = sum(a.get("steps", 0) for a in summary["attempts"])
    with atomic_write(case / RUN_SUMMARY) as handle:
        json.dump(summary, handle, indent=1, allow_nan=False)
        handle.write("\n")
    return summary
