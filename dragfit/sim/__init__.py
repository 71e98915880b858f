"""The planar multi-arm swimmer (docs/model.md sections 4-7): model, gaits, fluid forces,
momentum-formulation integrator, free and tethered runs, sweeps and figures.

>>> import math
>>> from dragfit.sim import Sculling, swim
>>> run = swim(Sculling(math.radians(20), math.radians(30), math.radians(40)), coefficients="strip")
>>> round(run.V_over_L, 3)  # doctest: +SKIP
"""

from dragfit.sim.forces import cylinder_added_mass, drag_from_coefficients, drag_from_table
from dragfit.sim.gaits import Sculling, Undulation
from dragfit.sim.model import TWO_ARMS, ArmMount, SwimmerParameters, body_masses, chain_kinematics, momentum_map
from dragfit.sim.swim import SwimResult, resolve_fluid, steady_state_batch, swim, tether

__all__ = ["cylinder_added_mass", "drag_from_coefficients", "drag_from_table", "Sculling", "Undulation", "TWO_ARMS", "ArmMount",
           "SwimmerParameters", "body_masses", "chain_kinematics", "momentum_map", "SwimResult", "resolve_fluid",
           "steady_state_batch", "swim", "tether"]
