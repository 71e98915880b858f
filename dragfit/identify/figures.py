"""Figures 5-8 of the paper, regenerated from an :class:`~dragfit.identify.pipeline.Identification`.

- Fig. 5: F_N,i and F_T,i per segment over the rotation angle, one file per case.
- Fig. 6: lambda_N,i per segment and angle, with the mean over angles, one file per case.
- Fig. 7: lambda~_N,i of every case and their average (with the least-squares intervals).
- Fig. 8: lambda~_T,i of the bent cases, their average, and the extrapolated segments.

PNG at 300 dpi; axes carry units, legends name the cases. Matplotlib is imported only here,
through ``matplotlib.figure.Figure`` (no pyplot state, no display needed).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from dragfit.atomic import save_figure

DPI = 300
_MARKERS = ("o", "s", "D", "^", "v", "P", "X", "<", ">", "*")


def _figure(width=6.4, height=4.0, **kwargs):
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), layout="constrained", **kwargs)


def _save(fig, path: Path) -> Path:
    return save_figure(fig, path, DPI)


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_") or "case"


def _label(result) -> str:
    return f"{result.case} ({result.configuration}, {result.omega:g} rad/s)"


def figure5(result, path, window: float | None = None) -> Path:
    """Write Fig. 5 for one case: F_N and F_T of every segment against the rotation angle.

    window : float, optional
        Transient window [s]; the angles it covers are shaded as left out.
    """
    from matplotlib import colormaps

    kin = result.kinematics
    angle = np.degrees(kin["theta"].values - kin["theta"].values[0] + kin["time"].values[0] * result.omega)
    fig = _figure(6.4, 6.0)
    axes = fig.subplots(2, 1, sharex=True)
    colours = colormaps["viridis"](np.linspace(0, 1, kin.sizes["segment"]))
    for k, seg in enumerate(kin["segment"].values):
        axes[0].plot(angle, kin["F_N"].sel(segment=seg).values, color=colours[k], label=f"segment {seg}")
        axes[1].plot(angle, kin["F_T"].sel(segment=seg).values, color=colours[k])
    axes[0].set_ylabel("normal force $F_N$ [N]")
    axes[1].set_ylabel("tangential force $F_T$ [N]")
    axes[1].set_xlabel("rotation angle $\\theta$ [deg]")
    axes[0].set_title(f"Fig. 5: segment forces, {_label(result)}")
    axes[0].legend(fontsize=7, ncol=2, loc="best")
    for ax in axes:
        ax.grid(alpha=0.3)
        if window:
            ax.axvspan(angle[0], np.degrees(window * abs(result.omega)), color="grey", alpha=0.2,
                       label="transient window (left out)")
    if window:
        axes[1].legend(fontsize=7, loc="best")
        after = kin["time"].values >= window
        if after.any():  # scale to the data used; the impulsive-start spike would flatten everything else
            for ax, name in zip(axes, ("F_N", "F_T")):
                values = kin[name].values[after]
                low, high = min(values.min(), 0.0), max(values.max(), 0.0)
                pad = 0.15 * (high - low or 1e-12)
                ax.set_ylim(low - pad, high + pad)
    return _save(fig, Path(path))


def figure6(result, path) -> Path:
    """Write Fig. 6 for one case: lambda_N per segment and angle, and its mean over angles."""
    lam = result.lambda_N.transpose("time", "segment")
    angle = np.degrees(lam["theta"].values - result.kinematics["theta"].values[0]
                       + result.kinematics["time"].values[0] * result.omega)
    fig = _figure()
    ax = fig.subplots()
    seg = lam["segment"].values
    points = ax.scatter(np.repeat(seg[None, :], lam.sizes["time"], axis=0).ravel(), lam.values.ravel(),
                        c=np.repeat(angle[:, None], seg.size, axis=1).ravel(), s=4, cmap="viridis",
                        label="per angle")
    ax.plot(seg, result.lambda_N_mean, "k--", linewidth=2.5, label="mean over angles")
    fig.colorbar(points, ax=ax, label="rotation angle $\\theta$ [deg]")
    ax.set_xlabel("segment (1 = base)")
    ax.set_ylabel("$\\lambda_N = -\\mathrm{sgn}(v_N)\\, F_N / v_N^2$ [kg/m]")
    ax.set_xticks(seg)
    ax.set_title(f"Fig. 6: normal coefficients, {_label(result)}")
    ax.legend(loc="best")
    ax.grid(alpha=0.3)
    return _save(fig, Path(path))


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
    ax.set_title("Fig. 7: normalised normal coefficients")
    ax.legend(fontsize=7, loc="best")
    ax.grid(alpha=0.3)
    return _save(fig, Path(path))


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
    ax.set_title("Fig. 8: normalised tangential coefficients")
    ax.legend(fontsize=7, loc="best")
    ax.grid(alpha=0.3)
    return _save(fig, Path(path))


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
