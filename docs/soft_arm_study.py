"""Regenerate the soft-arm study of docs/elsewhere.md: ``python3 docs/soft_arm_study.py`` (issue 23).

Runs :func:`dragfit.sim.flexibility.stiffness_sweep` on the bundled table, the A = 10 deg,
1 rad/s sculling stroke of cfd_data/sculling-A10 (4 cycles, the last 3 compared), with and
without the table's added mass, plus a resolution check (E = 3 MPa at 1, 2 and 4 elements per
segment), and writes docs/figures/soft-arm-stiffness.png and docs/figures/soft-arm-stiffness.json
(numbers to 4 significant digits, so the file is the same on any CPU). Needs pyelastica; about
15 minutes on 2 busy cores (``--figure-only`` redraws the figure from the JSON). Not part of the test suite (tests/sim/test_elastica.py checks that
the page quotes the JSON).
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import xarray as xr

from dragfit.cfd.motion import Sculling
from dragfit.coefficients import load_table
from dragfit.sim.flexibility import VARIABLES, plot_stiffness_sweep, stiffness_sweep
from dragfit.sim.soft_arm import arm_rod, run_tethered

HERE = Path(__file__).resolve().parent
FIGURE = HERE / "figures" / "soft-arm-stiffness.png"
NUMBERS = HERE / "figures" / "soft-arm-stiffness.json"
RESOLUTION_MODULUS = 3.0e6  # [Pa]


def rounded(x):
    return float(f"{x:.4g}")


def table_markdown(numbers: dict) -> str:
    """Return the study's Markdown table (docs/elsewhere.md quotes it; tests/sim/test_elastica.py checks that)."""
    am, dry = numbers["sweeps"]["added_mass"], numbers["sweeps"]["drag_only"]
    rows = ["| E [Pa] | EI base, tip [N m²] | largest bend [deg] | thrust at ψ = 30° [mN] | mean base power [mW] "
            "| thrust, drag only [mN] | power, drag only [mW] | largest bend, drag only [deg] |",
            "|---|---|---|---|---|---|---|---|"]
    for k, E in enumerate(am["bending_modulus_Pa"]):
        rows.append(f"| {f'{E:.0e}'.replace('e+0', 'e').replace('e+', 'e')} | {am['EI_base_N_m2'][k]:.3g}, {am['EI_tip_N_m2'][k]:.3g} | {am['max_bend_deg'][k]:.3g} "
                    f"| {1e3 * am['thrust_N'][k]:.4g} | {1e3 * am['base_power_W'][k]:.4g} "
                    f"| {1e3 * dry['thrust_N'][k]:.4g} | {1e3 * dry['base_power_W'][k]:.4g} "
                    f"| {dry['max_bend_deg'][k]:.3g} |")
    return "\n".join(rows) + "\n"


def redraw(numbers: dict) -> None:
    """Draw the figure from the numbers of a previous run (``--figure-only``)."""
    sweeps = []
    for key, sweep in numbers["sweeps"].items():
        data = {name: ("bending_modulus", sweep[name], {"units": unit}) for name, unit in VARIABLES.items()}
        attrs = {k: numbers[k] for k in ("amplitude_deg", "omega_rad_s", "offset_deg")}
        sweeps.append(xr.Dataset(data, coords={"bending_modulus": sweep["bending_modulus_Pa"]},
                                 attrs=attrs | {"added_mass": int(key == "added_mass")}))
    plot_stiffness_sweep(sweeps, FIGURE)


def main(argv=None) -> int:
    if "--figure-only" in (sys.argv[1:] if argv is None else argv):
        redraw(json.loads(NUMBERS.read_text(encoding="utf-8")))
        return 0
    table = load_table("bundled")
    motion = Sculling(10.0, 1.0, cycles=4)
    sweeps, out = [], {"table": table.name, "amplitude_deg": 10.0, "omega_rad_s": 1.0, "cycles": 4,
                       "offset_deg": 30.0, "sweeps": {}}
    for added in (True, False):
        start = time.perf_counter()
        ds = stiffness_sweep(table, motion, added_mass=added)
        sweeps.append(ds)
        key = "added_mass" if added else "drag_only"
        out["sweeps"][key] = {"bending_modulus_Pa": [rounded(v) for v in ds["bending_modulus"].values],
                              **{name: [rounded(v) for v in ds[name].values] for name in VARIABLES},
                              "wall_s": rounded(time.perf_counter() - start)}
    out["resolution"] = {"bending_modulus_Pa": RESOLUTION_MODULUS, "added_mass": True, "elements_per_segment": {}}
    for k in (1, 2, 4):
        run = run_tethered(table, motion, arm_rod(table, RESOLUTION_MODULUS, elements_per_segment=k), added_mass=True)
        out["resolution"]["elements_per_segment"][str(k)] = {
            name: rounded(run[name]) for name in ("thrust_N", "base_power_W", "max_bend_deg", "wall_s_per_cycle")}
    FIGURE.parent.mkdir(exist_ok=True)
    plot_stiffness_sweep(sweeps, FIGURE)
    NUMBERS.write_text(json.dumps(out, indent=1) + "\n", encoding="utf-8")
    print(table_markdown(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
