"""The normal-to-tangential coupling: the straight arm's tangential force in a normal motion (Section IV-A).

    F_T += kappa_c w^2,   w = v_N - u (the normal velocity relative to the water the body set moving)

kappa_c [kg/m] per body (positive: toward the tip). The paper's identification measures it on the
straight arm's impulsive rotation (the tangential force of a purely normal motion) and subtracts it
from the bent arms' tangential force before forming lambda_T, but law (1) then leaves it out of its
prediction; this term predicts it. In that steady rotation about the base the added mass's
tangential force m_a Omega v_N is m_a v_N^2 / r (r the centre's distance from the axis), which the
measured kappa_c already contains: a model with both terms takes the coupling net of it
(:meth:`Coupling.net_of`, docs/force-model-protocol.md section 2), so F_T there is the measured one.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from dragfit.laws.base import Law, as_array


@dataclasses.dataclass(frozen=True, eq=False)
class Coupling(Law):
    """The coupling on n bodies (sets kappa_c; combine it with law (1) or a memory).

    kappa_c : (n,) float   F_T per w^2, either sign (positive: toward the tip). [kg/m]
    """

    kappa_c: np.ndarray

    name = "coupling"
    sets = ("kappa_c",)
    UNITS = {"kappa_c": "kg/m"}

    def __post_init__(self):
        object.__setattr__(self, "kappa_c", as_array("coupling kappa_c", self.kappa_c, signed=True))

    def columns(self, stroke_m, radius_m) -> dict:
        return {"kappa_c": self.kappa_c}

    def body_entry(self, body_lambda_N: float, body_lambda_T: float) -> dict:
        return {"kappa_c": 0.0}

    @classmethod
    def from_table(cls, table) -> "Coupling":
        """Return the coupling a table's identification measured: kappa~_c c per segment (0 where none was given).

        table : a CoefficientTable: ``c`` [-] and ``method`` with ``coupling_kappa_norm_kg_m`` (kappa / c).
        """
        kappa_norm = (table.method or {}).get("coupling_kappa_norm_kg_m")
        if kappa_norm is None:
            return cls(np.zeros(table.n_segments))
        return cls(np.asarray(kappa_norm, dtype=float) * np.asarray(table.c, dtype=float))

    def net_of(self, added_mass_N, radius_m) -> "Coupling":
        """Return the coupling net of the added mass's steady tangential part: kappa_c - m_a / r.

        added_mass_N : (n,) m_a [kg];  radius_m : (n,) r, each centre's distance from the axis of the
        steady rotation the coupling was measured in [m] (> 0).
        """
        r = as_array("coupling radius", radius_m, self.n, positive=True)
        return Coupling(self.kappa_c - as_array("coupling added mass", added_mass_N, self.n) / r)
