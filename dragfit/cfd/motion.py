"""Prescribed rotations of the arm about +z in the CFD frame (docs/model.md sections 2 and 6).

Three motion kinds, each a frozen dataclass with the motion's rotation angle, rate and
angular acceleration as vectorised functions of time (:meth:`state`):

``impulsive``
    theta = omega t from rest at t = 0 (the paper's experiment and the bundled cases). The
    start is a jump of the rate; ``omega_dot`` is 0 for t > 0.
``sculling``
    eq. (3) of the paper in the CFD frame: the case starts at rest at theta = 0 at the start of
    a power stroke; the power stroke turns about +z (oral side leading, as in the impulsive
    cases) from 0 to 2A in T/7 at 6 omega, the recovery returns to 0 in 6T/7 at omega,
    T = 7A / (3 omega). The stroke ratio 6 is the paper's; ``power_ratio`` r sets another: the
    power stroke at r omega in T/(r + 1), the recovery at omega in r T/(r + 1),
    T = 2A (r + 1) / (r omega).
``oscillation``
    theta = Theta sin(2 pi f t), an impulsive start at rate 2 pi f Theta.

Sculling's rate jumps (0 -> 6 omega -> -omega -> 6 omega ...) are smoothed over a ramp of
``ramp_s`` seconds: each stroke starts and ends at rest and reaches its plateau rate with a
constant angular acceleration over ``ramp_s`` (a trapezoidal rate, theta is C1). The stroke
durations T/7, 6T/7 and the excursion 2A stay exact; the plateau rates are
2A / (T/7 - ramp_s) and 2A / (6T/7 - ramp_s), above 6 omega and omega by the factors
1 / (1 - 7 ramp_s / T) and 1 / (1 - 7 ramp_s / (6T)). The default ramp is
:data:`DEFAULT_RAMP_FRACTION` of the power stroke, so the power-stroke plateau is 5.3 % above
6 omega and the recovery's 0.9 % above omega.

OpenFOAM runs the prescribed motions with its own solid-body motion function
``tabulated6DoFMotion`` (:func:`motion_table`): a table ``(t ((x y z) (rx ry rz)))`` of
translations [m] and rotations [deg] about x, y, z through ``CofG``, which v1912 interpolates
with a Catmull-Rom spline (``interpolateSplineXY``; :func:`interpolate_table` reproduces it).
The table's uniform spacing is chosen from :func:`interpolation_bound` so that even linear
interpolation stays within :data:`TABLE_TOLERANCE` of theta(t).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dragfit import limits
from dragfit.limits import check_rate
from dragfit.errors import InputError, ParameterError
from dragfit.stroke import PAPER_POWER_RATIO, sculling_period, stroke_durations

KINDS = ("impulsive", "sculling", "oscillation")
MESHES = ("rotation", "mrf")
LEGACY = {"mesh-rotation": "rotation", "mrf": "mrf"}  # the manifests' motion before prescribed motions
DEFAULT_RAMP_FRACTION = 0.05  # [-] default ramp_s as a fraction of the power stroke T/7
TABLE_TOLERANCE = 1e-5  # [rad] largest interpolation error of the written table (0.00057 deg)
TABLE_PAD = 8  # samples the table extends beyond the end time (the last step may overshoot it)


def _positive(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise ParameterError(name, f"expected a positive finite number, got {value!r}")
    return float(value)


def _cycles(value) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or value != int(value) or value < 1:  # finite first: int(1e999) overflows
        raise ParameterError("cycles", f"expected a whole number >= 1, got {value!r}")
    return int(value)


@dataclass(frozen=True)
class Impulsive:
    """Constant-rate rotation from rest, theta = omega t.

    omega_rad_s : float   Rate, non-zero (negative: about -z, as a dataset may record). [rad/s]
    mesh : str            ``rotation`` (the mesh turns) or ``mrf`` (static mesh, rotating frame).
    """

    omega_rad_s: float
    mesh: str = "rotation"
    kind = "impulsive"

    def __post_init__(self):
        value = self.omega_rad_s
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value == 0:
            raise ParameterError("omega_rad_s", f"expected a finite non-zero rate in rad/s, got {value!r}")
        check_rate("omega_rad_s", value)
        if self.mesh not in MESHES:
            raise InputError(f"motion mesh: expected one of {', '.join(MESHES)}, got {self.mesh!r}")

    @property
    def peak_rate(self) -> float:
        """Largest |omega|. [rad/s]"""
        return abs(self.omega_rad_s)

    @property
    def peak_acceleration(self) -> float:
        """Largest |omega_dot| after the start. [rad/s^2]"""
        return 0.0

    def state(self, t):
        """Return ``(theta [rad], omega [rad/s], omega_dot [rad/s^2])``, each shaped like ``t`` [s]."""
        t = np.asanyarray(t, dtype=float)
        return self.omega_rad_s * t, np.full(t.shape, self.omega_rad_s), np.zeros(t.shape)


@dataclass(frozen=True)
class Sculling:
    """Eq. (3) in the CFD frame: power stroke 0 -> 2A at 6 omega in T/7, recovery at omega in 6T/7.

    amplitude_deg : float   A, half the excursion. [deg] (as the manifest records it)
    omega_rad_s : float     Recovery rate omega; the power stroke runs at ``power_ratio`` omega. [rad/s]
    cycles : int            Whole cycles the case simulates. [-]
    ramp_s : float or None  Time to reach each stroke's plateau rate from rest (and to stop). [s]
        Default (None): :data:`DEFAULT_RAMP_FRACTION` of the power stroke. At most half of it,
        so the power stroke keeps a plateau.
    power_ratio : float     r, the power stroke's rate over the recovery's, in [1, 20]; the
        paper's eq. (3) is r = 6 (:data:`PAPER_POWER_RATIO`). [-]
    """

    amplitude_deg: float
    omega_rad_s: float
    cycles: int = 1
    ramp_s: float | None = None
    power_ratio: float = 6.0
    kind = "sculling"

    def __post_init__(self):
        _positive("amplitude_deg", self.amplitude_deg)
        if self.amplitude_deg > 90:
            raise ParameterError("amplitude_deg", f"expected A in (0, 90] deg, got {self.amplitude_deg!r}")
        check_rate("omega_rad_s", _positive("omega_rad_s", self.omega_rad_s))
        object.__setattr__(self, "cycles", _cycles(self.cycles))
        ratio = self.power_ratio
        if isinstance(ratio, bool) or not isinstance(ratio, (int, float)) or not 1.0 <= ratio <= 20.0:
            raise ParameterError("power_ratio", f"expected the power stroke's rate over the recovery's in [1, 20], "
                                 f"got {ratio!r}")
        object.__setattr__(self, "power_ratio", float(ratio))
        if self.ramp_s is None:
            object.__setattr__(self, "ramp_s", DEFAULT_RAMP_FRACTION * self.strokes[0])
        _positive("ramp_s", self.ramp_s)
        if self.ramp_s > self.strokes[0] / 2.0:
            raise ParameterError("ramp_s", f"expected at most half the power stroke, {self.strokes[0] / 2:.6g} s, "
                                 f"got {self.ramp_s!r} s")

    @property
    def amplitude(self) -> float:
        """A. [rad]"""
        return math.radians(self.amplitude_deg)

    @property
    def period(self) -> float:
        """T = 2 A (r + 1) / (r omega), 7 A / (3 omega) at the paper's r = 6 (:mod:`dragfit.stroke`). [s]"""
        return sculling_period(self.amplitude, self.omega_rad_s, self.power_ratio)

    @property
    def strokes(self) -> tuple[float, float]:
        """Durations of the power and recovery strokes, T/(r + 1) and r T/(r + 1) (T/7, 6T/7). [s]"""
        return stroke_durations(self.period, self.power_ratio)

    @property
    def stroke_rad(self) -> float:
        """The angle the arm turns between reversals, 2A. [rad]"""
        return 2.0 * self.amplitude

    @property
    def plateau_rates(self) -> tuple[float, float]:
        """Plateau rates of the power and recovery strokes, 2A / (duration - ramp_s). [rad/s]"""
        return tuple(2.0 * self.amplitude / (tau - self.ramp_s) for tau in self.strokes)

    @property
    def peak_rate(self) -> float:
        """Largest |omega|: the power stroke's plateau. [rad/s]"""
        return self.plateau_rates[0]

    @property
    def peak_acceleration(self) -> float:
        """Largest |omega_dot|: the power stroke's ramps. [rad/s^2]"""
        return self.plateau_rates[0] / self.ramp_s

    @property
    def end_time(self) -> float:
        """cycles * T. [s]"""
        return self.cycles * self.period

    def state(self, t):
        """Return ``(theta [rad], omega [rad/s], omega_dot [rad/s^2])``, each shaped like ``t`` [s].

        Periodic with period T for t >= 0; at rest at theta = 0 for t < 0.
        """
        t = np.asanyarray(t, dtype=float)
        (tau_p, tau_r), (rate_p, rate_r) = self.strokes, self.plateau_rates
        phase = np.mod(t, self.period)
        power = phase < tau_p
        x_p, v_p, a_p = trapezoid(phase, tau_p, self.ramp_s, rate_p)
        x_r, v_r, a_r = trapezoid(phase - tau_p, tau_r, self.ramp_s, rate_r)
        rest = t < 0
        theta = np.where(rest, 0.0, np.where(power, x_p, 2.0 * self.amplitude - x_r))
        omega = np.where(rest, 0.0, np.where(power, v_p, -v_r))
        omega_dot = np.where(rest, 0.0, np.where(power, a_p, -a_r))
        return theta, omega, omega_dot


def trapezoid(u, duration: float, ramp: float, rate: float):
    """Return ``(x [rad], v [rad/s], a [rad/s^2])`` of one stroke with a trapezoidal rate.

    u : array of float
        Time since the stroke's start, clipped to [0, duration]. [s]
    duration, ramp : float
        Stroke duration and the ramp at either end, ramp <= duration / 2. [s]
    rate : float
        Plateau rate; the stroke covers rate * (duration - ramp). [rad/s]
    """
    u = np.clip(np.asanyarray(u, dtype=float), 0.0, duration)
    w = duration - u
    accel = rate / ramp
    x = np.where(u < ramp, 0.5 * accel * u ** 2,
                 np.where(w < ramp, rate * (duration - ramp) - 0.5 * accel * w ** 2, rate * (u - 0.5 * ramp)))
    v = np.where(u < ramp, accel * u, np.where(w < ramp, accel * w, rate))
    a = np.where(u < ramp, accel, np.where(w < ramp, -accel, 0.0))
    return x, v, a


@dataclass(frozen=True)
class Oscillation:
    """theta = Theta sin(2 pi f t).

    amplitude_deg : float   Theta. [deg] (as the manifest records it)
    frequency_hz : float    f. [Hz]
    cycles : int            Whole cycles the case simulates. [-]
    """

    amplitude_deg: float
    frequency_hz: float
    cycles: int = 1
    kind = "oscillation"

    def __post_init__(self):
        _positive("amplitude_deg", self.amplitude_deg)
        if self.amplitude_deg > 90:
            raise ParameterError("amplitude_deg", f"expected Theta in (0, 90] deg, got {self.amplitude_deg!r}")
        check_rate("frequency_hz", _positive("frequency_hz", self.frequency_hz), "Hz", 2.0 * math.pi)
        object.__setattr__(self, "cycles", _cycles(self.cycles))

    @property
    def amplitude(self) -> float:
        """Theta. [rad]"""
        return math.radians(self.amplitude_deg)

    @property
    def period(self) -> float:
        """1 / f. [s]"""
        return 1.0 / self.frequency_hz

    @property
    def stroke_rad(self) -> float:
        """The angle the arm turns between reversals, 2 Theta. [rad]"""
        return 2.0 * self.amplitude

    @property
    def peak_rate(self) -> float:
        """2 pi f Theta. [rad/s]"""
        return 2.0 * math.pi * self.frequency_hz * self.amplitude

    @property
    def peak_acceleration(self) -> float:
        """(2 pi f)^2 Theta. [rad/s^2]"""
        return (2.0 * math.pi * self.frequency_hz) ** 2 * self.amplitude

    @property
    def end_time(self) -> float:
        """cycles / f. [s]"""
        return self.cycles * self.period

    def state(self, t):
        """Return ``(theta [rad], omega [rad/s], omega_dot [rad/s^2])``, each shaped like ``t`` [s]."""
        t = np.asanyarray(t, dtype=float)
        k = 2.0 * math.pi * self.frequency_hz
        phase = k * t
        return self.amplitude * np.sin(phase), k * self.amplitude * np.cos(phase), -k * k * self.amplitude * np.sin(phase)


Motion = Impulsive | Sculling | Oscillation


# --- the manifest's record ------------------------------------------------------------------

def to_record(motion: Motion) -> dict:
    """Return the manifest's ``motion`` object of a motion (docs/data-model.md section 2)."""
    if isinstance(motion, Impulsive):
        return {"kind": motion.kind, "omega_rad_s": motion.omega_rad_s, "mesh": motion.mesh}
    if isinstance(motion, Sculling):
        record = {"kind": motion.kind, "amplitude_deg": motion.amplitude_deg, "omega_rad_s": motion.omega_rad_s,
                  "cycles": motion.cycles, "ramp_s": motion.ramp_s}
        # the paper's ratio is left out, so every manifest written before the option reads the same
        return record if motion.power_ratio == PAPER_POWER_RATIO else record | {"power_ratio": motion.power_ratio}
    return {"kind": motion.kind, "amplitude_deg": motion.amplitude_deg, "frequency_hz": motion.frequency_hz,
            "cycles": motion.cycles}


_FIELDS = {"impulsive": (Impulsive, ("omega_rad_s",), ("mesh",)),
           "sculling": (Sculling, ("amplitude_deg", "omega_rad_s", "cycles", "ramp_s"), ("power_ratio",)),
           "oscillation": (Oscillation, ("amplitude_deg", "frequency_hz", "cycles"), ())}


def from_record(record: dict, source: str = "manifest") -> Motion:
    """Return the motion of a manifest: its ``motion`` object, or the legacy string form.

    record : dict
        The whole manifest. A legacy ``"motion": "mesh-rotation"`` or ``"mrf"`` (or none) with a
        top-level ``omega_rad_s`` reads as :class:`Impulsive`.
    """
    value = record.get("motion", "mesh-rotation")
    if isinstance(value, str):
        if value not in LEGACY:
            raise InputError(f"{source}: field 'motion': {value!r}; expected an object with 'kind' "
                             f"({', '.join(KINDS)}) or one of {', '.join(LEGACY)}")
        return Impulsive(_number(record, "omega_rad_s", source), LEGACY[value])
    if not isinstance(value, dict) or value.get("kind") not in KINDS:
        found = value.get("kind") if isinstance(value, dict) else value
        raise InputError(f"{source}: field 'motion': kind {found!r}; expected one of {', '.join(KINDS)}")
    cls, required, optional = _FIELDS[value["kind"]]
    unknown = set(value) - {"kind", *required, *optional}
    if unknown:
        raise InputError(f"{source}: field 'motion': unknown entries {sorted(unknown)}; expected {list(required)}")
    numbers = [*required, *(name for name in optional if name in value and name != "mesh")]
    try:
        return cls(**{name: _number(value, name, f"{source}: field 'motion'") for name in numbers},
                   **{name: value[name] for name in optional if name in value and name not in numbers})
    except InputError as exc:
        raise InputError(f"{source}: field 'motion': {exc}") from None


def _number(record: dict, name: str, source: str):
    value = record.get(name)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{source}: field {name!r}: {value!r}; expected a number")
    return value


# --- OpenFOAM's table ------------------------------------------------------------------------

def interpolation_bound(motion: Motion, spacing: float) -> float:
    """Return the largest error of linear interpolation between samples ``spacing`` [s] apart. [rad]

    |theta - linear| <= spacing^2 max|theta''| / 8 on every interval (the remainder of linear
    interpolation; it holds for theta piecewise C2, as the trapezoidal rate is).
    """
    return spacing ** 2 * motion.peak_acceleration / 8.0


def table_times(motion: Sculling | Oscillation, tolerance: float = TABLE_TOLERANCE) -> np.ndarray:
    """Return the table's sample times: uniform, a whole number per period, from -spacing. [s]

    The spacing keeps :func:`interpolation_bound` within ``tolerance`` [rad]; the table starts one
    sample before 0 (the arm at rest) and runs :data:`TABLE_PAD` samples past the end time.
    """
    per_period = math.ceil(motion.period / math.sqrt(8.0 * tolerance / motion.peak_acceleration))
    spacing = motion.period / per_period
    n = per_period * motion.cycles
    limits.check("motion_rows", n + TABLE_PAD + 2, f"the {motion.kind} motion's table ({motion.cycles:,} cycle(s) of "
                 f"{per_period:,} rows)")  # before the rows are made: a cycle count of 1e9 is a typo
    return spacing * np.arange(-1, n + TABLE_PAD + 1)


def motion_table(motion: Sculling | Oscillation, reference_deg: float = 0.0,
                 tolerance: float = TABLE_TOLERANCE) -> str:
    """Return the ``tabulated6DoFMotion`` table text: ``(t ((0 0 0) (0 0 theta_deg)))`` per row.

    Rotations in degrees about +z through CofG (0 0 0), no translation (the v1912 reader, a
    ``List<Tuple2<scalar, Vector2D<vector>>>``). reference_deg [deg]: the angle theta at which
    the mesh was generated; the table holds theta(t) - reference_deg (the two-arm rig's mesh is
    generated at mid-stroke).
    """
    t = table_times(motion, tolerance)
    theta_deg = np.degrees(motion.state(t)[0]) - reference_deg
    rows = "".join(f"({ti:.15g} ((0 0 0) (0 0 {th:.15g})))\n" for ti, th in zip(t, theta_deg))
    return f"{t.size}\n(\n{rows})\n"


def read_motion_table(text: str, source: str = "motion table") -> tuple[np.ndarray, np.ndarray]:
    """Return ``(t [s], theta [rad])`` of a table written by :func:`motion_table` (z rotations only)."""
    values = np.array(text.replace("(", " ").replace(")", " ").split(), dtype=float)
    n = int(values[0])
    rows = values[1:].reshape(-1, 7)
    if rows.shape[0] != n or np.any(rows[:, 1:6] != 0):
        raise InputError(f"{source}: expected {n} rows (t ((0 0 0) (0 0 theta)))")
    return rows[:, 0], np.radians(rows[:, 6])


def interpolate_table(t, times, values):
    """Return ``values`` interpolated at ``t`` as OpenFOAM v1912's ``interpolateSplineXY`` does.

    A Catmull-Rom spline on the table's index (it assumes uniform spacing), the end intervals
    closed by linear extrapolation of the neighbour, constant outside the table.

    t : (m,) float   [s];  times, values : (n,) float, n >= 3, times increasing.
    """
    t = np.asanyarray(t, dtype=float)
    times, values = np.asanyarray(times, dtype=float), np.asanyarray(values, dtype=float)
    n = times.size
    hi = np.clip(np.searchsorted(times, t, side="left"), 1, n - 1)
    lo = hi - 1
    y1, y2 = values[lo], values[hi]
    y0 = np.where(lo == 0, 2 * y1 - y2, values[np.maximum(lo - 1, 0)])
    y3 = np.where(hi + 1 == n, 2 * y2 - y1, values[np.minimum(hi + 1, n - 1)])
    mu = (t - times[lo]) / (times[hi] - times[lo])
    inner = 0.5 * (2 * y1 + mu * (-y0 + y2 + mu * ((2 * y0 - 5 * y1 + 4 * y2 - y3) + mu * (-y0 + 3 * y1 - 3 * y2 + y3))))
    return np.where(t <= times[0], values[0], np.where(t >= times[-1], values[-1], inner))
