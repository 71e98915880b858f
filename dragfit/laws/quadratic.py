"""Law (1) of the paper (Section II-B, eq. 1): quadratic, decoupled, no memory (docs/model.md section 4).

    F_T = -lambda_T sgn(v_T) v_T^2,   F_N = -lambda_N sgn(v_N) v_N^2

lambda_T, lambda_N [kg/m] per body, v the centre's velocity relative to still water [m/s]. The
table's coefficients are the paper's per-angle estimate (:mod:`dragfit.identify`); this module's
:meth:`QuadraticDrag.fit` is the plain least-squares fit of the law to a forces dataset, the
law's own estimator (the identification's joint least squares, :mod:`dragfit.identify.lsq`, adds
the normalisation across cases and the coupling).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from dragfit.errors import FitError
from dragfit.laws.base import Law, as_array


@dataclasses.dataclass(frozen=True, eq=False)
class QuadraticDrag(Law):
    """Law (1) on n bodies.

    lambda_N, lambda_T : (n,) float
        Normal and tangential drag coefficients, finite, >= 0. [kg/m]
    """

    lambda_N: np.ndarray
    lambda_T: np.ndarray

    name = "law1"
    sets = ("lambda_N", "lambda_T", "n_N", "n_T")
    UNITS = {"lambda_N": "kg/m", "lambda_T": "kg/m"}

    def __post_init__(self):
        lam_N = as_array("law1 lambda_N", self.lambda_N)
        object.__setattr__(self, "lambda_N", lam_N)
        object.__setattr__(self, "lambda_T", as_array("law1 lambda_T", self.lambda_T, lam_N.size))

    def columns(self, stroke_m, radius_m) -> dict:
        return {"lambda_N": self.lambda_N, "lambda_T": self.lambda_T, "n_N": 2.0, "n_T": 2.0}

    def body_entry(self, body_lambda_N: float, body_lambda_T: float) -> dict:
        return {"lambda_N": body_lambda_N, "lambda_T": body_lambda_T}

    @classmethod
    def from_table(cls, table) -> "QuadraticDrag":
        """Return law (1) with a coefficient table's lambda_N, lambda_T (duck-typed: ``.lambda_N``, ``.lambda_T``)."""
        return cls(np.asarray(table.lambda_N, dtype=float), np.asarray(table.lambda_T, dtype=float))

    @classmethod
    def fit(cls, kins, window: float = 0.0, threshold: float = 0.3) -> "QuadraticDrag":
        """Return the least-squares law (1) of forces datasets' kinematics (:func:`~dragfit.identify.case_kinematics`).

        Per segment and component, lambda = sum(-F sgn(v) v^2) / sum(v^4) over the samples at
        t >= ``window`` [s] where the component's velocity is at least ``threshold`` of the speed
        [-]; lambda_T = 0 where no sample has a tangential velocity (a straight arm). FitError
        naming the segments where F_N has no sample, or a coefficient comes out negative.
        """
        out = {}
        for c in ("N", "T"):
            num = den = 0.0
            for kin in kins:
                part = kin.sel(time=kin["time"] >= window)
                v = part[f"velocity_{c}"].values
                speed = np.hypot(part["velocity_N"].values, part["velocity_T"].values)
                use = np.abs(v) >= threshold * speed
                q = np.where(use, v * np.abs(v), 0.0)
                num = num - (part[f"F_{c}"].values * q).sum(axis=0)
                den = den + (q * q).sum(axis=0)
            if c == "N" and not np.all(den > 0):
                bad = np.flatnonzero(~(den > 0)) + 1
                raise FitError(f"law1 fit: segments {bad.tolist()} have no normal velocity; expected a rotation")
            out[c] = np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)
            if np.any(out[c] < 0):
                bad = np.flatnonzero(out[c] < 0) + 1
                raise FitError(f"law1 fit: segments {bad.tolist()}: lambda_{c} < 0, the force does not oppose the "
                               "motion as law (1) requires")
        return cls(out["N"], out["T"])
