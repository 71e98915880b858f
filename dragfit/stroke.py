"""The sculling stroke of eq. (3): its period and its two strokes, for any power ratio (docs/model.md section 6).

The arm sweeps 2A, the power stroke at r omega and the recovery at omega (the paper: r = 6), so
the strokes last 2A / (r omega) and 2A / omega and the period is

    T = 2A (r + 1) / (r omega),   7A / (3 omega) at r = 6.

The CFD's prescribed motion (:mod:`dragfit.cfd.motion`), the simulator's gait
(:mod:`dragfit.sim.gaits`), its figures and the MuJoCo export's script (which gets a copy of this
file) all take these numbers from here. Only the standard library is imported.
"""

from __future__ import annotations

import math

#: Eq. (3): the power stroke six times faster than the recovery. [-]
PAPER_POWER_RATIO = 6.0

#: A bare angular speed above this is far beyond the paper's (0.7-2 rad/s: the gaits' 40-75 deg/s,
#: the CFD's 1 and 2 rad/s) and most likely meant in deg/s: dragfit and the exported script warn. [rad/s]
LIKELY_DEGREES = 2.0 * math.pi


def likely_degrees_note(field: str, text: str, rate: float) -> str | None:
    """Return a warning for a bare angular speed ``text``, read as ``rate`` [rad/s], above
    :data:`LIKELY_DEGREES` (None otherwise). ``field`` names the value as the caller's user sees it."""
    if abs(rate) <= LIKELY_DEGREES:
        return None
    return (f"{field} {text}: read as {abs(rate):g} rad/s ({math.degrees(abs(rate)):.4g} deg/s), as every command "
            f"reads a bare angular speed; for the paper's degrees per second write {field} {text}deg/s")


def sculling_period(amplitude: float, omega: float, power_ratio: float = PAPER_POWER_RATIO) -> float:
    """Return T = 2A (r + 1) / (r omega) [s] for the amplitude A [rad] and recovery rate omega [rad/s]."""
    return 2.0 * amplitude * (power_ratio + 1.0) / (power_ratio * omega)


def stroke_durations(period: float, power_ratio: float = PAPER_POWER_RATIO) -> tuple[float, float]:
    """Return the power and recovery strokes' durations T / (r + 1) and r T / (r + 1) [s] of the period T [s]."""
    return period / (power_ratio + 1.0), power_ratio * period / (power_ratio + 1.0)
