"""Tangential drag coefficients from the bent arms (Section IV-B, Fig. 8) and the ratio r.

Only segments whose centre velocity has a tangential part that matters carry tangential data. By
default these are the segments the paper names (Section IV-B): 6-10 of the fully bent (concave)
arm and 8-10 of the partially bent (convex) arm (:data:`PAPER_SEGMENTS`); explicit lists per case or
configuration replace them, and the threshold rule |v_T,i| / |v_i| > ``threshold`` stays as an
option (no single threshold gives both of the paper's lists with the bundled bends: the concave one
needs 0.35-0.42, the convex one below 0.17). There,

    lambda_T,i(theta) = -sgn(v_T,i) [F_T,i(theta) - kappa_i v_N,i^2] / v_T,i^2

where kappa_i v_N,i^2 is the tangential force that the straight arm's rotation produces at the same
segment. The straight arm moves only normally (v_T = 0), so its tangential force is a function of
the normal velocity alone: kappa_i = <F_T,i / v_N,i^2> over its angles (Section IV-A). "Rotated
onto the bent segment's frame" is read as: that force is attached to the segment, along the
segment's own tangent, so on the bent arm it acts along the bent tangent t_i (not along the
straight arm's fixed direction, whose projection on t_i would leak the much larger normal force
into the tangential one), with the bent segment's own normal velocity: kappa_i v_N,i(bent)^2.
kappa is normalised by c_i like the drag coefficients, so it carries between arms of slightly
different proportions. Without a straight case nothing can be subtracted: by default such bent
cases then give no tangential data (:mod:`dragfit.identify.plausibility`), and named segments are
used uncorrected with a warning.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from dragfit.errors import FitError
from dragfit.identify.normal import _check_velocity, after_window

#: The threshold rule's usual value: tangential data where |v_T| / |v| exceeds 0.3 (v_T^2 >= 9 % of |v|^2). [-]
DEFAULT_THRESHOLD = 0.3

#: The segments with tangential data that the paper names per bent configuration (Section IV-B).
PAPER_SEGMENTS = {"concave": (6, 7, 8, 9, 10), "convex": (8, 9, 10)}

#: The two readings of the paper's r ("dividing the average lambda~_N values with the lambda~_T"):
#: the mean of per-segment ratios, and the ratio of the means over the same segments.
RATIO_ESTIMATORS = ("ratio_of_means", "mean_of_ratios")

#: The default estimator of r. The tip segments have the smallest lambda~_T (a few per cent of
#: lambda~_N), where a small error of F_T makes a large ratio; the mean of ratios weights each
#: segment by 1 / lambda~_T, so the least certain segments dominate it. The ratio of the means
#: weights the segments by lambda~_T: it is the r that reproduces the summed tangential drag of
#: the segments it was measured on.
DEFAULT_RATIO_ESTIMATOR = "ratio_of_means"


def tangential_segments(kin: xr.Dataset, threshold: float) -> np.ndarray:
    """Return the segment indices (1-based) where |v_T| / |v| > ``threshold`` [-]."""
    ratio = np.abs(kin["v_T"].values) / kin["speed"].values
    return kin["segment"].values[ratio > threshold]


def case_tangential_segments(kin: xr.Dataset, segments=None, threshold: float | None = None) -> np.ndarray:
    """Return the segments (1-based, sorted) of one case whose lambda_T is measured.

    segments : dict, optional
        Lists keyed by case name or configuration (a case name wins); a case found there uses its list.
    threshold : float, optional
        For a case not in ``segments``: the threshold rule |v_T| / |v| > threshold [-] when given,
        else the paper's list of its configuration (:data:`PAPER_SEGMENTS`; none for other arms).
    A straight arm has none (it measures the coupling instead).
    """
    if is_straight(kin):
        return np.zeros(0, int)
    segments = segments or {}
    for key in (kin.attrs["case"], kin.attrs["configuration"]):
        if key in segments:
            chosen = np.unique(np.asarray(segments[key], dtype=int))
            n = kin.sizes["segment"]
            bad = chosen[(chosen < 1) | (chosen > n)]
            if bad.size:
                raise FitError(f"case {kin.attrs['case']}: tangential segments {bad.tolist()} are not segments "
                               f"of the arm; expected numbers in 1..{n}")
            return chosen
    if threshold is not None:
        return tangential_segments(kin, threshold)
    return np.asarray(PAPER_SEGMENTS.get(kin.attrs["configuration"], ()), dtype=int)


def is_straight(kin: xr.Dataset) -> bool:
    """Return True for an unbent arm (every v_T = 0): the case that measures the coupling kappa."""
    return kin.attrs["bend_angle_rad"] == 0.0


def coupling_per_angle(kin: xr.Dataset, window: float) -> xr.DataArray:
    """Return kappa / c : (time, segment) float, F_T / (c v_N^2) of a straight case per angle. [kg/m]"""
    _check_velocity(kin, "v_N", kin["segment"].values)
    part = after_window(kin, window)
    out = (part["F_T"] / (part["c"] * part["v_N"] ** 2)).transpose("time", "segment")
    out.attrs = {"units": "kg/m", "long_name": "normalised tangential force per normal velocity squared"}
    return out.assign_coords(theta=part["theta"])


def lambda_T_per_angle(kin: xr.Dataset, kappa_norm, window: float, segments) -> xr.DataArray | None:
    """Return lambda_T : (time, segment) float over ``segments``, or None where there are none. [kg/m]

    kappa_norm : (n,) float
        Normalised coupling kappa_i / c_i from the straight case(s); zeros subtract nothing. [kg/m]
    segments : (k,) int
        The case's segments with tangential data (:func:`case_tangential_segments`).
    """
    segments = np.asarray(segments, dtype=int)
    if segments.size == 0:
        return None
    _check_velocity(kin, "v_T", segments)
    part = after_window(kin, window).sel(segment=segments)
    kappa = xr.DataArray(np.asarray(kappa_norm, dtype=float), dims="segment",
                         coords={"segment": kin["segment"].values}).sel(segment=segments)
    corrected = part["F_T"] - kappa * part["c"] * part["v_N"] ** 2
    lam = (-np.sign(part["v_T"]) * corrected / part["v_T"] ** 2).transpose("time", "segment")
    lam.attrs = {"units": "kg/m", "long_name": "tangential drag coefficient per angle"}
    return lam.assign_coords(theta=part["theta"])


def tangential_ratio(lambda_N_norm, lambda_T_norm_fully_bent, segments,
                     estimator: str = DEFAULT_RATIO_ESTIMATOR):
    """Return r = lambda~_N / lambda~_T over ``segments`` (Section IV-B; the paper: 3.2). [-]

    lambda_N_norm : (..., n) float
        The normalised normal coefficients averaged over all cases (leading axes: replicas). [kg/m]
    lambda_T_norm_fully_bent : (..., n) float
        The fully bent arm's normalised tangential coefficients (only ``segments`` are read). [kg/m]
    segments : (k,) int
        1-based indices of the segments with tangential data.
    estimator : str
        ``"ratio_of_means"`` (sum lambda~_N / sum lambda~_T) or ``"mean_of_ratios"``
        (mean of lambda~_N,i / lambda~_T,i); see :data:`DEFAULT_RATIO_ESTIMATOR` for the choice.
    Returns a float, or an array of the leading shape.
    """
    segments = np.asarray(segments, dtype=int)
    if segments.size == 0:
        raise FitError("tangential ratio r: no segment of the fully bent arm has tangential data")
    idx = segments - 1
    N = np.asarray(lambda_N_norm, dtype=float)[..., idx]
    T = np.asarray(lambda_T_norm_fully_bent, dtype=float)[..., idx]
    if estimator == "ratio_of_means":
        r = N.sum(axis=-1) / T.sum(axis=-1)
    elif estimator == "mean_of_ratios":
        r = np.mean(N / T, axis=-1)
    else:
        raise ValueError(f"estimator: expected one of {RATIO_ESTIMATORS}, got {estimator!r}")
    return float(r) if np.ndim(r) == 0 else r
