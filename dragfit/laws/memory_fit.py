"""The fit of a memory's two parameters per segment on sculling runs, and its intervals (docs/held-out.md section 4).

A memory law (:class:`~dragfit.laws.inflow.Inflow`, :class:`~dragfit.laws.wake.WakeDrag`) has, per
segment, an entrained fraction alpha [-] and a relaxation length kappa [-] (a fraction of the
length its law names). :func:`fit_memory` fits both per segment: weighted least squares of the
CFD's F_N (the memory's force plus the added mass's) over the complete cycles after the first,
outside the rate ramps (the added mass's domain, fixed by the oscillation), each stroke's samples
weighted by the inverse RMS of the CFD's F_N over that stroke (the recovery's force is 1/36 of the
power stroke's: so both strokes count alike).

Intervals: the residual block bootstrap. Each replica adds to the fitted force the weighted
residuals of each run resampled in circular blocks of :func:`~dragfit.stats.correlation_block`
samples (twice their integrated autocorrelation time), unweighted again, and refits from the
estimate; percentile intervals of alpha and kappa. Their coverage on synthetic runs with AR(1)
noise in time is measured by :mod:`dragfit.laws.coverage` (the protocol reports them only with it).
They see the scatter of the CFD about the model, not the model's own error, which repeats every
cycle: the model-form band of :mod:`dragfit.identify.wake` (refits on other runs) measures that.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from dragfit.errors import FitError
from dragfit.laws import formulas
from dragfit.laws.base import _history_loop, kinematic_radii, kinematic_strokes
from dragfit.stats import correlation_block

#: Bounds of the fitted log kappa [-] (docs/held-out.md section 4).
LOG_KAPPA_BOUNDS = (-6.0, 6.0)


def fit_samples(kin, period: float) -> np.ndarray:
    """Return the mask (time,) of the samples a memory fit uses: complete cycles after the first, no ramp."""
    t = kin["time"].values
    cycles = math.floor(t[-1] / period * (1 + 1e-9))
    return (t >= period) & (t <= cycles * period * (1 + 1e-12)) & (kin["omega_dot"].values == 0)


def stroke_weights(F, omega, mask) -> np.ndarray:
    """Return per-sample weights (time,): 1 / RMS of F over the samples of the same stroke (sign of omega)."""
    w = np.zeros(F.shape)
    for sign in (1.0, -1.0):
        stroke = mask & (np.sign(omega) == sign)
        if stroke.any():
            rms = math.sqrt(float(np.mean(F[stroke] ** 2)))
            if rms > 0:
                w[stroke] = 1.0 / rms
    return w


@dataclasses.dataclass(frozen=True)
class MemoryFit:
    """The per-segment memory parameters with intervals, base to tip (n segments).

    law : str   the memory law's name;  alpha, kappa : (n,) float;  alpha_ci, kappa_ci : (n, 2) float at ``confidence``
    nrmse_law1, nrmse_model : (n,) float   weighted NRMSE of F_N on the fitted samples, law (1) + added
        mass and the memory + added mass [-]
    block : (n,) int   the bootstrap's block length, the largest of the runs' [samples];  samples : int
    cases : list of str;  confidence : float;  n_boot : int (0: no intervals, NaN)
    replicas : (n, n_boot, 2) float   the bootstrap's (alpha, kappa);  solutions : scipy OptimizeResults
    """

    law: str
    alpha: np.ndarray
    kappa: np.ndarray
    alpha_ci: np.ndarray
    kappa_ci: np.ndarray
    nrmse_law1: np.ndarray
    nrmse_model: np.ndarray
    block: np.ndarray
    samples: int
    cases: list
    confidence: float
    n_boot: int
    replicas: np.ndarray
    solutions: list

    def summary(self) -> dict:
        """Return a JSON-ready summary, one row per segment (intervals null without a bootstrap)."""
        def interval(ci):
            return None if not np.all(np.isfinite(ci)) else [float(v) for v in ci]

        rows = [{"segment": i + 1, "alpha": float(self.alpha[i]), "alpha_ci": interval(self.alpha_ci[i]),
                 "kappa": float(self.kappa[i]), "kappa_ci": interval(self.kappa_ci[i]),
                 "nrmse_law1_added_mass": float(self.nrmse_law1[i]), "nrmse_model": float(self.nrmse_model[i]),
                 "bootstrap_block": int(self.block[i])} for i in range(self.alpha.size)]
        return {"law": self.law,
                "method": "per segment, weighted least squares of F_N (each stroke by 1 / its CFD RMS) over the "
                          "complete cycles after the first, outside the rate ramps; percentile intervals of a "
                          "residual block bootstrap (circular blocks of twice the residuals' integrated "
                          "autocorrelation time, within each run; refits from the estimate)",
                "cases": list(self.cases), "samples": self.samples, "confidence": self.confidence,
                "n_boot": self.n_boot, "segments": rows}


@dataclasses.dataclass
class _Run:
    """One run's samples of one segment, as the residuals need them."""

    h: np.ndarray
    mid_T: np.ndarray
    mid_N: np.ndarray
    v_N: np.ndarray
    added: np.ndarray
    observed: np.ndarray
    weight: np.ndarray
    mask: np.ndarray
    stroke: float
    radius: float


def _runs(kins, masks, i, m_a) -> list[_Run]:
    out = []
    for kin, mask in zip(kins, masks):
        v_N, v_T = kin["velocity_N"].values[:, i], kin["velocity_T"].values[:, i]
        F = kin["F_N"].values[:, i]
        out.append(_Run(np.diff(kin["time"].values), np.ascontiguousarray(0.5 * (v_T[1:] + v_T[:-1]))[:, None],
                        np.ascontiguousarray(0.5 * (v_N[1:] + v_N[:-1]))[:, None], v_N,
                        -m_a * kin["dvdt_N"].values[:, i], F, stroke_weights(F, kin["omega"].values, mask), mask,
                        float(kinematic_strokes(kin)[i]), float(kinematic_radii(kin)[i])))
    return out


def _force(law, run: _Run, lam: float, alpha: float, kappa: float) -> np.ndarray:
    """Return F_N (time,) [N] of segment ``run`` under ``law`` (a MemoryLaw class) at (alpha, kappa), with the added mass."""
    lam_eff, state = law.segment_row(lam, alpha, kappa, run.stroke, run.radius)
    u = np.empty((run.v_N.size, 1))
    u[0] = 0.0
    _history_loop(u, run.mid_T, run.mid_N, run.h, np.asarray([state], dtype=float))
    w = run.v_N - u[:, 0]
    return -lam_eff * formulas.signed_power(w, 2.0) + run.added


def _residual(law, runs, lam, observed):
    def residual(p):
        kappa = math.exp(p[1])
        return np.concatenate([((_force(law, r, lam, p[0], kappa) - F) * r.weight)[r.mask]
                               for r, F in zip(runs, observed)])
    return residual


def _solve(residual, starts, bounds, segment: int):
    from scipy.optimize import least_squares  # here: a simulation never fits (keeps `import dragfit.sim` fast)

    sol = min((least_squares(residual, start, bounds=bounds, x_scale=[0.1, 1.0]) for start in starts),
              key=lambda s: s.cost)
    if not sol.success:
        raise FitError(f"segment {segment}: the memory fit did not converge ({sol.message})")
    return sol


def _bootstrap(residual_of, runs, sol, bounds, n_boot: int, rng) -> tuple[np.ndarray, int]:
    """Return the replicas (n_boot, 2) of (alpha, log kappa) and the largest block length [samples].

    The residual r = (F_model - F) w of the fitted samples; a replica's data are F_model - r* / w,
    r* each run's r resampled in circular blocks (every sample equally likely to be drawn).
    """
    from scipy.optimize import least_squares

    sizes = [int(r.mask.sum()) for r in runs]
    edges = np.cumsum([0, *sizes])
    parts = [sol.fun[lo:hi] for lo, hi in zip(edges[:-1], edges[1:])]
    model = [r.observed[r.mask] + e / r.weight[r.mask] for r, e in zip(runs, parts)]
    blocks = [correlation_block(e[:, None]) for e in parts]
    out = np.empty((n_boot, 2))
    for b in range(n_boot):
        observed = []
        for r, f, e, size, block in zip(runs, model, parts, sizes, blocks):
            starts = rng.integers(0, size, -(-size // block))
            idx = ((starts[:, None] + np.arange(block)[None, :]) % size).reshape(-1)[:size]
            F = r.observed.copy()
            F[r.mask] = f - e[idx] / r.weight[r.mask]
            observed.append(F)
        out[b] = least_squares(residual_of(observed), sol.x, bounds=bounds, x_scale=[0.1, 1.0]).x
    return out, max(blocks)


def fit_memory(kins, lambda_N, added_mass_N, law, *, confidence: float = 0.95, n_boot: int = 0,
               seed: int = 0) -> MemoryFit:
    """Return the memory ``law``'s alpha, kappa per segment fitted on sculling cases (docs/held-out.md section 4).

    kins : list of :func:`~dragfit.identify.kinematics.case_kinematics` of sculling cases of one arm,
        each of 2 or more cycles (``period_s`` attribute) with ``stroke_rad``.
    lambda_N : (n,) float   law (1)'s coefficients (the table's). [kg/m]
    added_mass_N : (n,) float or None   the added mass (the table's). [kg]
    law : a :class:`~dragfit.laws.base.MemoryLaw` class (its ``segment_row``, ``ALPHA_BOUNDS``, ``STARTS``).
    n_boot : bootstrap replicas for the intervals (0: none, NaN intervals); seed : their RNG seed.
    FitError naming the case when a case has no complete cycle after the first.
    """
    lambda_N = np.asarray(lambda_N, dtype=float)
    n = lambda_N.size
    m_a = np.zeros(n) if added_mass_N is None else np.asarray(added_mass_N, dtype=float)
    masks = []
    for kin in kins:
        period = float(kin.attrs.get("period_s", math.nan))
        mask = fit_samples(kin, period) if math.isfinite(period) else np.zeros(kin.sizes["time"], bool)
        if not mask.any():
            raise FitError(f"case {kin.attrs['case']}: no complete sculling cycle after the first; the memory fit "
                           "needs sculling cases of 2 or more cycles")
        masks.append(mask)
    bounds = ([law.ALPHA_BOUNDS[0], LOG_KAPPA_BOUNDS[0]], [law.ALPHA_BOUNDS[1], LOG_KAPPA_BOUNDS[1]])
    out = {k: np.zeros(n) for k in ("alpha", "kappa", "nrmse_law1", "nrmse_model")}
    ci = {k: np.full((n, 2), np.nan) for k in ("alpha", "kappa")}
    replicas, blocks, solutions = np.full((n, n_boot, 2), np.nan), np.zeros(n, dtype=int), []
    rng = np.random.default_rng(seed)
    tail = (1.0 - confidence) / 2.0
    for i in range(n):
        runs = _runs(kins, masks, i, m_a[i])
        observed = [r.observed for r in runs]

        def residual_of(data, runs=runs, lam=lambda_N[i]):
            return _residual(law, runs, lam, data)

        residual = residual_of(observed)
        sol = _solve(residual, law.STARTS, bounds, i + 1)
        solutions.append(sol)
        out["alpha"][i], out["kappa"][i] = sol.x[0], math.exp(sol.x[1])
        if n_boot:
            draws, blocks[i] = _bootstrap(residual_of, runs, sol, bounds, n_boot, rng)
            replicas[i] = np.column_stack([draws[:, 0], np.exp(draws[:, 1])])
            for k, name in enumerate(("alpha", "kappa")):
                ci[name][i] = np.quantile(replicas[i][:, k], [tail, 1.0 - tail])
        scale = math.sqrt(np.mean(np.concatenate([(r.observed * r.weight)[r.mask] for r in runs]) ** 2))
        law1 = residual(law.NO_MEMORY)
        out["nrmse_law1"][i] = math.sqrt(np.mean(law1 ** 2)) / scale
        out["nrmse_model"][i] = math.sqrt(np.mean(sol.fun ** 2)) / scale
    return MemoryFit(law=law.name, alpha=out["alpha"], kappa=out["kappa"], alpha_ci=ci["alpha"],
                     kappa_ci=ci["kappa"], nrmse_law1=out["nrmse_law1"], nrmse_model=out["nrmse_model"],
                     block=blocks, samples=int(sum(m.sum() for m in masks)), cases=[k.attrs["case"] for k in kins],
                     confidence=confidence, n_boot=int(n_boot), replicas=replicas, solutions=solutions)
