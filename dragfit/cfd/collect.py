"""Copy a finished ``dragfit cfd run`` case into the cfd_data layout: the files worth keeping, nothing else.

    dragfit cfd collect /work/runs/straight-1rad --out cfd_data/straight-1rad

Kept: the force files exactly as OpenFOAM wrote them (postProcessing/*/<start>/force.dat and
moment.dat: ``0``, and a resumed run's restart times), the case dictionaries (system/,
constant/ dictionaries, 0.orig/ fields as set up,
Allrun), the manifest dragfit-case.json and a logs summary run-summary.json (cells, checkMesh
verdict, steps, wall times, OpenFOAM build, SHA-256 of the STL and of its geometry, the digest
that `dragfit cfd setup` reproduces on any CPU: dragfit.geometry.export.stl_digest). Not kept: the mesh, the STL and the result fields (rerun to get them). The copy is
built beside DEST and moved into place at the end: a failure leaves DEST as it was.
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

from dragfit.atomic import atomic_folder, atomic_write, sha256_file
from dragfit.cfd.case_manifest import COLLECTED_SUMMARY, RUN_SUMMARY, load_run_summary
from dragfit.cfd.checkpoints import solver_logs
from dragfit.errors import InputError, ParameterError
from dragfit.geometry.export import stl_digest
from dragfit.inputs import read_bytes
from dragfit.outputs import is_inside, is_time_name, check_folder_target, check_replace_folder

#: The command named in the marker of a collected copy: only its own earlier copy is replaced.
COLLECT = "dragfit cfd collect"
CONSTANT = ("dynamicMeshDict", "transportProperties", "turbulenceProperties", "MRFProperties")


def _read(path: Path) -> str:
    return read_bytes(path, "the file a finished `dragfit cfd run` leaves", error=InputError).decode("utf-8", "replace")


def log_facts(case: Path) -> dict:
    """Return facts read from the solver and mesher logs (build, execution time, mesh sizes).

    A resumed run has a solver log per attempt (``log.pimpleFoam``, ``log.pimpleFoam.1``, ...): the
    time steps are those of all of them, the build and execution time the last one's.
    """
    facts = {}
    logs = solver_logs(case) or [case / "log.pimpleFoam"]
    solver = "\n".join(_read(log) for log in logs)
    if m := re.search(r"^Build\s*:\s*(.+)$", solver, re.M):
        facts["openfoam_build"] = m.group(1).strip()
    if m := re.search(r"^nProcs\s*:\s*(\d+)", solver, re.M):
        facts["solver_ranks"] = int(m.group(1))
    times = re.findall(r"^ExecutionTime = (\S+) s\s+ClockTime = (\S+) s", solver, re.M)
    if times:
        facts["solver_execution_time_s"], facts["solver_clock_time_s"] = float(times[-1][0]), float(times[-1][1])
    dts = [float(v) for v in re.findall(r"^deltaT = (\S+)", solver, re.M)]
    if dts:
        facts["delta_t_s"] = {"min": min(dts), "max": max(dts), "last": dts[-1]}
    facts["solver_finished"] = bool(re.search(r"^End\s*$", solver, re.M))
    snappy = _read(case / "log.snappyHexMesh")
    if m := re.search(r"^Finished meshing in = (\S+) s", snappy, re.M):
        facts["snappy_wall_s"] = float(m.group(1))
    return facts


def _copy_kept(case: Path, dest: Path, summary: dict) -> None:
    (dest / "system").mkdir()
    for path in sorted((case / "system").iterdir()):
        if path.is_file():
            shutil.copy2(path, dest / "system" / path.name)
    (dest / "constant").mkdir()
    for name in CONSTANT:
        if (case / "constant" / name).is_file():
            shutil.copy2(case / "constant" / name, dest / "constant" / name)
    shutil.copytree(case / "0.orig", dest / "0.orig")
    for name in ("Allrun", "dragfit-case.json"):
        shutil.copy2(case / name, dest / name)
    for fo in sorted((case / "postProcessing").iterdir()):
        # a resumed run's restarts: postProcessing/<object>/<start time>/, each kept (ingest merges them)
        starts = sorted((p.name for p in fo.iterdir() if p.is_dir() and is_time_name(p.name)), key=float)
        for start in starts or ["0"]:
            (dest / "postProcessing" / fo.name / start).mkdir(parents=True)
            for kind in ("force.dat", "moment.dat"):
                source = fo / start / kind
                if not source.is_file():
                    raise InputError(f"{source}: missing; expected every forces function object's {kind}")
                shutil.copy2(source, dest / "postProcessing" / fo.name / start / kind)
    stl = case / "constant" / "triSurface" / "arm.stl"
    summary = {**summary, **log_facts(case), "stl_sha256": sha256_file(stl), "stl_geometry_sha256": stl_digest(stl)}
    with atomic_write(dest / COLLECTED_SUMMARY) as handle:
        json.dump(summary, handle, indent=1)
        handle.write("\n")


def collect(case, dest) -> Path:
    """Copy the kept files of the finished run ``case`` into ``dest``; return ``dest``.

    ``dest`` is new, empty, or a folder an earlier collect wrote and no one changed since (the
    output policy, :func:`dragfit.outputs.check_replace_folder`); it is replaced only once the
    new copy is complete. Raises InputError naming the file when ``case`` is no finished run (no
    ``dragfit-run.json`` with a step count, a missing log, force file or folder).
    """
    case, dest = Path(case), Path(dest)
    check_collect_target(case, dest)
    summary = load_run_summary(case / RUN_SUMMARY)
    if "steps" not in summary:
        raise InputError(f"{case / RUN_SUMMARY}: the run did not finish (no 'steps'); expected a case after "
                         "`dragfit cfd run` to its end time (not one that stopped after meshing)")
    with atomic_folder(dest, "dest", COLLECT, [case]) as tmp:
        try:
            _copy_kept(case, tmp, summary)
        except FileNotFoundError as exc:
            raise InputError(f"{exc.filename}: missing; expected the files a finished `dragfit cfd run` leaves") from None
    return dest


def check_collect_target(case: Path, dest: Path) -> None:
    """Raise InputError unless ``dest`` may receive the collected copy of ``case`` (before any work)."""
    if is_inside(dest, case):
        raise ParameterError("dest", f" {dest}: inside the case {case}; expected a folder elsewhere (e.g. cfd_data/NAME)")
    check_replace_folder("dest", dest, [case], COLLECT)
    check_folder_target("dest", dest)
