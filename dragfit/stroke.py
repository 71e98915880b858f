"""The sculling stroke of eq. (3): its period and its two strokes, for any power ratio (docs/model.md section 6).

The arm sweeps 2A, the power stroke at r omega and the recovery at omega (the paper: r = 6), so
the strokes last 2A / (r omega) and 2A / omega and the period is

    T = 2A (r + 1) / (r omega),   7A / (3 omega) at r = 6.

The CFD's prescribed motion (:mod:`dragfit.cfd.motion`), the simulator's gait
(:mod:`dragfit.sim.gaits`), its figures and the MuJoCo export's script (which gets a copy of this
file) all take these numbers from here. Only the standard library is imported.
"""

from __future__ import annotations

#: Eq. (3): the power stroke six times faster than the recovery. [-]
PAPER_POWER_RATIO = 6.0


def sculling_period(amplitude: float, omega: float, power_ratio: float = PAPER_POWER_RATIO) -> float:
    """Return T = 2A (r + 1) / (r omega) [s] for the amplitude A [rad] and recovery rate omega [rad/s]."""
    return 2.0 * amplitude * (power_ratio + 1.0) / (power_ratio * omega)


def stroke_durations(period: float, power_ratio: float = PAPER_POWER_RATIO) -> tuple[float, float]:
    """Return the power and recovery strokes' durations T / (r + 1) and r T / (r + 1) [s] of the period T [s]."""
    return period / (power_ratio + 1.0), power_ratio * period / (power_ratio + 1.0)
