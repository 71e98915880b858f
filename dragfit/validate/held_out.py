"""Out of sample: every model on the runs no fit has seen, judged on the whole force (docs/force-model-protocol.md).

For one run and every model a table carries (the protocol's sums of terms, :mod:`dragfit.identify.wake`),
:func:`predict_run` compares with the CFD by the whole-force measures of
:mod:`dragfit.validate.whole_force`, with the model-form band (the range over the table's band
refits, :func:`dragfit.identify.wake.band_tables`) and the CFD's own band at the run's level.
:func:`held_out_study` runs the protocol's list of runs (:data:`PROTOCOL_RUNS`) and every other run
of its folders, reporting the listed ones that do not exist as not run yet; the towed series'
self-propulsion speeds come from :mod:`dragfit.validate.towed`.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from dragfit.coefficients import table_models
from dragfit.identify.wake import MEMORIES, band_tables, protocol_models, table_added_mass, with_models
from dragfit.laws.added_mass import potential_added_mass
from dragfit.markdown import pipe_table
from dragfit.validate.cfd_band import describe
from dragfit.validate.report import MODEL_NAMES
from dragfit.validate.sculling import validate_sculling
from dragfit.validate.towed import tow_record, towed_series
from dragfit.validate.whole_force import GOALS, prediction
from dragfit.water import DENSITY

#: The protocol's held-out runs (docs/force-model-protocol.md section 5), by folder of cfd_data/.
PROTOCOL_RUNS = {"towed": ("towed-A20-psi30-U0.00", "towed-A20-psi30-U0.05", "towed-A20-psi30-U0.10",
                           "towed-A20-psi30-U0.15", "towed-A20-psi30-U0.10-k-3"),
                 "held-out": ("sculling-A15-w2", "sculling-A10-r4", "sculling-A25-w0.7"),
                 "plain-arm": ("plain-sculling-A20",)}
#: The folders of which only the listed runs are held out (the plain arm's other variants are another study's).
LISTED_ONLY = ("plain-arm",)
#: The measures of a prediction that carry a model-form band.
BANDED = ("force_relative", "impulse_power_relative", "impulse_recovery_relative", "thrust_worst_relative",
          "thrust_peak_relative", "thrust_30deg_relative")


def band_of_predictions(nominal: dict, refits: list[dict]) -> dict:
    """Return per model and :data:`BANDED` measure the range [low, high] over the nominal and the refits' predictions."""
    out = {}
    for name, entry in nominal["models"].items():
        values = [entry["errors"]] + [p["models"][name]["errors"] for p in refits if name in p["models"]]
        out[name] = {k: [float(min(v[k] for v in values)), float(max(v[k] for v in values))]
                     for k in BANDED if k in entry["errors"]}
    return out


def predict_run(ds, table, refit_tables: dict, cfd_band: dict | None = None) -> dict:
    """Return the :func:`prediction` of one run under ``table``, with the model-form band over ``refit_tables``
    (``{label: table}``) and the CFD's band at the run's level (``cfd_band``, carried as given)."""
    nominal = prediction(validate_sculling(ds, table))
    refits = [prediction(validate_sculling(ds, t)) for t in refit_tables.values()]
    return {**nominal, "level": ds.attrs.get("resolution"), "cfd_band": cfd_band,
            "model_form_band": band_of_predictions(nominal, refits), "band_refits": list(refit_tables)}


def other_arm_table(identification, table):
    """Return another arm's table carrying the protocol's models with the bundled arm's memories and C_a.

    identification : the :class:`~dragfit.identify.Identification` of the other arm's impulsive cases
    (its law (1) and coupling); table : the bundled arm's table carrying its models, whose C_a,N per
    segment gives the other arm its added mass on its own segments (no oscillation of that arm was
    run) and whose alpha, kappa the other arm takes (the geometry transfer, docs/force-model-protocol.md
    section 5). The band refits' alpha, kappa are carried over the same way.
    """
    own = identification.table
    segments = own.segments.copy()
    C_a = np.asarray(table.segments["C_a_N"], dtype=float)
    segments["added_mass_N"] = C_a * potential_added_mass(segments["d"], segments["l"], DENSITY)
    segments["C_a_N"] = C_a
    own = dataclasses.replace(own, segments=segments)
    models = table_models(table)
    memories = {k: MEMORIES[k](own.lambda_N, law.alpha, law.kappa) for k in MEMORIES
                if (law := next((m.law(k) for m in models.values() if m.law(k) is not None), None)) is not None}
    mass, _ = table_added_mass(own)
    carried = [m for m in protocol_models(own, memories, mass) if m.name != "law1"]
    laws = table.laws or {}
    return with_models(own, carried, best=laws.get("best"), band=laws.get("band"), choice=laws.get("choice"))


def held_out_study(runs: dict, table, *, other_arm=None, cfd_bands=None) -> dict:
    """Return the protocol's held-out study (JSON-ready): every run of :data:`PROTOCOL_RUNS`, predicted or not run yet.

    runs : ``{"group/folder": forces dataset}`` of the runs that exist (``cfd_data/`` names): every one of
        the protocol's folders is predicted (of :data:`LISTED_ONLY`, the listed runs only);
    table : the bundled arm's table carrying its models and band refits (``laws.band``);
    other_arm : the other arm's table (:func:`other_arm_table`) for the plain-arm runs, or None;
    cfd_bands : ``{level: band}`` (:func:`dragfit.validate.cfd_band.sculling_band` per level), optional.
    Returns ``runs`` (one entry per protocol run: ``status`` "predicted" or "not run yet"), ``towed``
    (the towed series, :func:`dragfit.validate.towed.towed_study`, with each model's speed error and
    band), ``goals`` and ``models`` (the names, in the protocol's order).
    """
    bands = cfd_bands or {}
    refits = {"bundled": band_tables(table), "other": band_tables(other_arm) if other_arm is not None else {}}
    entries, towed = [], []
    for group, names in PROTOCOL_RUNS.items():
        extra = [] if group in LISTED_ONLY else sorted(f.split("/", 1)[1] for f in runs
                                                      if f.split("/", 1)[0] == group and f.split("/", 1)[1] not in names)
        for name in (*names, *extra):
            folder = f"{group}/{name}"
            ds = runs.get(folder)
            if ds is None or (group == "plain-arm" and other_arm is None):
                entries.append({"folder": folder, "status": "not run yet" if ds is None else
                                "no impulsive run of that arm"})
                continue
            arm = other_arm if group == "plain-arm" else table
            entry = predict_run(ds, arm, refits["other" if group == "plain-arm" else "bundled"],
                                bands.get(str(ds.attrs.get("resolution"))))
            entries.append({"folder": folder, "status": "predicted", **entry})
            if tow_record(ds) is not None:
                towed.append(ds)
    series = towed_series(towed, table, refits["bundled"], GOALS["speed_relative"]) if towed else []
    return {"protocol": "docs/force-model-protocol.md", "runs": entries, "towed": series, "goals": GOALS,
            "models": [m for m in table_models(table)]}


def _pct(value) -> str:
    return "n/a" if value is None else f"{100 * value:.0f} %"


def _banded(entry: dict, name: str, key: str, signed: bool = False) -> str:
    value = entry["models"][name]["errors"][key]
    low, high = entry["model_form_band"][name][key]
    text = f"{100 * value:+.0f} %" if signed else f"{100 * value:.0f} %"
    if high - low < 0.005:
        return text
    return text + (f" [{100 * low:+.0f}, {100 * high:+.0f}]" if signed else f" [{100 * low:.0f}–{100 * high:.0f}]")


def markdown(study: dict) -> list[str]:
    """Return the held-out study as Markdown lines: a summary over the runs, then one table per run."""
    models = [m for m in study["models"] if any(m in e.get("models", {}) for e in study["runs"])]
    lines = ["", "Every model on every held-out run of docs/force-model-protocol.md section 5, over the cycles "
             "after the first; errors relative to the CFD's (an impulse's and the mean force's: the vector "
             "difference over the CFD's magnitude). In brackets, the model-form band: the range over the refits of "
             "the memories on each training run alone and on each other level of the sculling series. Goals: the "
             f"mean force within {_pct(GOALS['force_relative'])}, both impulses within "
             f"{_pct(GOALS['impulse_relative'])}, the towed self-propulsion speed within {_pct(GOALS['speed_relative'])}.",
             ""]
    predicted = [e for e in study["runs"] if e["status"] == "predicted"]
    rows = [[MODEL_NAMES.get(m, m), *(" / ".join(_pct(e["models"][m]["errors"][k]) for k in
                                                  ("force_relative", "impulse_power_relative",
                                                   "impulse_recovery_relative")) if m in e["models"] else "n/a"
                                      for e in predicted)] for m in models]
    if predicted:
        lines += ["Mean force / power impulse / recovery impulse errors:", ""]
        lines += pipe_table(["model", *(e["folder"] for e in predicted)], rows)
    missing = [e["folder"] for e in study["runs"] if e["status"] != "predicted"]
    if missing:
        lines += ["", "Not run yet (or not predictable here): " + ", ".join(f"`{m}`" for m in missing) + "."]
    for e in predicted:
        lines += ["", f"**{e['folder']}** ({e['case']}, level {e['level']}; the CFD's own band at this level: "
                  f"{describe(e['cfd_band'])}).", ""]
        towed = "towed_axial_relative" in next(iter(e["models"].values()))["errors"]
        head = ["model", "mean force", "power impulse", "recovery impulse",
                *(["axial force at the tow's ψ"] if towed else ["T(ψ) worst, 0–90°", "T peak", "T at 30°"]),
                "median NRMSE F_N", "goals met"]
        rows = []
        for m in models:
            if m not in e["models"]:
                continue
            entry = e["models"][m]
            met = "all" if entry["goals_met"]["all"] else ", ".join(k for k, v in entry["goals_met"].items()
                                                                    if v and k != "all") or "none"
            thrust = ([f"{100 * entry['errors']['towed_axial_relative']:+.0f} %"] if towed else
                      [_banded(e, m, "thrust_worst_relative"), _banded(e, m, "thrust_peak_relative", True) +
                       f" at {entry['thrust']['peak_offset_deg']['model']:g}° (CFD "
                       f"{entry['thrust']['peak_offset_deg']['cfd']:g}°)", _banded(e, m, "thrust_30deg_relative", True)])
            rows.append([MODEL_NAMES.get(m, m), _banded(e, m, "force_relative"), _banded(e, m, "impulse_power_relative"),
                         _banded(e, m, "impulse_recovery_relative"), *thrust, f"{entry['median_nrmse_F_N']:.3f}", met])
        lines += pipe_table(head, rows)
    for s in study["towed"]:
        lines += ["", f"**Towed series** (A = {s['amplitude_deg']:g}°, ψ = {s['offset_deg']:g}°, level "
                  f"{s['resolution']}, U = {', '.join(f'{u:g}' for u in s['speeds_m_s'])} m/s): the self-propulsion "
                  f"speed V_CFD = {_speed(s['cfd']['crossing'])} m/s.", ""]
        rows = [[MODEL_NAMES.get(m, m), _speed(v["on_cfd_kinematics"]), _pct_signed(v["error"]),
                 "n/a" if v["band"] is None else f"[{v['band'][0]:.4f}, {v['band'][1]:.4f}]",
                 "yes" if v["met"] else "no"] for m, v in s["speed"].items()]
        lines += pipe_table(["model", "V on the CFD's kinematics [m/s]", "over V_CFD", "model-form band [m/s]",
                             "within the goal"], rows)
    return lines


def _speed(value) -> str:
    if isinstance(value, dict):
        value = value.get("speed_m_s")
    return "none in range" if value is None else f"{value:.4f}"


def _pct_signed(value) -> str:
    return "n/a" if value is None else f"{100 * value:+.1f} %"
