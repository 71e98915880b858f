"""Identification of lambda_N, lambda_T per segment from rotation cases (docs/model.md section 3, Section IV).

The paper's method, step by step: per case and segment, lambda_N(theta) after the transient window,
averaged over the angles (Fig. 6); normalised by c_i and averaged over all cases (Fig. 7);
lambda_T from the bent arms after subtracting the straight arm's coupling (Fig. 8), normalised and
averaged; segments without tangential data get lambda~_N / r, r measured on the fully bent arm.
Every coefficient carries an uncertainty budget (:mod:`dragfit.identify.uncertainty`) and its
interval. The joint least-squares fit (:mod:`dragfit.identify.lsq`) is run beside it as a
cross-check, and a coefficient where the two disagree beyond the combined interval is reported. Cases with a prescribed motion (sculling,
oscillation) do not enter law (1)'s per-angle estimates; they give the added mass
(:mod:`dragfit.laws.added_mass`), which the table then carries as ``added_mass_N``, ``C_a_N``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import xarray as xr

from dragfit.coefficients import CoefficientTable, make_table
from dragfit.coefficients.strip import PAPER_RATIO
from dragfit.errors import FitError, InputError
from dragfit.geometry import geometry_from_attrs
from dragfit.laws.added_mass import MorisonFit, morison_fit
from dragfit.identify.budget import combine, plain_block, replica_cases, uncertainty_budget
from dragfit.identify.kinematics import case_kinematics
from dragfit.identify.lsq import LeastSquaresResult, joint_least_squares
from dragfit.identify.normal import after_window, case_mean, lambda_N_per_angle
from dragfit.identify.plausibility import coupling_fallback, tangential_notes, warn_all
from dragfit.identify.tangential import (DEFAULT_RATIO_ESTIMATOR, PAPER_SEGMENTS, RATIO_ESTIMATORS,
                                         case_tangential_segments, coupling_per_angle, is_straight,
                                         lambda_T_per_angle)
from dragfit.identify.uncertainty import BOOTSTRAP, check_segment_count

#: Relative slack on an interval before a difference counts as a disagreement (rounding only:
#: noise-free data give zero-width intervals). [-]
AGREEMENT_TOLERANCE = 1e-9

#: Default transient window after the impulsive start (docs/coefficients.md's example). [s]
DEFAULT_WINDOW = 0.2


@dataclasses.dataclass(frozen=True)
class CaseResult:
    """One case's per-angle and averaged coefficients (n segments).

    kinematics : xarray.Dataset
        :func:`case_kinematics` of the whole case (F_N, F_T over all times). [N, m/s]
    lambda_N : (time, segment) xarray.DataArray
        Per-angle normal coefficient after the window. [kg/m]
    lambda_N_mean, lambda_N_std, lambda_N_norm : (n,) float
        Mean and spread over angles, and mean / c. [kg/m]
    tangential_segments : (k,) int
        Segments whose lambda_T is measured (the paper's list, an explicit one, or the threshold rule).
    lambda_T : (time, k) xarray.DataArray or None
        Per-angle tangential coefficient after the coupling subtraction. [kg/m]
    lambda_T_mean, lambda_T_norm : (k,) float
        Mean over angles and mean / c, on ``tangential_segments``. [kg/m]
    kappa_norm : (time, segment) xarray.DataArray or None
        F_T / (c v_N^2) of a straight case per angle. [kg/m]
    """

    case: str
    configuration: str
    omega: float
    kinematics: xr.Dataset
    lambda_N: xr.DataArray
    lambda_N_mean: np.ndarray
    lambda_N_std: np.ndarray
    lambda_N_norm: np.ndarray
    tangential_segments: np.ndarray
    lambda_T: xr.DataArray | None = None
    lambda_T_mean: np.ndarray | None = None
    lambda_T_norm: np.ndarray | None = None
    kappa_norm: xr.DataArray | None = None


@dataclasses.dataclass(frozen=True)
class Identification:
    """The identified table and everything behind it.

    table : CoefficientTable
        The result (paper method), with the method, cross-check and disagreements in ``method``.
    cases : list of CaseResult
    lambda_N_norm, lambda_T_norm : (n,) float
        Averaged normalised coefficients (lambda_T_norm extrapolated where ``source`` says). [kg/m]
    kappa_norm : (n,) float
        Straight-arm coupling subtracted from the bent arms' tangential forces (0: none). [kg/m]
    ratio : float
        r = lambda~_N / lambda~_T used for the extrapolation (the default estimator). [-]
    ratio_source : str
    ratio_estimates : dict
        r under both estimators, ``{"ratio_of_means", "mean_of_ratios"}`` (empty without data). [-]
    lsq : LeastSquaresResult
    disagreements : list of dict
        ``{"segment", "coefficient", "per_angle", "least_squares", "ci", "relative_difference"}``.
    uncertainty : dict
        The budget, as ``table.method["uncertainty"]``.
    added_mass : MorisonFit or None
        The Morison fit over the cases with a prescribed motion, where any were given.
    """

    table: CoefficientTable
    cases: list
    lambda_N_norm: np.ndarray
    lambda_T_norm: np.ndarray
    kappa_norm: np.ndarray
    ratio: float
    ratio_source: str
    lsq: LeastSquaresResult
    disagreements: list
    ratio_estimates: dict = dataclasses.field(default_factory=dict)
    uncertainty: dict = dataclasses.field(default_factory=dict)
    added_mass: MorisonFit | None = None

    def summary(self) -> dict:
        """Return a JSON-ready summary: per-segment table rows, r, and the disagreements."""
        return {"segments": self.table.to_dict()["segments"], "tangential_ratio": self.ratio,
                "tangential_ratio_source": self.ratio_source, "tangential_ratio_estimates": self.ratio_estimates,
                "tangential_ratio_ci": self.table.method.get("tangential_ratio_ci"),
                "disagreements": self.disagreements,
                "least_squares": self.table.method["least_squares"]}


def _same_arm(kins: list[xr.Dataset], params_list) -> None:
    first = params_list[0]
    for kin, params in zip(kins[1:], params_list[1:]):
        for name in ("D", "length_ratio", "tip_ratio", "n_segments"):
            a, b = getattr(first, name), getattr(params, name)
            if abs(a - b) > 1e-12 * max(abs(a), 1.0):
                raise InputError(f"case {kin.attrs['case']}: arm parameter {name} = {b} differs from case "
                                 f"{kins[0].attrs['case']}'s {a}; expected cases of one arm (identify one arm at a time)")


#: How far the densities of the cases of one table may part [-]: 998 and 1000 kg/m^3 are one water;
#: air (1.2) and water are not, and lambda, proportional to rho, would average the two fluids'.
SAME_FLUID_RTOL = 0.01


def _same_fluid(datasets, names) -> None:
    """Raise InputError if the cases' recorded densities (``density_kg_m3``) are of different fluids."""
    known = [(name, float(ds.attrs["density_kg_m3"])) for ds, name in zip(datasets, names)
             if ds.attrs.get("density_kg_m3") is not None]
    if known:
        low, high = min(known, key=lambda item: item[1]), max(known, key=lambda item: item[1])
        if high[1] > low[1] * (1 + SAME_FLUID_RTOL):
            raise InputError(f"case {high[0]}: density {high[1]:g} kg/m^3, case {low[0]}: {low[1]:g} kg/m^3; "
                             "expected cases in one fluid (lambda is proportional to its density: identify each "
                             "fluid apart)")


def _check_options(window, threshold, n_boot, confidence, estimator=DEFAULT_RATIO_ESTIMATOR):
    if not (np.isfinite(window) and window >= 0):
        raise InputError(f"transient window: expected a time >= 0 s, got {window}")
    if threshold is not None and not 0 <= threshold < 1:
        raise InputError(f"tangential threshold: expected |v_T|/|v| in [0, 1), got {threshold}")
    if int(n_boot) != n_boot or n_boot < 10:
        raise InputError(f"n_boot: expected a whole number of bootstrap replicas >= 10, got {n_boot}")
    if not 0 < confidence < 1:
        raise InputError(f"confidence: expected a level in (0, 1), got {confidence}")
    if estimator not in RATIO_ESTIMATORS:
        raise InputError(f"ratio estimator: expected one of {', '.join(RATIO_ESTIMATORS)}, got {estimator!r}")


def _case_result(kin: xr.Dataset, window: float, segments, threshold) -> CaseResult:
    lam_N = lambda_N_per_angle(kin, window)
    mean, std = case_mean(lam_N, kin, "N")
    return CaseResult(case=kin.attrs["case"], configuration=kin.attrs["configuration"], omega=kin.attrs["omega_rad_s"],
                      kinematics=kin, lambda_N=lam_N, lambda_N_mean=mean, lambda_N_std=std,
                      lambda_N_norm=mean / kin["c"].values,
                      tangential_segments=case_tangential_segments(kin, segments, threshold),
                      kappa_norm=coupling_per_angle(kin, window) if is_straight(kin) else None)


def _with_tangential(result: CaseResult, kappa_norm, window) -> CaseResult:
    lam_T = lambda_T_per_angle(result.kinematics, kappa_norm, window, result.tangential_segments)
    if lam_T is None:
        return result
    # a single case may give a non-positive lambda_T where the coupling dominates its tangential
    # force (the convex arm's segment 8); only the average over cases must be positive
    mean, _ = case_mean(lam_T, result.kinematics, "T", positive=False)
    c = result.kinematics["c"].sel(segment=lam_T["segment"]).values
    return dataclasses.replace(result, lambda_T=lam_T, lambda_T_mean=mean, lambda_T_norm=mean / c)


def _per_case_T(results, n: int) -> np.ndarray:
    """Return (cases, n) float: each case's lambda~_T on its tangential segments, NaN elsewhere. [kg/m]"""
    out = np.full((len(results), n), np.nan)
    for k, r in enumerate(results):
        if r.lambda_T is not None:
            out[k, r.tangential_segments - 1] = r.lambda_T_norm
    return out


def _pooled_std(arrays, n: int) -> np.ndarray:
    """Return the std per segment of all normalised per-angle samples pooled over cases. [kg/m]"""
    out = np.full(n, np.nan)
    for seg in range(1, n + 1):
        values = [a.sel(segment=seg).values for a in arrays if seg in a["segment"].values]
        if values:
            out[seg - 1] = float(np.std(np.concatenate(values)))
    return out


def _check_positive(lam_T_norm, cfd, bent) -> None:
    for seg in cfd:
        if not lam_T_norm[seg - 1] > 0:
            cases = ", ".join(r.case for r in bent if seg in r.tangential_segments)
            raise FitError(f"segment {seg}, cases {cases}: mean lambda~_T = {lam_T_norm[seg - 1]:.4g} kg/m is not "
                           "positive; the tangential force does not oppose the motion as law (1) requires "
                           "(choose other tangential segments)")


def _disagreements(table_N, table_T, ci_N, ci_T, cfd_segments, lsq: LeastSquaresResult, c) -> list[dict]:
    """Return the coefficients whose least-squares value lies outside the paper estimate's combined interval."""
    out = []
    for kind, values, ls, ci, segments in (
            ("lambda_N_norm", table_N, lsq.lambda_N_norm, ci_N, range(1, len(table_N) + 1)),
            ("lambda_T_norm", table_T, lsq.lambda_T_norm, ci_T, cfd_segments)):
        for seg in segments:
            i = int(seg) - 1
            lo, hi = ci[i] / c[i]
            slack = AGREEMENT_TOLERANCE * abs(values[i])
            if not lo - slack <= ls[i] <= hi + slack:
                out.append({"segment": int(seg), "coefficient": kind, "per_angle": float(values[i]),
                            "least_squares": float(ls[i]), "ci": [float(lo), float(hi)],
                            "relative_difference": float(values[i] / ls[i] - 1.0)})
    return out


def _tangential_record(segments, threshold) -> dict:
    """Return the method's record of how the tangential segments were chosen."""
    return {"tangential_selection": ("threshold" if threshold is not None else "paper")
                                    + (" with explicit lists" if segments else ""),
            "tangential_threshold": None if threshold is None else float(threshold),
            "tangential_threshold_meaning": "a segment has tangential data where |v_T| / |v| exceeds it",
            "paper_tangential_segments": {k: list(v) for k, v in PAPER_SEGMENTS.items()}}


def _uncertainty_record(budget: dict, blocks: dict, discretisation, n_boot: int, confidence: float) -> dict:
    """Return ``method.uncertainty``: how the intervals were made, and the components per segment and for r."""
    return {
        "confidence": confidence,
        "combination": "interval = value -+ z u, z the normal quantile, u the quadrature sum of the assessed "
                       "standard uncertainties (kg/m) listed per segment; null: not assessed (or, for ratio, "
                       "not applicable: r enters the extrapolated lambda_T only)",
        "bootstrap": {"method": BOOTSTRAP, "n_boot": int(n_boot), "block_samples": blocks},
        "discretisation": ("not assessed (no convergence series given)" if discretisation is None else
                           f"{discretisation['source']}: level {discretisation['level']} against "
                           f"{sorted(set(discretisation['reference']))}"),
        "shipped_level": None if discretisation is None else plain_block(discretisation),
        "ratio": budget["ratio"],
        "segments": budget["segments"],
    }


def _least_squares_record(lsq: LeastSquaresResult, c) -> dict:
    """Return ``method.least_squares``: the cross-check's coefficients [kg/m] and sampling intervals."""
    return {"lambda_N": (lsq.lambda_N_norm * c).tolist(), "lambda_T": (lsq.lambda_T_norm * c).tolist(),
            "lambda_N_ci": (lsq.lambda_N_norm_ci * c[:, None]).tolist(),
            "lambda_T_ci": (lsq.lambda_T_norm_ci * c[:, None]).tolist(),
            "tangential_ratio": lsq.ratio, "tangential_ratio_ci": lsq.ratio_ci.tolist(),
            "confidence": lsq.confidence, "n_boot": int(lsq.n_boot),
            "bootstrap": "circular blocks of each case's automatic length (as the uncertainty budget), "
                         "percentile intervals; sampling only"}


def identify(datasets, *, transient_window: float = DEFAULT_WINDOW, tangential_segments: dict | None = None,
             tangential_threshold: float | None = None, ratio_estimator: str = DEFAULT_RATIO_ESTIMATOR,
             discretisation: dict | None = None, n_boot: int = 200, confidence: float = 0.95, seed=0,
             name: str | None = None, inputs: list | None = None) -> Identification:
    """Return lambda_N, lambda_T per segment identified from rotation cases (docs/model.md section 3).

    datasets : list of xarray.Dataset
        Forces datasets (docs/data-model.md section 3) of one arm: any mix of straight and bent
        configurations and angular speeds.
    transient_window : float
        Samples at t < window are the impulsive-start transient and left out. [s] Default 0.2.
    tangential_segments : dict, optional
        Segments (1-based) with tangential data, keyed by case name or configuration; default the
        paper's (concave 6-10, convex 8-10, :data:`~dragfit.identify.tangential.PAPER_SEGMENTS`).
    tangential_threshold : float, optional
        Instead of the paper's lists, for cases not in ``tangential_segments``: a segment has
        tangential data where |v_T| / |v| exceeds this. [-]
    ratio_estimator : str
        ``"ratio_of_means"`` (default) or ``"mean_of_ratios"``: the r used for the extrapolation;
        both are recorded in ``method.tangential_ratio_estimates``.
    discretisation : dict, optional
        Relative mesh errors of the level the cases were run at
        (:func:`~dragfit.identify.uncertainty.discretisation_errors`); None: not assessed.
    n_boot, confidence, seed : bootstrap replicas, interval level [-] and RNG seed.
    name : str, optional
        Table name; default ``dragfit-identified-D<D in mm>mm``.
    inputs : list of dict, optional
        Provenance ``{"path", "sha256", "case"}`` of the files the datasets came from.

    Raises :class:`~dragfit.errors.FitError` naming segment and case where a coefficient cannot
    be formed (no samples after the window, a zero velocity, a force that does not oppose the
    motion, an ill-conditioned least-squares system).
    """
    datasets = list(datasets)
    if not datasets:
        raise InputError("identify: no forces dataset given; expected one or more cases")
    _check_options(transient_window, tangential_threshold, n_boot, confidence, ratio_estimator)
    datasets, kins, params, added = _law1_cases(datasets, transient_window, n_boot, confidence, seed)
    n = params.n_segments
    check_segment_count(discretisation, n)
    tangential_segments, fallback = coupling_fallback(kins, tangential_segments, tangential_threshold)
    results = [_case_result(kin, transient_window, tangential_segments, tangential_threshold) for kin in kins]
    tangential = _tangential_data(results, n, transient_window)
    results = tangential.results
    lam_N_cases = np.array([r.lambda_N_norm for r in results])
    lam_T_cases = _per_case_T(results, n)
    point = combine(lam_N_cases, lam_T_cases, tangential.ratio_rows, tangential.ratio_segments,
                    tangential.extrapolated, ratio_estimator, PAPER_RATIO)
    _check_positive(point.lambda_T_norm, tangential.cfd, tangential.bent)
    ratio = float(point.ratio)
    ratio_source = _ratio_source(tangential, ratio_estimator, fallback)
    notes = ([fallback] if fallback else []) + tangential_notes(tangential, ratio, tangential.ratio_segments.size > 0)

    rng = np.random.default_rng(seed)
    rep_N, rep_T, blocks = replica_cases(results, tangential.kappa_norm, n, int(n_boot), rng)
    reps = combine(rep_N, rep_T, tangential.ratio_rows, tangential.ratio_segments, tangential.extrapolated,
                   ratio_estimator, PAPER_RATIO)
    c = kins[0]["c"].values
    budget = uncertainty_budget(point, reps, lam_N_cases, lam_T_cases, c, tangential.cfd, tangential.extrapolated,
                                discretisation, confidence)

    cut = [after_window(r.kinematics, transient_window) for r in results]
    lsq = joint_least_squares(cut, [r.tangential_segments for r in results], tangential.ratio_segments, ratio,
                              n_boot=int(n_boot), confidence=confidence, seed=seed,
                              block=[blocks[r.case] for r in results], estimator=ratio_estimator)
    disagreements = _disagreements(point.lambda_N_norm, point.lambda_T_norm, budget["lambda_N_ci"],
                                   budget["lambda_T_ci"], tangential.cfd, lsq, c)

    std_N = c * _pooled_std([r.lambda_N / r.kinematics["c"] for r in results], n)
    std_T = c * _pooled_std([r.lambda_T / r.kinematics["c"].sel(segment=r.lambda_T["segment"])
                             for r in tangential.bent], n)
    std_T[tangential.extrapolated - 1] = np.nan
    source = np.where(np.isin(np.arange(1, n + 1), tangential.cfd), "cfd", "extrapolated")
    uncertainty = _uncertainty_record(budget, blocks, discretisation, n_boot, confidence)
    method = {
        "name": "paper-section-IV",
        "transient_window_s": float(transient_window),
        **_tangential_record(tangential_segments, tangential_threshold),
        "tangential_ratio": ratio,
        "tangential_ratio_estimator": ratio_estimator if tangential.ratio_segments.size else "paper",
        "tangential_ratio_estimates": point.ratio_estimates,
        "tangential_ratio_ci": budget["ratio"]["ci"],
        "tangential_ratio_source": ratio_source,
        "coupling_subtracted": tangential.coupling_subtracted,
        "coupling_kappa_norm_kg_m": tangential.kappa_norm.tolist(),
        "lambda_N_definition": "-sgn(v_N) F_N / v_N^2 per angle after the window, mean over angles, "
                               "normalised by c and averaged over cases",
        "cases": [{"case": r.case, "configuration": r.configuration, "omega_rad_s": r.omega,
                   "frame": ds.attrs.get("frame"), "samples_used": int(r.lambda_N.sizes["time"]),
                   "tangential_segments": r.tangential_segments.tolist()} for r, ds in zip(results, datasets)],
        "uncertainty": uncertainty,
        "least_squares": _least_squares_record(lsq, c),
        "disagreements": disagreements,
        **({"warnings": notes} if notes else {}),
    }
    if added is not None:
        method["added_mass"] = added.summary()
    table = make_table(name or f"dragfit-identified-D{params.D * 1000:g}mm", params, point.lambda_N_norm * c,
                       point.lambda_T_norm * c, lambda_N_std=std_N, lambda_T_std=std_T, lambda_T_source=source,
                       lambda_N_ci=budget["lambda_N_ci"], lambda_T_ci=budget["lambda_T_ci"], method=method,
                       provenance={"inputs": list(inputs or [])},
                       added_mass_N=None if added is None else added.added_mass_N,
                       C_a_N=None if added is None else added.C_a_N)
    warn_all(notes)
    return Identification(table=table, cases=results, lambda_N_norm=point.lambda_N_norm,
                          lambda_T_norm=point.lambda_T_norm, kappa_norm=tangential.kappa_norm, ratio=ratio,
                          ratio_source=ratio_source, lsq=lsq, disagreements=disagreements,
                          ratio_estimates=point.ratio_estimates, uncertainty=uncertainty, added_mass=added)


def _law1_cases(datasets, window: float, n_boot: int, confidence: float, seed):
    """Return ``(datasets, kinematics, params, added mass)``: the impulsive cases, which give law (1) per
    angle, and the Morison fit of the prescribed-motion cases among them (None without one)."""
    kins = [case_kinematics(ds) for ds in datasets]
    names = [k.attrs["case"] for k in kins]
    if len(set(names)) != len(names):
        raise InputError(f"identify: case names {names} repeat; expected each case once")
    params_list = [geometry_from_attrs(ds.attrs, k.attrs["source"])[1] for ds, k in zip(datasets, kins)]
    _same_arm(kins, params_list)
    _same_fluid(datasets, names)
    moving = [k.attrs["motion_kind"] != "impulsive" for k in kins]
    if all(moving):
        raise InputError(f"identify: cases {', '.join(names)} all have a prescribed motion; law (1)'s per-angle "
                         "identification needs impulsive (constant-rate) cases (identify_added_mass fits "
                         "lambda_N and the added mass of these alone)")
    added = (morison_fit([k for k, m in zip(kins, moving) if m], window=window, n_boot=int(n_boot),
                         confidence=confidence, seed=seed) if any(moving) else None)
    keep = [k for k, m in enumerate(moving) if not m]
    return [datasets[k] for k in keep], [kins[k] for k in keep], params_list[keep[0]], added


@dataclasses.dataclass(frozen=True)
class _Tangential:
    """Where the cases give lambda_T (Section IV-B): the coupling subtracted, the segments measured and extrapolated.

    results : the case results, the bent ones with lambda_T (coupling kappa subtracted)
    kappa_norm : (n,) float  the straight cases' normalised coupling (zeros without one) [kg/m]
    bent : the results with lambda_T; cfd : segments (1-based) with tangential data in any case
    ratio_rows, ratio_segments : the fully bent arm's rows and segments that give r
    extrapolated : segments whose lambda_T is lambda_N / r
    """

    results: list
    kappa_norm: np.ndarray
    coupling_subtracted: bool
    bent: list
    cfd: np.ndarray
    full: list
    ratio_segments: np.ndarray
    ratio_rows: list
    extrapolated: np.ndarray


def _tangential_data(results, n: int, window: float) -> _Tangential:
    """Return the tangential side of the identification: kappa from the straight cases, lambda_T on the bent."""
    straight = [r for r in results if r.kappa_norm is not None]
    kappa_norm = (np.mean([r.kappa_norm.mean("time").values for r in straight], axis=0) if straight
                  else np.zeros(n))
    results = [r if r.kappa_norm is not None else _with_tangential(r, kappa_norm, window) for r in results]
    bent = [r for r in results if r.lambda_T is not None]
    cfd = np.unique(np.concatenate([r.tangential_segments for r in bent])) if bent else np.zeros(0, int)
    full = [r for r in bent if r.configuration == "concave"] or bent
    ratio_segments = np.unique(np.concatenate([r.tangential_segments for r in full])) if full else np.zeros(0, int)
    ratio_rows = [k for k, r in enumerate(results) if any(r is f for f in full)]
    return _Tangential(results, kappa_norm, bool(straight), bent, cfd, full, ratio_segments, ratio_rows,
                       np.setdiff1d(np.arange(1, n + 1), cfd))


def _ratio_source(tangential: _Tangential, estimator: str, fallback: str | None = None) -> str:
    """Return where r comes from, in words: the estimator over the fully bent arm's segments, or the paper."""
    if not tangential.ratio_segments.size:
        why = "no straight-arm case to subtract the coupling from" if fallback else \
            "no bent-arm case with tangential data given"
        return f"paper's {PAPER_RATIO:g} (Section IV-B): {why}"
    how = "sum of lambda~_N / sum of lambda~_T" if estimator == "ratio_of_means" else "mean of lambda~_N / lambda~_T"
    return (f"data: {how} over segments {tangential.ratio_segments.tolist()} of "
            f"{', '.join(r.case for r in tangential.full)}")


def identify_added_mass(datasets, *, transient_window: float = DEFAULT_WINDOW, n_boot: int = 200,
                        confidence: float = 0.95, seed=0) -> MorisonFit:
    """Return the Morison fit (lambda_N [kg/m], m_a,N [kg], C_a,N [-] per segment) of forces datasets.

    datasets : list of xarray.Dataset
        Cases of one arm whose rate changes (oscillation, sculling; impulsive cases may join but
        carry no acceleration). Samples at t < ``transient_window`` [s] are left out.
    """
    datasets = list(datasets)
    if not datasets:
        raise InputError("identify: no forces dataset given; expected one or more cases")
    _check_options(transient_window, None, n_boot, confidence)
    kins = [case_kinematics(ds) for ds in datasets]
    _same_arm(kins, [geometry_from_attrs(ds.attrs, k.attrs["source"])[1] for ds, k in zip(datasets, kins)])
    return morison_fit(kins, window=transient_window, n_boot=int(n_boot), confidence=confidence, seed=seed)

