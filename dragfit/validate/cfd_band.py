"""The sculling CFD's own error band, carried beside every model-to-CFD comparison (issue 24).

A sculling series (``dragfit cfd convergence`` on cases that differ only in level; its JSON,
``dragfit.convergence/1`` with ``"series": "sculling"``, such as the bundled
``cfd_data/convergence/sculling.json``) gives for the shipped level of each quantity the error
bound against the Richardson value (or the finest level) and the GCI of the finest level. The
band carried here is the larger of the two: the interval the CFD value at the shipped level is
trusted to, as a fraction of it (an angle in degrees). A comparison "law (1) = X of the CFD" then
reads X with the interval X / (1 + b) .. X / (1 - b) that the CFD's band alone allows.

The band is measured on one stroke (the series' amplitude and rate) and carried to the other
sculling runs of the same level and arm as an assumption, which the report states.
"""

from __future__ import annotations

import math

from dragfit.cfd.openfoam_case import resolution_mesh, resolution_name
from dragfit.errors import InputError
from dragfit.inputs import read_json_object

#: The quantities whose band is carried: relative ones, then angles (degrees).
RELATIVE = ("thrust_30deg_N", "force_magnitude_N", "power_impulse_N_s", "recovery_impulse_N_s")
ANGLES = ("force_direction_deg",)


def sculling_band(analysis: dict, source: str) -> dict:
    """Return ``{"level", "source", "amplitude_deg", <quantity>: band}`` from a sculling series' JSON.

    analysis : the document ``dragfit cfd convergence`` writes for a sculling series;
    source : where it was read from (a path, for the report).
    Each band is max(shipped error bound, GCI of the finest level): relative [-] for
    :data:`RELATIVE`, degrees for :data:`ANGLES`.
    """
    if analysis.get("series") != "sculling":
        raise InputError(f"{source}: series {analysis.get('series')!r}; expected the analysis of a sculling series "
                         "(dragfit cfd convergence on sculling cases)")
    try:
        shipped, totals = analysis["shipped"], analysis["totals"]
        if not isinstance(shipped.get("level"), str):
            raise InputError(f"{source}: field 'shipped.level': {shipped.get('level')!r}; expected a level's name "
                             "such as 'k-1'")
        band = {"level": shipped["level"], "source": source}
        for key in RELATIVE:
            band[key] = max(_bound(shipped, key, "error_bound", source), _bound(totals, key, "gci_fine", source))
        for key in ANGLES:
            reference = _number(totals[key]["reference"], f"totals.{key}.reference", source)
            gci_deg = _bound(totals, key, "gci_fine", source) * abs(reference)
            band[key] = max(_bound(shipped, key, "error_bound", source), gci_deg)
        # every level's own error bound (the goal block of the analysis): the band of a coarser level
        goal = analysis.get("goal", {})
        band["levels"] = {level: {key: float(goal[key]["levels"][level]["error_bound"]) for key in RELATIVE
                                  if level in goal.get(key, {}).get("levels", {})}
                          for level in goal.get("thrust_30deg_N", {}).get("levels", {})}
    except (KeyError, TypeError, AttributeError, ValueError) as exc:
        raise InputError(f"{source}: {exc} missing; expected the shipped and totals blocks of "
                         "a dragfit.convergence/1 sculling analysis") from None
    if not all(math.isfinite(band[key]) and band[key] >= 0 for key in (*RELATIVE, *ANGLES)):
        raise InputError(f"{source}: a band is negative or not finite; expected bounds >= 0")
    return {**band, "force_vector": force_vector_band(band)}


def force_vector_band(band: dict) -> float:
    """Return the band of the cycle-mean force vector, relative [-]: its magnitude's and its direction's
    (in radians, a small turn of a vector being that fraction of it) added in quadrature."""
    return math.hypot(band["force_magnitude_N"], math.radians(band["force_direction_deg"]))


def level_bands(analysis: dict, source: str) -> dict:
    """Return ``{resolution: band}`` for every level of a sculling series: the shipped level's
    :func:`sculling_band`, and each other level's error bounds of the analysis' ``goal`` block.

    The keys are the resolutions a forces dataset records (``k-2``, ``smoke`` for k = -3), so a
    run finds the band of its own mesh level.
    """
    shipped = sculling_band(analysis, source)
    out = {_name(shipped["level"]): shipped}
    try:
        levels = {level for key in (*RELATIVE, *ANGLES) for level in analysis["goal"][key]["levels"]}
        for level in sorted(levels - {shipped["level"]}):
            band = {"level": level, "source": source}
            for key in (*RELATIVE, *ANGLES):
                band[key] = float(analysis["goal"][key]["levels"][level]["error_bound"])
            out[_name(level)] = {**band, "force_vector": force_vector_band(band)}
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"{source}: {exc} missing or not a number; expected the goal block of a "
                         "dragfit.convergence/1 sculling analysis") from None
    return out


def _name(level: str) -> str:
    """Return the resolution name a dataset records for the level ``k-2`` of a series (``smoke`` for k-3)."""
    return resolution_name(resolution_mesh(level))


def _number(value, field: str, source: str) -> float:
    """Return ``value`` if it is a finite JSON number (not text, not a flag); InputError naming the field."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"{source}: field {field!r}: {value!r}; expected a finite number")
    return float(value)


def _bound(block: dict, key: str, name: str, source: str) -> float:
    """Return ``block[key][name]``, an error bound: a finite number >= 0 ("0.05", true or -0.1 once passed)."""
    value = _number(block[key][name], f"{'shipped' if name == 'error_bound' else 'totals'}.{key}.{name}", source)
    if value < 0:
        raise InputError(f"{source}: field '{'shipped' if name == 'error_bound' else 'totals'}.{key}.{name}': "
                         f"{value:g}; expected a bound >= 0")
    return value


def ratio_interval(ratio: float, band: float) -> list[float] | None:
    """Return [ratio / (1 + band), ratio / (1 - band)]: a model-over-CFD ratio under the CFD's relative band.

    None where the band reaches 100 % (the CFD value could be 0: no bound on the ratio).
    """
    if band >= 1.0:
        return None
    return [ratio / (1.0 + band), ratio / (1.0 - band)]


def describe(band: dict | None) -> str:
    """Return a band in words for a report: ``thrust ±3.6 %, ... (level k-1, from <source>)``; None: not measured."""
    if band is None:
        return "not measured"
    parts = [f"{name} ±{100 * band[key]:.1f} %" for key, name in
             (("force_vector", "mean force vector"), ("thrust_30deg_N", "thrust at 30°"),
              ("power_impulse_N_s", "power impulse"), ("recovery_impulse_N_s", "recovery impulse"),
              ("force_magnitude_N", "|mean force|")) if key in band]
    return ", ".join(parts) + f", direction ±{band['force_direction_deg']:.1f}° (level {band['level']}, {band['source']})"


def level_band(band: dict | None, level, quantity: str = "thrust_30deg_N") -> float | None:
    """Return the relative error bound of ``quantity`` at mesh level ``level`` from a series' band, or None.

    The level's own bound against the series' reference (its ``levels`` block), measured on the
    series' stroke and arm and carried to other runs of that level as an assumption. ``level`` is
    a series' name (``k-3``) or the resolution a dataset records for it (``smoke``).
    """
    if band is None:
        return None
    levels = {_level_name(name): bounds for name, bounds in band.get("levels", {}).items()}
    return levels.get(_level_name(str(level)), {}).get(quantity)


def _level_name(level: str) -> str:
    """Return :func:`_name` of a level, or the text itself where it names no level of the ladder."""
    try:
        return _name(level)
    except InputError:
        return level


def band_of(ds, band: dict | None) -> dict | None:
    """Return ``band`` for a forces dataset of the band's level (its ``resolution`` attribute), else None.

    The band was measured on one series; it is carried to the other sculling runs of that level
    (an assumption the reports state), not to a coarser or finer mesh.
    """
    if band is None or str(ds.attrs.get("resolution")) != band["level"]:
        return None
    return band


def read_sculling_band(path, source: str | None = None) -> dict:
    """Return :func:`sculling_band` of the sculling series' analysis file ``path`` (``source`` names it, default the path)."""
    return sculling_band(read_json_object(path, "a sculling series' analysis (dragfit cfd convergence)"),
                         str(path) if source is None else source)
