"""Normal drag coefficients per segment and angle (Section IV-A, Fig. 6) and their normalisation (Fig. 7).

lambda_N,i(theta) = -sgn(v_N,i) F_N,i(theta) / v_N,i^2. For a force that opposes the motion, as
law (1) says it does, this is the paper's |F_N,i| / v_N,i^2; keeping the sign makes a force that
pushes the segment forward show up as a negative coefficient instead of being hidden by |.|.
Samples before the end of the impulsive-start transient (t < window) are left out.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from dragfit.errors import FitError
from dragfit.laws.base import after_window  # noqa: F401  (the identification's window, defined with the laws)

#: |v| below this fraction of |omega| L counts as zero velocity. [-]
ZERO_VELOCITY = 1e-9


def _check_velocity(kin: xr.Dataset, name: str, segments) -> None:
    v = np.abs(kin[name].sel(segment=segments).values)
    tiny = ZERO_VELOCITY * abs(kin.attrs["omega_rad_s"]) * kin.attrs["L_m"]
    for segment, value in zip(np.atleast_1d(segments), np.atleast_1d(v)):
        if value <= tiny:
            raise FitError(f"segment {int(segment)}, case {kin.attrs['case']}: {name} = {value:.3g} m/s is zero; "
                           f"lambda = F / {name}^2 cannot be formed")


def lambda_N_per_angle(kin: xr.Dataset, window: float) -> xr.DataArray:
    """Return lambda_N : (time, segment) float, per sample after the window. [kg/m]

    kin : xarray.Dataset
        A case from :func:`~dragfit.identify.kinematics.case_kinematics`.
    window : float
        Transient window: samples at t < window are dropped. [s]
    """
    _check_velocity(kin, "v_N", kin["segment"].values)
    part = after_window(kin, window)
    v_N = part["v_N"]
    lam = (-np.sign(v_N) * part["F_N"] / v_N ** 2).transpose("time", "segment")
    lam.attrs = {"units": "kg/m", "long_name": "normal drag coefficient per angle"}
    return lam.assign_coords(theta=part["theta"])


def case_mean(per_angle: xr.DataArray, kin: xr.Dataset, kind: str,
              positive: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(mean, std)`` over angles of a per-angle coefficient, per segment. [kg/m]

    Raises FitError naming segment and case where the mean is not positive (law (1) fails there),
    unless ``positive`` is False (the caller checks an average over cases instead).
    """
    mean = per_angle.mean("time").values
    std = per_angle.std("time").values
    for segment, value in zip(per_angle["segment"].values, mean if positive else ()):
        if not value > 0:
            raise FitError(f"segment {int(segment)}, case {kin.attrs['case']}: mean lambda_{kind} = {value:.4g} kg/m "
                           "is not positive; the force does not oppose the motion as law (1) requires")
    return mean, std
