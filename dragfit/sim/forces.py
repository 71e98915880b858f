"""The simulator's fluid: a force-law model (:mod:`dragfit.laws`) on the swimmer's bodies.

The simulator takes its fluid as one :class:`~dragfit.laws.FluidModel` over the swimmer's
``n_body`` bodies (the main body, then every arm's segments, base to tip), and nothing else:

- its drag rows (:meth:`~dragfit.laws.FluidModel.rows`, the parameters of
  :func:`~dragfit.laws.formulas.drag_force`), per run, since the wake's relaxation length is a
  fraction of each segment's stroke (:func:`shape_strokes`);
- its added mass (:class:`~dragfit.laws.AddedMass`: m_T, m_N [kg], J [kg m^2] per body), which
  the integrator adds to the locked inertia (the fluid impulse; exact in the momentum
  formulation);
- its memory (a wake state u per body, integrated with the motion) and whether it is
  homogeneous in the rates (V ~ omega, used by sweeps).

So the numpy integrator, the compiled kernel and the MuJoCo export evaluate the same formulas; a
model the kernel cannot run does not exist (every law is a row of the general drag). This module
builds the swimmer's model from a coefficient table and the option values of ``simulate``.
"""

from __future__ import annotations

import math

import numpy as np

from dragfit.coefficients.table import BODY_LAMBDA
from dragfit.errors import InputError, ParameterError
from dragfit.laws import AddedMass, FluidModel, PowerLawDrag, QuadraticDrag
from dragfit.sim.model import segment_diameters
from dragfit.water import DENSITY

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


def body_lambdas(table) -> tuple[float, float]:
    """Return the main body's ``(lambda_N, lambda_T)`` [kg/m]: the table's, else :data:`BODY_LAMBDA` (Section V)."""
    return (float(getattr(table, "body_lambda_N", BODY_LAMBDA)), float(getattr(table, "body_lambda_T", BODY_LAMBDA)))


def on_swimmer(params, model: FluidModel, table=None) -> FluidModel:
    """Return the segment model ``model`` on the swimmer's bodies (the body's quadratic drag first).

    table : the table the model came from, for the body's coefficients (default 0.19 kg/m).
    """
    n = params.n_segments
    if model.n != n:
        raise InputError(f"coefficients: the table has {model.n} segments, the swimmer's arms have {n}")
    _check_same_arm(params, table)
    return model.swimmer(params.n_arms, *body_lambdas(table))


#: How far a table's arm may be from the swimmer's and still be that arm [-]: an arm imported from a
#: faceted surface measures D 0.14 % below the parametric arm it was cut from (the README's own arm).
SAME_ARM_RTOL = 0.02


def _check_same_arm(params, table) -> None:
    """Raise InputError if a table's arm (D, L, segment lengths) is not the swimmer's: its lambda belong to
    that arm, and on another they would drive a swimmer they were never measured on (a table of a 0.4 m
    arm once ran on the 0.2 m swimmer in silence)."""
    if table is None or not hasattr(table, "D"):
        return
    arm = params.arm
    name = getattr(table, "name", "table")
    for what, mine, theirs in (("D", arm.D, float(table.D)), ("L", arm.L, float(table.L))):
        if not math.isclose(mine, theirs, rel_tol=SAME_ARM_RTOL):
            raise InputError(f"coefficients: table {name!r} is of an arm with {what} = {theirs:g} m, the swimmer's "
                             f"arms have {what} = {mine:g} m (docs/model.md section 5); expected a table of the "
                             "swimmer's arm")
    lengths = np.asarray(table.segments["l"], dtype=float)
    if not np.allclose(lengths, arm.segment_length, rtol=SAME_ARM_RTOL, atol=0.0):
        raise InputError(f"coefficients: table {name!r}: segment lengths {lengths.min():.4g}-{lengths.max():.4g} m, "
                         f"the swimmer's are {arm.segment_length:.4g} m each; expected a table of the swimmer's arm")


def drag_from_coefficients(params, lambda_T, lambda_N, body_lambda_T=BODY_LAMBDA,
                           body_lambda_N=BODY_LAMBDA) -> FluidModel:
    """Return law (1) on the swimmer: the body's coefficients then the arm's, on every arm.

    lambda_T, lambda_N : (n,) float  per segment, base to tip. [kg/m]
    body_lambda_T, body_lambda_N : float  [kg/m] Default :data:`~dragfit.coefficients.table.BODY_LAMBDA` (Section V).
    """
    lambda_T, lambda_N = np.asarray(lambda_T, float), np.asarray(lambda_N, float)
    if lambda_T.shape != (params.n_segments,) or lambda_N.shape != (params.n_segments,):
        raise InputError(f"coefficients: the table has {lambda_N.shape[0] if lambda_N.ndim else 0} segments, "
                         f"the swimmer's arms have {params.n_segments}")
    law = QuadraticDrag(lambda_N, lambda_T).swimmer(params.n_arms, body_lambda_N, body_lambda_T)
    return FluidModel("law1", (law,))


def strip_added_mass(params, coefficient: float = 1.0, density: float = DENSITY) -> AddedMass:
    """Return strip theory's added mass C_a rho pi d^2 l / 4 of every segment [kg] (none on the main body)."""
    l = params.arm.segment_length
    return AddedMass.strip(segment_diameters(params.arm), np.full(params.n_segments, l), density, coefficient)


def table_added_mass(params, table) -> AddedMass:
    """Return the added mass a coefficient table identified (``added_mass_N`` per segment, issue 15). [kg]

    J = m_N l^2 / 12 (a uniform line of added mass along the segment). ParameterError naming the
    table if it carries no (or no complete) added mass.
    """
    name = getattr(table, "name", "table")
    m_seg = getattr(table, "added_mass_N", None)
    if m_seg is None:
        raise ParameterError("added_mass", f" table: table {name!r} has no added_mass_N; expected a table identified "
                             "with a sculling or oscillation case (dragfit identify), or added_mass strip", ("added_mass",))
    m_seg = np.asarray(m_seg, dtype=float)
    n = params.n_segments
    if m_seg.shape != (n,) or not np.all(np.isfinite(m_seg)) or np.any(m_seg < 0):
        raise ParameterError("added_mass", f" table: table {name!r}: added_mass_N {m_seg.tolist()}; expected {n} "
                             "finite non-negative values [kg]")
    return AddedMass.of_segments(m_seg, np.full(n, params.arm.segment_length))


def cylinder_added_mass(params, density: float = DENSITY, coefficient: float = 1.0) -> AddedMass:
    """Return strip theory's added mass on the swimmer's bodies (none on the main body), to add to a model."""
    return strip_added_mass(params, coefficient, density).swimmer(params.n_arms)


def segment_model(table, law: str = "law1", added_mass: str = "none", exponents=None, params=None) -> FluidModel:
    """Return the model ``law`` on a table's segments (before :func:`on_swimmer`).

    law : ``law1`` (eq. 1), ``law_n`` (the fitted exponents of a ``dragfit.exponent/1`` document
        ``exponents``), or a model the table carries (:func:`dragfit.coefficients.table_models`).
    added_mass : ``none`` (the model as it is), ``strip`` or ``table`` (that added mass, in place of
        the model's own if it has one).
    """
    from dragfit.coefficients import table_models

    models = table_models(table)
    if law == "law_n":
        if exponents is None:
            raise ParameterError("law", "'law_n' needs the exponent fit (dragfit.exponent/1): exponents", ("exponents",))
        base = FluidModel("law_n", (PowerLawDrag.from_exponents(table, exponents, "exponent"),))
    elif law in models:
        base = models[law]
    else:
        raise ParameterError("law", f"{law!r}: expected one of {', '.join(['law_n', *models])} for table "
                             f"{getattr(table, 'name', 'table')!r}")
    kind = added_mass_kind(added_mass)
    if kind == "none":
        return base
    from dragfit.sim.model import SwimmerParameters

    params = params or SwimmerParameters()
    mass = strip_added_mass(params) if kind == "strip" else table_added_mass(params, table)
    return base.with_laws(f"{base.name} + {kind} added mass", mass)


def drag_from_table(params, table, law: str = "law1", exponents=None) -> FluidModel:
    """Return the drag of ``table`` on the swimmer (the body's 0.19 kg/m first, then every arm)."""
    return on_swimmer(params, segment_model(table, law, "none", exponents, params), table)


def shape_strokes(centre_dot, tangent, period: float) -> np.ndarray:
    """Return each body's stroke length [m] (R, n_body): its centre's path between reversals in the body frame.

    centre_dot, tangent : (N, 3, R, n_body, 2) shape velocities [m/s] and unit axes at the RK4 samples
    of one period (:class:`~dragfit.sim.integrate.CycleShape`); period : (R, 1) [s]. The path is the period
    mean of |v_N| (Simpson per step) times the period; the reversals, the sign changes of v_N over the
    period (at least 1). For sculling that is 2A times the centre's distance from the arm's base
    exactly (|v_N| = r omega and 6 r omega, two reversals); for an undulating arm, its own path. The
    main body does not move in its own frame: 0, no memory.
    """
    v_N = centre_dot[..., 1] * tangent[..., 0] - centre_dot[..., 0] * tangent[..., 1]    # (N, 3, R, n_body)
    mean = ((np.abs(v_N[:, 0]) + 4.0 * np.abs(v_N[:, 1]) + np.abs(v_N[:, 2])) / 6.0).mean(axis=0)
    samples = v_N.reshape(-1, *v_N.shape[2:])                                           # in time order
    changes = np.ones(mean.shape)
    for index in np.ndindex(mean.shape):
        signs = np.sign(samples[(slice(None), *index)])
        signs = signs[signs != 0]
        if signs.size:  # around the period: the last sample's sign against the first's too
            changes[index] = max(1, int(np.count_nonzero(signs != np.roll(signs, 1))))
    return np.where(mean > 0, mean * np.asarray(period, dtype=float) / changes, 0.0)


def arm_radii(params) -> np.ndarray:
    """Return each body's centre distance from its arm's base along the straight arm, (j - 1/2) l [m] (0: main body)."""
    radius = (np.arange(params.n_segments) + 0.5) * params.arm.segment_length
    return np.concatenate([[0.0], np.tile(radius, params.n_arms)])


__all__ = ["ADDED_MASS", "BODY_LAMBDA", "added_mass_kind",
           "arm_radii", "cylinder_added_mass", "drag_from_coefficients", "drag_from_table", "on_swimmer", "shape_strokes",
           "segment_model", "strip_added_mass", "table_added_mass"]
