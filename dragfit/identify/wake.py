"""The force models a coefficient table carries: the protocol's sums of terms, their memories fitted on sculling runs.

The models (docs/force-model-protocol.md section 3), each a :class:`~dragfit.laws.FluidModel` of
the terms of :mod:`dragfit.laws` on the table's segments: law (1) (the table's lambda_N, lambda_T),
the coupling (the table's kappa_c, net of the added mass's steady tangential part where both are
in a model, :meth:`~dragfit.laws.Coupling.net_of`), the added mass (the table's, strip theory's
where it has none), the present memory (``wake``) and the dynamic inflow (``inflow``), whose alpha,
kappa per segment are fitted on sculling runs (:func:`dragfit.laws.memory_fit.fit_memory`).
:func:`carry_models` returns the table carrying them in its optional ``laws`` field, with each
fit's summary (the protocol page's SHA-256 in its provenance) and the model-form band's refits
(:func:`band_fits`: each training run alone, each other level of the sculling series).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from dragfit.coefficients.laws import table_models
from dragfit.errors import InputError
from dragfit.identify.kinematics import case_kinematics, motion_kind
from dragfit.laws import AddedMass, Coupling, FluidModel, Inflow, QuadraticDrag, WakeDrag
from dragfit.laws.memory_fit import fit_memory
from dragfit.laws.protocol import provenance
from dragfit.water import DENSITY

#: The protocol's models, in its order (docs/force-model-protocol.md section 3): name -> terms. A
#: memory replaces law (1)'s normal drag (its lambda_N by lambda_N / (1 - alpha)^2); law (1) keeps F_T.
MODELS = {"law1": ("law1",), "law1+coupling": ("law1", "coupling"), "law1+added_mass": ("law1", "added_mass"),
          "law1+coupling+added_mass": ("law1", "coupling", "added_mass"), "law1+memory": ("law1", "wake"),
          "wake": ("law1", "wake", "coupling", "added_mass"), "law1+inflow": ("law1", "inflow"),
          "inflow": ("law1", "inflow", "coupling", "added_mass")}
#: The models a table gives without a fit (law (1) and its quasi-steady terms).
QUASI_STEADY = ("law1", "law1+coupling", "law1+added_mass", "law1+coupling+added_mass")
#: The memories, by the law name each model's memory term has.
MEMORIES = {"wake": WakeDrag, "inflow": Inflow}
#: The candidate the protocol weighs (its section 7) and the model it falls back on.
CANDIDATE, FALLBACK = "inflow", "law1+coupling+added_mass"
#: Bootstrap replicas of the candidate's intervals in the table's fit (the protocol's section 4).
N_BOOT = 199


def table_added_mass(table, kin=None) -> tuple[AddedMass, str]:
    """Return the added mass the models use: the table's, else strip theory's (C_a = 1) on its segments.

    kin : a case's kinematics, whose water density strip theory takes (default :data:`~dragfit.water.DENSITY`).
    """
    mass = getattr(table, "added_mass_N", None)
    l = np.asarray(table.segments["l"], dtype=float)
    if mass is not None and np.all(np.isfinite(mass)):
        return AddedMass.of_segments(mass, l), "table (identified)"
    rho = DENSITY if kin is None else float(kin.attrs.get("density_kg_m3", DENSITY))
    return AddedMass.strip(np.asarray(table.segments["d"], dtype=float), l, rho), "strip theory (C_a = 1)"


def straight_radii(table) -> np.ndarray:
    """Return each segment centre's distance from the base along the straight arm [m] (n,): the coupling's steady rotation."""
    l = np.asarray(table.segments["l"], dtype=float)
    return np.cumsum(l) - 0.5 * l


def protocol_models(table, memories: dict, mass: AddedMass) -> list[FluidModel]:
    """Return the protocol's models on ``table``'s segments, in :data:`MODELS` order.

    memories : ``{"wake": WakeDrag, "inflow": Inflow}`` laws (either may be missing: its models are);
    mass : the added mass. The coupling is the table's, net of the added mass's steady part in a
    model that has both (docs/force-model-protocol.md section 2).
    """
    law1 = QuadraticDrag.from_table(table)
    measured = Coupling.from_table(table)
    net = measured.net_of(mass.m_N, straight_radii(table))
    out = []
    for name, terms in MODELS.items():
        if any(t in MEMORIES and t not in memories for t in terms):
            continue
        if name == "wake":   # the present model, as it was: the coupling as measured, on w
            laws = (law1, memories["wake"], measured, mass)
        else:
            pick = {"law1": law1, "coupling": net if "added_mass" in terms else measured, "added_mass": mass,
                    **memories}
            laws = tuple(pick[t] for t in terms)
        out.append(FluidModel(name, laws))
    return out


def fit_memories(table, datasets, *, n_boot: int = 0, seed: int = 0) -> tuple[dict, dict]:
    """Return ``({law name: law}, {law name: MemoryFit})``: both memories fitted on the sculling cases ``datasets``.

    n_boot : the candidate's bootstrap replicas (the present memory's intervals are not computed).
    InputError naming a case that is not sculling.
    """
    datasets = list(datasets)
    if not datasets:
        raise InputError("memory fit: no sculling case given; expected one or more")
    for ds in datasets:
        if motion_kind(ds) != "sculling":
            raise InputError(f"case {ds.attrs.get('case')}: a {motion_kind(ds)} motion; the memories are fitted on "
                             "sculling cases")
    kins = [case_kinematics(ds) for ds in datasets]
    mass, _ = table_added_mass(table, kins[0])
    laws, fits = {}, {}
    for name, law in MEMORIES.items():
        fit = fit_memory(kins, table.lambda_N, mass.m_N, law, n_boot=n_boot if name == CANDIDATE else 0, seed=seed)
        laws[name], fits[name] = law(np.asarray(table.lambda_N, dtype=float), fit.alpha, fit.kappa), fit
    return laws, fits


def band_fits(table, training, levels=()) -> dict:
    """Return the model-form band's refits: ``{label: {"cases": [...], memory name: {"alpha", "kappa"}}}``.

    training : the training runs, each refitted alone (leave one run out); levels : the other levels
    of the sculling series, each fitted alone (docs/force-model-protocol.md section 4).
    """
    out = {}
    for ds in [*training, *levels]:
        if len(training) < 2 and ds in training:
            continue   # one training run: leaving it out leaves nothing
        laws, _ = fit_memories(table, [ds])
        out[str(ds.attrs.get("case"))] = {"cases": [str(ds.attrs.get("case"))],
                                          **{k: {"alpha": law.alpha.tolist(), "kappa": law.kappa.tolist()}
                                             for k, law in laws.items()}}
    return out


def band_tables(table) -> dict:
    """Return ``{label: table}``: ``table`` carrying each band refit's models instead of its own (its ``laws.band``)."""
    band = (table.laws or {}).get("band") or {}
    mass, _ = table_added_mass(table)
    out = {}
    for label, refit in band.items():
        memories = {k: MEMORIES[k](np.asarray(table.lambda_N, dtype=float), refit[k]["alpha"], refit[k]["kappa"])
                    for k in MEMORIES if k in refit}
        models = [m for m in protocol_models(table, memories, mass) if m.name not in QUASI_STEADY[:2]]
        out[label] = with_models(table, models, best=table.laws.get("best"))
    return out


def with_models(table, models, best: str | None = None, fits: dict | None = None, **extra):
    """Return ``table`` carrying ``models`` (FluidModels over its segments) in its ``laws`` field.

    best : the model the simulator uses by default (must be one the table then gives);
    fits : per model name, the JSON summary of its fit (recorded beside the models); extra :
    further entries of ``laws`` (``choice``, ``band``).
    """
    laws = {"models": [m.to_json() for m in models], "best": best or models[-1].name}
    if fits:
        laws["fits"] = fits
    laws.update({k: v for k, v in extra.items() if v is not None})
    carrying = dataclasses.replace(table, laws=laws)
    if laws["best"] not in table_models(carrying):
        raise InputError(f"best model {laws['best']!r}: not one of the table's {', '.join(table_models(carrying))}")
    return carrying


def carry_models(table, sculling, inputs=(), *, levels=(), best: str | None = None, choice: dict | None = None,
                 n_boot: int = N_BOOT):
    """Return ``table`` carrying the protocol's models, the memories fitted on the sculling cases ``sculling``.

    Without sculling cases the table carries the quasi-steady models and law (1) + coupling + added
    mass is its best. ``inputs``: provenance of the sculling files (path, sha256, case), recorded with
    the fits, beside the protocol page's SHA-256; levels : the sculling series' other levels, for the
    band; best, choice : the model the table recommends and why (:mod:`dragfit.validate.choice`;
    default the protocol's fallback, law (1) + coupling + added mass).
    """
    mass, source = table_added_mass(table, case_kinematics(sculling[0]) if sculling else None)
    if not sculling:
        return with_models(table, [m for m in protocol_models(table, {}, mass) if m.name != "law1"], best=FALLBACK)
    memories, fits = fit_memories(table, sculling, n_boot=n_boot)
    models = [m for m in protocol_models(table, memories, mass) if m.name != "law1"]
    record = {k: {**fit.summary(), "added_mass": source, "inputs": list(inputs), "protocol": provenance()}
              for k, fit in fits.items()}
    band = band_fits(table, sculling, levels)
    return with_models(table, models, best=best or FALLBACK, fits=record, band=band or None, choice=choice)
