"""Statistics of correlated series: circular block bootstrap weights and their block length.

CFD force residuals are correlated over many time steps (the wake), so every interval in dragfit
resamples blocks of consecutive samples, not single samples. Used by the identification
(:mod:`dragfit.identify`) and by the force laws' fits (:mod:`dragfit.laws`).
"""

from __future__ import annotations

import numpy as np

#: 1 - rho^2 of two regressors below this is an ill-conditioned least-squares fit. [-]
ILL_CONDITIONED = 1e-10


def block_bootstrap_weights(sizes, n_boot: int, rng, block=None) -> np.ndarray:
    """Return W : (n_boot, sum(sizes)) float, the count of each sample in each replica. [-]

    sizes : (k,) int
        Samples per case; each case is resampled on its own, in circular blocks of ``block``
        consecutive samples, so every replica keeps every case's sample count.
    block : int or (k,) int, optional
        Block length, one for all cases or one per case; default ceil(size^(1/3)), the usual rate
        for variance estimation (the identification passes the automatic lengths of
        :func:`dragfit.identify.uncertainty.politis_white_block_length` instead).
    """
    parts = []
    blocks = np.broadcast_to(np.asarray(block if block is not None else 0, dtype=int), (len(sizes),))
    for m, chosen in zip(sizes, blocks):
        b = min(m, int(chosen) or int(np.ceil(m ** (1.0 / 3.0))))
        n_blocks = int(np.ceil(m / b))
        # circular blocks: every sample is equally likely to be drawn (plain moving blocks
        # under-sample both ends and so underestimate the variance)
        starts = rng.integers(0, m, size=(n_boot, n_blocks))
        idx = ((starts[:, :, None] + np.arange(b)[None, None, :]) % m).reshape(n_boot, -1)[:, :m]
        counts = np.zeros((n_boot, m))
        np.add.at(counts, (np.repeat(np.arange(n_boot), m), idx.reshape(-1)), 1.0)
        parts.append(counts)
    return np.concatenate(parts, axis=1)


def correlation_block(residuals) -> int:
    """Return a bootstrap block length [samples]: 2 tau, tau the integrated autocorrelation time.

    residuals : (m, k) float
        Residual series of one case, one column per segment. tau = 1 + 2 sum rho_j over the lags
        before rho first drops below 0 (the initial-positive-sequence rule), the median over the
        columns; at least ceil(m^(1/3)), at most m / 4.
    """
    r = np.asarray(residuals, dtype=float)
    m = r.shape[0]
    r = r - r.mean(axis=0)
    spectrum = np.fft.rfft(r, n=2 * m, axis=0)
    acf = np.fft.irfft(spectrum * np.conj(spectrum), axis=0)[:m]
    acf = acf / np.where(acf[0] > 0, acf[0], 1.0)
    taus = []
    for column in acf.T:
        negative = np.flatnonzero(column[1:] < 0)
        lags = column[1: 1 + (negative[0] if negative.size else m - 1)]
        taus.append(1.0 + 2.0 * lags.sum())
    block = int(np.ceil(2.0 * np.median(taus)))
    return int(min(max(block, np.ceil(m ** (1.0 / 3.0))), max(1, m // 4)))
