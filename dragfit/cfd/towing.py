"""The towed arm: a sculling arm in a stream, as a swimmer's arm sees the water (docs/cfd.md, "Towed cases").

A swimmer moving forward at speed U sees the water stream backward at U along its axis. A towed
case holds the arm's pivot fixed in the CFD frame and lets the water stream past it:

    u_inf = -U e_fwd,  e_fwd = (-cos(psi + A), -sin(psi + A), 0),

where e_fwd is the body's forward axis in the CFD frame (docs/model.md section 6 and
:func:`dragfit.validate.sculling.axial_thrust`: a power stroke starts at theta = 0, the
swimmer's arm at phi_1 = psi + A, so phi_1 = psi + A - theta). U = 0 is the tethered case.
This is ITTC's towed self-propulsion test done in the CFD: the net axial force at each towing
speed, and the speed where the arms' thrust balances the body's drag.

On the isolated arm the far field is a free stream (OpenFOAM's ``freestreamVelocity`` and
``freestreamPressure``: fixed value where the stream enters, zero gradient where it leaves, sorted
by the stream's direction against each face's normal, so it holds on the rotating mesh of the
sculling case, whose far field turns with the arm). The initial field is the stream. On the
two-arm rig the stream runs along the symmetry plane (the body's -X). A tank's walls cannot carry
a stream (a towing tank moves the model, not the water; so does this construction, in the arm's
frame): refused.

The domain. Downstream of the arm the box reaches at least :data:`DOWNSTREAM_D` base diameters
(two arm lengths of the paper's arm) along the stream from every point of the arm, over the
whole stroke (the isolated arm's mesh turns with it, so the stream's direction in the mesh turns
by -2A); upstream at least :data:`UPSTREAM_D`, the tethered case's clearance. Why 20 D: the
stream carries the wake U T per cycle (2-6 D at 0.05-0.15 m/s and T = 0.81 s), so 20 D holds the
wake of the last 3-10 cycles, whose induced velocity at the arm falls as the inverse of the
distance (a vortex 20 D away induces a 20th of what it induced one D away), and older wake leaves
through the free-stream outflow. The tethered box (46 D x 31 D x 20 D) already gives 20 D
downstream for the paper's gait (psi = 30, A = 20 deg: the stream at 10-50 deg in the mesh):
that case keeps it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dragfit.errors import InputError, ParameterError

DOWNSTREAM_D = 20.0  # [D] water downstream of every point of the arm, along the stream
UPSTREAM_D = 15.0  # [D] water upstream of every point of the arm, as the tethered case's clearance
STROKE_SAMPLES = 9  # directions of the stream in the mesh over the stroke, for the domain and the wake box


@dataclass(frozen=True)
class Tow:
    """The stream of a towed case: the swimmer's speed and the offset that fixes its axis.

    speed_m_s : float   U >= 0, the body's forward speed; the water streams at U backward. [m/s]
    offset_deg : float  psi, the sculling offset of the arm from the body's axis. [deg]
    """

    speed_m_s: float
    offset_deg: float

    def __post_init__(self):
        for name, value, unit in (("tow", self.speed_m_s, "m/s"), ("offset", self.offset_deg, "deg")):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ParameterError(name, f"expected a finite number in {unit}, got {value!r}")
        if self.speed_m_s < 0:
            raise ParameterError("tow", f"expected a towing speed >= 0 m/s (the body moving forward), "
                                 f"got {self.speed_m_s!r}")
        if not -180.0 <= self.offset_deg <= 180.0:
            raise ParameterError("offset", f"expected psi in [-180, 180] deg, got {self.offset_deg!r}")

    @property
    def offset(self) -> float:
        """psi. [rad]"""
        return math.radians(self.offset_deg)

    def forward_axis(self, amplitude: float) -> np.ndarray:
        """Return e_fwd, the body's forward axis in the CFD frame, (3,) float; amplitude A [rad]. [-]"""
        phi = self.offset + amplitude
        return np.array([-math.cos(phi), -math.sin(phi), 0.0])

    def stream(self, amplitude: float) -> np.ndarray:
        """Return the water's velocity u_inf = -U e_fwd in the CFD frame, (3,) float; amplitude A [rad]. [m/s]"""
        return -self.speed_m_s * self.forward_axis(amplitude) + 0.0  # + 0.0: no -0 in a written value

    def record(self, amplitude: float) -> dict:
        """Return the manifest's ``tow`` object (docs/data-model.md section 2); amplitude A [rad]."""
        return {"speed_m_s": self.speed_m_s, "offset_deg": self.offset_deg,
                "forward_axis": [round(float(v), 15) + 0.0 for v in self.forward_axis(amplitude)],
                "stream_m_s": [round(float(v), 15) + 0.0 for v in self.stream(amplitude)]}


def tow_from_record(record: dict | None) -> Tow | None:
    """Return the :class:`Tow` of a manifest's ``tow`` object (``None``: a case in still water)."""
    if record is None:
        return None
    try:
        return Tow(float(record["speed_m_s"]), float(record["offset_deg"]))
    except (KeyError, TypeError, ValueError) as error:
        raise InputError(f"tow: expected an object with speed_m_s and offset_deg, got {record!r}") from error


def stroke_directions(tow: Tow, amplitude: float, turns_with_arm: bool) -> np.ndarray:
    """Return the stream's unit directions in the mesh over the stroke, (STROKE_SAMPLES, 3) float. [-]

    turns_with_arm : the isolated arm's mesh turns with the arm (theta = 0..2A), so the stream
        turns by -theta in it; the rig's mesh stays (one direction, repeated).
    """
    phi = tow.offset + amplitude
    theta = np.linspace(0.0, 2.0 * amplitude, STROKE_SAMPLES) if turns_with_arm else np.zeros(STROKE_SAMPLES)
    angle = phi - theta
    return np.column_stack([np.cos(angle), np.sin(angle), np.zeros(STROKE_SAMPLES)])


def towed_bounds(lo, hi, arm_points, directions, D: float) -> tuple[np.ndarray, np.ndarray]:
    """Return the box ``(lo, hi)`` grown so the stream has room downstream and upstream of the arm. [m]

    lo, hi : (3,) float, the tethered box [m];  arm_points : (k, 3) float, points of the arm in
    the mesh (base and tip) [m];  directions : (m, 3) float, the stream's unit directions [-].
    Every point p + DOWNSTREAM_D D u and p - UPSTREAM_D D u lies in the box; faces that must move
    move outward to a whole half D (a readable blockMeshDict), the others stay.
    """
    p = np.asarray(arm_points, dtype=float)[:, None, :]
    u = np.asarray(directions, dtype=float)[None, :, :]
    reach = np.concatenate([(p + DOWNSTREAM_D * D * u).reshape(-1, 3), (p - UPSTREAM_D * D * u).reshape(-1, 3)])
    need_lo, need_hi = reach.min(axis=0), reach.max(axis=0)
    half = 0.5 * D
    new_lo = np.where(need_lo < lo, np.floor(need_lo / half + 1e-9) * half, lo)
    new_hi = np.where(need_hi > hi, np.ceil(need_hi / half - 1e-9) * half, hi)
    return new_lo, new_hi


def wake_shifts(tow: Tow, directions, period: float) -> np.ndarray:
    """Return how far the stream carries the water in one cycle, per direction, (m, 3) float. [m]

    The wake box of the mesh (its level-1 refinement behind the arm) is grown by these, so the
    last cycle's wake is resolved as it leaves the arm. period : the sculling period T [s].
    """
    return tow.speed_m_s * period * np.asarray(directions, dtype=float)


def check_tow(tow: Tow, motion, tank) -> None:
    """Raise :class:`InputError` if the case cannot carry the stream: not sculling, or a tank."""
    if getattr(motion, "kind", None) != "sculling":
        raise ParameterError("tow", f"the towed arm sculls (eq. (3)); expected motion sculling, "
                             f"got {getattr(motion, 'kind', motion)}", also=("motion",))
    if tank is not None:
        raise ParameterError("tow", "no-slip walls around the rig cannot carry a stream; tow it in open water "
                             "(without tank)", also=("tank",))


def stream_from_attrs(attrs, source: str) -> np.ndarray | None:
    """Return a forces dataset's stream u_inf in the CFD frame, (3,) float [m/s], or None in still water.

    attrs : the dataset's attributes; ``tow`` is the manifest's ``tow`` object as JSON text
    (docs/data-model.md section 2). Its stream must be three finite numbers in the plane of the
    rotation, of magnitude its ``speed_m_s``; InputError naming ``source`` otherwise.
    """
    import json

    text = attrs.get("tow")
    if text is None:
        return None
    try:
        record = json.loads(text)
        stream = np.asarray(record["stream_m_s"], dtype=float)
        speed = float(record["speed_m_s"])
    except (TypeError, ValueError, KeyError, json.JSONDecodeError):
        raise InputError(f"{source}: attribute 'tow': expected the manifest's tow object with stream_m_s "
                         f"[ux, uy, 0] and speed_m_s") from None
    if stream.shape != (3,) or not np.isfinite(stream).all() or not math.isfinite(speed) or speed < 0 \
            or stream[2] != 0 or abs(float(np.linalg.norm(stream)) - speed) > 1e-9 * max(speed, 1.0):
        raise InputError(f"{source}: attribute 'tow': stream_m_s {stream.tolist()} and speed_m_s {speed!r}; "
                         "expected a finite in-plane stream [ux, uy, 0] of magnitude speed_m_s >= 0")
    return stream
