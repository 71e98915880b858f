"""The wake model: law (1) on the velocity relative to the water each segment set moving (issue 20, item 2).

Per body i a state u_i [m/s], the normal velocity of the water the body set moving, which relaxes
toward alpha_i v_N,i over a fraction kappa_i of the body's stroke length l_i [m] (the path its
centre travels between reversals):

    du/dt = |v_N| (alpha v_N - u) / (kappa l),   F_N = -lambda'_N w |w|,   w = v_N - u,

with lambda'_N = lambda_N / (1 - alpha)^2, so a steady rotation (u = alpha v_N) gives law (1)
with the table's lambda_N exactly. alpha [-] is the fraction of the body's velocity the water
takes up (alpha < 0: water that lags, so the force grows over a stroke, as on the thick base
segments whose strokes are a diameter or two long); kappa [-] the relaxation length as a
fraction of the stroke. The time scale kappa l / |v_N| is a length over a speed, so the model is
homogeneous in the rates (V ~ omega holds exactly), and because l is the stroke, runs at different
amplitudes collapse when time is measured in strokes, as the bundled sculling runs do
(docs/model.md section 4). F_T is another law's (:mod:`dragfit.laws.tangential` couples it to w).

The fit (:func:`fit_wake`, the protocol of docs/held-out.md section 4): per segment, weighted
least squares of the CFD's F_N over the complete cycles after the first, outside the rate
ramps, each stroke weighted by the inverse RMS of its CFD force; intervals from the residuals'
covariance for residuals correlated in time as exp(-|dt| / tau), tau and their scale the
residuals' own), whose coverage :mod:`dragfit.laws.coverage` measures on synthetic runs with
correlated noise.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.optimize import least_squares
from scipy.stats import norm

from dragfit.errors import FitError
from dragfit.laws import formulas
from dragfit.laws.base import Law, as_array, kinematic_strokes, wake_history
from dragfit.stats import correlation_block

#: Bounds of the fitted alpha [-] and log kappa [-] (docs/held-out.md section 4).
ALPHA_BOUNDS = (-0.9, 0.95)
LOG_KAPPA_BOUNDS = (-6.0, 6.0)
#: Starting points (alpha, log kappa) of the per-segment fit; the best end point is kept.
STARTS = ((0.3, math.log(0.3)), (0.1, math.log(1.0)), (-0.3, math.log(0.3)))


def inverse_length(kappa, stroke_m) -> np.ndarray:
    """Return 1 / (kappa l) [1/m] per body, 0 where there is no memory (kappa infinite or l = 0)."""
    kappa, stroke_m = np.broadcast_arrays(np.asarray(kappa, dtype=float), np.asarray(stroke_m, dtype=float))
    use = np.isfinite(kappa) & (kappa > 0) & (stroke_m > 0)
    return np.where(use, 1.0 / (np.where(use, kappa, 1.0) * np.where(use, stroke_m, 1.0)), 0.0)


@dataclasses.dataclass(frozen=True, eq=False)
class WakeDrag(Law):
    """The wake model's normal drag on n bodies (sets F_N and the memory).

    lambda_N : (n,) float   the steady coefficient: law (1)'s at a constant rate. [kg/m]
    alpha : (n,) float      entrained fraction, < 1. [-]
    kappa : (n,) float      relaxation length over the stroke, > 0 (infinite: no memory). [-]
    """

    lambda_N: np.ndarray
    alpha: np.ndarray
    kappa: np.ndarray

    name = "wake"
    replaces = ("N",)
    sets = ("lambda_N", "n_N", "alpha", "inv_length")
    memory = True
    UNITS = {"lambda_N": "kg/m", "alpha": "1", "kappa": "1"}
    NULL = {"kappa": math.inf}

    def __post_init__(self):
        n = as_array("wake lambda_N", self.lambda_N).size
        object.__setattr__(self, "lambda_N", as_array("wake lambda_N", self.lambda_N, n))
        alpha = as_array("wake alpha", self.alpha, n, signed=True)
        if np.any(alpha >= 1.0):
            raise FitError(f"wake alpha: {alpha.tolist()}; expected values below 1 (the water cannot outrun the body)")
        object.__setattr__(self, "alpha", alpha)
        kappa = as_array("wake kappa", self.kappa, n, positive=True, finite=False)
        object.__setattr__(self, "kappa", kappa)

    def columns(self, stroke_m) -> dict:
        return {"lambda_N": self.lambda_N / (1.0 - self.alpha) ** 2, "n_N": 2.0, "alpha": self.alpha,
                "inv_length": inverse_length(self.kappa, stroke_m)}

    def body_entry(self, body_lambda_N: float, body_lambda_T: float) -> dict:
        return {"lambda_N": body_lambda_N, "alpha": 0.0, "kappa": math.inf}


@dataclasses.dataclass(frozen=True)
class WakeFit:
    """The per-segment wake parameters with intervals, base to tip (n segments).

    alpha, kappa : (n,) float;  alpha_ci, kappa_ci : (n, 2) float at ``confidence`` [-]
    nrmse_law1, nrmse_wake : (n,) float   weighted NRMSE of F_N on the fitted samples, law (1) +
        added mass and the wake model + added mass [-]
    correlation_s : (n,) float   the residuals' correlation time the covariance assumes [s];  samples : int
    cases : list of str;  confidence : float;  solutions : list of scipy OptimizeResult (the raw result)
    """

    alpha: np.ndarray
    kappa: np.ndarray
    alpha_ci: np.ndarray
    kappa_ci: np.ndarray
    nrmse_law1: np.ndarray
    nrmse_wake: np.ndarray
    correlation_s: np.ndarray
    samples: int
    cases: list
    confidence: float
    solutions: list

    def law(self, lambda_N) -> WakeDrag:
        """Return the fitted :class:`WakeDrag` with the steady coefficients ``lambda_N`` (n,) [kg/m]."""
        return WakeDrag(np.asarray(lambda_N, dtype=float), self.alpha, self.kappa)

    def summary(self) -> dict:
        """Return a JSON-ready summary, one row per segment."""
        rows = [{"segment": i + 1, "alpha": float(self.alpha[i]), "alpha_ci": self.alpha_ci[i].tolist(),
                 "kappa": float(self.kappa[i]), "kappa_ci": self.kappa_ci[i].tolist(),
                 "nrmse_law1_added_mass": float(self.nrmse_law1[i]), "nrmse_wake": float(self.nrmse_wake[i]),
                 "residual_correlation_s": float(self.correlation_s[i])} for i in range(self.alpha.size)]
        return {"method": "per segment, weighted least squares of F_N (each stroke by 1 / its CFD RMS) over the "
                          "complete cycles after the first, outside the rate ramps; intervals from a sandwich covariance "
                          "of (alpha, log kappa) with exponentially correlated residuals",
                "cases": list(self.cases), "samples": self.samples, "confidence": self.confidence, "segments": rows}


def _fit_samples(kin, period: float) -> np.ndarray:
    """Return the mask (time,) of the samples a wake fit uses: complete cycles after the first, no ramp."""
    t = kin["time"].values
    cycles = math.floor(t[-1] / period * (1 + 1e-9))
    return (t >= period) & (t <= cycles * period * (1 + 1e-12)) & (kin["omega_dot"].values == 0)


def _stroke_weights(F, omega, mask) -> np.ndarray:
    """Return per-sample weights (time,): 1 / RMS of F over the samples of the same stroke (sign of omega)."""
    w = np.zeros(F.shape)
    for sign in (1.0, -1.0):
        stroke = mask & (np.sign(omega) == sign)
        if stroke.any():
            rms = math.sqrt(float(np.mean(F[stroke] ** 2)))
            if rms > 0:
                w[stroke] = 1.0 / rms
    return w


def _segment_model(kin, i, stroke, lam, m_a):
    """Return f(alpha, log kappa) -> F_N (time,) [N] of segment ``i``: the wake drag plus the added mass."""
    t = kin["time"].values
    v = kin["velocity_N"].values[:, i:i + 1]
    added = -m_a * kin["dvdt_N"].values[:, i]

    def forces(p):
        alpha, log_kappa = p
        u = wake_history(t, v, alpha, inverse_length(math.exp(log_kappa), stroke))[:, 0]
        w = v[:, 0] - u
        return -lam / (1.0 - alpha) ** 2 * formulas.signed_power(w, 2.0) + added
    return forces


def correlation_time(residual, t, stroke) -> float:
    """Return the residuals' correlation time [s], the largest of their strokes'.

    Within each stroke kind (``stroke`` the sign of omega per sample) the sampling is about even:
    there an exponential correlation exp(-dt / tau) has the integrated autocorrelation time
    (1 + phi) / (1 - phi) ~ 2 tau / dt samples, half of :func:`~dragfit.stats.correlation_block`,
    so tau = block dt / 4 with that stroke's median step. The largest is kept (the cautious side).
    """
    taus = [0.0]
    for sign in np.unique(stroke):
        part = stroke == sign
        steps = np.diff(t[part])
        if part.sum() > 8:
            # samples of several strokes of a kind, joined: their steps across the gaps are left out
            dt = float(np.median(steps))
            taus.append(correlation_block(np.asarray(residual)[part, None]) * dt / 4.0)
    return max(taus)


def _covariance(jac, residual, times, strokes, correlation_s):
    """Return the covariance (2, 2) of least squares whose residuals are correlated in time.

    (J'J)^-1 S (J'J)^-1 with S = sum_k sum_j (s_k J_k)(s_j J_j)' exp(-|t_k - t_j| / tau) within each
    case: the scores' covariance when the residuals are an exponentially correlated process in time
    (an AR(1) in time; uneven sampling and the gaps at the ramps are handled by the times), of
    standard deviation s_k, the RMS residual of the sample's stroke kind, and correlation time tau
    (``correlation_s`` per case, :func:`correlation_time`). Two exponential recursions, forward and
    backward. (Weighting products of residuals by that kernel instead, as a kernel HAC estimator
    does, would count the correlation twice over and halve the variance.)
    times, strokes : list of (m_case,) sample times [s] and stroke signs, in the order of ``jac``.
    """
    meat = np.zeros((jac.shape[1], jac.shape[1]))
    start = 0
    for t, stroke, tau in zip(times, strokes, correlation_s):
        r = residual[start:start + t.size]
        scale = np.zeros(t.size)
        for sign in np.unique(stroke):
            scale[stroke == sign] = math.sqrt(float(np.mean(r[stroke == sign] ** 2)))
        h = jac[start:start + t.size] * scale[:, None]
        start += t.size
        decay = np.exp(-np.diff(t) / tau) if tau > 0 else np.zeros(t.size - 1)
        forward, backward = h.copy(), h.copy()
        for k in range(1, t.size):
            forward[k] += decay[k - 1] * forward[k - 1]
        for k in range(t.size - 2, -1, -1):
            backward[k] += decay[k] * backward[k + 1]
        meat += h.T @ (forward + backward - h)
    bread = np.linalg.pinv(jac.T @ jac)
    return bread @ meat @ bread


def fit_wake(kins, lambda_N, added_mass_N=None, *, confidence: float = 0.95) -> WakeFit:
    """Return the wake parameters alpha, kappa per segment fitted on sculling cases (docs/held-out.md section 4).

    kins : list of :func:`~dragfit.identify.kinematics.case_kinematics` of sculling cases of one arm,
        each of 2 or more cycles (``period_s`` attribute) with ``stroke_rad``.
    lambda_N : (n,) float   law (1)'s coefficients (the table's, from the impulsive cases). [kg/m]
    added_mass_N : (n,) float or None   the added mass (the table's). [kg]
    FitError naming the case when a case has no complete cycle after the first.
    """
    lambda_N = np.asarray(lambda_N, dtype=float)
    n = lambda_N.size
    m_a = np.zeros(n) if added_mass_N is None else np.asarray(added_mass_N, dtype=float)
    masks = []
    for kin in kins:
        period = float(kin.attrs.get("period_s", math.nan))
        mask = _fit_samples(kin, period) if math.isfinite(period) else np.zeros(kin.sizes["time"], bool)
        if not mask.any():
            raise FitError(f"case {kin.attrs['case']}: no complete sculling cycle after the first; the wake fit "
                           "needs sculling cases of 2 or more cycles")
        masks.append(mask)
    strokes = [kinematic_strokes(kin) for kin in kins]
    out = {k: np.zeros(n) for k in ("alpha", "kappa", "nrmse_law1", "nrmse_wake")}
    ci = {k: np.zeros((n, 2)) for k in ("alpha", "kappa")}
    correlation, solutions = np.zeros(n), []
    z = norm.ppf(0.5 + confidence / 2.0)
    for i in range(n):
        models = [_segment_model(kin, i, s[i], lambda_N[i], m_a[i]) for kin, s in zip(kins, strokes)]
        observed = [kin["F_N"].values[:, i] for kin in kins]
        weights = [_stroke_weights(F, kin["omega"].values, m) for F, kin, m in zip(observed, kins, masks)]

        def residual(p):
            return np.concatenate([((f(p) - F) * w)[m] for f, F, w, m in zip(models, observed, weights, masks)])

        bounds = ([ALPHA_BOUNDS[0], LOG_KAPPA_BOUNDS[0]], [ALPHA_BOUNDS[1], LOG_KAPPA_BOUNDS[1]])
        sol = min((least_squares(residual, start, bounds=bounds, x_scale=[0.1, 1.0]) for start in STARTS),
                  key=lambda s: s.cost)
        if not sol.success:
            raise FitError(f"segment {i + 1}: the wake fit did not converge ({sol.message})")
        solutions.append(sol)
        times = [kin["time"].values[m] for kin, m in zip(kins, masks)]
        bounds_at = np.cumsum([0, *[t.size for t in times]])
        signs = [np.sign(kin["omega"].values[m]) for kin, m in zip(kins, masks)]
        taus = [correlation_time(sol.fun[lo:hi], t, sign)
                for lo, hi, t, sign in zip(bounds_at[:-1], bounds_at[1:], times, signs)]
        cov = _covariance(sol.jac, sol.fun, times, signs, taus)
        se = np.sqrt(np.maximum(np.diag(cov), 0.0))
        out["alpha"][i], out["kappa"][i] = sol.x[0], math.exp(sol.x[1])
        ci["alpha"][i] = sol.x[0] - z * se[0], sol.x[0] + z * se[0]
        ci["kappa"][i] = np.exp([sol.x[1] - z * se[1], sol.x[1] + z * se[1]])
        correlation[i] = max(taus)
        law1 = residual((0.0, LOG_KAPPA_BOUNDS[1]))   # alpha = 0: u stays 0, law (1) + added mass
        scale = math.sqrt(np.mean(np.concatenate([(F * w)[m] for F, w, m in zip(observed, weights, masks)]) ** 2))
        out["nrmse_law1"][i] = math.sqrt(np.mean(law1 ** 2)) / scale
        out["nrmse_wake"][i] = math.sqrt(np.mean(sol.fun ** 2)) / scale
    return WakeFit(alpha=out["alpha"], kappa=out["kappa"], alpha_ci=ci["alpha"], kappa_ci=ci["kappa"],
                   nrmse_law1=out["nrmse_law1"], nrmse_wake=out["nrmse_wake"], correlation_s=correlation,
                   samples=int(sum(m.sum() for m in masks)), cases=[k.attrs["case"] for k in kins],
                   confidence=confidence, solutions=solutions)
