"""Issue 2 target: generating and segmenting one suckered configuration at default
resolution in under 1 s on a 2-core machine (the booleans alone about 0.1 s)."""

from __future__ import annotations

import time


from dragfit.geometry import ArmParameters, build_arm
from dragfit.geometry.arm import frustum_mesh, sucker_cylinders, union


def _best(fn, repeat: int = 5) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> dict:
    params = ArmParameters()
    body, suckers = frustum_mesh(params), sucker_cylinders(params)
    result = {"target_s": 1.0,
              "boolean_union_s": _best(lambda: union([body, *suckers]))}
    for configuration in ("straight", "concave", "convex"):
        result[f"build_{configuration}_s"] = _best(lambda: build_arm(configuration, params))
    result["n_faces"] = int(len(build_arm("straight", params).mesh.faces))
    return result
