"""Tangential drag coefficients from the bent arms (Section IV-B, Fig. 8) and the ratio r.

Only segments whose centre velocity has a tangential part that matters carry tangential data:
|v_T,i| / |v_i| > ``threshold`` (a stated fraction, never a segment list). There,

    lambda_T,i(theta) = -sgn(v_T,i) [F_T,i(theta) - kappa_i v_N,i^2] / v_T,i^2

where kappa_i v_N,i^2 is the tangential force that the straight arm's rotation produces at the same
segment. The straight arm moves only normally (v_T = 0), so its tangential force is a function of
the normal velocity alone: kappa_i = <F_T,i / v_N,i^2> over its angles (Section IV-A). "Rotated
onto the bent segment's frame" is read as: that force is attached to the segment, along the
segment's own tangent, so on the bent arm it acts along the bent tangent t_i (not along the
straight arm's fixed direction, whose projection on t_i would leak the much larger normal force
into the tangential one), with the bent segment's own normal velocity: kappa_i v_N,i(bent)^2.
kappa is normalised by c_i like the drag coefficients, so it carries between arms of slightly
different proportions. Without a straight case nothing is subtracted, and the method says so.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from dragfit.errors import FitError
from dragfit.identify.normal import _check_velocity, after_window

#: Default: a segment has tangential data where |v_T| / |v| exceeds 0.3 (v_T^2 >= 9 % of |v|^2). [-]
DEFAULT_THRESHOLD = 0.3


def tangential_segments(kin: xr.Dataset, threshold: float) -> np.ndarray:
    """Return the segment indices (1-based) where |v_T| / |v| > ``threshold`` [-]."""
    ratio = np.abs(kin["v_T"].values) / kin["speed"].values
    return kin["segment"].values[ratio > threshold]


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


def lambda_T_per_angle(kin: xr.Dataset, kappa_norm, window: float, threshold: float) -> xr.DataArray | None:
    """Return lambda_T : (time, segment) float over the segments with tangential data, or None. [kg/m]

    kappa_norm : (n,) float
        Normalised coupling kappa_i / c_i from the straight case(s); zeros subtract nothing. [kg/m]
    """
    segments = tangential_segments(kin, threshold)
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


def tangential_ratio(lambda_N_norm, lambda_T_norm_fully_bent, segments) -> float:
    """Return r = mean over ``segments`` of lambda~_N,i / lambda~_T,i (Section IV-B; the paper: 3.2). [-]

    lambda_N_norm : (n,) float
        The normalised normal coefficients averaged over all cases. [kg/m]
    lambda_T_norm_fully_bent : (n,) float
        The fully bent arm's normalised tangential coefficients (only ``segments`` are read). [kg/m]
    segments : (k,) int
        1-based indices of the segments with tangential data.
    """
    segments = np.asarray(segments, dtype=int)
    if segments.size == 0:
        raise FitError("tangential ratio r: no segment of the fully bent arm has tangential data")
    idx = segments - 1
    return float(np.mean(np.asarray(lambda_N_norm)[idx] / np.asarray(lambda_T_norm_fully_bent)[idx]))
