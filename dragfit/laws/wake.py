"""The present memory (``wake``): law (1) on the velocity relative to water that relaxes toward alpha v_N.

Per body i a state u_i [m/s], the normal velocity of the water the body set moving, which relaxes
toward alpha_i v_N,i over a fraction kappa_i of the body's stroke length l_i [m] (the path its
centre travels between reversals), at the normal speed:

    du/dt = |v_N| (alpha v_N - u) / (kappa l),   F_N = -lambda'_N w |w|,   w = v_N - u,

with lambda'_N = lambda_N / (1 - alpha)^2, so a steady rotation (u = alpha v_N) gives law (1)
with the table's lambda_N exactly. It is the model of docs/held-out.md, kept to be
compared: it is not passive by construction (with the storage 1/2 lambda'_N kappa l u^2 only for
alpha <= 2 sqrt 2 - 2; a pumping cycle at alpha = 0.9 gets work out of the water), its relaxation
rides with the arm (|v_N| only, over the arm's own path), and on the impulsive starts it puts F_N
13-53 % above law (1) at theta = 0.2-0.4 rad, where the CFD shows nothing of the kind
(docs/force-model-protocol.md section 1). The dynamic inflow (:mod:`dragfit.laws.inflow`) is the
passive memory. F_T is another law's (:mod:`dragfit.laws.coupling` couples it to w).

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
class WakeDrag(MemoryLaw):
    """The present memory's normal drag on n bodies (sets F_N and the memory).

    lambda_N : (n,) float   the steady coefficient: law (1)'s at a constant rate. [kg/m]
    alpha : (n,) float      entrained fraction, < 1. [-]
    kappa : (n,) float      relaxation length over the stroke, > 0 (infinite: no memory). [-]
    """

    lambda_N: np.ndarray
    alpha: np.ndarray
    kappa: np.ndarray

    name = "wake"
    replaces = ("lambda_N", "n_N")
    sets = ("lambda_N", "n_N", "entrain", "decay_N")
    UNITS = {"lambda_N": "kg/m", "alpha": "1", "kappa": "1"}
    NULL = {"kappa": math.inf}
    #: Bounds of the fitted alpha [-] (docs/held-out.md section 4); starts (alpha, log kappa) of the fit.
    ALPHA_BOUNDS = (-0.9, 0.95)
    STARTS = ((0.3, math.log(0.3)), (0.1, math.log(1.0)), (-0.3, math.log(0.3)))
    #: (alpha, log kappa) of no memory: law (1).
    NO_MEMORY = (0.0, LOG_KAPPA_BOUNDS[1])

    def __post_init__(self):
        n = as_array("wake lambda_N", self.lambda_N).size
        object.__setattr__(self, "lambda_N", as_array("wake lambda_N", self.lambda_N, n))
        alpha = as_array("wake alpha", self.alpha, n, signed=True)
        if np.any(alpha >= 1.0):
            raise FitError(f"wake alpha: {alpha.tolist()}; expected values below 1 (the water cannot outrun the body)")
        object.__setattr__(self, "alpha", alpha)
        object.__setattr__(self, "kappa", as_array("wake kappa", self.kappa, n, positive=True, finite=False))

    def drag_columns(self) -> dict:
        return {"lambda_N": self.lambda_N / (1.0 - self.alpha) ** 2, "n_N": 2.0}

    def relaxation(self):
        return np.zeros(self.n), self.kappa

    def state_coefficients(self) -> dict:
        return {"entrain": self.alpha, "decay_N": np.ones(self.n)}

    def body_entry(self, body_lambda_N: float, body_lambda_T: float) -> dict:
        return {"lambda_N": body_lambda_N, "alpha": 0.0, "kappa": math.inf}

    @classmethod
    def segment_row(cls, lambda_N: float, alpha: float, kappa: float, stroke_m: float, radius_m: float):
        """Return ``(lambda'_N, (drive, entrain, decay_N, decay_V))`` of one segment [kg/m, 1/m]."""
        inv = 1.0 / (kappa * stroke_m) if stroke_m > 0 and math.isfinite(kappa) else 0.0
        return lambda_N / (1.0 - alpha) ** 2, (0.0, alpha * inv, inv, 0.0)
