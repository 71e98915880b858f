"""Water: the fluid of the paper's experiments and of every CFD case dragfit sets up (docs/model.md section 2).

One home for its properties, which the case writer, the readers' defaults, strip theory, the
added mass and the simulator's neutrally buoyant bodies share.
"""

#: Density of water. [kg/m^3]
DENSITY = 1000.0
#: Kinematic viscosity of water, mu / rho = 1.0e-3 Pa s / 1000 kg/m^3. [m^2/s]
KINEMATIC_VISCOSITY = 1.0e-6
