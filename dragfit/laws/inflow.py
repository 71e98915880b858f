"""The dynamic inflow (``inflow``): the water's momentum, driven by the segment's force, decaying convectively.

Per body i (Pitt and Peters' dynamic inflow, one state per segment; docs/model.md section 4 and
docs/force-model-protocol.md section 2) the normal velocity u_i [m/s] of the water the body set
moving carries a momentum m_w u, driven by the force the body exerts on the water and carried
away at the body's speed through the water |v| = sqrt(v_N^2 + v_T^2) over a relaxation length L:

    m_w du/dt = lambda'_N w|w| - m_w (|v| / L) u,   F_N = -lambda'_N w|w|,   w = v_N - u,
    lambda'_N = lambda_N / (1 - alpha)^2,   m_w = lambda_N L / alpha,   L = kappa r,

r the centre's distance from its arm's base [m], alpha in [0, 1) [-], kappa > 0 [-]. Then

- a steady rotation with v_T = 0 has u = alpha v_N and F_N = -lambda_N v_N |v_N|: law (1) with the
  table's lambda_N exactly;
- with the storage S = 1/2 m_w u^2 [J], the power into the water less dS/dt is
  lambda'_N |w|^3 + m_w (|v| / L) u^2 >= 0 for any motion: passive by construction;
- the relaxation length is a length (kappa r: a relaxation angle kappa of a rotation about the
  base, as the impulsive starts show), so the model is homogeneous in the rates (V ~ omega holds
  exactly), and the decay runs at the speed through the water: a swimmer leaves the water it set
  moving behind, a stream sheds it;
- alpha = 0 is law (1) (no drive: u stays 0).

The fit: :func:`dragfit.laws.memory_fit.fit_memory` with this law.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from dragfit.errors import FitError
from dragfit.laws.base import MemoryLaw, as_array
from dragfit.laws.memory_fit import LOG_KAPPA_BOUNDS


@dataclasses.dataclass(frozen=True, eq=False)
class Inflow(MemoryLaw):
    """The dynamic inflow's normal drag on n bodies (sets F_N and the memory).

    lambda_N : (n,) float   the steady coefficient: law (1)'s at a constant rate. [kg/m]
    alpha : (n,) float      the steady entrained fraction u / v_N, in [0, 1). [-]
    kappa : (n,) float      relaxation length over the centre's distance r from its arm's base, > 0
                            (infinite: no memory). [-]
    """

    lambda_N: np.ndarray
    alpha: np.ndarray
    kappa: np.ndarray

    name = "inflow"
    replaces = ("lambda_N", "n_N")
    sets = ("lambda_N", "n_N", "drive", "decay_V")
    UNITS = {"lambda_N": "kg/m", "alpha": "1", "kappa": "1"}
    NULL = {"kappa": math.inf}
    #: Bounds of the fitted alpha [-] (docs/force-model-protocol.md section 4); starts (alpha, log kappa).
    ALPHA_BOUNDS = (0.0, 0.95)
    STARTS = ((0.3, math.log(0.3)), (0.1, math.log(1.0)), (0.5, math.log(0.1)))
    #: (alpha, log kappa) of no memory: law (1).
    NO_MEMORY = (0.0, LOG_KAPPA_BOUNDS[1])

    def __post_init__(self):
        n = as_array("inflow lambda_N", self.lambda_N).size
        object.__setattr__(self, "lambda_N", as_array("inflow lambda_N", self.lambda_N, n))
        alpha = as_array("inflow alpha", self.alpha, n)
        if np.any(alpha >= 1.0):
            raise FitError(f"inflow alpha: {alpha.tolist()}; expected values in [0, 1) (the water cannot outrun the "
                           "body, and a negative alpha would be a negative water mass)")
        object.__setattr__(self, "alpha", alpha)
        object.__setattr__(self, "kappa", as_array("inflow kappa", self.kappa, n, positive=True, finite=False))

    def drag_columns(self) -> dict:
        return {"lambda_N": self.lambda_N / (1.0 - self.alpha) ** 2, "n_N": 2.0}

    def relaxation(self):
        return self.kappa, np.zeros(self.n)

    def state_coefficients(self) -> dict:
        return {"drive": self.alpha / (1.0 - self.alpha) ** 2, "decay_V": np.ones(self.n)}

    def body_entry(self, body_lambda_N: float, body_lambda_T: float) -> dict:
        return {"lambda_N": body_lambda_N, "alpha": 0.0, "kappa": math.inf}

    def water_mass(self, radius_m) -> np.ndarray:
        """Return m_w = lambda_N L / alpha [kg] per body (infinite where alpha = 0: the water never moves)."""
        length = self.kappa * np.asarray(radius_m, dtype=float)
        with np.errstate(divide="ignore"):
            return np.where(self.alpha > 0, self.lambda_N * length / np.where(self.alpha > 0, self.alpha, 1.0), np.inf)

    @classmethod
    def segment_row(cls, lambda_N: float, alpha: float, kappa: float, stroke_m: float, radius_m: float):
        """Return ``(lambda'_N, (drive, entrain, decay_N, decay_V))`` of one segment [kg/m, 1/m]."""
        inv = 1.0 / (kappa * radius_m) if radius_m > 0 and math.isfinite(kappa) else 0.0
        return lambda_N / (1.0 - alpha) ** 2, (alpha / (1.0 - alpha) ** 2 * inv, 0.0, 0.0, inv)
