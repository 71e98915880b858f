"""The second, independent estimator: a joint least-squares fit of law (1) with bootstrap intervals.

All samples of all cases (after the transient window) enter one linear least-squares problem per
segment, in normalised coefficients shared by every case (lambda_case,i = c_case,i lambda~_i):

    -F_N = lambda~_N (c sgn(v_N) v_N^2)                       over every case
     F_T = lambda~_T (-c sgn(v_T) v_T^2) + kappa~ (c v_N^2)   over the straight cases and the bent
                                                              cases where the segment has tangential data

so the straight arm's coupling kappa~ is fitted together with lambda~_T instead of being
subtracted first (without a straight case the kappa term is dropped, as the per-angle method then
subtracts nothing, :mod:`dragfit.identify.plausibility`). Where the per-angle method averages ratios with equal weight per sample,
least squares weights each sample by v^4: the two agree on data that follow the law and part
ways where the data do not, which is what the comparison is for.

Confidence intervals: a circular block bootstrap of the time samples within each case (blocks keep
the serial correlation of CFD time series; resampling within cases keeps every case in every
replica), percentile intervals.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import xarray as xr

from dragfit.errors import FitError
from dragfit.stats import ILL_CONDITIONED, block_bootstrap_weights
from dragfit.identify.tangential import is_straight, tangential_ratio



@dataclasses.dataclass(frozen=True)
class LeastSquaresResult:
    """Joint least-squares coefficients with bootstrap intervals, base to tip (n segments).

    lambda_N_norm, lambda_T_norm, kappa_norm : (n,) float
        Normalised coefficients lambda / c [kg/m]; lambda_T_norm is lambda_N_norm / ratio where a
        segment has no tangential data, kappa_norm is 0 where not fitted.
    lambda_N_norm_ci, lambda_T_norm_ci : (n, 2) float
        Percentile bootstrap intervals at ``confidence``. [kg/m]
    ratio, ratio_ci : float, (2,) float
        r = mean lambda~_N / lambda~_T over the fully bent arm's tangential segments. [-]
    tangential_segments : (k,) int
        Segments whose lambda_T was fitted (1-based).
    rms_N, rms_T : (n,) float
        Residual RMS of the normal and tangential fits (rms_T over the samples used). [N]
    replicas : dict of (n_boot, n) float
        The bootstrap replicas of lambda_N_norm, lambda_T_norm (the raw result).
    """

    lambda_N_norm: np.ndarray
    lambda_T_norm: np.ndarray
    kappa_norm: np.ndarray
    lambda_N_norm_ci: np.ndarray
    lambda_T_norm_ci: np.ndarray
    ratio: float
    ratio_ci: np.ndarray
    tangential_segments: np.ndarray
    rms_N: np.ndarray
    rms_T: np.ndarray
    confidence: float
    n_boot: int
    replicas: dict


def _stack(cases: list[xr.Dataset], tangential: list[np.ndarray]):
    """Return the sample matrices (N, n) of all cases: regressors, targets and the tangential mask."""
    rows = {k: [] for k in ("xN", "yN", "a", "b", "yT", "mT")}
    for kin, segs in zip(cases, tangential):
        m = kin.sizes["time"]
        c, v_N, v_T = (kin[k].values for k in ("c", "v_N", "v_T"))
        ones = np.ones((m, 1))
        rows["xN"].append(ones * (c * np.sign(v_N) * v_N ** 2))
        rows["yN"].append(-kin["F_N"].values)
        rows["a"].append(ones * (-c * np.sign(v_T) * v_T ** 2))
        rows["b"].append(ones * (c * v_N ** 2))
        rows["yT"].append(kin["F_T"].values)
        mask = np.ones(c.size, bool) if is_straight(kin) else np.isin(kin["segment"].values, segs)
        rows["mT"].append(np.broadcast_to(mask, (m, c.size)).astype(float))
    return {k: np.concatenate(v, axis=0) for k, v in rows.items()}


def joint_least_squares(cases: list[xr.Dataset], tangential: list[np.ndarray], fully_bent: np.ndarray,
                        fallback_ratio: float, *, n_boot: int = 200, confidence: float = 0.95,
                        seed=0, block=None, estimator: str = "ratio_of_means") -> LeastSquaresResult:
    """Return the joint least-squares fit of law (1) over every sample of every case.

    cases : list of xarray.Dataset
        Cases from :func:`case_kinematics`, already cut to t >= the transient window.
    tangential : list of (k,) int
        Each case's segments with tangential data (empty for the straight arm).
    fully_bent : (k,) int
        Segments over which r is averaged (the fully bent arm's tangential segments); empty:
        r = ``fallback_ratio``.
    n_boot, confidence, seed, block : bootstrap replicas, interval level [-], RNG seed, block length(s).
    estimator : str
        How r is formed (:func:`dragfit.identify.tangential.tangential_ratio`).
    """
    S = _stack(cases, tangential)
    n = S["xN"].shape[1]
    rng = np.random.default_rng(seed)
    W = np.vstack([np.ones((1, S["xN"].shape[0])),
                   block_bootstrap_weights([k.sizes["time"] for k in cases], n_boot, rng, block)])
    names = [k.attrs["case"] for k in cases]
    # normal: one unknown per segment, closed form for all replicas at once
    sxx = W @ (S["xN"] ** 2)
    if np.any(sxx[0] <= 0):
        i = int(np.argmax(sxx[0] <= 0))
        raise FitError(f"segment {i + 1}, cases {', '.join(names)}: no normal velocity in any sample")
    lam_N = (W @ (S["xN"] * S["yN"])) / sxx
    rms_N = np.sqrt(np.mean((S["yN"] - lam_N[0] * S["xN"]) ** 2, axis=0))
    # tangential: lambda~_T and kappa~ per segment with tangential data
    fitted = np.unique(np.concatenate([np.asarray(t, dtype=int) for t in tangential] or [np.zeros(0, int)]))
    with_kappa = any(is_straight(k) for k in cases)
    lam_T = np.full((W.shape[0], n), np.nan)
    kappa = np.zeros(n)
    rms_T = np.zeros(n)
    for seg in fitted:
        i = seg - 1
        m, a, b, y = S["mT"][:, i], S["a"][:, i], S["b"][:, i], S["yT"][:, i]
        saa, say = W @ (m * a * a), W @ (m * a * y)
        if with_kappa:
            sab, sbb, sby = W @ (m * a * b), W @ (m * b * b), W @ (m * b * y)
            if 1.0 - sab[0] ** 2 / (saa[0] * sbb[0]) < ILL_CONDITIONED:
                raise FitError(f"segment {seg}, cases {', '.join(names)}: the tangential fit is ill-conditioned "
                               "(tangential and normal velocities in a fixed ratio in every sample)")
            det = saa * sbb - sab ** 2
            lam_T[:, i] = (sbb * say - sab * sby) / det
            kappa[i] = (saa[0] * sby[0] - sab[0] * say[0]) / det[0]
        else:
            lam_T[:, i] = say / saa
        used = m > 0
        rms_T[i] = np.sqrt(np.mean((y - lam_T[0, i] * a - kappa[i] * b)[used] ** 2))
    fully_bent = np.asarray(fully_bent, dtype=int)
    if fully_bent.size:
        ratio = tangential_ratio(lam_N, lam_T, fully_bent, estimator)
    else:
        ratio = np.full(W.shape[0], float(fallback_ratio))
    missing = np.setdiff1d(np.arange(1, n + 1), fitted) - 1
    lam_T[:, missing] = lam_N[:, missing] / ratio[:, None]
    alpha = (1.0 - confidence) / 2.0
    q = [alpha, 1.0 - alpha]
    return LeastSquaresResult(
        lambda_N_norm=lam_N[0], lambda_T_norm=lam_T[0], kappa_norm=kappa,
        lambda_N_norm_ci=np.quantile(lam_N[1:], q, axis=0).T, lambda_T_norm_ci=np.quantile(lam_T[1:], q, axis=0).T,
        ratio=float(ratio[0]), ratio_ci=np.quantile(ratio[1:], q), tangential_segments=fitted,
        rms_N=rms_N, rms_T=rms_T, confidence=confidence, n_boot=n_boot,
        replicas={"lambda_N_norm": lam_N[1:], "lambda_T_norm": lam_T[1:], "ratio": ratio[1:]})
