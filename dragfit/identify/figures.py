"""Figures 5-8 of the paper, regenerated from an :class:`~dragfit.identify.pipeline.Identification`.

- Fig. 5: F_N,i and F_T,i per segment over the rotation angle, one file per case.
- Fig. 6: lambda_N,i per segment and angle, with the mean over angles, one file per case.
- Fig. 7: lambda~_N,i of every case and their average (with the least-squares intervals).
- Fig. 8: lambda~_T,i of the bent cases, their average, and the extrapolated segments.

PNG at 300 dpi in the style of :mod:`dragfit.figstyle`; axes carry units, legends name the
cases. Matplotlib is imported only here, through ``matplotlib.figure.Figure`` (no pyplot state,
no display needed).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from dragfit.figstyle import save as _save, styled

_MARKERS = ("o", "s", "D", "^", "v", "P", "X", "<", ">", "*")
#: width of a segment's slot in Fig. 6 over which its per-angle points spread, by angle [segments]
SPREAD = 0.7


def _figure(width=6.4, height=4.0, **kwargs):
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), layout="constrained", **kwargs)


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_") or "case"


def _label(result) -> str:
    return f"{result.case} ({result.configuration}, {result.omega:g} rad/s)"


def _angle(result, theta) -> np.ndarray:
    """Return the rotation angle [deg] from the impulsive start of ``theta`` [rad]."""
    kin = result.kinematics
    return np.degrees(theta - kin["theta"].values[0] + kin["time"].values[0] * result.omega)


@styled
def figure5(result, path, window: float | None = None) -> Path:
    """Write Fig. 5 for one case: F_N and F_T [mN] of every segment against the rotation angle [deg].

    Left column: the start-up at full scale (the impulsive-start peak); right column: the whole
    rotation, scaled to the part the fit uses.

    window : float, optional
        Transient window [s]; the angles it covers are shaded and labelled as left out.
    """
    from matplotlib import colormaps
    from matplotlib.transforms import blended_transform_factory

    kin = result.kinematics
    angle = _angle(result, kin["theta"].values)
    shaded = np.degrees(window * abs(result.omega)) if window else None
    # the impulsive-start peak lasts a few steps: a tenth of the window shows it and its decay
    limit = 0.1 * shaded if shaded else angle[0] + 0.01 * (angle[-1] - angle[0])
    startup = np.arange(angle.size) < max(np.searchsorted(angle, limit, side="right"), 5)  # 5 samples at least
    fitted = kin["time"].values >= (window or 0.0)
    fig = _figure(7.2, 5.4)
    axes = fig.subplots(2, 2, sharex="col", width_ratios=[1, 3])
    colours = colormaps["viridis"](np.linspace(0, 1, kin.sizes["segment"]))
    for row, (name, label) in enumerate((("F_N", "normal force $F_N$ [mN]"), ("F_T", "tangential force $F_T$ [mN]"))):
        mN = kin[name].transpose("time", "segment").values * 1e3
        left, right = axes[row]
        for k, seg in enumerate(kin["segment"].values):
            left.plot(angle[startup], mN[startup, k], color=colours[k])
            right.plot(angle, mN[:, k], color=colours[k], label=f"{seg}" if row == 0 else None)
        low, high = min(mN[fitted].min(), 0.0), max(mN[fitted].max(), 0.0)
        pad = 0.08 * (high - low or 1e-12)
        right.set_ylim(low - pad, high + pad)
        left.set_ylabel(label)
        for ax in (left, right):
            ax.axhline(0.0, color="0.5", lw=0.6)
            if shaded:  # the start-up panel lies inside the window: its label goes in its middle
                ax.axvspan(angle[0], shaded, color="grey", alpha=0.2, lw=0)
                where = (ax.transAxes, 0.5) if ax is left else (ax.transData, 0.5 * (angle[0] + shaded))
                # on a light box at the band's top, so the curves it crosses do not hide it
                ax.text(where[1], 0.97, "transient window, left out", rotation=90, ha="center", va="top",
                        fontsize=6.5, color="0.25", in_layout=False,
                        bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.8, "pad": 1.0},
                        transform=blended_transform_factory(where[0], ax.transAxes))
    axes[0, 0].set_xlim(angle[0], angle[startup][-1])
    axes[0, 0].set_title("start-up, full scale")
    axes[0, 1].set_title("whole rotation, scaled to the fitted part")
    for ax in axes[1]:
        ax.set_xlabel("rotation angle $\\theta$ [deg]")
    fig.legend(loc="outside right center", title="segment")
    fig.suptitle(f"Fig. 5: segment forces, {_label(result)}")
    return _save(fig, Path(path))


@styled
def figure6(result, path) -> Path:
    """Write Fig. 6 for one case: lambda_N [kg/m] per segment and angle, and its mean over angles.

    Each segment's per-angle values spread across its slot from left (first angle) to right
    (last), so that they do not hide each other in one vertical strip.
    """
    lam = result.lambda_N.transpose("time", "segment")
    angle = _angle(result, lam["theta"].values)
    fig = _figure()
    ax = fig.subplots()
    seg = lam["segment"].values
    span = np.ptp(angle) or 1.0
    x = seg[None, :] + SPREAD * ((angle[:, None] - angle.min()) / span - 0.5)
    points = ax.scatter(x.ravel(), lam.values.ravel(), c=np.repeat(angle[:, None], seg.size, axis=1).ravel(),
                        s=2, cmap="viridis", label="per angle (left to right: increasing $\\theta$)")
    ax.plot(seg, result.lambda_N_mean, "k--", marker="_", markersize=14, linewidth=1.5, label="mean over angles")
    fig.colorbar(points, ax=ax, label="rotation angle $\\theta$ [deg]")
    ax.set_xlabel("segment (1 = base)")
    ax.set_ylabel("$\\lambda_N = -\\mathrm{sgn}(v_N)\\, F_N / v_N^2$ [kg/m]")
    ax.set_xticks(seg)
    ax.set_title(f"Fig. 6: normal coefficients, {_label(result)}")
    ax.legend(loc="upper right")
    return _save(fig, Path(path))


@styled
def figure7(ident, path) -> Path:
    """Write Fig. 7: lambda~_N of every case, their average and the least-squares intervals."""
    fig = _figure()
    ax = fig.subplots()
    n = ident.lambda_N_norm.size
    seg = np.arange(1, n + 1)
    for k, result in enumerate(ident.cases):
        ax.plot(seg, result.lambda_N_norm, _MARKERS[k % len(_MARKERS)], fillstyle="none", label=_label(result))
    ax.plot(seg, ident.lambda_N_norm, "k--", linewidth=2, label="average over cases")
    ci = ident.lsq.lambda_N_norm_ci
    ax.errorbar(seg + 0.15, ident.lsq.lambda_N_norm, yerr=np.abs(ci.T - ident.lsq.lambda_N_norm), fmt="none",
                ecolor="grey", capsize=2, label=f"joint least squares, {ident.lsq.confidence:.0%} interval")
    ax.set_xlabel("segment (1 = base)")
    ax.set_ylabel("$\\tilde\\lambda_N = \\lambda_N / c_i$ [kg/m]")
    ax.set_xticks(seg)
    ax.set_yscale("log")  # segments 1 to 10 span two decades; a linear axis flattens 7-10 to zero
    ax.set_title("Fig. 7: normalised normal coefficients")
    ax.legend(loc="upper right")
    return _save(fig, Path(path))


@styled
def figure8(ident, path) -> Path:
    """Write Fig. 8: lambda~_T of the bent cases, the average, and the extrapolated segments (dotted)."""
    fig = _figure()
    ax = fig.subplots()
    n = ident.lambda_T_norm.size
    seg = np.arange(1, n + 1)
    for k, result in enumerate(ident.cases):
        if result.lambda_T is not None:
            ax.plot(result.tangential_segments, result.lambda_T_norm, _MARKERS[k % len(_MARKERS)],
                    fillstyle="none", label=_label(result))
    source = ident.table.segments["lambda_T_source"].to_numpy()
    cfd = source == "cfd"
    if cfd.any():
        ax.plot(seg[cfd], ident.lambda_T_norm[cfd], "k-", linewidth=2, label="average over bent cases")
    ax.plot(seg, np.where(cfd, np.nan, ident.lambda_T_norm), "k:", linewidth=2, marker=".",
            label=f"extrapolated, $\\tilde\\lambda_N / r$, r = {ident.ratio:.3g}")
    ci = ident.lsq.lambda_T_norm_ci
    ax.errorbar(seg + 0.15, ident.lsq.lambda_T_norm, yerr=np.abs(ci.T - ident.lsq.lambda_T_norm), fmt="none",
                ecolor="grey", capsize=2, label=f"joint least squares, {ident.lsq.confidence:.0%} interval")
    ax.set_xlabel("segment (1 = base)")
    ax.set_ylabel("$\\tilde\\lambda_T = \\lambda_T / c_i$ [kg/m]")
    ax.set_xticks(seg)
    ax.set_yscale("log")  # as Fig. 7: three decades from segment 1 to 10
    ax.set_title("Fig. 8: normalised tangential coefficients")
    ax.legend(loc="lower left")
    return _save(fig, Path(path))


def angle_spread(result) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return ``(low, high, mean)`` : (n,) float of each segment's lambda_N over the angles after the window. [kg/m]"""
    lam = result.lambda_N.transpose("time", "segment").values
    return lam.min(axis=0), lam.max(axis=0), np.asarray(result.lambda_N_mean, dtype=float)


def angle_spread_words(result) -> str:
    """Return what Fig. 6 shows of one case in numbers: how far lambda_N moves over the angles, per segment."""
    low, high, mean = angle_spread(result)
    rel = (high - low) / mean
    k_max, k_min = int(np.argmax(rel)), int(np.argmin(rel))
    std = result.lambda_N.transpose("time", "segment").values.std(axis=0) / mean
    return (f"Here λ_N ranges over the angles by {100 * rel[k_min]:.0f} % of its mean (segment {k_min + 1}) to "
            f"{100 * rel[k_max]:.0f} % (segment {k_max + 1}: {low[k_max]:.3g} to {high[k_max]:.3g} kg/m), "
            f"{100 * float(np.median(rel)):.0f} % in the median segment; its standard deviation over the angles is "
            f"{100 * float(np.median(std)):.0f} % of the mean in the median segment.")


def figure_facts(ident) -> dict[str, dict]:
    """Return ``{figure file stem: facts}`` of the figures whose captions quote the data (Fig. 6's spread)."""
    return {f"fig6_lambda_N_{_slug(result.case)}": {"spread": angle_spread_words(result)} for result in ident.cases}


def write_figures(ident, folder) -> list[Path]:
    """Write Figs. 5 and 6 for every case and Figs. 7 and 8 into ``folder``; return the files."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for result in ident.cases:
        written.append(figure5(result, folder / f"fig5_forces_{_slug(result.case)}.png",
                               ident.table.method.get("transient_window_s")))
        written.append(figure6(result, folder / f"fig6_lambda_N_{_slug(result.case)}.png"))
    written.append(figure7(ident, folder / "fig7_lambda_N_norm.png"))
    written.append(figure8(ident, folder / "fig8_lambda_T_norm.png"))
    return written
