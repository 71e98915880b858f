#!/usr/bin/env python3
"""One arm of the table in PyElastica, its base driven through the sculling stroke (eq. 3), tethered.

``python3 sculling_arm.py [--amplitude DEG] [--omega RAD_S] [--offset DEG] [--youngs-modulus PA] ...``
next to ``table.json`` (written by ``dragfit export elastica``) prints one JSON object: the
cycle-mean force on the base and on every segment (the CFD frame of docs/model.md section 2:
the arm along +x at rest, turning about +z), the thrust of either arm of the swimmer at the
offset psi, thrust(psi) = -cos(psi + A) F_x - sin(psi + A) F_y (docs/prescribed-motions.md
section 5), the mean mechanical power at the base, the largest tip deflection and bend.

The stroke is the CFD's (``dragfit cfd setup --motion sculling``): from rest at theta = 0, a
power stroke through 2A at 6 omega in T/7, the recovery back at omega in 6T/7, T = 7A / (3 omega),
each stroke reaching its plateau rate over a ramp of 5 % of the power stroke. The default rod
(E = 30 GPa in bending) is rigid to 0.05 % of L and reproduces the rigid arm's law (1);
softer rods show what flexibility does (``--youngs-modulus 3e6``). Needs dragfit and pyelastica
(``pip install 'dragfit[elastica]'``); ``dragfit export elastica`` copies this file unchanged.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from dragfit.cfd.motion import Sculling
from dragfit.coefficients import read_table
from dragfit.errors import DragfitError
from dragfit.sim.forces import segment_model
from dragfit.sim.rod_forcing import VELOCITIES
from dragfit.sim.soft_arm import MAX_FREQUENCY, arm_rod, run_tethered

RIGID = 3.0e10  # [Pa] bending modulus of the default, rigid rod (tip within 0.05 % of L)


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--table", default=str(Path(__file__).with_name("table.json")),
                   help="the coefficient table (default: table.json beside this script)")
    p.add_argument("--amplitude", type=float, default=10.0, metavar="DEG", help="sculling amplitude A [deg] (10)")
    p.add_argument("--omega", type=float, default=1.0, metavar="RAD_S", help="recovery-stroke rate [rad/s] (1)")
    p.add_argument("--offset", type=float, default=30.0, metavar="DEG", help="offset psi of the thrust [deg] (30)")
    p.add_argument("--cycles", type=int, default=2, metavar="N", help="cycles; the first is left out (2)")
    p.add_argument("--youngs-modulus", type=float, default=RIGID, metavar="PA",
                   help=f"bending Young's modulus [Pa] ({RIGID:g}: rigid; silicone rubbers 1e5-1e6)")
    p.add_argument("--elements-per-segment", type=int, default=1, metavar="K", help="rod elements per segment (1)")
    p.add_argument("--max-frequency", type=float, default=MAX_FREQUENCY, metavar="RAD_S",
                   help=f"fastest element mode kept [rad/s] ({MAX_FREQUENCY:g}); sets the time step")
    p.add_argument("--velocity", choices=VELOCITIES, default="segment",
                   help="evaluate law (1) at each segment's centre (default) or at every element")
    p.add_argument("--added-mass", action="store_true", help="the table's added_mass_N in the rod's node masses")
    p.add_argument("--law", default="law1", metavar="NAME",
                   help="the force model: law1 (default) or any the table carries (e.g. its best, with a memory); "
                        "its added mass, if any, comes with --added-mass")
    return p


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    try:
        table = read_table(args.table)
        motion = Sculling(args.amplitude, args.omega, cycles=args.cycles)
        rod = arm_rod(table, args.youngs_modulus, elements_per_segment=args.elements_per_segment,
                      max_frequency=args.max_frequency)
        model = None if args.law == "law1" else segment_model(table, args.law)
        result = run_tethered(table, motion, rod, offset_deg=args.offset, added_mass=args.added_mass,
                              velocity=args.velocity, model=model)
    except DragfitError as exc:
        print(f"sculling_arm.py: error: {exc}", file=sys.stderr)
        return 2
    if not math.isfinite(result["thrust_N"]):
        print("sculling_arm.py: error: the run gave a non-finite thrust", file=sys.stderr)
        return 1
    print(json.dumps({"table": table.name, "law": args.law, "amplitude_deg": args.amplitude, "omega_rad_s": args.omega,
                      **result}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
