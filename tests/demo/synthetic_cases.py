"""A cfd_data-like folder of the paper's four cases whose forces follow a known table exactly,
written as OpenFOAM v1912 function-object files with case manifests (what `dragfit cfd setup`
writes), so the demo can be tested on data with a known answer."""

import json

from dragfit.cfd import openfoam_forces
from dragfit.geometry import geometry_record, patch_name
from dragfit.identify import synthetic_case

PAPER_CASES = [("straight", 1.0), ("convex", 1.0), ("convex", 2.0), ("concave", 1.0)]


def write_cases(root, table, noise=0.0, seed=0, kappa=None):
    """Write the four cases under ``root``; return their folders."""
    folders = []
    for k, (configuration, omega) in enumerate(PAPER_CASES):
        name = f"{configuration}-{omega:g}rad"
        ds = synthetic_case(table.lambda_N, table.lambda_T, configuration, omega, case=name, noise=noise,
                            seed=seed + k, kappa=kappa)
        folder = root / name
        forces = ds["force"].transpose("time", "segment", "component").values
        n = forces.shape[1]
        openfoam_forces.write(folder, ds["time"].values,
                              {patch_name(i + 1, n): forces[:, i, :] for i in range(n)})
        manifest = {"schema": "dragfit.case/1", "case": name, "configuration": configuration,
                    "omega_rad_s": omega, "frame": ds.attrs["frame"], "motion": "mesh-rotation",
                    "density_kg_m3": 1000.0,
                    "patches": {**{patch_name(i, n): i for i in range(1, n + 1)}, "base": None},
                    "function_objects": {f"forces_{patch_name(i, n)}": patch_name(i, n) for i in range(1, n + 1)},
                    "geometry": geometry_record(configuration)}
        (folder / "dragfit-case.json").write_text(json.dumps(manifest))
        folders.append(folder)
    return folders
