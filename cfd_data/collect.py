"""Copy a finished ``dragfit cfd run`` case into cfd_data/: the files worth keeping, nothing else.

    python3 cfd_data/collect.py /work/runs/straight-1rad [cfd_data/straight-1rad]

Kept: the force files exactly as OpenFOAM wrote them (postProcessing/*/0/force.dat and
moment.dat), the case dictionaries (system/, constant/ dictionaries, 0.orig/ fields as set up,
Allrun), the manifest dragfit-case.json and a logs summary run-summary.json (cells, checkMesh
verdict, steps, wall times, OpenFOAM build, SHA-256 of the STL that `dragfit cfd setup`
regenerates). Not kept: the mesh, the STL and the result fields (rerun to get them).
"""

from __future__ import annotations

import json
import re
import shutil
import sys
from pathlib import Path

from dragfit.atomic import atomic_write, sha256_file

CONSTANT = ("dynamicMeshDict", "transportProperties", "turbulenceProperties", "MRFProperties")


def log_facts(case: Path) -> dict:
    """Return facts read from the solver and mesher logs (build, execution time, mesh sizes)."""
    facts = {}
    solver = (case / "log.pimpleFoam").read_text(errors="replace")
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
    snappy = (case / "log.snappyHexMesh").read_text(errors="replace")
    if m := re.search(r"^Finished meshing in = (\S+) s", snappy, re.M):
        facts["snappy_wall_s"] = float(m.group(1))
    return facts


def collect(case, dest) -> Path:
    """Copy the kept files of ``case`` into ``dest`` (replacing it); return ``dest``."""
    case, dest = Path(case), Path(dest)
    summary = json.loads((case / "dragfit-run.json").read_text())
    if "steps" not in summary:
        raise SystemExit(f"{case}: the run did not finish (no steps in dragfit-run.json)")
    if dest.exists():
        shutil.rmtree(dest)
    (dest / "system").mkdir(parents=True)
    for path in sorted((case / "system").iterdir()):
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
            shutil.copy2(fo / "0" / kind, dest / "postProcessing" / fo.name / "0" / kind)
    summary.update(log_facts(case))
    summary["stl_sha256"] = sha256_file(case / "constant" / "triSurface" / "arm.stl")
    with atomic_write(dest / "run-summary.json") as handle:
        json.dump(summary, handle, indent=1)
        handle.write("\n")
    return dest


if __name__ == "__main__":
    if len(sys.argv) not in (2, 3):
        raise SystemExit(__doc__)
    source = Path(sys.argv[1])
    target = Path(sys.argv[2]) if len(sys.argv) == 3 else Path(__file__).parent / source.name
    print(collect(source, target))
