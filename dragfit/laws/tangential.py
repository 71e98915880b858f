"""The tangential law: skin friction with a speed exponent and the normal-to-tangential coupling (issue 20, item 4).

    F_T = -lambda_T sgn(v_T) |v_T|^n_T + kappa_c w_N^2,   w_N = v_N - u (the relative normal velocity)

lambda_T [N (s/m)^n_T], n_T [-], kappa_c [kg/m] per body. Law (1)'s tangential part is n_T = 2,
kappa_c = 0. The coupling is the tangential force the straight arm's purely normal rotation
produces (Section IV-A; toward the tip on the bundled arm, kappa_c > 0), which the paper's identification
subtracts from the bent arms' tangential force before forming lambda_T but law (1) then leaves
out of its prediction; here it is predicted. A friction-dominated force grows more slowly than
v^2 (a laminar boundary layer: Blasius, |v|^1.5; the convex arm's tip segments measure n_T =
1.6-1.7, docs/prescribed-motions.md section 8).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from dragfit.errors import FitError
from dragfit.laws.base import Law, after_window, as_array


@dataclasses.dataclass(frozen=True, eq=False)
class TangentialLaw(Law):
    """The tangential law on n bodies (sets F_T; combine it with a law that sets F_N).

    lambda_T : (n,) float   [N (s/m)^n_T];  n_T : (n,) float  exponent > 0 [-]
    kappa_c : (n,) float    coupling, F_T per w_N^2 (positive: toward the tip) [kg/m]
    """

    lambda_T: np.ndarray
    n_T: np.ndarray
    kappa_c: np.ndarray

    name = "tangential"
    replaces = ("lambda_T", "n_T")
    sets = ("lambda_T", "n_T", "kappa_c")
    UNITS = {"lambda_T": "N (s/m)^n_T", "n_T": "1", "kappa_c": "kg/m"}

    def __post_init__(self):
        n = as_array("tangential lambda_T", self.lambda_T).size
        object.__setattr__(self, "lambda_T", as_array("tangential lambda_T", self.lambda_T, n))
        object.__setattr__(self, "n_T", as_array("tangential n_T", self.n_T, n, positive=True))
        object.__setattr__(self, "kappa_c", as_array("tangential kappa_c", self.kappa_c, n, signed=True))

    def columns(self, stroke_m, radius_m) -> dict:
        return {"lambda_T": self.lambda_T, "n_T": self.n_T, "kappa_c": self.kappa_c}

    def body_entry(self, body_lambda_N: float, body_lambda_T: float) -> dict:
        return {"lambda_T": body_lambda_T, "n_T": 2.0, "kappa_c": 0.0}

    @classmethod
    def from_table(cls, table) -> "TangentialLaw":
        """Return law (1)'s tangential part plus the coupling the table's identification measured.

        table : a CoefficientTable: ``lambda_T`` [kg/m], ``c`` [-] and ``method`` with
        ``coupling_kappa_norm_kg_m`` (kappa / c of the straight case; 0 where none was given).
        """
        kappa_norm = np.asarray((table.method or {}).get("coupling_kappa_norm_kg_m") or np.zeros(table.n_segments),
                                dtype=float)
        return cls(np.asarray(table.lambda_T, dtype=float), np.full(table.n_segments, 2.0),
                   kappa_norm * np.asarray(table.c, dtype=float))

    @classmethod
    def fit(cls, kins, n_T, kappa_norm, segments: dict, extrapolated_norm, *, window: float = 0.2) -> "TangentialLaw":
        """Return the tangential law with exponent ``n_T`` fitted on impulsive cases, per segment, normalised by c.

        On each case's segments with tangential data (``segments``: case name -> 1-based list), the
        force left after the coupling, F_T - kappa~_c c v_N^2, is fitted by least squares to
        -lambda~_T c sgn(v_T) |v_T|^n_T over the samples at t >= ``window`` [s] of every case at once
        (lambda~_T [N (s/m)^n_T] shared by the arms, as the paper's lambda~ are); segments no case
        informs get ``extrapolated_norm`` (n,) [N (s/m)^n_T]. The returned law is on the normalised
        coefficients: :meth:`on_arm` puts it on an arm's c and kappa~_c.
        kappa_norm : (n,) the straight arm's coupling kappa / c [kg/m].
        """
        n = np.size(kappa_norm)
        num, den = np.zeros(n), np.zeros(n)
        for kin in kins:
            part = after_window(kin, window)
            use = np.isin(part["segment"].values, segments.get(part.attrs["case"], []))
            c = part["c"].values
            v_T, v_N = part["velocity_T"].values, part["velocity_N"].values        # (time, n)
            x = c * np.sign(v_T) * np.abs(v_T) ** np.asarray(n_T, dtype=float)
            rest = part["F_T"].values - kappa_norm * c * v_N ** 2
            num += np.where(use, -(rest * x).sum(axis=0), 0.0)
            den += np.where(use, (x * x).sum(axis=0), 0.0)
        lam = np.where(den > 0, num / np.where(den > 0, den, 1.0), np.asarray(extrapolated_norm, dtype=float))
        if np.any(lam < 0):
            raise FitError(f"tangential law: segments {(np.flatnonzero(lam < 0) + 1).tolist()}: the force left after "
                           "the coupling pushes along the motion; expected a drag (lambda_T > 0)")
        return cls(lam, np.broadcast_to(np.asarray(n_T, dtype=float), (n,)).copy(), np.asarray(kappa_norm, float))

    def on_arm(self, c) -> "TangentialLaw":
        """Return the law of normalised coefficients on an arm of aspect factors ``c`` (n,) [-]: lambda~ c, kappa~ c."""
        c = np.asarray(c, dtype=float)
        return TangentialLaw(self.lambda_T * c, self.n_T, self.kappa_c * c)
