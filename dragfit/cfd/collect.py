"""Copy a finished ``dragfit cfd run`` case into the cfd_data layout: the files worth keeping, nothing else.

    dragfit cfd collect /work/runs/straight-1rad --out cfd_data/straight-1rad

Kept: the force files exactly as OpenFOAM wrote them (postProcessing/*/0/force.dat and
moment.dat), the case dictionaries (system/, constant/ dictionaries, 0.orig/ fields as set up,
Allrun), the manifest dragfit-case.json and a logs summary run-summary.json (cells, checkMesh
verdict, steps, wall times, OpenFOAM build, SHA-256 of the STL and of its geometry, the digest
that `dragfit cfd setup` reproduces on any CPU: dragfit.geometry.export.stl_digest). Not kept: the mesh, the STL and the result fields (rerun to get them). The copy is
built beside DEST and moved into place at the end: a failure leaves DEST as it was.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import tempfile
from pathlib import Path

from dragfit.atomic import atomic_write, sha256_file
from dragfit.errors import InputError
from dragfit.geometry.export import stl_digest

CONSTANT = ("dynamicMeshDict", "transportProperties", "turbulenceProperties", "MRFProperties")


def _read(path: Path) -> str:
    try:
        return path.read_text(errors="replace")
    except FileNotFoundError:
        raise InputError(f"{path}: missing; expected the file a finished `dragfit cfd run` leaves") from None


def log_facts(case: Path) -> dict:
    """Return facts read from the solver and mesher logs (build, execution time, mesh sizes)."""
    facts = {}
    solver = _read(case / "log.pimpleFoam")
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
    (dest / "system").mkdir(parents=True)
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
        (dest / "postProcessing" / fo.name / "0").mkdir(parents=True)
        for kind in ("force.dat", "moment.dat"):
            source = fo / "0" / kind
            if not source.is_file():
                raise InputError(f"{source}: missing; expected every forces function object's {kind}")
            shutil.copy2(source, dest / "postProcessing" / fo.name / "0" / kind)
    stl = case / "constant" / "triSurface" / "arm.stl"
    summary = {**summary, **log_facts(case), "stl_sha256": sha256_file(stl), "stl_geometry_sha256": stl_digest(stl)}
    with atomic_write(dest / "run-summary.json") as handle:
        json.dump(summary, handle, indent=1)
        handle.write("\n")


def collect(case, dest) -> Path:
    """Copy the kept files of the finished run ``case`` into ``dest`` (replacing it); return ``dest``.

    Raises InputError naming the file when ``case`` is no finished run (no ``dragfit-run.json``
    with a step count, a missing log, force file or folder).
    """
    case, dest = Path(case), Path(dest)
    try:
        summary = json.loads(_read(case / "dragfit-run.json"))
    except json.JSONDecodeError as exc:
        raise InputError(f"{case / 'dragfit-run.json'}: not JSON ({exc.msg})") from None
    if "steps" not in summary:
        raise InputError(f"{case / 'dragfit-run.json'}: the run did not finish (no 'steps'); expected a case after "
                         "`dragfit cfd run` without --mesh-only")
    if dest.resolve() == case.resolve() or case.resolve() in dest.resolve().parents:
        raise InputError(f"--out {dest}: inside the case {case}; expected a folder elsewhere (e.g. cfd_data/NAME)")
    dest.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{dest.name}.", dir=dest.parent))
    try:
        try:
            _copy_kept(case, tmp / "case", summary)
        except FileNotFoundError as exc:
            raise InputError(f"{exc.filename}: missing; expected the files a finished `dragfit cfd run` leaves") from None
        if dest.exists():
            shutil.rmtree(dest)
        os.replace(tmp / "case", dest)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return dest
