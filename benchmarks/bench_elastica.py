"""Issue 23 targets: the stiff-rod check and the stiffness sweep each in minutes on 2 cores; the wall
time per sculling cycle of the PyElastica arm beside dragfit's own simulator (the rigid chain).

``python3 benchmarks/run.py elastica``. The PyElastica runs are the stiff rod of the check (E = 30
GPa, 1 element per segment, 2 cycles of the A = 10 deg stroke) and one soft rod of the sweep (E = 3
MPa, 2 elements per segment, the table's added mass, 2 cycles); dragfit's are one tethered cycle
(the loads of the rigid two-arm swimmer, ``dragfit simulate --tethered``) and one free-swimming
cycle of the Fig. 9 gait, each at dragfit's default 140 steps per cycle.
"""

from __future__ import annotations

import time

from dragfit.cfd.motion import Sculling
from dragfit.coefficients import load_table
from dragfit.sim import swim, tether
from dragfit.sim.gaits import FIG9
from dragfit.sim.soft_arm import arm_rod, run_tethered

SWEEP_POINTS = 8  # moduli of dragfit.sim.flexibility.MODULI


def _timed(fn):
    start = time.perf_counter()
    value = fn()
    return time.perf_counter() - start, value


def main() -> dict:
    table = load_table("bundled")
    stroke = Sculling(10.0, 1.0, cycles=2)
    rigid_rod, soft_rod = arm_rod(table, 3.0e10), arm_rod(table, 3.0e6, elements_per_segment=2)
    run_tethered(table, Sculling(2.0, 1.0, cycles=2), arm_rod(table, 1e6))          # numba compile / cache load
    rigid_s, rigid = _timed(lambda: run_tethered(table, stroke, rigid_rod))
    soft_s, soft = _timed(lambda: run_tethered(table, stroke, soft_rod, added_mass=True))
    tether(FIG9, coefficients=table)
    tether_s, _ = _timed(lambda: tether(FIG9, coefficients=table))
    swim_s, run9 = _timed(lambda: swim(FIG9, coefficients=table))
    return {
        "target": "stiff check and sweep each in minutes on 2 cores",
        "stiff_check_s": rigid_s,
        "stiff_rod_s_per_cycle": rigid["wall_s_per_cycle"], "stiff_rod_steps_per_cycle": rigid["steps_per_cycle"],
        "stiff_rod_elements": rigid["rod"]["elements"],
        "soft_rod_s_per_cycle": soft["wall_s_per_cycle"], "soft_rod_steps_per_cycle": soft["steps_per_cycle"],
        "soft_rod_elements": soft["rod"]["elements"],
        "sweep_estimate_s": SWEEP_POINTS * 4 * soft["wall_s_per_cycle"],   # 4 cycles per point
        "dragfit_tethered_s_per_cycle": tether_s,
        "dragfit_free_swim_s_per_cycle": swim_s / len(run9.cycle_velocity),
        "pyelastica_over_dragfit_tethered": rigid["wall_s_per_cycle"] / tether_s,
    }
