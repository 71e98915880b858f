"""Validation of the drag model (1) with an identified table against CFD forces (issue 7).

``compare`` (per case and segment metrics, whole-arm force and moment), ``loo`` (leave one case
out), ``sculling`` (law (1) with and without added mass on a sculling case: stroke impulses,
cycle-mean force, thrust over the offset), ``metrics`` (pure metric functions), ``report``
(figures and Markdown).
"""

from __future__ import annotations

from dragfit.coefficients import strip_theory_table
from dragfit.errors import InputError
from dragfit.geometry import geometry_from_attrs
from dragfit.identify import DEFAULT_WINDOW, motion_kind
from dragfit.validate.cfd_band import band_of
from dragfit.validate.compare import compare_case, predicted_forces, whole_arm
from dragfit.validate.loo import leave_one_out
from dragfit.validate.sculling import validate_sculling
from dragfit.validate.tangential import tangential_loo
from dragfit.validate.towed import tow_record, towed_study
from dragfit.validate.two_arm import far_plane_result, is_far, isolated_reference, pair_result, pair_series, rig_of


def validate(datasets, table, *, transient_window: float | None = None, leave_out: bool = True,
             table_name: str | None = None, exponents=None, cfd_band=None) -> dict:
    """Return every metric of ``table`` against the CFD cases ``datasets`` (JSON-ready dict).

    datasets : list of xarray.Dataset
        Forces datasets (docs/data-model.md section 3).
    table : CoefficientTable
        The coefficients under test.
    transient_window : float, optional
        Samples before this flow time are left out. [s] Default: the table's
        ``method.transient_window_s``, else the identification's default.
    leave_out : bool
        Also run the leave-one-case-out study (needs two or more cases): the headline, out of sample.
    exponents : dict, optional
        A ``dragfit.exponent/1`` document: the sculling cases also compare that law (``law_n``).
    cfd_band : dict, optional
        The sculling CFD's band (:func:`dragfit.validate.cfd_band.sculling_band`): carried to every
        sculling case of the band's level (``resolution``), the level whose series measured it.

    Impulsive cases go to ``cases`` (and the leave-one-out study), sculling cases of an isolated
    arm to ``sculling`` (:func:`~dragfit.validate.sculling.validate_sculling`), towed cases
    (``dragfit cfd setup --tow``) to ``towed`` (:func:`~dragfit.validate.towed.towed_study`: each
    model's cycle-mean force vector and axial force against the CFD's, T(U) and the
    self-propulsion speed per series), two-arm rig cases
    (``dragfit cfd setup --arms 2``) to ``two_arm``: each pair's axial force beside twice the
    isolated arm's of the same motion, if given (the same arm and level preferred, a far-plane rig
    case first), and law (1)'s, the curve over psi per amplitude and level, and the far-plane
    cases (a rig whose plane is 10 D or more away: an isolated arm) beside the isolated cases
    (:mod:`dragfit.validate.two_arm`); an oscillation is refused.

    Every ``cases[]`` entry is in sample (``"in_sample": true``: the table may have been fitted to
    it) and carries ``skill_vs_strip``; every ``leave_one_out[]`` entry carries ``nrmse_held_out``,
    ``r2_held_out`` and the held-out ``skill_vs_strip``; ``tangential_held_out`` the held-out F_T
    skill of the candidate tangential laws (:mod:`dragfit.validate.tangential`).
    """
    datasets = list(datasets)
    if transient_window is None:
        transient_window = float(table.method.get("transient_window_s", DEFAULT_WINDOW))
    kinds = [motion_kind(ds) for ds in datasets]
    for ds, kind in zip(datasets, kinds):
        if kind not in ("impulsive", "sculling"):
            raise InputError(f"case {ds.attrs.get('case')}: a {kind} motion; dragfit validate takes impulsive and "
                             "sculling cases (dragfit identify fits an oscillation's added mass)")
    impulsive = [ds for ds, kind in zip(datasets, kinds) if kind == "impulsive"]
    strip = strip_theory_table(geometry_from_attrs(datasets[0].attrs)[1]) if datasets else None
    baseline = None if strip is None else (strip.lambda_N, strip.lambda_T)
    cases = [{**compare_case(ds, table.lambda_N, table.lambda_T, transient_window, baseline), "in_sample": True}
             for ds in impulsive]
    towed = [ds for ds in datasets if tow_record(ds) is not None]
    scull = [(ds, validate_sculling(ds, table, exponents, band_of(ds, cfd_band)))
             for ds, kind in zip(datasets, kinds) if kind == "sculling" and tow_record(ds) is None]
    isolated = [(ds, res) for ds, res in scull if is_far(ds)]
    pairs = [pair_result(ds, res, *isolated_reference(ds, res, isolated)) for ds, res in scull
             if rig_of(ds) is not None and not is_far(ds)]
    plain = [(ds, res) for ds, res in isolated if rig_of(ds) is None]
    far = [far_plane_result(ds, res, isolated_reference(ds, res, plain)[0]) for ds, res in isolated
           if rig_of(ds) is not None]
    held_out = leave_out and len(impulsive) > 1
    return {"table": table_name or table.name, "transient_window_s": transient_window,
            "baseline": "strip-theory table (no CFD): skill = 1 - MSE_table / MSE_strip",
            "cases": cases,
            "leave_one_out": leave_one_out(impulsive, cases, transient_window, baseline) if leave_out else [],
            "tangential_held_out": tangential_loo(impulsive, transient_window, strip) if held_out else [],
            "sculling": [res for ds, res in scull if rig_of(ds) is None],
            **({"two_arm": {"pairs": pairs, "series": pair_series(pairs, cfd_band), "far_plane": far}} if pairs or far else {}),
            **({"towed": towed_study(towed, table)} if towed else {})}


__all__ = ["validate", "compare_case", "predicted_forces", "whole_arm", "leave_one_out", "validate_sculling"]
