"""The force laws, each defined once: parameters, force, state, fit and JSON form (docs/model.md section 4).

Below :mod:`dragfit.identify` and :mod:`dragfit.sim`; every consumer of a fluid force asks here:

- :mod:`~dragfit.laws.formulas`: the formulas and the RK4 step (numpy and numba alike, and copied
  into the MuJoCo export);
- :mod:`~dragfit.laws.base`: what a law is, and :class:`FluidModel`, a named sum of laws;
- one module per law: :mod:`~dragfit.laws.quadratic` (law (1), ``law1``),
  :mod:`~dragfit.laws.power` (the fitted |v|^n law, ``law_n``, and ``dragfit.exponent/1``),
  :mod:`~dragfit.laws.added_mass` (``added_mass``, the Morison fit and ``dragfit.added-mass/1``),
  :mod:`~dragfit.laws.tangential` (``tangential``), :mod:`~dragfit.laws.coupling` (``coupling``), the
  memories :mod:`~dragfit.laws.inflow` (``inflow``, the dynamic inflow) and :mod:`~dragfit.laws.wake`
  (``wake``, the present memory), fitted by :mod:`~dragfit.laws.memory_fit`.

>>> import numpy as np
>>> from dragfit.laws import FluidModel, QuadraticDrag
>>> model = FluidModel("law1", (QuadraticDrag(np.array([0.5]), np.array([0.1])),))
>>> model.rows(np.ones(1)).tolist()
[[0.5, 0.1, 2.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0]]
"""

from __future__ import annotations

from dragfit.errors import InputError
from dragfit.laws.added_mass import AddedMass
from dragfit.laws.base import FluidModel, Law, MemoryLaw, kinematic_radii, kinematic_strokes, state_history
from dragfit.laws.coupling import Coupling
from dragfit.laws.inflow import Inflow
from dragfit.laws.power import PowerLawDrag
from dragfit.laws.quadratic import QuadraticDrag
from dragfit.laws.tangential import TangentialLaw
from dragfit.laws.wake import WakeDrag

#: Every law by its name (the JSON form's ``law`` field).
LAWS = {cls.name: cls for cls in (QuadraticDrag, PowerLawDrag, AddedMass, TangentialLaw, Coupling, Inflow, WakeDrag)}


def law_from_json(doc, source: str = "law") -> Law:
    """Return the law of a JSON form ``{"law": name, ...}``; InputError listing the known names otherwise."""
    name = doc.get("law") if isinstance(doc, dict) else None
    if name not in LAWS:
        raise InputError(f"{source}: field 'law': {name!r}; expected one of {', '.join(LAWS)}")
    return LAWS[name].from_json(doc, source)


def model_from_json(doc, source: str = "model") -> FluidModel:
    """Return the :class:`FluidModel` of ``{"name": ..., "laws": [...]}`` (:meth:`FluidModel.to_json`)."""
    if not isinstance(doc, dict) or not isinstance(doc.get("name"), str) or not isinstance(doc.get("laws"), list):
        raise InputError(f"{source}: expected an object with 'name' (text) and 'laws' (a list)")
    return FluidModel(doc["name"], tuple(law_from_json(law, f"{source}: laws[{k}]")
                                         for k, law in enumerate(doc["laws"])))


__all__ = ["LAWS", "AddedMass", "Coupling", "FluidModel", "Inflow", "Law", "MemoryLaw", "PowerLawDrag", "QuadraticDrag",
           "TangentialLaw", "WakeDrag", "kinematic_radii", "kinematic_strokes", "law_from_json", "model_from_json",
           "state_history"]
