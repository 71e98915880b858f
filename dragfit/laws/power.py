"""The fitted |v|^n law and its fit: the speed exponent per segment and component (issue 15, item 6).

    F_c = -lambda_n,c sgn(v_c) |v_c|^n_c,   c = N, T

lambda_n [N (s/m)^n] (kg/m at n = 2), n [-] per body. lambda = F / v^2 is a constant only if the
force is quadratic in the speed. Per segment i and component c the power law

    |F_c,i| = lambda_n,c,i |v_c,i|^n_c,i

is fitted by least squares in log space, log|F| = log lambda_n + n log|v|, over the samples of
cases at different rates: impulsive cases at two or more omega (each one speed per segment), and
the plateaus of sculling strokes (6 omega and omega, where the rate is constant, so no added
mass). A sample enters where its velocity component is a real part of the motion
(|v_c| / |v| > ``threshold``, as the tangential identification) and the force opposes it. The
bent arms' tangential force also carries the normal-to-tangential coupling (Section IV-A), which
this fit does not separate: n_T of a bent arm is that of the whole tangential force.

Intervals: the circular block bootstrap within each case (:func:`~dragfit.stats.
block_bootstrap_weights`, blocks from :func:`~dragfit.stats.correlation_block`),
percentile intervals; ``quadratic`` says whether 2 lies inside. With cases at only two speeds per
segment the fit is a two-point slope: the interval reflects the noise within the cases, not a
model error between them.

The fit's JSON form is ``dragfit.exponent/1`` (:func:`exponent_document`, written here only;
:meth:`PowerLawDrag.from_exponents` reads it onto a table).
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

from dragfit.errors import FitError, FormatError, InputError
from dragfit.inputs import Field, check_fields, read_json_object
from dragfit.laws.base import Law, after_window, as_array
from dragfit.stats import block_bootstrap_weights, correlation_block

if TYPE_CHECKING:  # annotations only: xarray is not imported with the laws
    import xarray as xr

#: The schema of the exponent fit's JSON document.
SCHEMA = "dragfit.exponent/1"


@dataclasses.dataclass(frozen=True, eq=False)
class PowerLawDrag(Law):
    """The fitted |v|^n law on n bodies; n = 2 everywhere is law (1).

    lambda_N, lambda_T : (n,) float   [N (s/m)^n];  n_N, n_T : (n,) float  exponents, > 0 [-]
    It breaks the exact V proportional to omega scaling of eq. 1 where an exponent is not 2.
    """

    lambda_N: np.ndarray
    lambda_T: np.ndarray
    n_N: np.ndarray
    n_T: np.ndarray

    name = "law_n"
    sets = ("lambda_N", "lambda_T", "n_N", "n_T")
    UNITS = {"lambda_N": "N (s/m)^n_N", "lambda_T": "N (s/m)^n_T", "n_N": "1", "n_T": "1"}

    def __post_init__(self):
        n = as_array("law_n lambda_N", self.lambda_N).size
        for name in ("lambda_N", "lambda_T"):
            object.__setattr__(self, name, as_array(f"law_n {name}", getattr(self, name), n))
        for name in ("n_N", "n_T"):
            object.__setattr__(self, name, as_array(f"law_n {name}", getattr(self, name), n, positive=True))

    def columns(self, stroke_m, radius_m) -> dict:
        return {"lambda_N": self.lambda_N, "lambda_T": self.lambda_T, "n_N": self.n_N, "n_T": self.n_T}

    def body_entry(self, body_lambda_N: float, body_lambda_T: float) -> dict:
        return {"lambda_N": body_lambda_N, "lambda_T": body_lambda_T, "n_N": 2.0, "n_T": 2.0}

    @classmethod
    def from_exponents(cls, table, doc: dict, source: str = "exponent") -> "PowerLawDrag":
        """Return the law of a ``dragfit.exponent/1`` document on a table's segments.

        table : duck-typed ``.lambda_N``, ``.lambda_T`` [kg/m]: segments the fit left out keep the
        table's lambda and n = 2. FormatError / InputError naming ``source`` for a wrong document.
        """
        check_exponents(doc, source)
        values = {}
        for c in ("N", "T"):
            lam = np.array(getattr(table, f"lambda_{c}"), dtype=float)
            n = np.full(lam.size, 2.0)
            for row in (doc.get(f"F_{c}") or {}).get("segments", []):
                i = int(row["segment"]) - 1
                if not 0 <= i < lam.size:
                    raise InputError(f"{source}: F_{c} segment {row['segment']}: expected 1..{lam.size}")
                lam[i], n[i] = float(row["lambda_n"]), float(row["n"])
            values[c] = (lam, n)
        return cls(values["N"][0], values["T"][0], values["N"][1], values["T"][1])


#: Relative spread of log|v| below which a segment's speeds do not determine n. [-]
MIN_SPREAD = 0.05
#: The largest speed exponent a document may give [-]: laminar drag is 1 (Stokes), bluff-body drag
#: 2; beyond 4 |v|^n overflows the simulator's forces for speeds of a few m/s, so it is refused.
MAX_EXPONENT = 4.0
#: One segment's fit in a ``dragfit.exponent/1`` document, as the fitted law uses it.
SEGMENT_FIELDS = {"segment": Field("integer", "-", low=1, required=True),
                  "n": Field("number", "-", low=0.0, high=MAX_EXPONENT, open_low=True, required=True),
                  "lambda_n": Field("number", "N (s/m)^n", low=0.0, open_low=True, required=True)}
#: Slack on the interval when testing n = 2: noise-free data give an interval of round-off width. [-]
ROUND_OFF = 1e-9


@dataclasses.dataclass(frozen=True)
class ExponentFit:
    """Fitted exponents of one component, base to tip (n segments; NaN where not fitted).

    n, n_ci : (n,), (n, 2) float        Exponent and percentile interval. [-]
    lambda_n : (n,) float               Coefficient of |F| = lambda_n |v|^n. [kg/m at n = 2; N (s/m)^n]
    quadratic : (n,) bool               2 inside the interval (widened by :data:`ROUND_OFF`).
    speed_range : (n, 2) float          Smallest and largest |v| fitted. [m/s]
    samples : (n,) int; component : str; cases : list of str; confidence : float
    """

    component: str
    n: np.ndarray
    n_ci: np.ndarray
    lambda_n: np.ndarray
    quadratic: np.ndarray
    speed_range: np.ndarray
    samples: np.ndarray
    cases: list
    confidence: float

    def summary(self) -> dict:
        """Return a JSON-ready summary, one row per fitted segment."""
        rows = [{"segment": i + 1, "n": float(self.n[i]), "n_ci": self.n_ci[i].tolist(),
                 "lambda_n": float(self.lambda_n[i]), "quadratic": bool(self.quadratic[i]),
                 "speed_range_m_s": self.speed_range[i].tolist(), "samples": int(self.samples[i])}
                for i in range(self.n.size) if np.isfinite(self.n[i])]
        return {"component": self.component, "law": f"|F_{self.component}| = lambda_n |v_{self.component}|^n",
                "cases": list(self.cases), "confidence": self.confidence, "segments": rows}


def _samples(kin: xr.Dataset, component: str, threshold: float):
    """Return ``(log|v|, log|F|, mask)`` : (time, n) of one case's usable samples."""
    v = kin[f"velocity_{component}"].values
    F = kin[f"F_{component}"].values
    speed = np.hypot(kin["velocity_N"].values, kin["velocity_T"].values)
    steady = np.abs(kin["omega_dot"].values)[:, None] == 0  # constant rate: no added mass
    with np.errstate(divide="ignore", invalid="ignore"):
        share = np.abs(v) / speed
        mask = steady & (share > threshold) & (-np.sign(v) * F > 0)
        return np.log(np.abs(v)), np.log(np.abs(F)), mask


def _fit(W, m, x, y):
    """Return ``(slope, intercept, spread of x, weight)`` : (n_weights, n) of weighted line fits per segment."""
    sw, sx, sy = W @ m, W @ (m * x), W @ (m * y)
    sxx, sxy = W @ (m * x * x), W @ (m * x * y)
    with np.errstate(divide="ignore", invalid="ignore"):
        mean_x = sx / sw
        var = sxx / sw - mean_x ** 2
        slope = (sxy / sw - mean_x * sy / sw) / var
        intercept = sy / sw - slope * mean_x
    return slope, intercept, np.sqrt(np.maximum(np.nan_to_num(var), 0.0)), sw


def fit_exponent(kins: list[xr.Dataset], component: str = "N", *, window: float = 0.2, threshold: float = 0.3,
                 n_boot: int = 200, confidence: float = 0.95, seed=0) -> ExponentFit:
    """Return the exponent n of |F_c| = lambda_n |v_c|^n per segment, fitted over every case.

    kins : list of xarray.Dataset
        Cases of one arm from :func:`~dragfit.identify.kinematics.case_kinematics` at different rates.
    component : ``N`` or ``T``;  window : transient window [s];  threshold : |v_c| / |v| [-].

    A segment is fitted where its samples span speeds of more than :data:`MIN_SPREAD` in log|v|;
    FitError if no segment is.
    """
    if component not in ("N", "T"):
        raise FitError(f"component: expected 'N' or 'T', got {component!r}")
    kins = [after_window(k, window) for k in kins]
    parts = [_samples(k, component, threshold) for k in kins]
    x = np.concatenate([p[0] for p in parts])
    y = np.concatenate([p[1] for p in parts])
    m = np.concatenate([p[2] for p in parts]).astype(float)
    x, y = np.where(m > 0, x, 0.0), np.where(m > 0, y, 0.0)
    n_seg = x.shape[1]
    slope, intercept, spread, counts = _fit(np.ones((1, x.shape[0])), m, x, y)
    fitted = (counts[0] >= 2) & (spread[0] > MIN_SPREAD)
    if not fitted.any():
        raise FitError(f"cases {', '.join(k.attrs['case'] for k in kins)}: no segment's {component} samples span "
                       "more than one speed; expected cases at different rates")
    residual = np.where(m > 0, y - intercept[0] - slope[0] * x, 0.0)
    rng = np.random.default_rng(seed)
    bounds = np.cumsum([0, *[k.sizes["time"] for k in kins]])
    W = np.hstack([block_bootstrap_weights([hi - lo], n_boot, rng, correlation_block(residual[lo:hi]))
                   for lo, hi in zip(bounds[:-1], bounds[1:])])
    slope = np.vstack([slope, _fit(W, m, x, y)[0]])
    nan = np.full(n_seg, np.nan)
    n_hat = np.where(fitted, slope[0], nan)
    alpha = (1.0 - confidence) / 2.0
    ci = np.full((n_seg, 2), np.nan)
    ci[fitted] = np.nanquantile(slope[1:, fitted], [alpha, 1.0 - alpha], axis=0).T
    speeds = np.where(m[:, fitted] > 0, np.exp(x[:, fitted]), np.nan)
    speed_range = np.full((n_seg, 2), np.nan)
    speed_range[fitted] = np.column_stack([np.nanmin(speeds, axis=0), np.nanmax(speeds, axis=0)])
    return ExponentFit(component=component, n=n_hat, n_ci=ci,
                       lambda_n=np.where(fitted, np.exp(intercept[0]), nan),
                       quadratic=fitted & (ci[:, 0] - ROUND_OFF <= 2.0) & (2.0 <= ci[:, 1] + ROUND_OFF),
                       speed_range=speed_range, samples=m.sum(axis=0).astype(int),
                       cases=[k.attrs["case"] for k in kins], confidence=confidence)


def read_exponents(path) -> dict:
    """Return the ``dragfit.exponent/1`` document of the file ``path`` (``dragfit identify --exponent``), checked."""
    return check_exponents(read_json_object(path, f"a speed-exponent fit ({SCHEMA}, as dragfit identify writes "
                                                  "it)"), path)


def check_exponents(doc, source) -> dict:
    """Return ``doc`` if it is a ``dragfit.exponent/1`` document: per component a fit with one row per
    segment (:data:`SEGMENT_FIELDS`, each segment once) or an ``error``; FormatError naming the field."""
    check_fields(doc, {"schema": Field("string", choices=(SCHEMA,), required=True), "F_N": Field("object"),
                       "F_T": Field("object")}, source)
    for c in ("N", "T"):
        fit = doc.get(f"F_{c}")
        if fit is None or "error" in fit:
            continue
        check_fields(fit, {"segments": Field("array", required=True)}, source, f"F_{c}.")
        seen = set()
        for k, row in enumerate(fit["segments"]):
            check_fields(row, SEGMENT_FIELDS, source, f"F_{c}.segments[{k}].")
            if row["segment"] in seen:
                raise FormatError(f"{source}: field 'F_{c}.segments[{k}].segment': segment {row['segment']} appears "
                                  "twice; expected one fit per segment")
            seen.add(row["segment"])
    return doc
def fit_exponents(kins: list[xr.Dataset], *, window: float = 0.2, **options) -> dict:
    """Return ``{"N": ExponentFit or FitError, "T": ...}``: both components' fits (a component no
    case informs, e.g. F_T of a straight arm, gets the FitError that says why)."""
    out = {}
    for c in ("N", "T"):
        try:
            out[c] = fit_exponent(kins, c, window=window, **options)
        except FitError as exc:
            out[c] = exc
    return out


def exponent_document(fits: dict, window: float, **extra) -> dict:
    """Return the ``dragfit.exponent/1`` document of :func:`fit_exponents`' result (JSON-ready).

    ``F_N``/``F_T``: each fit's :meth:`ExponentFit.summary`, or ``{"error": message}``; ``extra``
    (e.g. ``cases``, ``provenance``) is added as given.
    """
    doc = {"schema": SCHEMA, "transient_window_s": float(window)}
    for c in ("N", "T"):
        fit = fits[c]
        doc[f"F_{c}"] = {"error": str(fit)} if isinstance(fit, Exception) else fit.summary()
    return {**doc, **extra}
