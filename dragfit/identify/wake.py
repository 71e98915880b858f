"""The wake model of a coefficient table: its fit on sculling cases and the table that carries it (issue 20).

The model (docs/model.md section 4, docs/held-out.md): the table's law (1) coefficients as the
steady lambda_N, the wake's alpha and kappa per segment fitted on sculling cases
(:func:`dragfit.laws.wake.fit_wake`), the tangential law (law (1)'s lambda_T with the straight
arm's coupling on the relative velocity, :meth:`dragfit.laws.TangentialLaw.from_table`) and the
table's added mass (strip theory's where it has none). :func:`with_models` returns the table
carrying it in its optional ``laws`` field.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from dragfit.coefficients.laws import table_models
from dragfit.errors import InputError
from dragfit.identify.kinematics import case_kinematics, motion_kind
from dragfit.laws import AddedMass, FluidModel, QuadraticDrag, TangentialLaw
from dragfit.laws.wake import WakeFit, fit_wake
from dragfit.water import DENSITY

#: The name of the wake model in a table and in ``dragfit validate``.
NAME = "wake"


def table_added_mass(table, kin) -> tuple[AddedMass, str]:
    """Return the added mass the wake model uses: the table's, else strip theory's on ``kin``'s segments."""
    mass = getattr(table, "added_mass_N", None)
    l = np.asarray(table.segments["l"], dtype=float)
    if mass is not None and np.all(np.isfinite(mass)):
        return AddedMass.of_segments(mass, l), "table (identified)"
    rho = float(kin.attrs.get("density_kg_m3", DENSITY))
    return AddedMass.strip(kin["d"].values, kin["l"].values, rho), "strip theory (C_a = 1)"


def wake_model(table, datasets, *, confidence: float = 0.95) -> tuple[FluidModel, WakeFit]:
    """Return the wake model of ``table`` fitted on the sculling cases ``datasets``, and the fit.

    datasets : forces datasets (docs/data-model.md section 3) of sculling runs of the table's arm,
        2 or more cycles each. InputError naming a case that is not sculling.
    """
    datasets = list(datasets)
    for ds in datasets:
        if motion_kind(ds) != "sculling":
            raise InputError(f"case {ds.attrs.get('case')}: a {motion_kind(ds)} motion; the wake model is fitted on "
                             "sculling cases")
    if not datasets:
        raise InputError("wake model: no sculling case given; expected one or more")
    kins = [case_kinematics(ds) for ds in datasets]
    mass, _ = table_added_mass(table, kins[0])
    fit = fit_wake(kins, table.lambda_N, mass.m_N, confidence=confidence)
    return FluidModel(NAME, (fit.law(table.lambda_N), TangentialLaw.from_table(table), mass)), fit


def with_models(table, models, best: str | None = None, fits: dict | None = None):
    """Return ``table`` carrying ``models`` (FluidModels over its segments) in its ``laws`` field.

    best : the model the simulator uses by default (must be one the table then gives);
    fits : per model name, the JSON summary of its fit (recorded beside the models).
    """
    laws = {"models": [m.to_json() for m in models], "best": best or models[-1].name}
    if fits:
        laws["fits"] = fits
    carrying = dataclasses.replace(table, laws=laws)
    if laws["best"] not in table_models(carrying):
        raise InputError(f"best model {laws['best']!r}: not one of the table's {', '.join(table_models(carrying))}")
    return carrying


def carry_models(table, sculling, inputs=()):
    """Return ``table`` carrying ``law1_tangential`` and the wake model fitted on the sculling cases ``sculling``.

    The wake model is the table's best (the simulator's default); without sculling cases the table
    carries only the tangential variant of law (1), and law (1) stays its best. ``inputs``:
    provenance of the sculling files (path, sha256, case), recorded with the fit.
    """
    coupled = FluidModel("law1_tangential", (QuadraticDrag.from_table(table), TangentialLaw.from_table(table)))
    if not sculling:
        return with_models(table, [coupled], best="law1")
    model, fit = wake_model(table, sculling)
    return with_models(table, [coupled, model], best=model.name,
                       fits={model.name: {**fit.summary(), "inputs": list(inputs)}})
