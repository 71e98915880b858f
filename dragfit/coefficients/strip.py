"""Strip-theory estimate of the drag coefficients, for users without CFD data.

Each segment is taken as a circular cylinder of its centre diameter d_i and length l_i in
cross-flow, with the quadratic drag of docs/model.md section 4:

    lambda_N,i = 1/2 rho C_N d_i l_i  [kg/m],    lambda_T,i = lambda_N,i / r

C_N: the drag coefficient of a long circular cylinder in steady cross-flow is about 1.0-1.2
over Re = 200-1100, the range of the paper's cases (Re_D = rho omega x d / mu with
omega = 1-2 rad/s, x up to 0.2 m, d = 2-19 mm): Schlichting & Gersten, Boundary-Layer Theory
(8th ed., 2000), Fig. 1.4; White, Fluid Mechanics (7th ed., 2011), Fig. 7.16a. The default
C_N = 1.1 is the middle of that band. r = 3.2 is the paper's ratio lambda~_N / lambda~_T
(Section IV-B). This is an estimate: no end effects, no suckers, no unsteadiness, no
interaction between segments; the table's ``name`` and ``method`` say so.
"""

from __future__ import annotations

import numpy as np

from dragfit.coefficients.table import CoefficientTable, make_table
from dragfit.errors import InputError
from dragfit.water import DENSITY

#: Cylinder cross-flow drag coefficient, middle of 1.0-1.2 at Re 200-1100 (see module doc). [-]
DEFAULT_C_N = 1.1
#: lambda~_N / lambda~_T of the paper's fully bent arm (Section IV-B). [-]
PAPER_RATIO = 3.2


def strip_lambda_N(d, l, C_N: float = DEFAULT_C_N, rho: float = DENSITY):
    """Return lambda_N = 1/2 rho C_N d l of cylinders in cross-flow. [kg/m]

    d, l : (n,) float
        Segment centre diameters and lengths. [m]
    C_N : float
        Cross-flow drag coefficient. [-]
    rho : float
        Fluid density. [kg/m^3]
    """
    return 0.5 * rho * C_N * np.asanyarray(d, dtype=float) * np.asanyarray(l, dtype=float)


def strip_theory_table(params=None, C_N: float = DEFAULT_C_N, ratio: float = PAPER_RATIO,
                       rho: float = DENSITY) -> CoefficientTable:
    """Return the strip-theory estimate for an arm (default :class:`ArmParameters`).

    params : ArmParameters, optional
        The arm (D, taper, L, n). [SI] Default ``ArmParameters()`` (D = 0.02 m, L = 0.2 m, n = 10).
    C_N : float
        Cylinder cross-flow drag coefficient. [-] Default 1.1 (module doc).
    ratio : float
        lambda_N / lambda_T. [-] Default 3.2 (Section IV-B).
    rho : float
        Fluid density. [kg/m^3] Default 1000.
    """
    from dragfit.geometry import ArmParameters

    params = params or ArmParameters()
    for label, value in (("C_N", C_N), ("ratio", ratio), ("rho", rho)):
        if not (isinstance(value, (int, float)) and np.isfinite(value) and value > 0):
            raise InputError(f"strip_theory_table: {label}: expected a positive finite number, got {value!r}")
    n = params.n_segments
    l = np.full(n, params.segment_length)
    d = params.diameter((np.arange(n) + 0.5) * params.segment_length)
    lam_n = strip_lambda_N(d, l, C_N, rho)
    method = {"name": "strip-theory-estimate",
              "description": "ESTIMATE, not identified from CFD: lambda_N = 1/2 rho C_N d l of a cylinder "
                             "in cross-flow, lambda_T = lambda_N / ratio",
              "C_N": float(C_N), "density_kg_m3": float(rho), "tangential_ratio": float(ratio),
              "C_N_reference": "circular cylinder in cross-flow, C_D about 1.0-1.2 at Re 200-1100 "
                               "(Schlichting & Gersten 2000 Fig. 1.4; White 2011 Fig. 7.16a)",
              "ratio_reference": "Sfakiotakis et al. ICRA 2012, Section IV-B"}
    return make_table(f"strip-theory-estimate-D{params.D * 1000:g}mm", params, lam_n, lam_n / ratio,
                      lambda_T_source=["extrapolated"] * n, method=method,
                      provenance={"inputs": []})
