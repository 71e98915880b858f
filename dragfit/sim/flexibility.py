"""What flexibility does to the sculling thrust: the same stroke over bending stiffness (issue 23).

:func:`stiffness_sweep` runs :func:`~dragfit.sim.soft_arm.run_tethered` for each bending modulus E
(EI(s) = E pi r(s)^4 / 4 on the table's tapered arm, rho = 1000 kg/m^3) and collects the
cycle-mean thrust at an offset, the mean mechanical power at the base and the largest bend per
run; :func:`plot_stiffness_sweep` draws them against E beside the rigid arm's.

What the model includes: the arm's elastic deformation under the fluid and inertial loads (its
lag in the power stroke, the release of the stored bending energy, its changed segment velocities
and orientations), each segment's force from law (1) at its own velocity and tangent, and the
added mass as the rod's mass when asked. What it cannot include: the coefficients come from CFD of
rigid arms turning about their base, so the flow's answer to the bending (the shed vorticity of a
whipping tip, the wake that the recovery stroke moves back through, which costs the rigid arm 3
times law (1)'s recovery impulse, docs/prescribed-motions.md section 8) is absent; nor does the
rod dissipate energy internally (no viscoelastic loss: a real rubber's damping would cost power
and calm the ringing after each ramp).
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from dragfit.figstyle import save, styled
from dragfit.sim.figures import _pyplot
from dragfit.sim.soft_arm import arm_rod, run_tethered

#: Bending moduli of the study [Pa]: a rigid reference, 3D-printed plastics, elastomers, silicone rubbers.
MODULI = (3.0e10, 1.0e9, 1.0e8, 3.0e7, 1.0e7, 3.0e6, 1.0e6, 3.0e5)
#: Material ranges drawn on the figure: (name, low [Pa], high [Pa]).
MATERIALS = (("silicone rubbers", 1.0e5, 1.0e6), ("polyurethane elastomers", 1.0e7, 1.0e8),
             ("3D-printed plastics", 1.5e9, 3.5e9))
VARIABLES = {"thrust_N": "N", "base_power_W": "W", "max_bend_deg": "deg", "max_tip_deflection_over_L": "1",
             "cycle_mean_force_x_N": "N", "cycle_mean_force_y_N": "N", "EI_base_N_m2": "N m^2",
             "EI_tip_N_m2": "N m^2", "wall_s_per_cycle": "s"}


def stiffness_sweep(table, motion, moduli=MODULI, *, offset_deg: float = 30.0, added_mass: bool = True,
                    elements_per_segment: int = 2) -> xr.Dataset:
    """Return the tethered sculling arm over bending moduli ``moduli`` [Pa] : dimension ``bending_modulus``.

    Variables (units in attrs): ``thrust_N`` at ``offset_deg`` [deg], ``base_power_W``,
    ``max_bend_deg``, ``max_tip_deflection_over_L``, the cycle-mean CFD-frame force, EI at the
    base and the tip, ``wall_s_per_cycle``; over the cycles after the first of ``motion``.
    """
    runs = [run_tethered(table, motion, arm_rod(table, E, elements_per_segment=elements_per_segment),
                         offset_deg=offset_deg, added_mass=added_mass) for E in moduli]
    data = {name: ("bending_modulus", [_value(run, name) for run in runs], {"units": unit})
            for name, unit in VARIABLES.items()}
    return xr.Dataset(data, coords={"bending_modulus": ("bending_modulus", np.asarray(moduli, float), {"units": "Pa"})},
                      attrs={"table": table.name, "amplitude_deg": motion.amplitude_deg,
                             "omega_rad_s": motion.omega_rad_s, "cycles": motion.cycles, "offset_deg": offset_deg,
                             "added_mass": int(added_mass), "elements_per_segment": elements_per_segment,
                             "density_kg_m3": runs[0]["rod"]["density_kg_m3"]})


def _value(run: dict, name: str) -> float:
    if name.startswith("cycle_mean_force_"):
        return run["cycle_mean_force_N"]["xy".index(name[-3])]
    if name.startswith("EI_"):
        return run["rod"][name]
    return run[name]


@styled
def plot_stiffness_sweep(sweeps, path, labels=None):
    """Draw thrust [mN], base power [mW] and the largest bend [deg] against E [Pa]; return the path.

    sweeps : one or more :func:`stiffness_sweep` datasets (e.g. with and without added mass), whose
        stiffest point is the rigid reference (a dotted line in the thrust and power panels).
    """
    plt = _pyplot()
    sweeps = [sweeps] if isinstance(sweeps, xr.Dataset) else list(sweeps)
    labels = labels or [("with added mass" if ds.attrs["added_mass"] else "drag only") for ds in sweeps]
    fig, axes = plt.subplots(3, 1, figsize=(6.4, 7.2), sharex=True)
    panels = (("thrust_N", 1e3, "thrust at ψ = {offset:g}° [mN]"),
              ("base_power_W", 1e3, "mean power at the base [mW]"),
              ("max_bend_deg", 1.0, "largest bend [deg]"))
    for ds, label, style in zip(sweeps, labels, ("o-", "s--", "^:")):
        E = ds["bending_modulus"].values
        stiff = int(np.argmax(E))
        for ax, (name, scale, _) in zip(axes, panels):
            line, = ax.semilogx(E, ds[name].values * scale, style, label=label)
            if name != "max_bend_deg":
                ax.axhline(ds[name].values[stiff] * scale, color=line.get_color(), lw=0.8, ls=":")
    first = sweeps[0]
    for ax, (_, _, ylabel) in zip(axes, panels):
        ax.set_ylabel(ylabel.format(offset=first.attrs["offset_deg"]))
        for k, (name, low, high) in enumerate(MATERIALS):
            ax.axvspan(low, high, color=f"C{k + 4}", alpha=0.12, lw=0)
            if ax is axes[0]:
                ax.text(math.sqrt(low * high), 1.0, name, transform=ax.get_xaxis_transform(), ha="center",
                        va="bottom", fontsize=7)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=8, loc="upper right")
    axes[-1].set_xlabel("bending Young's modulus E [Pa]  (EI = E π r⁴ / 4, r from 10 mm to 1 mm)")
    fig.suptitle(f"One sculling arm, A = {first.attrs['amplitude_deg']:g}°, {first.attrs['omega_rad_s']:g} rad/s "
                 f"recovery; dotted: the rigid arm", fontsize=10)
    fig.tight_layout()
    return save(fig, path)
