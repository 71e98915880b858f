"""The paper's simulation figures as PNG files: Fig. 9a/12 (snapshots with velocity arrows),
Fig. 9b (v_b(t)/L with the steady mean), Fig. 10 (V/L against A, psi, omega), Fig. 11 (V/L
against k and B) and the tethered axial force against offset (Fig. 14's comparison).

Every function writes one 300 dpi file atomically in the style of :mod:`dragfit.figstyle` and
returns its path; axes are in the units shown on them (degrees on the gait axes, as the paper
plots them). ``number``, where taken, is the paper's figure ("Fig. 9a") that the title starts with.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from dragfit.figstyle import save as _save, styled
from dragfit.stroke import PAPER_POWER_RATIO, stroke_durations


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


#: symbols of the gait parameters in titles
SYMBOLS = {"amplitude": "A", "offset": "ψ", "omega": "ω", "B": "B", "k": "k", "chi": "χ"}


def _title(number: str | None, text: str) -> str:
    return f"{number}: {text}" if number else text


def _gait_label(gait) -> str:
    d = gait.describe() if hasattr(gait, "describe") else {}
    parts = [f"A = {math.degrees(d['amplitude_rad']):.4g}°", f"ψ = {math.degrees(d['offset_rad']):.4g}°",
             f"ω = {math.degrees(d['omega_rad_s']):.4g}°/s"] if d else []
    if d.get("gait") == "undulation":
        parts += [f"B = {math.degrees(d['B_rad']):.4g}°", f"k = {d['k']:.3g}", f"χ = {math.degrees(d['chi_rad']):.4g}°"]
    return ", ".join(parts)


@styled
def plot_velocity(result, path, number: str | None = None) -> Path:
    """Fig. 9b: the body's axial velocity v_b(t)/L [1/s] against t [s], steady mean dashed."""
    plt = _pyplot()
    L = result.params.L
    fig, ax = plt.subplots(figsize=(6.4, 3.0))
    ax.plot(result.time, result.velocity[:, 0] / L, lw=1.2, label="$v_b(t)/L$")
    ax.axhline(result.V_over_L, color="red", ls="--", lw=1.2, label=f"V/L = {result.V_over_L:.3f} 1/s (steady)")
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("$v_b / L$ [1/s]")
    ax.set_title(_title(number, f"body axial velocity, {_gait_label(result.gait)}"))
    top = float(np.max(result.velocity[:, 0] / L))
    ax.set_ylim(min(0.0, float(np.min(result.velocity[:, 0] / L))) - 0.05 * top, 1.3 * top)  # room for the legend
    ax.legend(loc="upper right", ncol=2)
    fig.tight_layout()
    return _save(fig, path)


def snapshot_times(result, per_stroke: int = 3) -> np.ndarray:
    """Return the snapshot times [s] of the last full period: ``per_stroke`` in the power stroke
    (the first T / (r + 1), :mod:`dragfit.stroke`) and as many in the recovery, evenly inside each stroke."""
    T = result.gait.period
    power_s, recovery_s = stroke_durations(T, getattr(result.gait, "power_ratio", PAPER_POWER_RATIO))
    t0 = result.time[-1] + (result.time[1] - result.time[0]) - T
    frac = (np.arange(per_stroke) + 0.5) / per_stroke
    return np.concatenate([t0 + frac * power_s, t0 + power_s + frac * recovery_s])


@styled
def plot_snapshots(result, path, per_stroke: int = 3, number: str | None = None) -> Path:
    """Fig. 9a / 12: the mechanism at ``per_stroke`` instants of the power stroke (top row) and of
    the recovery (bottom row) of the last period, arrows for segment and body velocities.

    x is measured from the body centre at the first snapshot [mm]; every panel has the same
    limits, which hold the arms, the body and every arrow."""
    from dragfit.sim.swim import snapshot

    plt = _pyplot()
    times = snapshot_times(result, per_stroke)
    start = result.time[-1] + (result.time[1] - result.time[0]) - result.gait.period   # t_0: last period
    snap = snapshot(result, times)
    c, v, t, length = snap["centre"], snap["velocity"], snap["tangent"], snap["length"]
    mm = 1e3
    x0 = snap["body"][0, 0]
    vmax = np.abs(v).max()
    scale = 60.0 / vmax if vmax > 0 else 1.0                       # mm of arrow per m/s
    a, b = result.params.body_length, result.params.body_width
    corners = np.array([[a, b], [-a, b], [-a, -b], [a, -b], [a, b]]) / 2
    panels = []
    for k in range(len(times)):
        ends = np.stack([c[k] - 0.5 * length[:, None] * t[k], c[k] + 0.5 * length[:, None] * t[k]], 1)
        ct, st = math.cos(snap["body"][k][2]), math.sin(snap["body"][k][2])
        rect = corners @ np.array([[ct, st], [-st, ct]]) + c[k, 0]
        panels.append((ends, rect))
    # limits that hold every drawn thing: arm segments, body outline, and the arrow tips
    points = np.concatenate([np.concatenate([e[1:].reshape(-1, 2), r]) for e, r in panels]
                            + [(c + v * scale / mm)[..., :2].reshape(-1, 2)])
    (xlo, ylo), (xhi, yhi) = (points.min(axis=0) - [x0, 0]) * mm - 12, (points.max(axis=0) - [x0, 0]) * mm + 12
    fig, axes = plt.subplots(2, per_stroke, figsize=(7.2, 5.4), sharex=True, sharey=True, layout="constrained")
    for k, ax in enumerate(axes.ravel()):
        ends, rect = panels[k]
        cx, cy = (c[k, :, 0] - x0) * mm, c[k, :, 1] * mm
        for j in range(1, c.shape[1]):
            ax.plot((ends[j, :, 0] - x0) * mm, ends[j, :, 1] * mm, color="0.25", lw=2.5, solid_capstyle="round")
        ax.fill((rect[:, 0] - x0) * mm, rect[:, 1] * mm, color="0.8", ec="0.2")
        ax.quiver(cx, cy, v[k, :, 0] * scale, v[k, :, 1] * scale, color="tab:blue", angles="xy",
                  scale_units="xy", scale=1, width=0.006)
        stroke = "power stroke" if k < per_stroke else "recovery"
        ax.set_title(f"{stroke}, t = {times[k] - start:.3f} s", fontsize=8)
        ax.set_aspect("equal")
        ax.set_xlim(xlo, xhi)
        ax.set_ylim(ylo, yhi)
    for ax in axes[-1]:
        ax.set_xlabel("x from the first body centre [mm]")
    for ax in axes[:, 0]:
        ax.set_ylabel("y [mm]")
    fig.suptitle(_title(number, f"one period of the mechanism, {_gait_label(result.gait)}\n"
                                f"(t from the start of the period; arrows: velocity, {1e3 / scale:.3g} mm/s per mm)"))
    return _save(fig, path)


@styled
def plot_tethered_force(result, path) -> Path:
    """The fluid axial force on the held mechanism [mN] over one period [s], with its mean."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 3.0))
    ax.plot(result.time, result.force[:, 0] * 1e3, lw=1.2, label="axial force $F_x(t)$")
    ax.axhline(result.mean_axial_force * 1e3, color="red", ls="--",
               label=f"mean = {result.mean_axial_force * 1e3:.3g} mN")
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("axial force [mN] (positive forward)")
    ax.set_title(f"Tethered: {_gait_label(result.gait)}")
    ax.legend()
    fig.tight_layout()
    return _save(fig, path)


@styled
def plot_fig10(ds, path) -> Path:
    """Fig. 10: V/L [1/s] against A (lines: psi, at the lowest omega), against psi (lines: A),
    and against omega (lines: psi, at the middle A). ``ds``: a sculling sweep (amplitude,
    offset, omega)."""
    plt = _pyplot()
    V = ds["V_over_L"].transpose("amplitude", "offset", "omega").values
    A, psi, om = (np.degrees(ds[n].values) for n in ("amplitude", "offset", "omega"))
    fig, axes = plt.subplots(1, 3, figsize=(7.2, 3.0), sharey=True)
    for j, p in enumerate(psi):
        axes[0].plot(A, V[:, j, 0], "o-", label=f"ψ = {p:.0f}°")
    axes[0].set_xlabel("amplitude A [deg]")
    axes[0].set_title(f"(a) ω = {om[0]:.0f}°/s")
    for i, a in enumerate(A):
        axes[1].plot(psi, V[i, :, 0], "s-", label=f"A = {a:.0f}°")
    axes[1].set_xlabel("offset ψ [deg]")
    axes[1].set_title(f"(b) ω = {om[0]:.0f}°/s")
    mid = len(A) // 2
    for j, p in enumerate(psi):
        axes[2].plot(om, V[mid, j, :], "^-", label=f"ψ = {p:.0f}°")
    axes[2].set_xlabel("recovery angular speed ω [deg/s]")
    axes[2].set_title(f"(c) A = {A[mid]:.0f}°")
    axes[0].set_ylabel("V / L [1/s]")
    axes[0].set_ylim(bottom=0.0)  # from zero: the spread over A is a few % of V, not the whole axis
    for ax, where in zip(axes, ("lower left", "lower left", "lower right")):  # below the data: V from 0
        ax.legend(fontsize=6.5, loc=where, ncol=2)
    fig.suptitle(f"Fig. 10: sculling, mean steady velocity (coefficients: {ds.attrs.get('coefficients', '?')})")
    fig.tight_layout()
    return _save(fig, path)


@styled
def plot_fig11(ds, path, sculling_V_over_L: float | None = None) -> Path:
    """Fig. 11: V/L [1/s] against k (lines: B) of an undulation sweep (dims B, k; others of
    length 1), with sculling alone at the same A, psi, omega dashed when given."""
    plt = _pyplot()
    other = [d for d in ds["V_over_L"].dims if d not in ("B", "k")]
    V = ds["V_over_L"].isel({d: 0 for d in other}).transpose("B", "k")
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for i, B in enumerate(np.degrees(ds["B"].values)):
        ax.plot(ds["k"].values, V.values[i], "o-", label=f"B = {B:.0f}°")
    if sculling_V_over_L is not None:
        ax.axhline(sculling_V_over_L, color="k", ls="--", label="sculling alone")
    ax.set_xlabel("wavelengths on the arm k [-]")
    ax.set_ylabel("V / L [1/s]")
    units = {"rad": ("°", math.degrees), "rad/s": ("°/s", math.degrees)}
    label = ", ".join(f"{SYMBOLS.get(d, d)} = "
                      f"{units.get(ds[d].attrs.get('units'), ('', float))[1](float(ds[d].values[0])):.4g}"
                      f"{units.get(ds[d].attrs.get('units'), ('', float))[0]}" for d in other)
    ax.set_title(f"Fig. 11: sculling with undulation, {label}")
    ax.legend()
    fig.tight_layout()
    return _save(fig, path)


@styled
def plot_tethered_offset(ds, path) -> Path:
    """Fig. 14's comparison: the tethered mean axial force [mN] against offset [deg], one line
    per amplitude. ``ds``: a tethered sculling sweep (amplitude, offset; omega of length 1)."""
    plt = _pyplot()
    F = ds["mean_axial_force"].isel(omega=0).transpose("amplitude", "offset").values
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for i, A in enumerate(np.degrees(ds["amplitude"].values)):
        ax.plot(np.degrees(ds["offset"].values), F[i] * 1e3, "o-", label=f"A = ±{A:.0f}°")
    ax.set_xlabel("offset ψ [deg]")
    ax.set_ylabel("mean axial force [mN] (positive forward)")
    ax.set_ylim(bottom=min(0.0, float(np.nanmin(F)) * 1e3 * 1.1))  # from zero, as Fig. 10
    ax.set_title(f"Fig. 14: tethered sculling, recovery {math.degrees(float(ds['omega'].values[0])):.3g}°/s, "
                 "power stroke 6× faster")
    ax.legend()
    fig.tight_layout()
    return _save(fig, path)


@styled
def plot_sweep(ds, directory) -> list[Path]:
    """Write the figure that fits a sweep: Fig. 10 (sculling over A, psi, omega), Fig. 11
    (undulation over B, k), the tethered force against offset, or V/L against each swept
    parameter otherwise. Returns the paths."""
    directory = Path(directory)
    swept = [d for d in ds.dims if ds.sizes[d] > 1]
    if ds.attrs.get("tethered") and "offset" in swept:
        return [plot_tethered_offset(ds, directory / "tethered_force_vs_offset.png")]
    if ds.attrs.get("gait") == "sculling" and {"amplitude", "offset", "omega"} <= set(swept):
        return [plot_fig10(ds, directory / "fig10.png")]
    if ds.attrs.get("gait") == "undulation" and {"B", "k"} <= set(swept):
        return [plot_fig11(ds, directory / "fig11.png")]
    plt = _pyplot()
    var = "mean_axial_force" if ds.attrs.get("tethered") else "V_over_L"
    paths = []
    for d in swept:
        fig, ax = plt.subplots(figsize=(6, 4))
        line = ds[var].mean(dim=[x for x in ds.dims if x != d])
        unit = ds[d].attrs.get("units", "")
        x = np.degrees(ds[d].values) if unit in ("rad", "rad/s") else ds[d].values
        ax.plot(x, line.values, "o-")
        ax.set_xlabel(f"{d} [{'deg' if unit == 'rad' else 'deg/s' if unit == 'rad/s' else unit}]")
        ax.set_ylabel(f"{var} [{ds[var].attrs.get('units', '')}] (mean over the other parameters)")
        ax.grid(alpha=0.3)
        fig.tight_layout()
        paths.append(_save(fig, directory / f"sweep_{d}.png"))
    return paths
