"""Law (1) against the sculling CFD like for like: each arm variant with its own lambda_N (issue 24).

How far law (1) is from the sculling CFD depends on which CFD it is held against: a suckered or a
plain arm, meshed with prism layers on its surface or without. Here each variant is identified
from its own impulsive run (law (1), docs/model.md section 3) and law (1) with those lambda_N is
compared with the same variant's sculling run, so that the ratio CFD / law (1) measures the law
and not a difference of geometry or mesh. Between the variants:

- the suckers' share: the plain layered arm's ratio over the suckered layered arm's;
- the layers' share: the plain arm's ratio without layers over its ratio with them, and the
  ratio of the two meshes' CFD forces themselves (law (1) barely moves: the lambda_N of the two
  impulsive runs differ less than their sculling forces do).

Each quantity is taken over the cycles after the first (:func:`~dragfit.validate.sculling.validate_sculling`):
the thrust at psi = 30 deg, the cycle-mean force's magnitude and the impulses of the power and of
the recovery stroke (magnitudes of the vector impulses). [N, N s]
"""

from __future__ import annotations

import numpy as np

from dragfit.errors import InputError
from dragfit.identify import identify
from dragfit.identify.kinematics import motion_kind
from dragfit.markdown import pipe_table
from dragfit.validate.sculling import validate_sculling

#: The quantities compared, by name: each a scalar of a sculling validation entry and a model.
QUANTITIES = ("thrust_30deg_N", "force_magnitude_N", "power_impulse_N_s", "recovery_impulse_N_s")


def variant(manifest: dict) -> dict:
    """Return ``{"suckers": bool, "layers": bool, "label": str}`` of a case manifest (dragfit-case.json).

    suckers : the arm's geometry has sucker pairs (``n_sucker_pairs`` > 0);
    layers : the mesh has prism layers on the arm (``layers.n`` > 0; a manifest without a layers
        block is a layer-less mesh).
    """
    try:
        pairs = int(manifest["geometry"]["parameters"]["n_sucker_pairs"])
    except (KeyError, TypeError, ValueError):
        raise InputError(f"case {manifest.get('case')}: manifest: geometry.parameters.n_sucker_pairs missing; "
                         "expected the arm geometry dragfit cfd setup writes") from None
    layers = bool((manifest.get("layers") or {}).get("n", 0))
    label = f"{'suckered' if pairs else 'plain'} arm, {'layered' if layers else 'no layers'}"
    return {"suckers": pairs > 0, "layers": layers, "label": label}


def quantities(entry: dict, model: str) -> dict:
    """Return :data:`QUANTITIES` of one model (``cfd``, ``law1``, ...) of a sculling validation entry. [N, N s]"""
    mean = entry["cycle_mean_force_cfd_N"] if model == "cfd" else entry["cycle_mean_force_model_N"][model]
    impulse = entry["impulse_per_stroke_N_s"]
    return {"thrust_30deg_N": float(entry["thrust_at_30deg_N"][model]),
            "force_magnitude_N": float(np.hypot(*mean)),
            "power_impulse_N_s": float(np.hypot(*impulse["power"][model])),
            "recovery_impulse_N_s": float(np.hypot(*impulse["recovery"][model]))}


def compare(label: str, impulsive, sculling) -> dict:
    """Return law (1) with the arm's own lambda_N against its sculling CFD (JSON-ready).

    label : the variant's name (:func:`variant`);
    impulsive : forces datasets of the variant's impulsive rotations (identified with
        :func:`dragfit.identify.identify`, the bundled procedure);
    sculling : forces datasets of the same variant's sculling runs.
    Returns ``{"variant", "impulsive_cases", "lambda_N_kg_m", "sculling": [{"case", "amplitude_deg",
    "cfd": {...}, "law1": {...}, "cfd_over_law1": {...}}]}``, the quantities of :data:`QUANTITIES`.
    """
    if not impulsive or any(motion_kind(ds) != "impulsive" for ds in impulsive):
        raise InputError(f"{label}: expected one or more impulsive cases for the arm's own lambda_N")
    table = identify(list(impulsive)).table
    rows = []
    for ds in sculling:
        entry = validate_sculling(ds, table)
        cfd, law = quantities(entry, "cfd"), quantities(entry, "law1")
        rows.append({"case": entry["case"], "amplitude_deg": entry["motion"]["amplitude_deg"],
                     "cycles_compared": entry["cycles_compared"], "cfd": cfd, "law1": law,
                     "cfd_over_law1": {k: cfd[k] / law[k] for k in QUANTITIES}})
    return {"variant": label, "impulsive_cases": [str(ds.attrs.get("case")) for ds in impulsive],
            "lambda_N_kg_m": table.lambda_N.tolist(), "sculling": rows}


def shares(comparisons: list[dict]) -> list[dict]:
    """Return what the suckers and the layers each move, between variants sculled at the same amplitude.

    comparisons : :func:`compare` results whose ``variant`` labels are :func:`variant`'s. Returns
    one entry per pair found (suckered/plain both layered; plain layered/no layers) and amplitude:
    ``{"share", "amplitude_deg", "of", "to", "ratio_change", "cfd_change", "law1_change"}``, each
    change the second variant's value over the first's per quantity [-].
    """
    by = {(c["variant"], row["amplitude_deg"]): row for c in comparisons for row in c["sculling"]}
    pairs = (("suckers", "suckered arm, layered", "plain arm, layered"),
             ("layers", "plain arm, layered", "plain arm, no layers"))
    out = []
    for share, first, second in pairs:
        for (label, amplitude), a in sorted(by.items()):
            b = by.get((second, amplitude))
            if label != first or b is None:
                continue
            out.append({"share": share, "amplitude_deg": amplitude, "of": first, "to": second,
                        "ratio_change": {k: b["cfd_over_law1"][k] / a["cfd_over_law1"][k] for k in QUANTITIES},
                        "cfd_change": {k: b["cfd"][k] / a["cfd"][k] for k in QUANTITIES},
                        "law1_change": {k: b["law1"][k] / a["law1"][k] for k in QUANTITIES}})
    return out


def markdown(comparisons: list[dict], moved: list[dict]) -> list[str]:
    """Return the report's table of the variants' CFD / law (1) ratios and what suckers and layers move."""
    rows = [[c["variant"], row["case"], f"{row['amplitude_deg']:g}", ", ".join(c["impulsive_cases"]),
             f"{row['cfd']['thrust_30deg_N'] * 1e3:.3f}", f"{row['law1']['thrust_30deg_N'] * 1e3:.3f}",
             *(f"{row['cfd_over_law1'][k]:.3f}" for k in QUANTITIES)]
            for c in comparisons for row in c["sculling"]]
    lines = pipe_table(["arm", "sculling case", "A [deg]", "own λ_N from", "CFD thrust ψ = 30° [mN]",
                        "law (1) [mN]", "CFD / law (1): thrust", "|mean force|", "power impulse",
                        "recovery impulse"], rows)
    if moved:
        lines += ["", *pipe_table(["share", "A [deg]", "from → to", "CFD / law (1) thrust changes ×",
                                   "CFD thrust ×", "CFD |mean force| ×", "law (1) thrust ×"],
                                  [[m["share"], f"{m['amplitude_deg']:g}", f"{m['of']} → {m['to']}",
                                    f"{m['ratio_change']['thrust_30deg_N']:.3f}", f"{m['cfd_change']['thrust_30deg_N']:.3f}",
                                    f"{m['cfd_change']['force_magnitude_N']:.3f}",
                                    f"{m['law1_change']['thrust_30deg_N']:.3f}"] for m in moved])]
    return lines


def study(cases) -> dict:
    """Return every variant's comparison and what the suckers and the layers move (JSON-ready).

    cases : iterable of ``(dataset, manifest)``: forces datasets with their case manifests, any mix
        of variants (:func:`variant`). A variant is compared where it has both an impulsive run of
        the straight arm (its own lambda_N) and a sculling run; other cases are left out.
    Returns ``{"comparisons": [...], "shares": [...]}`` (:func:`compare`, :func:`shares`).
    """
    grouped: dict[str, dict[str, list]] = {}
    for ds, manifest in cases:
        kind = motion_kind(ds)
        if kind == "sculling" or (kind == "impulsive" and ds.attrs.get("configuration") == "straight"):
            grouped.setdefault(variant(manifest)["label"], {"impulsive": [], "sculling": []})[kind].append(ds)
    comparisons = [compare(label, g["impulsive"], g["sculling"]) for label, g in sorted(grouped.items())
                   if g["impulsive"] and g["sculling"]]
    return {"comparisons": comparisons, "shares": shares(comparisons)}
