"""One arm of a coefficient table as a PyElastica rod, its base driven by a motion, tethered (issue 23).

The rod is the table's arm (docs/model.md section 1): straight along +x from its base at the
origin, length sum(l_i), circular sections whose radius follows the table's centre diameters
d_i (linear between segment centres, so the frustum D -> 0.1 D exactly), density 1000 kg/m^3
(neutrally buoyant, as the swimmer's arms). The base turns about +z by theta(t) of a motion of
:mod:`dragfit.cfd.motion` (:class:`~dragfit.sim.rod_forcing.PrescribedBaseRotation`), which
for ``Sculling`` is eq. (3) in the CFD frame, so the force on the arm is in the frame of
``dragfit validate`` and the thrust of either arm of the swimmer at offset psi is
``axial_thrust`` of :mod:`dragfit.validate.sculling`. The fluid forces are the table's law (1)
(:class:`~dragfit.sim.rod_forcing.TableForcing`), with the added mass in the node masses if asked.

**Stiffness and time step.** The bending stiffness is the material's, EI(s) = E pi r(s)^4 / 4.
An explicit step must resolve the rod's fastest element-scale modes: stretching and shearing
(2 c / l_e, c = sqrt(E / rho) or sqrt(alpha_c G / rho)) and the elements' rotation, whose
stiffness is the bending one, 4 EI / l_e, and the shear couple alpha_c G A l_e, against the
sections' rotary inertia J = rho I l_e. Scaling the bend matrix alone does not relax the step: the
rotation mode sqrt(4 EI / (l_e J)) = 2 c / l_e is as fast as Young's modulus makes the stretching.
So above ``max_frequency`` omega_max the rod is made numerically soft where the arm's motion does
not feel it: the stretch and shear moduli are capped at rho (omega_max l_e / 2)^2 (the stiff rod's
strains stay below 3e-4 in the sculling stroke; each run reports its largest), and the sections' rotary
inertia is raised to (alpha_c G A l_e + 4 EI / l_e) / omega_max^2 where J is smaller (radius of
gyration then about r_g = sqrt(J / m); each run reports its largest r_g / L). Below the caps the
rod is the material as it is. The step is 0.7 of position Verlet's limit 2 / omega for the
fastest of those modes. Measured on the bundled arm (tests/sim/test_elastica.py): with
E = 30 GPa and omega_max = 6e4 rad/s the cycle-mean force of the A = 10 deg stroke is within 0.2 %
of the rigid law (1), the tip within 0.05 % of L of the rigid arm's, the largest radius of
gyration 0.22 L (at the base).

**What it measures** over the cycles after the first (the first starts from still water at rest):
the cycle-mean fluid force on the arm (segments summed) and per segment, in the CFD frame; the
cycle-mean force the arm puts on its base (fluid force minus the change of the rod's momentum
over the cycles, so the two agree once the motion is periodic); the thrust at an offset; the
cycle-mean mechanical power at the base (the fluid's dissipation -sum F . dx plus the change of
the rod's energy, kinetic and elastic); the largest tip deflection from the rigid arm's tip over
the whole run and the largest bend, the angle between the tip and base elements' tangents.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass

import numba
import numpy as np

from dragfit.errors import InputError, NonFiniteError
from dragfit.sim.rod_forcing import (PrescribedBaseRotation, TableForcing, elastica, lump_added_mass,
                                     require_elastica)
from dragfit.validate.sculling import axial_thrust
from dragfit.water import DENSITY as WATER_DENSITY

DENSITY = WATER_DENSITY  # [kg/m^3] the arm's: neutrally buoyant (docs/model.md section 5)
#: PyElastica's shear correction alpha_c for a circular section (its factory function's value). [-]
ALPHA_C = 27.0 / 28.0
_CallBack = elastica.CallBackBaseClass if elastica is not None else object
MAX_FREQUENCY = 6.0e4  # [rad/s] default omega_max: no element mode above it
SAFETY = 0.7  # [-] fraction of position Verlet's stability limit 2 / omega


@dataclass(frozen=True)
class ArmRod:
    """The rod's parameters, element by element, base to tip (:func:`arm_rod`).

    radius : (n_e,) float  [m];  rest_length : float  each element's [m]
    bending_modulus, youngs_modulus, shear_modulus : float  E of EI, and the (capped) stretch E
        and shear G of the rod. [Pa]
    inertia_scale : (n_e,) float  rotary inertia over rho I l_e, >= 1. [-]
    density : float [kg/m^3];  time_step : float  [s], 0.7 of the explicit limit.
    """

    radius: np.ndarray
    rest_length: float
    bending_modulus: float
    youngs_modulus: float
    shear_modulus: float
    inertia_scale: np.ndarray
    density: float
    time_step: float

    @property
    def n_elements(self) -> int:
        return int(self.radius.size)

    @property
    def length(self) -> float:
        """Arm length L. [m]"""
        return self.rest_length * self.n_elements

    @property
    def bending_stiffness(self) -> np.ndarray:
        """EI : (n_e,) float  at the element centres. [N m^2]"""
        return self.bending_modulus * math.pi * self.radius**4 / 4.0

    @property
    def gyration_over_length(self) -> float:
        """Largest radius of gyration of a section over the arm length, sqrt(J / m) / L. [-]"""
        return float(np.max(np.sqrt(self.inertia_scale) * self.radius / 2.0) / self.length)


def element_radii(table, elements_per_segment: int) -> np.ndarray:
    """Return the radius at each element centre : (n * elements_per_segment,) float. [m]

    Linear in arclength through the segment centres' d_i / 2, extended linearly past the end
    centres. Segments of equal length only (the elements are of equal length).
    """
    l = np.asarray(table.segments["l"], dtype=float)
    d = np.asarray(table.segments["d"], dtype=float)
    if np.ptp(l) > 1e-9 * l.max():
        raise InputError(f"table {table.name!r}: segment lengths {l.tolist()}; the rod needs equal segments")
    k = int(elements_per_segment)
    if k < 1:
        raise InputError(f"elements per segment: {elements_per_segment!r}; expected a whole number >= 1")
    centres = (np.arange(l.size) + 0.5) * l[0]
    s = (np.arange(l.size * k) + 0.5) * l[0] / k
    slope = np.diff(d / 2.0) / np.diff(centres) if l.size > 1 else np.zeros(1)
    inside = np.interp(s, centres, d / 2.0)
    before = d[0] / 2.0 + slope[0] * (s - centres[0])
    after = d[-1] / 2.0 + slope[-1] * (s - centres[-1])
    return np.where(s < centres[0], before, np.where(s > centres[-1], after, inside))


def arm_rod(table, bending_modulus: float, *, elements_per_segment: int = 1, density: float = DENSITY,
            max_frequency: float = MAX_FREQUENCY) -> ArmRod:
    """Return the rod of ``table``'s arm with Young's modulus ``bending_modulus`` [Pa] in bending.

    The stretch and shear moduli (E, E / 3: an incompressible rubber) are capped and the rotary
    inertia floored at ``max_frequency`` [rad/s] (module docstring); density [kg/m^3].
    """
    for name, value in (("bending modulus", bending_modulus), ("density", density), ("max frequency", max_frequency)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise InputError(f"{name}: {value!r}; expected a positive number")
    radius = element_radii(table, elements_per_segment)
    le = float(np.asarray(table.segments["l"], dtype=float)[0]) / int(elements_per_segment)
    cap = density * (max_frequency * le / 2.0) ** 2
    E = min(float(bending_modulus), cap)
    G = min(float(bending_modulus) / 3.0, cap / ALPHA_C)
    A = math.pi * radius**2
    I = A**2 / (4.0 * math.pi)
    rotation = ALPHA_C * G * A * le + 4.0 * bending_modulus * I / le   # [N m] the element's rotational stiffness
    scale = np.maximum(1.0, rotation / max_frequency**2 / (density * I * le))
    fastest = max(2.0 * math.sqrt(E / density) / le, 2.0 * math.sqrt(ALPHA_C * G / density) / le,
                  float(np.max(np.sqrt(rotation / (scale * density * I * le)))))
    return ArmRod(radius, le, float(bending_modulus), E, G, scale, float(density), SAFETY * 2.0 / fastest)


def build_rod(rod: ArmRod):
    """Return the PyElastica ``CosseratRod`` of ``rod``: along +x from the origin, d1 = +y, d2 = +z."""
    ea = require_elastica()
    out = ea.CosseratRod.straight_rod(rod.n_elements, np.zeros(3), np.array([1.0, 0.0, 0.0]),
                                      np.array([0.0, 1.0, 0.0]), rod.length, rod.radius, rod.density,
                                      youngs_modulus=rod.youngs_modulus, shear_modulus=rod.shear_modulus)
    # the bend matrix from the bending modulus (PyElastica's is E I of the stretch modulus)
    out.bend_matrix[0, 0] *= rod.bending_modulus / rod.youngs_modulus
    out.bend_matrix[1, 1] *= rod.bending_modulus / rod.youngs_modulus
    out.mass_second_moment_of_inertia[:] *= rod.inertia_scale
    out.inv_mass_second_moment_of_inertia[:] /= rod.inertia_scale
    return out


def _energy(rod) -> float:
    return float(rod.compute_translational_energy() + rod.compute_rotational_energy()
                 + rod.compute_bending_energy() + rod.compute_shear_energy())


class Monitor(_CallBack):
    """Per step: impulse and work of the fluid force; per cycle: momentum, energy; the largest deflections."""

    def __init__(self, made: dict, n: int, steps: int, cycles: int, dt: float):
        require_elastica()
        self.made, self.steps, self.dt = made, steps, dt
        self.impulse = np.zeros((cycles, n, 3))
        self.work = np.zeros(cycles)
        self.tip = np.zeros(cycles)
        self.bend = np.zeros(cycles)
        self.strain = 0.0
        self.momentum, self.energy, self.previous = [], [], None

    def boundary(self, system):
        """Record the rod's momentum [N s] and energy [J] at a cycle's end."""
        self.momentum.append((system.mass * system.velocity_collection).sum(axis=1))
        self.energy.append(_energy(system))

    def make_callback(self, system, time, current_step):
        x = system.position_collection
        if current_step == 0:  # the forcing and the drive exist by now (PyElastica made them at finalize)
            self.forcing, self.base = self.made["TableForcing"], self.made["PrescribedBaseRotation"]
            self.previous = x.copy()
            self.length = float(system.rest_lengths.sum())
            self.boundary(system)
            return
        k = (current_step - 1) // self.steps
        self.impulse[k] += self.forcing.segment_forces.T * self.dt
        theta, _ = self.base.state(time)
        work, tip, bend, strain = _step_record(x, self.previous, self.forcing.element_forces, system.tangents,
                                               system.sigma, self.length, theta)
        self.work[k] += work
        self.tip[k], self.bend[k] = max(self.tip[k], tip), max(self.bend[k], bend)
        self.strain = max(self.strain, strain)
        if current_step % self.steps == 0:
            self.boundary(system)


@numba.njit(cache=True)
def _step_record(x, previous, element_forces, tangents, sigma, length, theta):
    """(work [J], tip deflection / L, bend [rad], largest |strain|) of one step; ``previous`` becomes ``x``.

    work = sum_e f_e . (dx_e + dx_e+1) / 2, the elements' forces on their nodes' displacements;
    the tip's distance from the rigid arm's, L (cos theta, sin theta); the in-plane angle between
    the tip and base elements' tangents; sigma the rod's shear and stretch strains (3, n_e).
    """
    work = 0.0
    for e in range(element_forces.shape[1]):
        for c in range(3):
            work += element_forces[c, e] * 0.5 * (x[c, e] - previous[c, e] + x[c, e + 1] - previous[c, e + 1])
    previous[:, :] = x
    n = x.shape[1] - 1
    tip = math.hypot(x[0, n] - length * math.cos(theta), x[1, n] - length * math.sin(theta)) / length
    a, b = tangents[:, 0], tangents[:, tangents.shape[1] - 1]
    bend = abs(math.atan2(a[0] * b[1] - a[1] * b[0], a[0] * b[0] + a[1] * b[1]))
    return work, tip, bend, np.abs(sigma).max()


def _kept(cls, store: dict):
    """Return a subclass of ``cls`` whose instance (made by PyElastica at finalize) lands in ``store``."""
    def __init__(self, *args, **kwargs):
        cls.__init__(self, *args, **kwargs)
        store[cls.__name__] = self
    return type(cls.__name__, (cls,), {"__init__": __init__})


def run_tethered(table, motion, rod: ArmRod, *, offset_deg: float = 30.0, added_mass: bool = False,
                 velocity: str = "segment", model=None) -> dict:
    """Return the tethered run of ``table``'s arm as ``rod`` under ``motion`` (JSON-ready dict, SI units).

    motion : a :mod:`dragfit.cfd.motion` motion with ``period`` and ``cycles`` >= 2; the thrust
        mapping needs ``amplitude`` (Sculling). offset_deg : psi of the reported thrust. [deg]
    added_mass : the table's added_mass_N in the node masses (:func:`lump_added_mass`).
    velocity : where the law is evaluated (:class:`TableForcing`); model : a FluidModel over the table's
        segments (default law (1); its memory relaxes over the motion's stroke where its law says so).
    Compared over cycles 2..N. NonFiniteError if the run diverges.
    """
    ea = require_elastica()
    if motion.cycles < 2:
        raise InputError(f"motion: {motion.cycles} cycle; expected 2 or more (the first starts from rest)")
    T = motion.period
    steps = int(math.ceil(T / rod.time_step))
    dt = T / steps

    class Simulator(ea.BaseSystemCollection, ea.Constraints, ea.Forcing, ea.CallBacks):
        pass

    sim = Simulator()
    cosserat = build_rod(rod)
    if added_mass:
        lump_added_mass(cosserat, table)
    sim.append(cosserat)
    made = {}
    sim.constrain(cosserat).using(_kept(PrescribedBaseRotation, made), constrained_position_idx=(0,),
                                  constrained_director_idx=(0,), motion=motion, time_step=dt, end_time=motion.end_time)
    sim.add_forcing_to(cosserat).using(_kept(TableForcing, made), table=table, velocity=velocity, model=model,
                                       stroke_rad=float(getattr(motion, "stroke_rad", 0.0)))
    sim.collect_diagnostics(cosserat).using(_kept(Monitor, made), made, table.n_segments, steps, motion.cycles, dt)
    sim.finalize()
    stepper = ea.PositionVerlet()
    t = np.float64(0.0)
    start = _time.perf_counter()
    for k in range(motion.cycles * steps):
        t = stepper.step(sim, t, dt)
        if k % steps == steps - 1 and not np.all(np.isfinite(cosserat.position_collection)):
            raise NonFiniteError(f"rod: the run diverged in cycle {k // steps + 1} (time step {dt:.3g} s); "
                                 "expected a smaller max frequency or a stiffer/softer rod within the caps")
    wall = _time.perf_counter() - start
    return _summary(made["Monitor"], motion, rod, dt, steps, wall, offset_deg, added_mass, velocity)


def _summary(m, motion, rod: ArmRod, dt, steps, wall, offset_deg, added_mass, velocity) -> dict:
    T, later = motion.period, slice(1, motion.cycles)
    span = T * (motion.cycles - 1)
    segments = m.impulse[later].sum(axis=0) / span                     # (n, 3) [N]
    fluid = segments.sum(axis=0)
    base = fluid - (m.momentum[-1] - m.momentum[1]) / span
    dissipated = -m.work[later].sum()
    power = (dissipated + m.energy[-1] - m.energy[1]) / span
    per_cycle = m.impulse.sum(axis=1) / T
    amplitude = getattr(motion, "amplitude", None)

    def thrust(F):
        return float(axial_thrust(F[:2], amplitude, [math.radians(offset_deg)])[0]) if amplitude else None

    return {
        "cycle_mean_force_N": fluid[:2].tolist(),
        "cycle_mean_base_force_N": base[:2].tolist(),
        "segment_cycle_mean_force_N": segments[:, :2].tolist(),
        "offset_deg": offset_deg,
        "thrust_N": thrust(fluid),
        "thrust_per_cycle_N": [thrust(F) for F in per_cycle],
        "base_power_W": float(power),
        "fluid_dissipation_W": float(dissipated / span),
        "max_tip_deflection_over_L": float(m.tip.max()),
        "max_bend_deg": float(np.degrees(m.bend[later].max())),
        "max_strain": m.strain,
        "cycles_compared": list(range(2, motion.cycles + 1)),
        "rod": {"elements": rod.n_elements, "bending_modulus_Pa": rod.bending_modulus,
                "EI_base_N_m2": float(rod.bending_stiffness[0]), "EI_tip_N_m2": float(rod.bending_stiffness[-1]),
                "stretch_modulus_Pa": rod.youngs_modulus, "shear_modulus_Pa": rod.shear_modulus,
                "max_gyration_over_L": rod.gyration_over_length, "density_kg_m3": rod.density},
        "added_mass": bool(added_mass), "velocity": velocity,
        "time_step_s": dt, "steps_per_cycle": steps, "period_s": T,
        "wall_s_per_cycle": wall / motion.cycles,
    }
