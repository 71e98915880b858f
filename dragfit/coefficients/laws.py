"""The force-law models a coefficient table gives (docs/coefficients.md, "The laws a table carries").

Every table gives law (1) (``law1``: its lambda_N, lambda_T) and, where it carries an added mass,
``law1+added_mass``. A table may also carry fitted models in the optional top-level field
``laws`` (``{"models": [FluidModel JSON...], "best": name, "fits": ..., "choice": ..., "band": ...}``,
:mod:`dragfit.laws`, :mod:`dragfit.identify.wake`), which a v1 reader ignores: the sums of terms of
docs/force-model-protocol.md (law (1), the coupling, the added mass, a memory). ``best`` is the
model the simulator uses by default (``law1`` when the table says nothing).
"""

from __future__ import annotations

import numpy as np

from dragfit.errors import FormatError, InputError
from dragfit.laws import AddedMass, FluidModel, QuadraticDrag, model_from_json

#: The model a table without a ``laws`` field is simulated with.
DEFAULT_MODEL = "law1"
#: The names of the models every table (or an exponent fit) gives: a carried model may not take one,
#: or it would replace the table's own law (1) in silence. (A carried ``law1+added_mass``, the
#: protocol's sum of those two terms, takes the place of the one built from ``added_mass_N``.)
RESERVED = ("law1", "law_n")


def check_laws(laws, source: str, n_segments: int, has_added_mass: bool, max_lambda: float) -> None:
    """Raise FormatError unless a table's ``laws`` field is sound, naming the field (docs/coefficients.md).

    laws : the field as read: an object with ``models`` (a list of FluidModel JSON, each named
        once, none a :data:`RESERVED` name, each of ``n_segments`` bodies, its fields the law's
        own with their declared units) and ``best`` (the name of a model the table gives).
    max_lambda : the largest drag coefficient a table may hold [kg/m]; a carried law's fields in
        kg/m are held to it as the table's are.
    """
    if not isinstance(laws, dict):
        raise FormatError(f"{source}: field 'laws': expected an object with 'models' (a list) and 'best' (a model's "
                          f"name), got {type(laws).__name__}")
    models = laws.get("models", [])
    if not isinstance(models, list):
        raise FormatError(f"{source}: field 'laws.models': expected a list of models, got {type(models).__name__}")
    carried = {doc.get("name") for doc in models if isinstance(doc, dict)}
    names = ["law1", *(["law1+added_mass"] if has_added_mass and "law1+added_mass" not in carried else [])]
    for k, doc in enumerate(models):
        where = f"laws.models[{k}]"
        try:
            model = model_from_json(doc, f"{source}: field '{where}'")
        except InputError as exc:
            raise FormatError(str(exc)) from None
        if model.name in RESERVED or model.name in names:
            why = "a name every table gives to its own models" if model.name in RESERVED else "another model's"
            raise FormatError(f"{source}: field '{where}.name': {model.name!r} is {why}; expected a name of its own")
        if model.n != n_segments:
            raise FormatError(f"{source}: field '{where}': {model.n} segments; the table has {n_segments}")
        for j, law in enumerate(model.laws):
            for field, unit in law.UNITS.items():
                values = np.asarray(getattr(law, field), dtype=float)
                if unit == "kg/m" and np.any(np.abs(values) > max_lambda):
                    raise FormatError(f"{source}: field '{where}.laws[{j}].{field}': "
                                      f"{float(np.max(np.abs(values))):g} kg/m; expected a drag coefficient below "
                                      f"{max_lambda:g} kg/m, as the table's own")
        names.append(model.name)
    best = laws.get("best", DEFAULT_MODEL)
    if best not in names:
        raise FormatError(f"{source}: field 'laws.best': {best!r}; expected one of the table's models, "
                          f"{', '.join(names)}")


def table_models(table) -> dict:
    """Return ``{name: FluidModel}`` over the table's segments: law1, law1+added_mass, and its carried models."""
    law1 = QuadraticDrag.from_table(table)
    models = {"law1": FluidModel("law1", (law1,))}
    mass = getattr(table, "added_mass_N", None)
    if mass is not None and np.all(np.isfinite(mass)):
        l = np.asarray(table.segments["l"], dtype=float)
        models["law1+added_mass"] = FluidModel("law1+added_mass", (law1, AddedMass.of_segments(mass, l)))
    carried = (getattr(table, "laws", None) or {}).get("models", [])
    name = getattr(table, "name", "table")
    for k, doc in enumerate(carried):
        try:
            model = model_from_json(doc, f"table {name!r}: field 'laws.models[{k}]'")
        except InputError as exc:
            raise FormatError(str(exc)) from None
        if model.n != table.n_segments:
            raise FormatError(f"table {name!r}: field 'laws.models[{k}]': {model.n} segments; the table has "
                              f"{table.n_segments}")
        memory = model.memory_law
        if memory is not None and not np.allclose(memory.lambda_N, table.lambda_N, rtol=1e-12, atol=0.0):
            raise FormatError(f"table {name!r}: field 'laws.models[{k}]': the {memory.name} memory's steady lambda_N "
                              "is not the table's lambda_N (the laws were fitted with other coefficients); expected "
                              "them refitted with the table (dragfit identify's memory fit)")
        models[model.name] = model
    return models


def best_model(table) -> str:
    """Return the name of the model the table recommends (its ``laws.best``), else :data:`DEFAULT_MODEL`."""
    return (getattr(table, "laws", None) or {}).get("best", DEFAULT_MODEL)
