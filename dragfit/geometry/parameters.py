"""Arm parameters and bend definitions (docs/model.md section 1), SI units throughout.

The paper gives the frustum proportions (tip 0.1 D, L = 10 D) and 19 staggered sucker pairs;
sucker sizes, their spacing and the bend shapes are dragfit's documented choices.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from dragfit.errors import InputError, ParameterError
from dragfit.limits import check_arm

CONFIGURATIONS = ("straight", "concave", "convex")


def _check_finite(obj, *names):
    for name in names:
        value = getattr(obj, name)
        if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
            raise InputError(f"{name}: expected a finite number, got {value!r}")


@dataclass(frozen=True)
class Bend:
    """A planar bend of the arm's centreline in the rotation (x-y) plane.

    The curvature is uniform over the arclength interval ``[start, 1] * L`` and zero before it,
    so the centreline is straight from the base to ``start * L`` and a circular arc after it.

    angle : float
        Total turn of the tangent from base to tip. [rad] Positive turns toward +y (the oral,
        leading side: the concave arm, cup facing the flow); negative turns away (convex).
    start : float
        Where the bend begins, as a fraction of the arm length L. [-] In [0, 1).
    """

    angle: float = 0.0
    start: float = 0.0

    def __post_init__(self):
        _check_finite(self, "angle", "start")
        if not 0.0 <= self.start < 1.0:
            raise InputError(f"bend_start: expected a fraction of L in [0, 1), got {self.start}")
        if abs(self.angle) > 1.5 * math.pi:
            raise InputError(f"bend_angle: expected at most 270 deg in magnitude, got {math.degrees(self.angle):.6g} deg")


#: The configurations of Fig. 3a. Concave: about 90 deg distributed along the whole arm.
#: Convex: 60 deg away from the flow over the last 30 % of the arm (segments 8-10 turn).
DEFAULT_BENDS = {
    "straight": Bend(0.0, 0.0),
    "concave": Bend(math.radians(90.0), 0.0),
    "convex": Bend(math.radians(-60.0), 0.7),
}


@dataclass(frozen=True)
class ArmParameters:
    """Geometry and tessellation of one octopus-like arm. [SI]

    D : float
        Base diameter. [m] Default 0.02 (the prototype of Section VI).
    tip_ratio : float
        Tip diameter / D. [-] Default 0.1 (Section III).
    length_ratio : float
        L / D. [-] Default 10 (Section III).
    n_segments : int
        Equal-arclength segments, numbered 1 (base) to n (tip). [-] Default 10 (Fig. 3b).
    n_sucker_pairs : int
        Sucker pairs along the oral side; 0 gives a plain frustum. [-] Default 19 (Section III).
    sucker_diameter_ratio : float
        Sucker diameter / local arm diameter. [-] Default 0.35.
    sucker_protrusion_ratio : float
        Sucker protrusion beyond the arm surface / local arm diameter. [-] Default 0.12.
    sucker_start, sucker_end : float
        Arclength positions of the first and last pair, fractions of L. [-] 0.05, 0.95.
    sucker_stagger : float
        Axial offset between the two rows, as a fraction of the pair pitch. [-] Default 0.5.
    sucker_row_angle : float
        Angle of each row from the oral direction (+y), about the arm axis. [rad] Default 30 deg.
    n_circumferential : int
        Polygon sides of the frustum cross-section. [-] Default 48.
    n_axial_per_segment : int
        Frustum rings per segment; segment boundaries always fall on rings. [-] Default 8.
    n_sucker_sides : int
        Polygon sides of each sucker cylinder. [-] Default 16.
    """

    D: float = 0.02
    tip_ratio: float = 0.1
    length_ratio: float = 10.0
    n_segments: int = 10
    n_sucker_pairs: int = 19
    sucker_diameter_ratio: float = 0.35
    sucker_protrusion_ratio: float = 0.12
    sucker_start: float = 0.05
    sucker_end: float = 0.95
    sucker_stagger: float = 0.5
    sucker_row_angle: float = math.radians(30.0)
    n_circumferential: int = 48
    n_axial_per_segment: int = 8
    n_sucker_sides: int = 16

    def __post_init__(self):
        _check_finite(self, *(f.name for f in dataclasses.fields(self)))
        for name in ("D", "length_ratio", "sucker_diameter_ratio", "sucker_protrusion_ratio"):
            if getattr(self, name) <= 0:
                raise InputError(f"{name}: expected a positive value, got {getattr(self, name)}")
        if not 0 < self.tip_ratio <= 1:
            raise InputError(f"tip_ratio: expected a value in (0, 1], got {self.tip_ratio}")
        for name, low in (("n_segments", 1), ("n_sucker_pairs", 0), ("n_circumferential", 8),
                          ("n_axial_per_segment", 1), ("n_sucker_sides", 6)):
            value = getattr(self, name)
            if int(value) != value or value < low:
                raise InputError(f"{name}: expected a whole number >= {low}, got {value}")
        check_arm(self)  # before any array of this size is made
        if not 0 <= self.sucker_start <= self.sucker_end <= 1:
            raise InputError("sucker_start, sucker_end: expected 0 <= sucker_start <= sucker_end <= 1, "
                             f"got {self.sucker_start}, {self.sucker_end}")
        if not 0 <= self.sucker_stagger <= 1:
            raise InputError(f"sucker_stagger: expected a fraction of the pitch in [0, 1], got {self.sucker_stagger}")
        if not 0 < self.sucker_row_angle < math.pi / 2:
            raise InputError(f"sucker_row_angle: expected an angle in (0, 90) deg, got {math.degrees(self.sucker_row_angle):.6g} deg")
        if self.sucker_diameter_ratio >= 2 * math.sin(self.sucker_row_angle):
            # the two rows' footprints would overlap across the oral line
            raise InputError(f"sucker_diameter_ratio: suckers do not fit, {self.sucker_diameter_ratio} "
                             f">= 2 sin(sucker_row_angle) = {2 * math.sin(self.sucker_row_angle):.4g}")
        if self.n_sucker_pairs > 1:
            pitch = (self.sucker_end - self.sucker_start) * self.L / (self.n_sucker_pairs - 1)
            if self.sucker_diameter_ratio * self.D >= pitch * 2:
                raise InputError(f"n_sucker_pairs: suckers do not fit, the sucker diameter {self.sucker_diameter_ratio * self.D:.4g} m "
                                 f"exceeds twice the pair pitch {pitch:.4g} m")

    @property
    def L(self) -> float:
        """Arm length. [m]"""
        return self.D * self.length_ratio

    @property
    def segment_length(self) -> float:
        """Centreline length of every segment, l_i = L / n. [m]"""
        return self.L / self.n_segments

    def diameter(self, s):
        """Return the frustum diameter at arclength ``s`` from the base. [m]

        s : float or (k,) float
            Arclength from the base. [m]
        """
        return self.D * (1.0 - (1.0 - self.tip_ratio) * (s / self.L))

    def replace(self, **changes) -> "ArmParameters":
        """Return a copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        """Return the parameters as a plain dict of SI values (for manifests)."""
        return dataclasses.asdict(self)


def parse_overrides(pairs, params: ArmParameters | None = None, bend: Bend | None = None):
    """Return ``(params, bend)`` with ``KEY=VALUE`` overrides applied.

    Keys are :class:`ArmParameters` fields, or ``bend_angle`` / ``bend_start`` of the bend.
    An angle may be given in degrees with a ``_deg`` suffix (``sucker_row_angle_deg=30``,
    ``bend_angle_deg=80``); every other value is SI. Unknown keys and unparsable values raise
    :class:`InputError` naming the key.
    """
    params = params or ArmParameters()
    bend = bend or Bend()
    arm_changes, bend_changes = {}, {}
    fields = {f.name: f for f in dataclasses.fields(ArmParameters)}
    for pair in pairs or ():
        key, sep, text = pair.partition("=")
        key = key.strip()
        if not sep:
            raise ParameterError("pairs", f" {pair!r}: expected KEY=VALUE")
        degrees = key.endswith("_deg")
        name = key.removesuffix("_deg")
        is_bend = name in ("bend_angle", "bend_start")
        if not is_bend and name not in fields:
            known = ", ".join(sorted([*fields, "bend_angle", "bend_start"]))
            raise ParameterError("pairs", f" {key}: unknown parameter; known: {known}")
        try:
            value = float(text)
        except ValueError:
            raise ParameterError("pairs", f" {key}: expected a number, got {text!r}") from None
        if degrees:
            if name not in ("sucker_row_angle", "bend_angle"):
                raise ParameterError("pairs", f" {key}: only angles take the _deg suffix")
            value = math.radians(value)
        if not is_bend and fields[name].type in ("int", int):
            if value != int(value):
                raise ParameterError("pairs", f" {key}: expected a whole number, got {text!r}")
            value = int(value)
        (bend_changes if is_bend else arm_changes)[name.removeprefix("bend_") if is_bend else name] = value
    return params.replace(**arm_changes), dataclasses.replace(bend, **bend_changes)
