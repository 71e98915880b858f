"""The paper's two-arm tethered rig (Section VI, Figs. 13-14) as one arm beside a symmetry plane.

Two arms, mirror images, turn about parallel vertical axes ``spacing`` [m] apart, counter-rotating
(eq. (3) per arm, docs/prescribed-motions.md section 5). The mirror symmetry lets the pair be
computed as one arm beside a symmetry plane half the spacing from its pivot; the pair's forces
are this arm's and its mirror image's.

Conventions (docs/cfd.md, "The two-arm rig"), derived from the paper:

* The body's frame: X forward (the thrust direction), Y lateral, z vertical. The arms trail
  behind the body; phi_1 = 0 is an arm along the body's axis, pointing backward (-X).
* **Each offset opens outward**, away from the other arm: the left arm (pivot at Y = +spacing/2)
  points along (-cos phi_1, sin phi_1). Opened inward, arms 200 mm long on pivots 25 mm apart
  would cross behind the body at any offset above a few degrees; the rig's spacing, just above
  the 20 mm base diameter, is what lets both arms reach phi_1 = 0 side by side.
* **The power stroke turns inward** (phi_1 falls from psi + A to psi - A), the recovery outward,
  as the paper's text says ("moving outwards during the recovery stroke and inwards during the
  power stroke"). Eq. (3) written literally raises phi_1 in the fast stroke; with the offsets
  opening outward that is an outward power stroke, whose drag points backward. The inward
  power stroke is the one whose mean force points forward (tests/cfd/test_tethered_rig.py).
* The CFD frame is the arm's own (docs/model.md section 2: arm along +x at theta = 0, rotation
  about +z): phi_1 = psi + A - theta, so the left arm is the CFD arm turned by pi - (psi + A),
  with no reflection. The symmetry plane, the body's axis Y = 0, is then the plane
  n . x = -spacing / 2 with n = (sin(psi + A), -cos(psi + A), 0) of the CFD frame.

The mesh moves by morphing (:func:`dynamic_mesh_dict`): the arm's patches move as a solid body
(``solidBodyMotionDisplacement`` with the motion's table), the far field is fixed, the symmetry
plane lets points slide along it, and ``displacementLaplacian`` with a diffusivity falling as the
inverse square of the distance to the arm carries the motion into the volume. The mesh is generated at mid-stroke (theta = A), so it
deforms by at most A either way, and moved to theta = 0 before the solver starts
(:func:`premove_table`; the runner checks the mesh at both extremes, theta = 2A and 0, and
keeps the worst of checkMesh's verdicts over every step of the way).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dragfit.cfd.towing import DOWNSTREAM_D
from dragfit import limits
from dragfit.errors import InputError

#: the paper's rig (Section VI): pivots 25 mm apart, tank 40 x 50 x 50 cm [m]
PAPER_SPACING = 0.025
PAPER_TANK = (0.40, 0.50, 0.50)
SYMMETRY = "symmetry"  # the symmetry plane's patch
TANK = "tank"  # the tank's walls (patch)
PREMOVE_STEPS = 8  # pseudo-time steps per A of the pre-move (measured: skewness grows smoothly at 2.5 deg a step)
SETTLE_RUNS = 2  # fresh one-step runs of the motion solver at theta = 0 before the solver starts (settle_times)
CLEARANCE_D = 15.0  # [D] far field beyond the swept arm, as the isolated arm's 15 D


@dataclass(frozen=True)
class TwoArmRig:
    """The two-arm rig around one arm: offset, spacing of the pivots and the optional tank.

    offset_deg : float         psi, the sculling offset from the body's axis. [deg]
    spacing_m : float          Distance between the two pivots. [m]
    tank_m : (3,) float or None
        Tank interior length (along the body's axis) x width x height. [m] ``None``: open water
        (a far field 15 D beyond the swept arm, as the isolated arm's).
    """

    offset_deg: float
    spacing_m: float = PAPER_SPACING
    tank_m: tuple[float, float, float] | None = None

    @property
    def offset(self) -> float:
        """psi. [rad]"""
        return math.radians(self.offset_deg)

    def record(self, amplitude: float) -> dict:
        """Return the manifest's ``rig`` object (amplitude A [rad] sets the plane's CFD-frame normal)."""
        forward, normal = body_axes(self.offset, amplitude)
        return {"arms": 2, "offset_deg": self.offset_deg, "spacing_m": self.spacing_m,
                "tank_m": None if self.tank_m is None else list(self.tank_m),
                "symmetry_plane": {"normal": [round(float(v), 15) for v in normal],
                                   "offset_m": -self.spacing_m / 2},
                "forward": [round(float(v), 15) for v in forward],
                "mesh_angle_deg": math.degrees(amplitude)}


def rig_from_record(record: dict | None) -> TwoArmRig | None:
    """Return the :class:`TwoArmRig` of a manifest's ``rig`` object (``None``: an isolated arm)."""
    if record is None:
        return None
    tank = record.get("tank_m")
    return TwoArmRig(float(record["offset_deg"]), float(record["spacing_m"]), None if tank is None else tuple(tank))


def check_rig(rig: TwoArmRig, amplitude: float, D: float, L: float) -> None:
    """Raise :class:`InputError` if the pair cannot move as asked: arms crossing, a pivot too close.

    amplitude : A [rad]; D : base diameter [m]; L : arm length [m].
    """
    for name, value in (("offset", rig.offset_deg), ("spacing", rig.spacing_m)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise InputError(f"{name}: expected a finite number, got {value!r}")
    if rig.spacing_m <= D:
        raise InputError(f"spacing: {rig.spacing_m:g} m puts the two bases ({D:g} m across) into each other; "
                         f"expected more than {D:g} m")
    low, high = rig.offset - amplitude, rig.offset + amplitude
    if low < 0:
        raise InputError(f"offset: psi - A = {math.degrees(low):.6g} deg; the two arms would cross behind the "
                         f"body; expected psi >= A")
    if high > math.pi / 2:
        raise InputError(f"offset: psi + A = {math.degrees(high):.6g} deg; expected at most 90 deg (an arm "
                         f"beside the body)")
    if rig.tank_m is not None:
        lo, hi = domain_box(rig, amplitude, D, L)
        if any(not (isinstance(v, (int, float)) and v > 0) for v in rig.tank_m):
            raise InputError(f"tank: expected three positive lengths in m, got {rig.tank_m!r}")
        # the tip over the stroke and the base cap (D across) about the pivot
        reach = np.array([[-L * math.cos(p), L * math.sin(p)] for p in np.linspace(low, high, 9)]
                         + [[D / 2, 0.0], [-D / 2, 0.0]])
        inside = (reach > lo[:2] + D / 2).all() and (reach < hi[:2] - D / 2).all() and hi[2] - lo[2] > 2 * D
        if not inside:
            raise InputError(f"tank: {'x'.join(f'{v:g}' for v in rig.tank_m)} m does not hold the arms' stroke "
                             f"with D/2 to spare (arm {L:g} m, psi {rig.offset_deg:g} deg, A "
                             f"{math.degrees(amplitude):g} deg)")


def body_axes(offset: float, amplitude: float) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(forward, lateral)``, the body's X and Y axes in the CFD frame, each (3,) float. [-]

    forward points in the thrust direction; lateral away from the symmetry plane, toward the
    modelled (left) arm. offset psi, amplitude A [rad]: at theta = 0 the CFD arm (+x) is at
    phi_1 = psi + A.
    """
    phi = offset + amplitude
    return (np.array([-math.cos(phi), -math.sin(phi), 0.0]),
            np.array([math.sin(phi), -math.cos(phi), 0.0]))


def domain_box(rig: TwoArmRig, amplitude: float, D: float, L: float,
               towed: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Return the domain's corners ``(lo, hi)`` in the body's frame (X, Y, z), pivot at the origin. [m]

    Open water: X from the swept tip 15 D aft to 15 D ahead of the pivot, Y from the symmetry
    plane to 15 D beyond the arm's reach, z +-10 D (the isolated arm's clearances); towed
    (the stream along -X, :mod:`dragfit.cfd.towing`), X reaches ``DOWNSTREAM_D`` aft of the tip. Tank: its
    interior, the symmetry plane at mid-width, mid-depth, centred along the body's axis on the
    point half an arm length behind the pivots (the middle of an arm laid along the axis).
    """
    half = rig.spacing_m / 2
    if rig.tank_m is None:
        aft = DOWNSTREAM_D if towed else CLEARANCE_D
        return (np.array([-(L + aft * D), -half, -10 * D]),
                np.array([CLEARANCE_D * D, L + CLEARANCE_D * D, 10 * D]))
    length, width, height = rig.tank_m
    return (np.array([-L / 2 - length / 2, -half, -height / 2]),
            np.array([-L / 2 + length / 2, -half + width / 2, height / 2]))


def block_corners(rig: TwoArmRig, amplitude: float, D: float, L: float, towed: bool = False) -> np.ndarray:
    """Return the background block's 8 corners in the CFD frame, blockMesh's order, (8, 3) float. [m]

    The block's first axis is the body's X, its second the lateral Y (its face ``(0 1 5 4)`` is
    the symmetry plane), its third z.
    """
    forward, lateral = body_axes(rig.offset, amplitude)
    lo, hi = domain_box(rig, amplitude, D, L, towed)
    local = np.array([[lo[0], lo[1], lo[2]], [hi[0], lo[1], lo[2]], [hi[0], hi[1], lo[2]], [lo[0], hi[1], lo[2]],
                      [lo[0], lo[1], hi[2]], [hi[0], lo[1], hi[2]], [hi[0], hi[1], hi[2]], [lo[0], hi[1], hi[2]]])
    return local[:, :1] * forward + local[:, 1:2] * lateral + local[:, 2:] * np.array([0.0, 0.0, 1.0])


def block_counts(rig: TwoArmRig, amplitude: float, D: float, L: float, cell: float,
                 towed: bool = False) -> np.ndarray:
    """Return the background block's cell counts along X, Y, z for cells of about ``cell`` [m], (3,) int.

    LimitError beyond the limit ``cells`` (a spacing or tank of 1e6 m asked for 2.5e9 cells; 1e308 m
    overflowed into negative counts in the blockMeshDict).
    """
    lo, hi = domain_box(rig, amplitude, D, L, towed)
    counts = np.maximum(1.0, np.ceil((hi - lo) / cell - 1e-9))
    total = float(np.prod(counts))
    limits.check("cells", int(total) if math.isfinite(total) else math.inf,
                 f"the rig's background mesh ({'x'.join(f'{v:.4g}' for v in hi - lo)} m in cells of {cell:.4g} m)")
    return counts.astype(int)


def location_in_water(rig: TwoArmRig, amplitude: float, D: float, L: float, towed: bool = False) -> np.ndarray:
    """Return snappyHexMesh's locationInMesh: a point ahead of the pivot, off every cell face, (3,) float. [m]"""
    forward, lateral = body_axes(rig.offset, amplitude)
    lo, hi = domain_box(rig, amplitude, D, L, towed)
    # ahead of the body (the arms trail behind it); irrational-looking fractions keep it off the faces
    local = np.array([0.6137 * hi[0], lo[1] + 0.3791 * (hi[1] - lo[1]), lo[2] + 0.4313 * (hi[2] - lo[2])])
    return local[0] * forward + local[1] * lateral + np.array([0.0, 0.0, local[2]])


def premove_table(amplitude_deg: float, steps: int = PREMOVE_STEPS) -> str:
    """Return the pre-move's ``tabulated6DoFMotion`` table: the mesh from mid-stroke to both extremes.

    Pseudo-time s [-] in steps of 1/steps: the rotation from the generated mesh (theta = A) goes
    0 -> +A (theta = 2A, the end of the power stroke) at s = 1, then -> -A (theta = 0, where the
    solver starts) at s = 3, and holds there for the :data:`SETTLE_RUNS` settling steps
    (:func:`settle_times`). Rows ``(s ((0 0 0) (0 0 deg)))``, one before 0 and two after the last.
    """
    s = np.arange(-1, 3 * steps + SETTLE_RUNS + 3) / steps
    angle = amplitude_deg * np.where(s < 0, 0.0, np.where(s <= 1, s, np.maximum(2.0 - s, -1.0)))
    rows = "".join(f"({si:.15g} ((0 0 0) (0 0 {ai:.15g})))\n" for si, ai in zip(s, angle))
    return f"{s.size}\n(\n{rows})\n"


def settle_times(steps: int = PREMOVE_STEPS) -> list[str]:
    """Return the pseudo-times (OpenFOAM's folder names) of the settling runs after the pre-move.

    Each settling run is a fresh ``moveDynamicMesh`` of one step at theta = 0 from the latest
    mesh, started as the solver starts: what it moves is what the solver's first step would move
    (the motion solver computes its diffusivity on the mesh it starts from). The runner records
    the last run's largest point move (``check_mesh_extremes.settle_max_move_m``).
    """
    return [f"{3 + i / steps:g}" for i in range(1, SETTLE_RUNS + 1)]


def pair_axial_force(force_cfd, offset: float, amplitude: float):
    """Return the pair's axial (forward) force: twice the modelled arm's, the lateral parts cancel. [N]

    force_cfd : (..., 2 or 3) float
        The modelled arm's force in the CFD frame (x, y first). [N]
    offset psi, amplitude A : [rad]
    """
    force_cfd = np.asanyarray(force_cfd, dtype=float)
    forward, _ = body_axes(offset, amplitude)
    return 2.0 * (force_cfd[..., 0] * forward[0] + force_cfd[..., 1] * forward[1])
