"""The joint angles the swimmer model means (docs/model.md sections 5-6), checked before a run.

Angles are outward-positive, Phi_j = phi_1 + ... + phi_j, segment j of the left arm along
(-cos Phi_j, sin Phi_j) from its anchor at a rear corner of the body. So:

- Phi_1 < -90 deg points segment 1 forward and inward from the corner, into the body: the
  model has no body-arm contact, so such a gait is refused;
- |Phi_j| > 180 deg is an arm wound past straight forward: refused (the angle is no longer
  what the gait parameters say, and the paper's gaits stay far inside);
- an arm whose points reach the body axis (y < 0 for the left arm) crosses its mirror image:
  still a valid run of the model (no contact, docs/model.md 5), so only a warning.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from dragfit.errors import ParameterError
from dragfit.sim.model import SwimmerParameters
from dragfit.sim.sweep import make_gait

#: samples of one gait period used to find the angle ranges (the sculling extremes are exact
#: at the stroke reversals, which are added; an undulation's sines are then within 1e-4 rad)
SAMPLES = 701
BODY = -math.pi / 2  # [rad] Phi_1 below this points segment 1 into the body
WOUND = math.pi      # [rad] |Phi_j| above this winds an arm past straight forward


def cumulative_angles(gait) -> np.ndarray:
    """Return Phi_j(t) = phi_1 + ... + phi_j over one period. [rad]  (n_t, n_joints) float"""
    t = np.concatenate([np.linspace(0.0, gait.period, SAMPLES), gait.breakpoints])
    return np.cumsum(gait.phi(t), axis=-1)


def check_gait(gait, params=None) -> str | None:
    """Raise InputError if ``gait`` puts an arm into the body or past +-180 deg; return a warning or None.

    params : SwimmerParameters (default: the paper's), for the crossing warning: the anchor
        half-width [m] and the segment length [m].
    """
    describe = gait.describe()
    if not (math.isfinite(gait.period) and gait.period > 0):
        raise ParameterError("omega", f"{describe['omega_rad_s']:g} rad/s gives a period of {gait.period:g} s; "
                                      "expected a rate whose period is a finite time")
    psi, A = math.degrees(describe["offset_rad"]), math.degrees(describe["amplitude_rad"])
    Phi = cumulative_angles(gait)
    low = float(Phi[:, 0].min())
    if low < BODY - 1e-12:
        raise ParameterError("offset", f" {psi:g} deg, amplitude {A:g} deg: phi_1 reaches psi - A = "
                             f"{math.degrees(low):.6g} deg; below -90 deg segment 1 points into the body "
                             f"(expected psi - A >= -90 deg)", ("amplitude",))
    worst = float(np.abs(Phi).max())
    if worst > WOUND + 1e-12:
        j = int(np.unravel_index(np.abs(Phi).argmax(), Phi.shape)[1]) + 1
        raise ParameterError("offset", f" {psi:g} deg, amplitude {A:g} deg"
                             + (f", B {math.degrees(describe['B_rad']):g} deg" if "B_rad" in describe else "")
                             + f": the angle of segment {j} reaches {math.degrees(worst):.6g} deg; expected every "
                             f"segment within +-180 deg of trailing straight behind (psi + A <= 180 deg)",
                             ("amplitude", "B"))
    params = params or SwimmerParameters()
    half_width = abs(params.mounts[0].anchor[1])
    y = half_width + params.L / params.n_segments * np.cumsum(np.sin(Phi), axis=-1)
    if y.min() < 0:
        return (f"offset {psi:g} deg, amplitude {A:g} deg: the arms cross the body axis and each other "
                "during the stroke; the model has no contact, the run is valid as a model only")
    return None


def check_grid(grid: dict, gait: str, direction: str) -> str | None:
    """Raise InputError if a run of the grid puts an arm into the body or past +-180 deg; return a warning.

    grid : the sweep's values in SI (rad, rad/s). At each instant Phi_j = psi + A f(t) + B g_j(t)
    with |f| <= 1, linear in psi, A and B, and the shape does not depend on omega: so its extremes
    over the grid are at the largest A, the smallest or largest psi and B (for every k and chi),
    and those corners decide the refusals exactly; the crossing warning is judged there too.
    """
    corner = {"amplitude": [max(grid["amplitude"])], "offset": sorted({min(grid["offset"]), max(grid["offset"])}),
              "omega": [grid["omega"][0]]}
    if "B" in grid:
        corner.update(B=sorted({min(grid["B"]), max(grid["B"])}), k=list(grid["k"]), chi=list(grid["chi"]))
    found = set()
    for values in itertools.product(*corner.values()):
        message = check_gait(make_gait(gait, dict(zip(corner, values)), direction))
        if message:
            found.add(message)
    return f"at the grid's extremes: {sorted(found)[0]}" if found else None
