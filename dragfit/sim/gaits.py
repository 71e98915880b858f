"""Prescribed joint trajectories (docs/model.md section 6): sculling (eq. 3) and sculling with
undulation (eq. 4).

A gait is any object with

- ``period`` [s]: the gait is periodic, phi(t + period) = phi(t);
- ``n_joints`` [-];
- ``breakpoints`` : tuple of times in [0, period) [s] where phi_dot may jump (phi is continuous);
- ``phi(t)`` -> (n_t, n_joints) joint angles [rad] for t : (n_t,) [s];
- ``phi_dot(t)`` -> (n_t, n_joints) joint rates [rad/s], right-continuous at the breakpoints.

The angles are outward-positive (docs/model.md section 5) and every arm gets the same values
(mirror symmetry); a gait may instead return (n_t, n_arm, n_joints) arrays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dragfit.errors import InputError
from dragfit.limits import check_rate
from dragfit.stroke import PAPER_POWER_RATIO, sculling_period, stroke_durations


def _check(name, value, positive=False):
    if not (isinstance(value, (int, float)) and math.isfinite(value)) or (positive and value <= 0):
        raise InputError(f"{name}: expected a {'positive ' if positive else ''}finite number, got {value!r}")


@dataclass(frozen=True)
class Sculling:
    """Sculling, eq. 3: phi_1 sweeps +-A about psi, fast inward power stroke (T/7), slow
    outward recovery (6T/7) at rate omega; phi_i = 0 for i >= 2.

    amplitude : float   A [rad]
    offset : float      psi [rad]
    omega : float       recovery-stroke angular speed [rad/s]; the power stroke is r omega.
    n_joints : int      n [-] Default 10.
    power_ratio : float r, the power stroke's rate over the recovery's [-] Default 6 (eq. 3).

    phi_1 goes from psi + A down to psi - A in T/(r + 1), then back up in r T/(r + 1),
    T = 2A (r + 1) / (r omega) = 7A / (3 omega) at r = 6 (:mod:`dragfit.stroke`; the paper's text;
    eq. 3 read literally has the opposite sign, docs/model.md section 6).
    """

    amplitude: float
    offset: float
    omega: float
    n_joints: int = 10
    power_ratio: float = PAPER_POWER_RATIO

    def __post_init__(self):
        _check("amplitude", self.amplitude, positive=True)
        _check("offset", self.offset)
        _check("omega", self.omega, positive=True)
        check_rate("omega", self.omega)
        _check("power_ratio", self.power_ratio, positive=True)
        if int(self.n_joints) != self.n_joints or self.n_joints < 1:
            raise InputError(f"n_joints: expected a whole number >= 1, got {self.n_joints!r}")
        if self.power_ratio < 1:
            raise InputError(f"power_ratio: expected the power stroke's rate over the recovery's, >= 1, "
                             f"got {self.power_ratio!r}")

    @property
    def period(self) -> float:
        """T_s = 2A (r + 1) / (r omega), 7 A / (3 omega) at r = 6. [s]"""
        return sculling_period(self.amplitude, self.omega, self.power_ratio)

    @property
    def stroke_angle(self) -> float:
        """The angle phi_1 sweeps in each stroke, 2A. [rad]"""
        return 2.0 * self.amplitude

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """Stroke reversals: start of the power stroke (0) and of the recovery (T / (r + 1)). [s]"""
        return (0.0, stroke_durations(self.period, self.power_ratio)[0])

    def _phi1(self, t):
        T, A = self.period, self.amplitude
        power_s, recovery_s = stroke_durations(T, self.power_ratio)
        tau = np.mod(np.asarray(t, dtype=float), T)
        power = tau < power_s
        phi = np.where(power, self.offset + A - 2.0 * A * tau / power_s,
                       self.offset - A + 2.0 * A * (tau - power_s) / recovery_s)
        rate = np.where(power, -self.power_ratio * self.omega, self.omega)
        return phi, rate

    def phi(self, t) -> np.ndarray:
        """Joint angles. [rad]  phi : (n_t, n_joints) float"""
        out = np.zeros(np.shape(t) + (self.n_joints,))
        out[..., 0] = self._phi1(t)[0]
        return out

    def phi_dot(self, t) -> np.ndarray:
        """Joint rates, right-continuous at the reversals. [rad/s]  (n_t, n_joints) float"""
        out = np.zeros(np.shape(t) + (self.n_joints,))
        out[..., 0] = self._phi1(t)[1]
        return out

    def describe(self) -> dict:
        """Return the gait parameters (SI) for result metadata (``power_ratio`` where it is not the paper's 6)."""
        out = {"gait": "sculling", "amplitude_rad": self.amplitude, "offset_rad": self.offset,
               "omega_rad_s": self.omega, "period_s": self.period}
        return out if self.power_ratio == PAPER_POWER_RATIO else {**out, "power_ratio": self.power_ratio}


@dataclass(frozen=True)
class Undulation:
    """Sculling with undulation, eq. 4: phi_1 as :class:`Sculling`, and for i = 2..n
    phi_i = B sin(2 pi t / T -+ (i - 2) k 2 pi / n + chi), T_u = T_s.

    amplitude, offset, omega : as :class:`Sculling`. [rad], [rad], [rad/s]
    B : float     undulation amplitude, common to all joints. [rad]
    k : float     wavelengths along the arm. [-]
    chi : float   phase of the undulation relative to the sculling. [rad]
    direction : "tip" or "base"
        Wave travelling toward the tips (the paper's text, minus sign, default) or toward the
        base (eq. 4 as printed, plus sign).
    """

    amplitude: float
    offset: float
    omega: float
    B: float
    k: float
    chi: float = 0.0
    direction: str = "tip"
    n_joints: int = 10

    def __post_init__(self):
        for name in ("B", "k", "chi"):
            _check(name, getattr(self, name))
        if self.direction not in ("tip", "base"):
            raise InputError(f"direction: expected 'tip' or 'base', got {self.direction!r}")
        Sculling(self.amplitude, self.offset, self.omega, self.n_joints)  # validates the rest

    @property
    def _sculling(self) -> Sculling:
        return Sculling(self.amplitude, self.offset, self.omega, self.n_joints)

    @property
    def period(self) -> float:
        return self._sculling.period

    @property
    def stroke_angle(self) -> float:
        """The sculling part's sweep 2A (the undulation's strokes ride on it). [rad]"""
        return self._sculling.stroke_angle

    @property
    def breakpoints(self) -> tuple[float, ...]:
        return self._sculling.breakpoints

    def _phase(self, t):
        i = np.arange(2, self.n_joints + 1)
        sign = -1.0 if self.direction == "tip" else 1.0
        t = np.asarray(t, dtype=float)[..., None]
        return 2.0 * math.pi * t / self.period + sign * (i - 2) * self.k * 2.0 * math.pi / self.n_joints + self.chi

    def phi(self, t) -> np.ndarray:
        """Joint angles. [rad]  (n_t, n_joints) float"""
        out = self._sculling.phi(t)
        out[..., 1:] = self.B * np.sin(self._phase(t))
        return out

    def phi_dot(self, t) -> np.ndarray:
        """Joint rates. [rad/s]  (n_t, n_joints) float"""
        out = self._sculling.phi_dot(t)
        out[..., 1:] = self.B * 2.0 * math.pi / self.period * np.cos(self._phase(t))
        return out

    def describe(self) -> dict:
        return {**self._sculling.describe(), "gait": "undulation", "B_rad": self.B, "k": self.k,
                "chi_rad": self.chi, "direction": self.direction}


#: The paper's parameter sets (docs/model.md section 7), SI.
FIG9 = Sculling(math.radians(20), math.radians(30), math.radians(40))
FIG12 = Undulation(math.radians(5), math.radians(20), math.radians(40), math.radians(10), 0.8, math.radians(20))
#: Fig. 10 grid: A 5..25 step 5, psi 10..30 step 5, omega 40..75 step 5 (200 runs). [rad], [rad/s]
FIG10_GRID = {"amplitude": np.radians(np.arange(5, 26, 5.0)), "offset": np.radians(np.arange(10, 31, 5.0)),
              "omega": np.radians(np.arange(40, 76, 5.0))}
#: Fig. 11: A = 5 deg, psi = 20 deg, omega = 40 deg/s, chi = 20 deg; k 0..2, B 5..20 deg.
FIG11_GRID = {"amplitude": np.radians([5.0]), "offset": np.radians([20.0]), "omega": np.radians([40.0]),
              "B": np.radians(np.arange(5, 21, 5.0)), "k": np.round(np.arange(0, 2.01, 0.2), 10),
              "chi": np.radians([20.0])}
