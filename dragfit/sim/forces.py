"""The fluid-force interface of the simulator, the quadratic drag law (eq. 1) and added mass.

A fluid model is any object with

``forces(w, tangent, Omega) -> (f, tau)``
    w : (..., n_body, 2) float
        Velocity of every body's centre relative to the still water. [m/s]
    tangent : (..., n_body, 2) float
        Unit axis of every body (main body: its +x axis; segments: base to tip). [-]
    Omega : (..., n_body) float
        Angular velocity of every body. [rad/s]
    f : (..., n_body, 2) float
        Fluid force applied at each body's centre. [N]
    tau : (..., n_body) float
        Fluid moment about each body's centre. [N m]

  The vectors may be given in any frame rotated from the world frame (the simulator uses the
  swimmer's body frame), so a model must be rotation-equivariant, as any model of still water is.

``added_inertia(n_body) -> (m_T, m_N, J)`` : (n_body,) float each, [kg], [kg], [kg m^2]
    Added mass along each body's tangent and normal and added rotational inertia. The
    simulator adds them to the momentum (the fluid impulse), which keeps the momentum
    formulation exact; a pure drag model returns zeros.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dragfit.coefficients.table import BODY_LAMBDA
from dragfit.errors import InputError, ParameterError
from dragfit.water import DENSITY


def quadratic_drag(w, tangent, lambda_T, lambda_N):
    """Return the drag F_T = -lambda_T sgn(v_T) v_T^2, F_N = -lambda_N sgn(v_N) v_N^2 (eq. 1).

    w, tangent : (..., n_body, 2) float  [m/s], [-]
    lambda_T, lambda_N : (n_body,) float  [kg/m]
    Returns f : (..., n_body, 2) float [N], applied at the centres.
    """
    tx, ty = tangent[..., 0], tangent[..., 1]
    v_t = w[..., 0] * tx + w[..., 1] * ty
    v_n = w[..., 1] * tx - w[..., 0] * ty          # along n = (-ty, tx)
    f_t = -lambda_T * v_t * np.abs(v_t)
    f_n = -lambda_N * v_n * np.abs(v_n)
    return np.stack([f_t * tx - f_n * ty, f_t * ty + f_n * tx], axis=-1)


def power_law_drag(w, tangent, lambda_T, lambda_N, n_T, n_N):
    """Return the drag F_T = -lambda_T sgn(v_T) |v_T|^n_T, F_N = -lambda_N sgn(v_N) |v_N|^n_N.

    The fitted variant of eq. 1 (:mod:`dragfit.identify.exponent`); n = 2 is :func:`quadratic_drag`.
    w, tangent : (..., n_body, 2) float  [m/s], [-];  n_T, n_N : (n_body,) float [-]
    lambda_T, lambda_N : (n_body,) float  [N (s/m)^n]
    Returns f : (..., n_body, 2) float [N], applied at the centres.
    """
    tx, ty = tangent[..., 0], tangent[..., 1]
    v_t = w[..., 0] * tx + w[..., 1] * ty
    v_n = w[..., 1] * tx - w[..., 0] * ty          # along n = (-ty, tx)
    f_t = -lambda_T * np.sign(v_t) * np.abs(v_t) ** n_T
    f_n = -lambda_N * np.sign(v_n) * np.abs(v_n) ** n_N
    return np.stack([f_t * tx - f_n * ty, f_t * ty + f_n * tx], axis=-1)


class PowerLawDrag:
    """The drag law with a fitted speed exponent per body and component, no rotational drag.

    lambda_T, lambda_N : (n_body,) float  [N (s/m)^n];  n_T, n_N : (n_body,) float  [-]
    It breaks the exact V proportional to omega scaling of eq. 1 (the compiled kernel, which
    assumes n = 2, is not used).
    """

    def __init__(self, lambda_T, lambda_N, n_T, n_N):
        self.lambda_T, self.lambda_N = np.asarray(lambda_T, float), np.asarray(lambda_N, float)
        self.n_T, self.n_N = np.asarray(n_T, float), np.asarray(n_N, float)
        arrays = (self.lambda_T, self.lambda_N, self.n_T, self.n_N)
        if any(a.ndim != 1 or a.shape != self.lambda_N.shape or not np.all(np.isfinite(a)) or np.any(a < 0)
               for a in arrays):
            raise InputError("power-law drag: expected four finite non-negative (n_body,) arrays")

    def forces(self, w, tangent, Omega):
        return (power_law_drag(w, tangent, self.lambda_T, self.lambda_N, self.n_T, self.n_N),
                np.zeros(np.shape(Omega)))

    def added_inertia(self, n_body):
        z = np.zeros(n_body)
        return z, z, z


class QuadraticDrag:
    """The drag law of eq. 1 on every body, no rotational drag.

    lambda_T, lambda_N : (n_body,) float
        Tangential and normal coefficients of the main body and then every segment. [kg/m]
    """

    #: Forces homogeneous of degree 2 in the rates: running a gait s times faster is the same run
    #: with time divided by s (V scales with s, forces with s^2), which sweeps use over omega.
    quadratic = True

    def __init__(self, lambda_T, lambda_N):
        self.lambda_T = np.asarray(lambda_T, dtype=float)
        self.lambda_N = np.asarray(lambda_N, dtype=float)
        if self.lambda_T.ndim != 1 or self.lambda_T.shape != self.lambda_N.shape:
            raise InputError(f"drag coefficients: expected two (n_body,) arrays, got {self.lambda_T.shape}, "
                             f"{self.lambda_N.shape}")
        if not (np.all(np.isfinite(self.lambda_T)) and np.all(np.isfinite(self.lambda_N))
                and np.all(self.lambda_T >= 0) and np.all(self.lambda_N >= 0)):
            raise InputError("drag coefficients: expected finite, non-negative lambda [kg/m]")

    def forces(self, w, tangent, Omega):
        return quadratic_drag(w, tangent, self.lambda_T, self.lambda_N), np.zeros(np.shape(Omega))

    def added_inertia(self, n_body):
        z = np.zeros(n_body)
        return z, z, z


class AddedMass:
    """Added (fluid) inertia per body, off by default in the reference model.

    m_T, m_N : (n_body,) float  [kg];  J : (n_body,) float [kg m^2] (None: zero).
    """

    #: Inertial forces scale with acceleration, s^2 under a time rescaling (see QuadraticDrag).
    quadratic = True

    def __init__(self, m_T, m_N, J=None):
        self.m_T = np.asarray(m_T, dtype=float)
        self.m_N = np.asarray(m_N, dtype=float)
        self.J = np.zeros_like(self.m_N) if J is None else np.asarray(J, dtype=float)
        for name, a in (("m_T", self.m_T), ("m_N", self.m_N), ("J", self.J)):
            if a.shape != self.m_N.shape or not np.all(np.isfinite(a)) or np.any(a < 0):
                raise InputError(f"added mass {name}: expected a finite non-negative (n_body,) array")

    def forces(self, w, tangent, Omega):
        return np.zeros(np.shape(w)), np.zeros(np.shape(Omega))

    def added_inertia(self, n_body):
        if self.m_N.shape != (n_body,):
            raise InputError(f"added mass: expected {n_body} bodies, got {self.m_N.shape[0]}")
        return self.m_T, self.m_N, self.J


class Combined:
    """The sum of several fluid models (e.g. QuadraticDrag and AddedMass)."""

    def __init__(self, *models):
        self.models = models

    @property
    def quadratic(self) -> bool:
        """True when every part is (a model without the attribute counts as not quadratic)."""
        return all(getattr(m, "quadratic", False) for m in self.models)

    def forces(self, w, tangent, Omega):
        parts = [m.forces(w, tangent, Omega) for m in self.models]
        return sum(p[0] for p in parts), sum(p[1] for p in parts)

    def added_inertia(self, n_body):
        parts = [m.added_inertia(n_body) for m in self.models]
        return tuple(sum(p[i] for p in parts) for i in range(3))


def cylinder_added_mass(params, density: float = DENSITY, coefficient: float = 1.0) -> AddedMass:
    """Return the strip-theory added mass of the arm segments (none on the main body).

    m_N = C_a rho pi d^2 / 4 l along the normal, m_T = 0, J = m_N l^2 / 12. [kg], [kg m^2]
    """
    from dragfit.sim.model import segment_diameters

    l = params.arm.segment_length
    m_seg = coefficient * density * math.pi * segment_diameters(params.arm) ** 2 / 4.0 * l
    m_N = np.concatenate([[0.0], np.tile(m_seg, params.n_arms)])
    return AddedMass(np.zeros_like(m_N), m_N, m_N * l**2 / 12.0)


def table_added_mass(params, table) -> AddedMass:
    """Return the added mass a coefficient table identified (``added_mass_N`` per segment, issue 15).

    m_N = the table's added_mass_N on every arm's segments (none on the main body), m_T = 0,
    J = m_N l^2 / 12 (a uniform line of added mass along the segment, as :func:`cylinder_added_mass`).
    [kg], [kg m^2]. InputError naming the table if it carries no (or no complete) added mass.
    """
    name = getattr(table, "name", "table")
    m_seg = getattr(table, "added_mass_N", None)
    if m_seg is None:
        raise ParameterError("added_mass", f" table: table {name!r} has no added_mass_N; expected a table identified "
                             "with a sculling or oscillation case (dragfit identify), or added_mass strip", ("added_mass",))
    m_seg = np.asarray(m_seg, dtype=float)
    n = params.arm.n_segments
    if m_seg.shape != (n,) or not np.all(np.isfinite(m_seg)) or np.any(m_seg < 0):
        raise ParameterError("added_mass", f" table: table {name!r}: added_mass_N {m_seg.tolist()}; expected {n} "
                             "finite non-negative values [kg]")
    l = params.arm.segment_length
    m_N = np.concatenate([[0.0], np.tile(m_seg, params.n_arms)])
    return AddedMass(np.zeros_like(m_N), m_N, m_N * l**2 / 12.0)


#: The --added-mass choices of simulate and sweep: none (the paper's model), strip theory, the table's.
ADDED_MASS = ("none", "strip", "table")


def added_mass_kind(value) -> str:
    """Return ``none``, ``strip`` or ``table`` for an added-mass option (True: strip, False/None: none)."""
    if value is True:
        return "strip"
    if value is False or value is None:
        return "none"
    if value in ADDED_MASS:
        return value
    raise ParameterError("added_mass", f"expected one of {', '.join(ADDED_MASS)}, got {value!r}")


def drag_from_coefficients(params, lambda_T, lambda_N, body_lambda_T=BODY_LAMBDA,
                           body_lambda_N=BODY_LAMBDA) -> QuadraticDrag:
    """Return the drag of the swimmer: the body's coefficients then the arm's, on every arm.

    lambda_T, lambda_N : (n,) float  per segment, base to tip. [kg/m]
    body_lambda_T, body_lambda_N : float  [kg/m] Default :data:`~dragfit.coefficients.table.BODY_LAMBDA` (Section V).
    """
    lambda_T, lambda_N = np.asarray(lambda_T, float), np.asarray(lambda_N, float)
    n = params.n_segments
    if lambda_T.shape != (n,) or lambda_N.shape != (n,):
        raise InputError(f"coefficients: the table has {lambda_N.shape[0] if lambda_N.ndim else 0} segments, "
                         f"the swimmer's arms have {n}")
    return QuadraticDrag(np.concatenate([[body_lambda_T], np.tile(lambda_T, params.n_arms)]),
                         np.concatenate([[body_lambda_N], np.tile(lambda_N, params.n_arms)]))


def drag_from_table(params, table) -> QuadraticDrag | PowerLawDrag:
    """Return the drag from a coefficient table (duck-typed: .lambda_N, .lambda_T,
    .body_lambda_N, .body_lambda_T, all [kg/m]); a table with exponents ``.n_N``, ``.n_T``
    (:class:`FittedLawTable`) gives the power law."""
    if getattr(table, "n_N", None) is not None:
        quadratic = drag_from_table(params, table.table)
        n = params.n_arms
        return PowerLawDrag(np.concatenate([[quadratic.lambda_T[0]], np.tile(table.lambda_T, n)]),
                            np.concatenate([[quadratic.lambda_N[0]], np.tile(table.lambda_N, n)]),
                            np.concatenate([[2.0], np.tile(table.n_T, n)]),
                            np.concatenate([[2.0], np.tile(table.n_N, n)]))
    return drag_from_coefficients(params, table.lambda_T, table.lambda_N,
                                  getattr(table, "body_lambda_T", BODY_LAMBDA),
                                  getattr(table, "body_lambda_N", BODY_LAMBDA))


@dataclass(frozen=True)
class FittedLawTable:
    """A coefficient table with the fitted speed exponents (``dragfit.exponent/1``) of its segments.

    table : the CoefficientTable; segments the exponent fit left out keep its lambda and n = 2.
    lambda_N, lambda_T : (n,) float  [N (s/m)^n];  n_N, n_T : (n,) float [-]
    """

    table: object
    lambda_N: np.ndarray
    lambda_T: np.ndarray
    n_N: np.ndarray
    n_T: np.ndarray

    @property
    def name(self) -> str:
        return f"{getattr(self.table, 'name', 'table')} + fitted exponents"

    @property
    def added_mass_N(self):
        return getattr(self.table, "added_mass_N", None)

    @classmethod
    def from_exponents(cls, table, doc: dict, source: str = "exponent"):
        """Return the table with the exponents of a ``dragfit.exponent/1`` document applied."""
        if not isinstance(doc, dict) or doc.get("schema") != "dragfit.exponent/1":
            raise InputError(f"{source}: field 'schema': expected 'dragfit.exponent/1'")
        values = {}
        for c in ("N", "T"):
            lam = np.array(getattr(table, f"lambda_{c}"), dtype=float)
            n = np.full(lam.size, 2.0)
            for row in (doc.get(f"F_{c}") or {}).get("segments", []):
                i = int(row["segment"]) - 1
                if not 0 <= i < lam.size:
                    raise InputError(f"{source}: F_{c} segment {row['segment']}: expected 1..{lam.size}")
                lam[i], n[i] = float(row["lambda_n"]), float(row["n"])
            values[c] = (lam, n)
        return cls(table, values["N"][0], values["T"][0], values["N"][1], values["T"][1])
