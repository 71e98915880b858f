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

from dragfit.laws.base import Law, as_array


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
    replaces = ("T",)
    sets = ("lambda_T", "n_T", "kappa_c")
    UNITS = {"lambda_T": "N (s/m)^n_T", "n_T": "1", "kappa_c": "kg/m"}

    def __post_init__(self):
        n = as_array("tangential lambda_T", self.lambda_T).size
        object.__setattr__(self, "lambda_T", as_array("tangential lambda_T", self.lambda_T, n))
        object.__setattr__(self, "n_T", as_array("tangential n_T", self.n_T, n, positive=True))
        object.__setattr__(self, "kappa_c", as_array("tangential kappa_c", self.kappa_c, n, signed=True))

    def columns(self, stroke_m) -> dict:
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
