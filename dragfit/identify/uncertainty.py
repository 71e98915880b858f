"""The uncertainty budget of each identified coefficient (issue 10, item 3).

Four components, each a standard uncertainty (one standard deviation) in kg/m, combined in
quadrature into a nominal ``confidence`` interval value +- z u (z the normal quantile):

(a) ``sampling``: the noise of the time series within each run. Each case's per-angle series is
    resampled by a circular block bootstrap (:func:`~dragfit.identify.lsq.block_bootstrap_weights`)
    whose block length comes from the series' own autocorrelation, the automatic choice of
    Politis & White (2004), "Automatic block-length selection for the dependent bootstrap",
    Econometric Reviews 23(1), 53-70, with the correction of Patton, Politis & White (2009),
    Econometric Reviews 28(4), 372-375 (:func:`politis_white_block_length`). One weight matrix per
    case serves all its segments, so replicas keep the correlation between segments, and the whole
    estimator (coupling subtraction, averaging over cases, r, extrapolation) is rerun per replica.
(b) ``between_cases``: the spread of the per-case estimates beyond what sampling explains (a
    moment estimate of a random case effect): sqrt(max(0, s^2 / K - u_a^2)) with s the standard
    deviation of the K case estimates; zero with one case (nothing to compare).
(c) ``discretisation``: the mesh error of the level the cases were run at, |e| lambda with e the
    relative error of that level against the series' reference (:func:`discretisation_errors`);
    ``None`` (not assessed) without a convergence series or where it has no value.
(d) ``ratio``: for an extrapolated lambda_T = lambda_N / r, r's uncertainty not already in (a):
    the choice of estimator (half the difference of the two readings of the paper) and r's
    discretisation error where the series assesses it.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from dragfit.errors import InputError
from dragfit.inputs import Field, check_fields, read_json_object
from dragfit.stats import block_bootstrap_weights

#: Description of the sampling bootstrap, recorded in the table's method.
BOOTSTRAP = ("circular block bootstrap of each case's per-angle series, one block length per case: the largest "
             "of its series' automatic block lengths (Politis & White 2004, corrected by Patton, Politis & "
             "White 2009); each series' replicas widened where its long-run variance (Geyer 1992 initial "
             "positive sequence, corrected for the sample mean) is larger; the replicas give a standard deviation")


def _flat_top(t: np.ndarray) -> np.ndarray:
    """Return the flat-top lag window of Politis & Romano: 1 on |t| <= 1/2, 2(1 - |t|) to 1, then 0. [-]"""
    t = np.abs(t)
    return np.where(t <= 0.5, 1.0, np.where(t <= 1.0, 2.0 * (1.0 - t), 0.0))


def politis_white_block_length(x) -> float:
    """Return the circular-bootstrap block length b_CB of series ``x`` [samples] (>= 1).

    x : (m,) float
        One stationary series (units cancel).

    Politis & White (2004) with Patton, Politis & White (2009): the bandwidth M = 2 m_hat, m_hat
    the first lag after which K_N = max(5, ceil(sqrt(log10 m))) autocorrelations in a row are below
    2 sqrt(log10(m) / m); G = sum lambda(k/M) |k| R(k), g = sum lambda(k/M) R(k) over |k| <= M;
    b = (2 G^2 / D)^(1/3) m^(1/3) with D = (4/3) g^2, capped at min(3 sqrt(m), m / 3).
    For AR(1) with coefficient phi this tends to 6^(1/3) (phi / (1 - phi^2))^(2/3) m^(1/3).
    """
    x = np.asarray(x, dtype=float)
    m = x.size
    if m < 4:
        return 1.0
    x = x - x.mean()
    k_n = max(5, math.ceil(math.sqrt(math.log10(m))))
    m_max = min(math.ceil(math.sqrt(m)) + k_n, m - 1)
    b_max = math.ceil(min(3.0 * math.sqrt(m), m / 3.0))
    acv = np.array([np.dot(x[:m - k], x[k:]) / m for k in range(m_max + 1)])
    if acv[0] <= 0:
        return 1.0
    rho = np.abs(acv[1:] / acv[0])
    small = rho < 2.0 * math.sqrt(math.log10(m) / m)
    m_hat = m_max
    for lag in range(0, m_max - k_n + 1):
        if small[lag:lag + k_n].all():
            m_hat = lag
            break
    big_m = min(2 * m_hat, m_max)
    if big_m == 0:
        return 1.0
    lags = np.arange(1, big_m + 1)
    w = _flat_top(lags / big_m)
    g = acv[0] + 2.0 * np.sum(w * acv[1:big_m + 1])
    G = 2.0 * np.sum(w * lags * acv[1:big_m + 1])
    if g <= 0:
        return float(b_max)
    b = (2.0 * G ** 2 / ((4.0 / 3.0) * g ** 2)) ** (1.0 / 3.0) * m ** (1.0 / 3.0)
    return float(min(max(b, 1.0), b_max))


def case_block_length(series) -> int:
    """Return one block length [samples] for a case: the largest over its (m, k) series' columns."""
    series = np.asarray(series, dtype=float)
    series = series.reshape(series.shape[0], -1)
    return int(math.ceil(max(politis_white_block_length(series[:, j]) for j in range(series.shape[1]))))


def long_run_variance_of_mean(x) -> float:
    """Return the variance of the mean of series ``x`` (m,) from its autocovariances. [units of x squared]

    Geyer's initial positive sequence (Geyer 1992, "Practical Markov chain Monte Carlo",
    Statistical Science 7(4), 473-483): S = -R(0) + 2 sum of the pair sums R(2k) + R(2k+1) while
    they stay positive, up to lag W. The sample autocovariances, taken about the sample mean, are
    each biased low by about Var(mean) (for lags well below m), so their sum S over 2W + 1 lags
    estimates m Var(mean) - (2W + 1) Var(mean): Var(mean) = S / (m - 2W - 1). Without that
    correction a run only a few correlation times long looks far more certain than it is.
    """
    x = np.asarray(x, dtype=float)
    m = x.size
    if m < 4:
        return float(np.var(x) / max(m, 1))
    x = x - x.mean()
    spectrum = np.fft.rfft(x, 2 * m)
    acv = np.fft.irfft(spectrum * np.conj(spectrum))[:m] / m
    total, last = -acv[0], 0
    for k in range(m // 2 - 1):
        pair = acv[2 * k] + acv[2 * k + 1]
        if pair <= 0:
            break
        total += 2.0 * pair
        last = 2 * k + 1
    lags = 2 * last + 1
    # a series that never decorrelates within half its length has no estimable variance: take all of it
    return float(max(total, 0.0) / (m - lags)) if m - lags >= m // 4 else float(np.var(x))


def replica_means(series, weights) -> np.ndarray:
    """Return (n_boot, k) float: the time mean of ``series`` (m, k) under each replica's sample counts.

    weights : (n_boot, m) float
        Counts from :func:`~dragfit.identify.lsq.block_bootstrap_weights` (each row sums to m).

    The block bootstrap keeps the correlation between the columns, but with blocks not much
    longer than the correlation time it under-states each column's variance; where
    :func:`long_run_variance_of_mean` is larger, that column's replicas are spread about the mean
    to match it (never narrowed).
    """
    series = np.asarray(series, dtype=float)
    mean = series.mean(axis=0)
    reps = weights @ series / series.shape[0]
    boot = np.var(reps, axis=0, ddof=1)
    target = np.array([long_run_variance_of_mean(series[:, j]) for j in range(series.shape[1])])
    scale = np.where(boot > 0, np.sqrt(np.maximum(target / np.where(boot > 0, boot, 1.0), 1.0)), 1.0)
    return mean + (reps - mean) * scale


def case_weights(m: int, block: int, n_boot: int, rng) -> np.ndarray:
    """Return (n_boot, m) bootstrap counts of one case's samples in circular blocks of ``block``."""
    return block_bootstrap_weights([m], n_boot, rng, block)


def between_cases(case_values, sampling) -> np.ndarray:
    """Return (n,) the between-case component: sqrt(max(0, s^2/K - u_a^2)), 0 where K < 2. [kg/m]

    case_values : list of (n,) float with NaN where a case has no value
        Per-case estimates of one coefficient. [kg/m]
    sampling : (n,) float
        The sampling component of their mean. [kg/m]
    """
    values = np.asarray(case_values, dtype=float)
    k = np.sum(np.isfinite(values), axis=0)
    out = np.zeros(values.shape[1])
    for i in np.flatnonzero(k >= 2):
        column = values[np.isfinite(values[:, i]), i]
        out[i] = math.sqrt(max(0.0, np.var(column, ddof=1) / column.size - sampling[i] ** 2))
    return out


def combined(components: dict) -> np.ndarray:
    """Return (n,) the quadrature sum of the assessed components (None or NaN: not assessed). [kg/m]"""
    total = 0.0
    for value in components.values():
        if value is None:
            continue
        total = total + np.nan_to_num(np.asarray(value, dtype=float), nan=0.0) ** 2
    return np.sqrt(total)


def interval(value, u, confidence: float) -> np.ndarray:
    """Return (n, 2) float: value -+ z u, z the two-sided normal quantile of ``confidence``. [kg/m]"""
    from scipy.stats import norm  # scipy only where intervals are made

    z = float(norm.ppf(0.5 + confidence / 2.0))
    value, u = np.asarray(value, dtype=float), np.asarray(u, dtype=float)
    return np.column_stack([value - z * u, value + z * u])


# --- discretisation, from the convergence series ----------------------------------------------

SHIPPED_KEYS = ("level", "reference", "lambda_N_rel_error", "lambda_T_rel_error", "arm_F_N_rel_error",
                "arm_F_T_rel_error", "r_rel_error")
#: A relative discretisation error: a magnitude [-], never negative; null where not assessed.
_REL_ERROR = Field("number", "-", low=0.0, nullable=True)
#: The ``shipped`` block of a convergence.json (dragfit.convergence/1), as :func:`discretisation_errors` reads it.
SHIPPED_FIELDS = {"level": Field("string", required=True), "reference": Field("any", required=True),
                  "lambda_N_rel_error": Field("array", required=True),
                  "lambda_T_rel_error": Field("array", required=True, nullable=True),
                  **{key: dataclasses.replace(_REL_ERROR, required=True)
                     for key in ("arm_F_N_rel_error", "arm_F_T_rel_error", "r_rel_error")}}


def discretisation_errors(path) -> dict | None:
    """Return the ``shipped`` block of a convergence.json (relative errors of the shipped level), or None.

    path : str or Path or None
        A ``convergence.json`` of ``cfd_data/convergence/``; None: not assessed.
    Returns ``{"level", "reference", "lambda_N_rel_error": (n,), "lambda_T_rel_error": (n,) or None,
    "arm_F_N_rel_error", "arm_F_T_rel_error", "r_rel_error", "source"}`` with None for what the
    series does not assess. InputError naming the file and field on a malformed block.
    """
    if path is None:
        return None
    path = Path(path)
    doc = read_json_object(path, "a mesh-convergence series (convergence.json of dragfit cfd convergence)")
    block = check_fields(doc, {"shipped": Field("object", required=True)}, path)["shipped"]
    check_fields(block, SHIPPED_FIELDS, path, "shipped.")
    out = {"source": str(path), **{key: block[key] for key in SHIPPED_KEYS}}
    for key in ("lambda_N_rel_error", "lambda_T_rel_error"):
        out[key] = _per_segment(out[key], path, key)
    if out["lambda_N_rel_error"] is None:
        raise InputError(f"{path}: field 'shipped.lambda_N_rel_error': expected one number per segment, got null")
    reference = out["reference"]
    if isinstance(reference, str):
        out["reference"] = reference = [reference] * len(out["lambda_N_rel_error"])
    if not (isinstance(reference, list) and all(isinstance(r, str) for r in reference)):
        raise InputError(f"{path}: field 'shipped.reference': expected the reference of each segment's error "
                         f"(a list of names such as 'finest', 'richardson'), got {reference!r}")
    for key in ("reference", "lambda_T_rel_error"):
        if out[key] is not None and len(out[key]) != len(out["lambda_N_rel_error"]):
            raise InputError(f"{path}: field 'shipped.{key}': {len(out[key])} entries, but "
                             f"'shipped.lambda_N_rel_error' has {len(out['lambda_N_rel_error'])}; expected one per segment")
    return out


def check_segment_count(disc: dict | None, n_segments: int) -> None:
    """Raise InputError if the discretisation errors ``disc`` are not of an arm of ``n_segments`` segments."""
    if disc is not None and len(disc["lambda_N_rel_error"]) != n_segments:
        raise InputError(f"{disc['source']}: field 'shipped.lambda_N_rel_error': {len(disc['lambda_N_rel_error'])} "
                         f"segments, but the cases' arm has {n_segments}; expected the convergence series of this arm")


def _per_segment(values, path, key):
    """Return the per-segment relative errors [-] as an array, NaN where null; each a number >= 0 or null."""
    if values is None:
        return None
    for k, value in enumerate(values):
        if not _REL_ERROR.accepts(value):
            raise InputError(f"{path}: field 'shipped.{key}[{k}]': expected {_REL_ERROR.expected()}, got {value!r}")
    return np.array([np.nan if v is None else float(v) for v in values])
