"""Added mass per segment: the law and its fit, the Morison form with the normal drag (issue 15, item 2).

The law: a normal added mass m_a,N [kg] per body (m_T = 0, the added rotational inertia
J = m_a,N l^2 / 12 of a uniform line of added mass along a segment of length l). It is inertia:
the simulator adds it to the locked inertia (the fluid impulse), exact through the sculling
law's velocity jumps; on prescribed kinematics its force is -d/dt (m_a,N v_N n),
:func:`~dragfit.laws.formulas.rotation_added_mass_force`.

The fit. Where the arm accelerates (an oscillation, the sculling reversals), law (1) alone misses
the force the fluid needs to be accelerated with the segment. Per segment i, over every sample
of every case given,

    F_N,i = -lambda_N,i v_N,i |v_N,i| - m_a,N,i dv_N,i/dt,

with v_N the normal centre velocity and dv_N/dt its rate of change in the segment's frame
(:func:`~dragfit.identify.kinematics.case_kinematics`: ``velocity_N``, ``dvdt_N``). For a rigid
rotation about +z the normal added-mass force of a body is -m_a,N dv_N/dt in its rotating frame
(the term Omega x (M V) of Kirchhoff's equations is along the tangent for an added mass along
the normal only), so the fit does not use the centripetal acceleration. Two unknowns per segment,
one linear least-squares problem. The added-mass coefficient

    C_a,N,i = m_a,N,i / (rho pi d_i^2 l_i / 4)

is 1 in potential flow for a long circular cylinder moving normal to its axis, the physical
anchor to report against (finite length and the neighbouring segments lower it).

Confidence intervals: the circular block bootstrap of :func:`~dragfit.stats.block_bootstrap_weights`
(blocks keep the serial correlation of CFD residuals; within each case), percentile intervals.
The block length defaults to twice the residuals' integrated autocorrelation time
(:func:`~dragfit.stats.correlation_block`), at least the usual samples^(1/3): CFD residuals are
correlated over many steps, and blocks much shorter than that correlation make the intervals too
narrow (tests/identify/test_added_mass.py measures the coverage on AR(1) noise).

The fit's JSON form is ``dragfit.added-mass/1`` (:func:`added_mass_document`, written here only).
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import numpy as np

from dragfit.errors import FitError
from dragfit.laws.base import Law, after_window, as_array
from dragfit.stats import ILL_CONDITIONED, block_bootstrap_weights, correlation_block
from dragfit.water import DENSITY, KINEMATIC_VISCOSITY

if TYPE_CHECKING:  # annotations only: xarray is not imported with the laws
    import xarray as xr

#: The schema of the Morison fit's JSON document.
SCHEMA = "dragfit.added-mass/1"



@dataclasses.dataclass(frozen=True, eq=False)
class AddedMass(Law):
    """A normal added mass on n bodies: inertia, no drag.

    m_N : (n,) float   normal added mass, finite, >= 0. [kg]
    m_T : (n,) float   tangential added mass [kg] (default 0).
    J : (n,) float     added rotational inertia about the centre [kg m^2] (default 0).
    """

    m_N: np.ndarray
    m_T: np.ndarray | None = None
    J: np.ndarray | None = None

    name = "added_mass"
    UNITS = {"m_N": "kg", "m_T": "kg", "J": "kg m^2"}

    def __post_init__(self):
        m_N = as_array("added mass m_N", self.m_N)
        object.__setattr__(self, "m_N", m_N)
        for name in ("m_T", "J"):
            value = getattr(self, name)
            object.__setattr__(self, name, np.zeros(m_N.size) if value is None else
                               as_array(f"added mass {name}", value, m_N.size))

    def columns(self, stroke_m, radius_m) -> dict:
        return {}

    def body_entry(self, body_lambda_N: float, body_lambda_T: float) -> dict:
        return {"m_N": 0.0, "m_T": 0.0, "J": 0.0}

    @classmethod
    def of_segments(cls, m_N, l) -> "AddedMass":
        """Return m_a,N per segment with m_T = 0 and J = m_N l^2 / 12 (segment length l [m])."""
        m_N = as_array("added mass m_N", m_N)
        return cls(m_N, np.zeros(m_N.size), m_N * np.asarray(l, dtype=float) ** 2 / 12.0)

    @classmethod
    def strip(cls, d, l, density: float = DENSITY, coefficient: float = 1.0) -> "AddedMass":
        """Return strip theory's C_a rho pi d^2 l / 4 per segment (d, l [m], density [kg/m^3])."""
        return cls.of_segments(coefficient * potential_added_mass(d, l, density), l)


@dataclasses.dataclass(frozen=True)
class MorisonFit:
    """Per-segment Morison coefficients with bootstrap intervals, base to tip (n segments).

    lambda_N : (n,) float          Normal drag coefficient. [kg/m]
    added_mass_N : (n,) float      Normal added mass m_a,N. [kg]
    C_a_N : (n,) float             m_a,N / (rho pi d^2 l / 4). [-]
    potential_mass_N : (n,) float  rho pi d^2 l / 4, the potential-flow added mass of a cylinder. [kg]
    lambda_N_ci, added_mass_N_ci, C_a_N_ci : (n, 2) float   Percentile intervals at ``confidence``.
    rms_N : (n,) float             Residual RMS of the fit. [N]
    cases : list of str; n_samples : int; confidence : float; n_boot : int
    replicas : dict of (n_boot, n) float   The bootstrap replicas (the raw result).
    """

    lambda_N: np.ndarray
    added_mass_N: np.ndarray
    C_a_N: np.ndarray
    potential_mass_N: np.ndarray
    lambda_N_ci: np.ndarray
    added_mass_N_ci: np.ndarray
    C_a_N_ci: np.ndarray
    rms_N: np.ndarray
    cases: list
    n_samples: int
    confidence: float
    n_boot: int
    replicas: dict

    def summary(self) -> dict:
        """Return a JSON-ready summary, one row per segment."""
        rows = [{"segment": i + 1, "lambda_N": float(self.lambda_N[i]), "lambda_N_ci": self.lambda_N_ci[i].tolist(),
                 "added_mass_N": float(self.added_mass_N[i]), "added_mass_N_ci": self.added_mass_N_ci[i].tolist(),
                 "C_a_N": float(self.C_a_N[i]), "C_a_N_ci": self.C_a_N_ci[i].tolist(),
                 "potential_mass_N": float(self.potential_mass_N[i]), "rms_N": float(self.rms_N[i])}
                for i in range(self.lambda_N.size)]
        return {"method": "Morison F_N = -lambda_N v_N|v_N| - m_a,N dv_N/dt, per segment, block bootstrap",
                "units": {"lambda_N": "kg/m", "added_mass_N": "kg", "C_a_N": "1", "rms_N": "N"},
                "cases": list(self.cases), "n_samples": self.n_samples, "confidence": self.confidence,
                "n_boot": self.n_boot, "segments": rows}


def _solve(W, q, a, y, names):
    """Return ``(lambda_N, m_a)`` : (n_weights, n) of the weighted 2x2 normal equations per segment."""
    sqq, sqa, saa = W @ (q * q), W @ (q * a), W @ (a * a)
    sqy, say = W @ (q * y), W @ (a * y)
    for i in range(q.shape[1]):
        if saa[0, i] <= 0 or sqq[0, i] <= 0 or 1.0 - sqa[0, i] ** 2 / (sqq[0, i] * saa[0, i]) < ILL_CONDITIONED:
            raise FitError(f"segment {i + 1}, cases {', '.join(names)}: the Morison fit is ill-conditioned (no "
                           "acceleration independent of the velocity); expected a case whose rate changes "
                           "(oscillation, sculling)")
    det = sqq * saa - sqa ** 2
    return (saa * sqy - sqa * say) / det, (sqq * say - sqa * sqy) / det


def _interval(values, confidence: float) -> np.ndarray:
    """Return (n, 2) percentile intervals of the replicas ``values[1:]`` (row 0 is the estimate)."""
    alpha = (1.0 - confidence) / 2.0
    return np.quantile(values[1:], [alpha, 1.0 - alpha], axis=0).T


def potential_added_mass(d, l, rho: float) -> np.ndarray:
    """Return rho pi d^2 l / 4 : (n,) float, a circular cylinder's added mass normal to its axis. [kg]

    d, l : (n,) float   Diameter and length. [m];  rho : density. [kg/m^3]
    """
    return rho * math.pi * np.asarray(d, dtype=float) ** 2 * np.asarray(l, dtype=float) / 4.0


def stokes_wang_added_mass(d, frequency: float, nu: float = KINEMATIC_VISCOSITY) -> np.ndarray:
    """Return C_a of a circular cylinder oscillating with small amplitude in a viscous fluid : (n,) float. [-]

    Stokes (1851), Wang (1968), for KC << 1 and beta = d^2 f / nu >> 1: the inertia coefficient of
    the flow oscillating past a fixed cylinder is C_M = 2 + 4 (pi beta)^(-1/2) + (pi beta)^(-3/2),
    so a cylinder oscillating in still fluid carries C_a = C_M - 1 = 1 + 4 (pi beta)^(-1/2) +
    (pi beta)^(-3/2): the potential-flow 1 plus the oscillatory boundary layer's share.

    d : (n,) float [m];  frequency : oscillation frequency f [Hz];  nu : kinematic viscosity [m^2/s].
    """
    pb = math.pi * np.asarray(d, dtype=float) ** 2 * float(frequency) / float(nu)
    return 1.0 + 4.0 / np.sqrt(pb) + pb ** -1.5


def morison_fit(kins: list[xr.Dataset], *, window: float = 0.0, n_boot: int = 200, confidence: float = 0.95,
                seed=0, block=None) -> MorisonFit:
    """Return the per-segment Morison fit over every sample at t >= ``window`` [s] of every case.

    kins : list of xarray.Dataset
        Cases of one arm from :func:`~dragfit.identify.kinematics.case_kinematics` (any motion; only
        cases whose rate changes inform the added mass).
    n_boot, confidence, seed, block : bootstrap replicas, interval level [-], RNG seed, block length
        [samples] (default: :func:`correlation_block` of the point fit's residuals, per case).

    Raises :class:`~dragfit.errors.FitError` naming the segment where velocity and acceleration
    cannot be told apart (no acceleration in any sample, e.g. impulsive cases only).
    """
    kins = [after_window(k, window) for k in kins]
    names = [k.attrs["case"] for k in kins]
    q = np.concatenate([k["velocity_N"].values * np.abs(k["velocity_N"].values) for k in kins])  # [m^2/s^2]
    a = np.concatenate([k["dvdt_N"].values for k in kins])  # [m/s^2]
    y = -np.concatenate([k["F_N"].values for k in kins])  # [N]
    sizes = [k.sizes["time"] for k in kins]
    lam, mass = _solve(np.ones((1, y.shape[0])), q, a, y, names)
    rms = np.sqrt(np.mean((y - lam[0] * q - mass[0] * a) ** 2, axis=0))
    rng = np.random.default_rng(seed)
    bounds = np.cumsum([0, *sizes])
    W = np.hstack([block_bootstrap_weights([m], n_boot, rng, block or correlation_block(
        (y - lam[0] * q - mass[0] * a)[lo:hi])) for m, lo, hi in zip(sizes, bounds[:-1], bounds[1:])])
    lam_b, mass_b = _solve(W, q, a, y, names)
    lam, mass = np.vstack([lam, lam_b]), np.vstack([mass, mass_b])
    first = kins[0]
    rho = float(first.attrs.get("density_kg_m3", DENSITY))  # water when a dataset records none
    potential = potential_added_mass(first["d"].values, first["l"].values, rho)
    return MorisonFit(
        lambda_N=lam[0], added_mass_N=mass[0], C_a_N=mass[0] / potential, potential_mass_N=potential,
        lambda_N_ci=_interval(lam, confidence), added_mass_N_ci=_interval(mass, confidence),
        C_a_N_ci=_interval(mass / potential, confidence), rms_N=rms, cases=names,
        n_samples=int(y.shape[0]), confidence=confidence, n_boot=int(n_boot),
        replicas={"lambda_N": lam[1:], "added_mass_N": mass[1:]})


def added_mass_document(fit: MorisonFit, window: float, **extra) -> dict:
    """Return the ``dragfit.added-mass/1`` document of a Morison fit (JSON-ready; ``extra`` added as given)."""
    return {"schema": SCHEMA, **fit.summary(), "transient_window_s": float(window), **extra}
