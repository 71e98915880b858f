"""Issue 6 target: the smoke case end to end (set-up, mesh, checkMesh, a short run on 2 ranks)
well under the 3 minutes of the CI test, and the cost per time step of each mesh level.

Meshes every named level of the suckered straight arm (no solver run for those: the bundled
runs in cfd_data/ record the solver costs), then runs the smoke case through 8 deg.
"""

from __future__ import annotations

import math
import tempfile
import time
from pathlib import Path

from dragfit.cfd.openfoam_case import make_spec, write_case
from dragfit.cfd.openfoam_run import run_case
from dragfit.geometry import ArmParameters


def main(levels=("smoke", "coarse")) -> dict:
    result = {"target_s": 180.0}
    with tempfile.TemporaryDirectory() as tmp:
        smoke = write_case(make_spec("straight", 1.0, params=ArmParameters(n_sucker_pairs=0), resolution="smoke",
                                     sweep=math.radians(8), name="smoke"), Path(tmp) / "smoke")
        start = time.perf_counter()
        summary = run_case(smoke, n_ranks=2)
        result.update({"smoke_end_to_end_s": time.perf_counter() - start, "smoke_cells": summary["cells"],
                       "smoke_steps": summary["steps"], "smoke_solver_s": summary["wall_s"]["pimpleFoam"],
                       "smoke_mesh_s": summary["wall_s"]["snappyHexMesh"]})
        for level in levels:
            case = write_case(make_spec("straight", 1.0, resolution=level, name=level), Path(tmp) / f"suckered-{level}")
            mesh = run_case(case, mesh_only=True)
            result[f"suckered_{level}_cells"] = mesh["cells"]
            result[f"suckered_{level}_mesh_s"] = mesh["wall_total_s"]
    return result
