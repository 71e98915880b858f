"""Agreement metrics between the drag model's forces and the CFD forces (pure functions).

With a constant rotation rate the CFD force on a segment is nearly constant in time, so the
usual (centred) R^2 of one segment's time series divides by an almost-zero variance and says
nothing. Per segment, dragfit therefore reports the *uncentred* coefficient of determination
1 - sum(res^2) / sum(obs^2) (the fraction of the force's mean square the model reproduces),
the normalised RMS error and the mean bias; the centred R^2 is reported per case, pooled over
segments and times, where the spread along the arm gives it meaning.
"""

from __future__ import annotations

import numpy as np

from dragfit.errors import FitError


def _pair(predicted, observed):
    p, o = np.asanyarray(predicted, dtype=float), np.asanyarray(observed, dtype=float)
    if p.shape != o.shape:
        raise ValueError(f"predicted {p.shape} and observed {o.shape} differ in shape")
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(o))):
        raise FitError("validation: non-finite force samples")
    return p, o


def rms(x, axis=None):
    """Return the root mean square of ``x`` along ``axis``. [units of x]"""
    return np.sqrt(np.mean(np.square(x), axis=axis))


def nrmse(predicted, observed, axis=None):
    """Return RMS(predicted - observed) / RMS(observed) along ``axis``. [-]

    predicted, observed : (..., k) float
        Model and CFD samples, same shape. [N]
    """
    p, o = _pair(predicted, observed)
    scale = rms(o, axis)
    return rms(p - o, axis) / np.where(scale > 0, scale, np.nan)


def bias(predicted, observed, axis=None):
    """Return mean((predicted - observed) sgn(observed)) / RMS(observed) along ``axis``. [-]

    Positive where the model over-predicts the force's magnitude, whatever its sign (drag forces
    are negative along the motion).
    """
    p, o = _pair(predicted, observed)
    scale = rms(o, axis)
    return np.mean((p - o) * np.sign(o), axis=axis) / np.where(scale > 0, scale, np.nan)


def r2_uncentred(predicted, observed, axis=None):
    """Return 1 - sum((p - o)^2) / sum(o^2) along ``axis``. [-] (1 for an exact model)"""
    p, o = _pair(predicted, observed)
    total = np.sum(np.square(o), axis=axis)
    return 1.0 - np.sum(np.square(p - o), axis=axis) / np.where(total > 0, total, np.nan)


def r2(predicted, observed):
    """Return the centred coefficient of determination over all samples. [-]

    Raises FitError when the observations have no spread (R^2 is undefined there).
    """
    p, o = _pair(predicted, observed)
    total = np.sum(np.square(o - o.mean()))
    if not total > 0:
        raise FitError("validation: observed forces have no spread; the centred R^2 is undefined")
    return 1.0 - np.sum(np.square(p - o)) / total


def skill(predicted, baseline, observed):
    """Return 1 - MSE(predicted) / MSE(baseline) against ``observed``. [-]

    1: exact; 0: no better than the baseline; negative: worse. The baseline here is the
    strip-theory table, which uses no CFD at all.
    """
    p, o = _pair(predicted, observed)
    b, _ = _pair(baseline, observed)
    mse_b = np.mean(np.square(b - o))
    return 1.0 - np.mean(np.square(p - o)) / mse_b if mse_b > 0 else float("nan")


def grid_maximum(grid, values) -> tuple[float, str | None]:
    """Return ``(grid point of the largest value, edge)``: ``edge`` is ``"lower"`` or ``"upper"``
    when that point is the first or last of the grid (the curve may still rise beyond it: no
    peak is located), else None.

    grid : (n,) float, increasing; values : (n,) float.
    """
    grid, values = np.asarray(grid, dtype=float), np.asarray(values, dtype=float)
    k = int(np.argmax(values))
    edge = "lower" if k == 0 else "upper" if k == grid.size - 1 else None
    return float(grid[k]), (edge if grid.size > 1 else None)


def describe_maximum(grid, values, unit: str, name: str) -> str:
    """Return where ``values`` is largest over ``grid``, in words: ``"peak at 30 deg"``, or, at an
    edge, ``"largest at the grid's upper edge, 35 deg (grid 20-35 deg): no peak inside the grid"``.

    unit : the grid's unit (``deg``); name : the grid's quantity, for the message (``offset``).
    """
    where, edge = grid_maximum(grid, values)
    if edge is None:
        return f"peak at {name} {where:g} {unit}"
    return (f"largest at the grid's {edge} edge, {name} {where:g} {unit} (grid {min(grid):g}-{max(grid):g} {unit}): "
            "no peak inside the grid")


def peak_cell(where: float, grid, unit: str = "") -> str:
    """Return the grid point ``where`` of a curve's maximum for a table cell: ``30``, or ``60 (grid edge:
    no peak)`` when ``where`` is the first or last point of ``grid``; ``unit`` follows the number."""
    return f"{where:g}{' ' + unit if unit else ''}" + (" (grid edge: no peak)" if where in (min(grid), max(grid)) else "")
