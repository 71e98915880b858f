"""Case folders of prescribed motions (what `dragfit cfd setup --motion` and a run leave): forces as
OpenFOAM v1912 function-object files and the case manifest with its motion object."""

import json

import numpy as np

from dragfit.cfd import openfoam_forces
from dragfit.cfd.motion import to_record
from dragfit.geometry import geometry_record, patch_name


def write_motion_case(folder, motion, forces=None, *, configuration="straight", time=None, n_time=2001, tow=None):
    """Write ``folder``: ``forces`` (n_time, n, 3) [N] at ``time`` [s] (default zeros on n_time samples).

    tow : a :class:`dragfit.cfd.towing.Tow` or None: the manifest then records the towed case's stream.
    """
    n = 10
    time = np.linspace(0.0, motion.end_time, n_time)[1:] if time is None else np.asarray(time, dtype=float)
    forces = np.zeros((time.size, n, 3)) if forces is None else forces
    openfoam_forces.write(folder, time, {patch_name(i + 1, n): forces[:, i, :] for i in range(n)})
    manifest = {"schema": "dragfit.case/1", "case": folder.name, "configuration": configuration,
                "omega_rad_s": 1.0, "frame": "inertial", "motion": to_record(motion), "density_kg_m3": 1000.0,
                "patches": {patch_name(i, n): i for i in range(1, n + 1)},
                "function_objects": {f"forces_{patch_name(i, n)}": patch_name(i, n) for i in range(1, n + 1)},
                "geometry": geometry_record(configuration)}
    if tow is not None:
        manifest["tow"] = tow.record(motion.amplitude)
    (folder / "dragfit-case.json").write_text(json.dumps(manifest))
    return folder
