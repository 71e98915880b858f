"""Issue 4 target: the Fig. 10 grid (A 5..25 step 5, psi 10..30 step 5, omega 40..75 step 5:
200 free runs to steady state) in under 5 s on a 2-core machine, at a step where halving it
changes V/L by < 1e-6; plus the time of one Fig. 9 run. Issue 20: under the table's best model
(the inflow model of the bundled table) the grid costs at most 10x law (1)'s."""

from __future__ import annotations

import time

import numpy as np

from dragfit.coefficients import best_model, load_table
from dragfit.errors import InputError
from dragfit.sim import Sculling, steady_state_batch, swim, tether
from dragfit.sim.gaits import FIG9, FIG10_GRID


def _timed(fn, repeat=1):
    best, value = float("inf"), None
    for _ in range(repeat):
        start = time.perf_counter()
        value = fn()
        best = min(best, time.perf_counter() - start)
    return best, value


def main() -> dict:
    try:
        table = load_table("bundled")          # the default table of the CLI
    except InputError:                         # no CFD-identified table in this checkout
        table = load_table("strip")
    g = FIG10_GRID
    gaits = [Sculling(a, p, o) for a in g["amplitude"] for p in g["offset"] for o in g["omega"]]
    first, _ = _timed(lambda: steady_state_batch(gaits[:2], coefficients=table))   # numba compile / cache load
    grid_s, out = _timed(lambda: steady_state_batch(gaits, coefficients=table), repeat=3)
    steps = int(out["steps_per_cycle"].max())   # the automatic steps: 140 for law (1), more for a memory
    fine = steady_state_batch(gaits, coefficients=table, steps_per_cycle=2 * steps)
    numpy_s, ref = _timed(lambda: steady_state_batch(gaits, coefficients=table, engine="numpy"))
    fig9_kernel_s, _ = _timed(lambda: steady_state_batch([FIG9], coefficients=table), repeat=3)
    fig9_swim_s, run9 = _timed(lambda: swim(FIG9, coefficients=table), repeat=3)
    tether_s, _ = _timed(lambda: tether(FIG9, coefficients=table), repeat=3)
    change = np.abs(fine["V_over_L"] / out["V_over_L"] - 1)
    tight = steady_state_batch(gaits, coefficients=table, rtol=1e-13, atol=0.0, max_cycles=400)
    law1_s, _ = _timed(lambda: steady_state_batch(gaits, coefficients=table, law="law1"), repeat=3)
    return {
        "target_s": 5.0,
        "coefficients": table.name,
        "law": best_model(table),
        "fig10_law1_total_s": law1_s,
        "fig10_cost_over_law1": grid_s / law1_s,
        "fig10_cost_over_law1_target": 10.0,
        "steps_per_cycle": steps,
        "fig10_runs": len(gaits),
        "fig10_total_s": grid_s,
        "fig10_runs_per_s": len(gaits) / grid_s,
        "fig10_cycles_max": int(out["cycles"].max()),
        "fig10_cycles_mean": float(out["cycles"].mean()),
        "fig10_all_converged": bool(out["converged"].all()),
        "fig10_halving_step_max_rel_change_V_over_L": float(change.max()),
        "fig10_steady_state_error_at_default_rtol_max_rel": float(np.abs(out["V"] / tight["V"] - 1).max()),
        "fig10_numpy_engine_s": numpy_s,
        "numpy_vs_numba_max_rel_diff": float(np.abs(ref["V"] / out["V"] - 1).max()),
        "first_call_s_incl_compile_or_cache_load": first,
        "fig9_run_kernel_s": fig9_kernel_s,
        "fig9_run_with_time_series_s": fig9_swim_s,
        "fig9_V_over_L": run9.V_over_L,
        "fig9_cycles": run9.cycles,
        "tethered_run_s": tether_s,
    }
