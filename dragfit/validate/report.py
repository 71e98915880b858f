"""Validation figures and the Markdown report (issue 7)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

from dragfit.atomic import atomic_write
from dragfit.coefficients import table_models
from dragfit.figstyle import save
from dragfit.identify import case_kinematics
from dragfit.markdown import pipe_table
from dragfit.validate.compare import case_series
from dragfit.validate.metrics import grid_maximum, peak_cell
from dragfit.validate.whole_force import prediction


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "-", text).strip("-") or "case"


def plot_histories(ds, lambda_N, lambda_T, path) -> Path:
    """Write CFD (solid) and model (dashed) F_N, F_T per segment against the rotation angle; return the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    series = case_series(ds, lambda_N, lambda_T)
    angle = np.degrees(series["theta"].values)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharex=True)
    colours = plt.get_cmap("viridis")(np.linspace(0, 0.95, series.sizes["segment"]))
    for ax, comp in zip(axes, ("F_N", "F_T")):
        for k, segment in enumerate(series["segment"].values):
            ax.plot(angle, series[f"{comp}_cfd"].values[:, k] * 1e3, color=colours[k], lw=1.2,
                    label=f"seg {segment}" if comp == "F_N" else None)
            ax.plot(angle, series[f"{comp}_model"].values[:, k] * 1e3, color=colours[k], lw=1.0, ls="--")
        ax.set_xlabel("rotation angle θ [deg]")
        ax.set_ylabel(f"{comp.replace('_', '_')} [mN]")
        ax.set_title(f"{comp}: CFD (solid) vs drag model (dashed)")
        ax.axhline(0, color="k", lw=0.5)
        ax.grid(alpha=0.3)
    # limits from the last 80 % of the run, so the impulsive-start spike does not flatten the rest
    steady = slice(series.sizes["time"] // 5, None)
    for ax, comp in zip(axes, ("F_N", "F_T")):
        values = np.concatenate([series[f"{comp}_{k}"].values[steady].ravel() for k in ("cfd", "model")]) * 1e3
        lo, hi = min(values.min(), 0.0), max(values.max(), 0.0)
        pad = 0.15 * (hi - lo) or 1.0
        ax.set_ylim(lo - pad, hi + pad)
    axes[0].legend(ncol=2, fontsize=7, loc="lower right")
    fig.suptitle(f"case {series.attrs['case']} ({series.attrs['configuration']}, "
                 f"ω = {series.attrs['omega_rad_s']:g} rad/s)")
    fig.tight_layout()
    return _save(fig, path)


def plot_errors(result: dict, path) -> Path:
    """Write the per-segment NRMSE of F_N and F_T for every case as grouped bars; return the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cases = result["cases"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=False)
    width = 0.8 / len(cases)
    for ax, comp in zip(axes, ("F_N", "F_T")):
        for j, case in enumerate(cases):
            seg = np.array([s["segment"] for s in case["segments"]])
            err = np.array([np.nan if s[comp]["nrmse"] is None else s[comp]["nrmse"] for s in case["segments"]])
            ax.bar(seg + (j - (len(cases) - 1) / 2) * width, err, width, label=case["case"])
        ax.set_xlabel("segment (1 = base)")
        ax.set_ylabel(f"NRMSE of {comp} [-]")
        ax.set_title(f"{comp}: RMS(model - CFD) / RMS(CFD)")
        ax.set_xticks(seg)
        ax.grid(alpha=0.3, axis="y")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


#: Column headings of the sculling table's models.
MODEL_NAMES = {"law1": "law (1)", "law1+coupling": "law (1) + coupling", "law1+added_mass": "law (1) + added mass",
               "law1+coupling+added_mass": "law (1) + coupling + added mass", "law1+memory": "law (1) + memory",
               "wake": "wake model (present)", "law1+inflow": "law (1) + inflow", "inflow": "inflow model",
               "law_n": "fitted |v|^n law"}
#: The tangential laws held out (dragfit.validate.tangential), as the report names them.
TANGENTIAL_NAMES = {"law1": "law (1)", "law1_coupling": "law (1) + coupling", "blasius_coupling": "|v_T|^1.5 + coupling",
                    "fitted_n_coupling": "fitted n_T + coupling"}
#: Line style and label of the fitted-exponent model in the sculling figure.
FITTED_STYLE = {"law_n": ("tab:olive", "-.", MODEL_NAMES["law_n"])}


def _peak_label(offsets, thrust) -> str:
    """Return a legend's note on where a thrust curve is largest: a peak, or the grid's edge (no peak)."""
    where, edge = grid_maximum(offsets, thrust)
    return f"peak {where:g}°" if edge is None else f"largest at the grid's edge, {where:g}°"
def plot_water_velocity(datasets, table, path) -> Path:
    """Write the figure behind the wake model: the water velocity law (1) needs to reproduce the CFD.

    Per sculling case and segment, u = v_N + sgn(F) sqrt(|F| / lambda_N) [m/s] with F the CFD's F_N less
    the table's added-mass force, over the cycles after the first (ramps left out), in units of the
    recovery's speed omega r against time as a fraction of the period: runs at different amplitudes
    collapse when time is measured in strokes (docs/model.md section 4). The lines: the same
    velocity from the force of the table's best model's memory (state u_w), v_N - (v_N - u_w) / (1 - alpha).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    model = table_models(table).get(table.laws.get("best")) if table.laws else None
    model = model if model is not None and model.memory else None
    fig, axes = plt.subplots(1, len(datasets), figsize=(6.5 * len(datasets), 4.4), squeeze=False)
    mass = np.zeros(table.n_segments) if table.added_mass_N is None else np.nan_to_num(table.added_mass_N)
    for ax, ds in zip(axes[0], datasets):
        kin = case_kinematics(ds)
        t, T = kin["time"].values, float(kin.attrs["period_s"])
        keep = (t >= T) & (kin["omega_dot"].values == 0)
        F = kin["F_N"].values + mass * kin["dvdt_N"].values
        v = kin["velocity_N"].values
        u = v + np.sign(F) * np.sqrt(np.abs(F) / table.lambda_N)
        scale = float(kin.attrs["omega_rad_s"]) * np.hypot(kin["centre_x"].values, kin["centre_y"].values)
        colours = plt.get_cmap("viridis")(np.linspace(0, 0.9, 3))
        state = model.state(kin) if model is not None else None
        for segment, colour in zip((3, 6, 9), colours):
            k = segment - 1
            ax.plot((t[keep] - T) / T % 1.0, u[keep, k] / scale[k], ".", ms=1.5, color=colour, label=f"CFD, seg {segment}")
            if model is not None:
                alpha = float(model.memory_law.alpha[k])
                wake = state[:, k]
                # the model's force as law (1) would need it: the same u as the points (0 in a steady rotation)
                needed = v[:, k] - (v[:, k] - wake) / (1.0 - alpha)
                order = np.argsort((t[keep] - T) / T % 1.0)
                ax.plot(((t[keep] - T) / T % 1.0)[order], (needed[keep] / scale[k])[order], "-", lw=0.8,
                        color=colour, label=f"{MODEL_NAMES.get(model.name, model.name)}, seg {segment}")
        ax.set_xlabel("time in the cycle, t / T [-]")
        ax.set_ylabel("water velocity u / (ω r) [-]")
        ax.set_title(f"{kin.attrs['case']}: the water law (1) needs")
        ax.set_ylim(-6, 6)
        ax.grid(alpha=0.3)
    # one legend under the panels, in a size that survives the page width (the figure is 13 in wide and
    # shown at half that): inside each panel at 7 pt it covered the points and could not be read
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=12, markerscale=8, frameon=False)
    fig.tight_layout(rect=(0.0, 0.14, 1.0, 1.0))
    return _save(fig, path)


def plot_sculling(result: dict, ds, table, path) -> Path:
    """Write a sculling case's figure: thrust over the offset psi (as Fig. 14) and F_N(t) of three segments
    over the second cycle (at the drag's scale) and around the start of its power stroke (full scale)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from dragfit.identify import case_kinematics
    from dragfit.validate.sculling import sculling_models

    styles = {"cfd": ("k", "-", "CFD"), "law1": ("tab:blue", "--", "law (1)"),
              "law1+coupling+added_mass": ("tab:red", ":", "law (1) + coupling + added mass"),
              "wake": ("tab:purple", "-", "wake model (present)"), "inflow": ("tab:green", "-", "inflow model")}
    fig, (ax, bx, cx) = plt.subplots(1, 3, figsize=(15, 4.4))
    for key, (colour, ls, label) in {**styles, **FITTED_STYLE}.items():
        if key not in result["thrust_N"]:
            continue
        thrust = np.asarray(result["thrust_N"][key]) * 1e3
        ax.plot(result["thrust_offsets_deg"], thrust, color=colour, ls=ls, lw=1.5,
                label=f"{label} ({_peak_label(result['thrust_offsets_deg'], thrust)})")
    ax.set_xlabel("offset ψ [deg]")
    ax.set_ylabel("cycle-mean axial thrust of one arm [mN]")
    ax.set_title("tethered thrust over the offset (cf. Fig. 14)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")  # the curves rise to the right: the upper left is free
    kin = case_kinematics(ds)
    t = kin["time"].values
    fluid = sculling_models(table, kin)[0]
    series = {"cfd": kin["F_N"].values, **{k: fluid[k].forces(kin)[0] for k in styles if k in fluid}}
    T = result["period_s"]
    ramp = result["motion"]["ramp_s"]
    n = kin.sizes["segment"]
    shown = sorted({max(1, round(0.4 * n)), max(1, round(0.7 * n)), n})  # segments 4, 7, 10 of 10
    colours = plt.get_cmap("viridis")(np.linspace(0, 0.9, len(shown)))
    # (b) the second cycle at the drag's scale (the ramps' added-mass spikes run off it);
    # (c) the start of its power stroke, where the spikes are, at full scale
    windows = ((bx, (T, 2 * T), "F_N over cycle 2, at the drag's scale"),
               (cx, (T - 2 * ramp, T + 6 * ramp), "start of the power stroke: the ramp, full scale"))
    for axis, (lo, hi), title in windows:
        inside = (t >= lo) & (t <= hi)
        for segment, colour in zip(shown, colours):
            for key, (_, ls, label) in ((k, v) for k, v in styles.items() if k in series):
                axis.plot(t[inside], series[key][inside, segment - 1] * 1e3, color=colour, ls=ls, lw=1.0,
                          label=f"seg {segment}" if key == "cfd" else None)
        axis.set_title(title, fontsize=9)
        axis.set_xlabel("time [s]")
        axis.set_ylabel("F_N [mN]")
        axis.grid(alpha=0.3)
    inside = (t >= T) & (t <= 2 * T)
    columns = [k - 1 for k in shown]
    drag = np.abs(series["law1"][inside][:, columns]).max() * 1e3
    spike = np.abs(series["cfd"][inside][:, columns]).max() * 1e3
    bx.set_ylim(-1.6 * drag, 1.6 * drag)
    bx.text(0.98, 0.03, f"spikes up to {spike:.0f} mN clipped", transform=bx.transAxes, ha="right", fontsize=7)
    bx.legend(fontsize=7, title="black CFD, dashed law (1), dotted + coupling + added mass", title_fontsize=7)
    fig.suptitle(f"sculling case {result['case']}: A = {result['motion']['amplitude_deg']:g}°, "
                 f"ω = {result['motion']['omega_rad_s']:g} rad/s, added mass: {result['added_mass_source']}")
    fig.tight_layout()
    return _save(fig, path)


#: The offsets of the paper's Fig. 14, its axis. [deg]
FIG14_OFFSETS_DEG = (20.0, 35.0)


def plot_pair(series: list[dict], path) -> Path:
    """Write the two-arm rig's figure in the layout of the paper's Fig. 14: the pair's mean axial force [mN]
    over the offset psi [deg], one panel per amplitude, beside twice the isolated arm's (CFD) and law (1)'s."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(series), figsize=(5.2 * len(series), 4.2), squeeze=False, sharey=True)
    for ax, curve in zip(axes[0], series):
        psi = curve["offsets_deg"]
        ax.plot(psi, np.asarray(curve["pair_cfd_N"]) * 1e3, "ko-", lw=1.5, label="two-arm CFD (the pair)")
        isolated = [np.nan if v is None else v * 1e3 for v in curve["twice_isolated_cfd_N"]]
        ax.plot(psi, isolated, "s--", color="tab:orange", lw=1.2, label="2 × isolated arm, CFD")
        ax.plot(psi, np.asarray(curve["twice_law1_N"]) * 1e3, "^:", color="tab:blue", lw=1.2, label="2 × law (1)")
        title = (f"CFD at one offset only, ψ = {psi[0]:g}°: no curve" if len(psi) == 1 else peak_words(curve))
        ax.set_title(f"A = {curve['amplitude_deg']:g}° ({curve['resolution']}): {title}", fontsize=9)
        peak = curve.get("peak")
        if peak is not None and peak.get("band_deg"):
            ax.axvspan(*peak["band_deg"], color="0.85", zorder=0, label="the CFD peak's band")
        # the paper's Fig. 14 axis, 20-35 deg (widened to the offsets computed): a single point once sat
        # alone on a 28.5-31.5 deg axis, which looked like a curve's close-up
        ax.set_xlim(min(FIG14_OFFSETS_DEG[0], min(psi)) - 2.5, max(FIG14_OFFSETS_DEG[1], max(psi)) + 2.5)
        ax.set_xlabel("offset ψ [deg]")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("mean axial force of the pair [mN]")
    axes[0][0].legend(fontsize=8)
    fig.suptitle("two-arm rig (cf. Fig. 14)", fontsize=11)
    fig.tight_layout()
    return _save(fig, path)


def pair_markdown(two_arm: dict, figure: str | None) -> list[str]:
    """Return the Markdown lines of the two-arm rig: each case's pair force beside the isolated arm's and law (1)'s."""
    lines = ["## The two-arm rig: the pair's mean axial force (cf. Fig. 14)", "",
             "The pair's cycle-mean axial (forward) force, twice the modelled arm's forward component over the "
             "cycles after the first, beside twice the isolated arm's (CFD, same motion) and twice law (1)'s.", "",
             "| case | level | A [deg] | ψ [deg] | tank | pair CFD [mN] | 2 × isolated CFD [mN] | isolated case | "
             "pair / (2 × isolated) | 2 × law (1) [mN] | power stroke [mN s] | recovery [mN s] |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for p in two_arm["pairs"]:
        iso = p["twice_isolated_axial_force_cfd_N"]
        strokes = p["pair_stroke_axial_impulse_cfd_N_s"]
        tank = "open water" if p["tank_m"] is None else "×".join(f"{v:g}" for v in p["tank_m"]) + " m"
        same = "" if iso is None else (" (same arm, level)" if p["isolated_like_for_like"] else " (another arm or level)")
        lines.append(f"| {p['case']} | {p.get('resolution')} | {p['amplitude_deg']:g} | {p['offset_deg']:g} | {tank} | "
                     f"{p['pair_axial_force_cfd_N'] * 1e3:.3f} | {'n/a' if iso is None else f'{iso * 1e3:.3f}'} | "
                     f"{p['isolated_case'] or 'none'}{same} | "
                     f"{'n/a' if iso is None else format(p['pair_over_twice_isolated'], '.3f')} | "
                     f"{p['pair_axial_force_law1_N'] * 1e3:.3f} | {strokes['power'] * 1e3:.3f} | "
                     f"{strokes['recovery'] * 1e3:.3f} |")
    for far in two_arm.get("far_plane", []):
        iso = far["isolated_arm_axial_force_cfd_N"]
        lines += ["", f"Far plane ({far['case']}, {far['resolution']}: the symmetry plane {far['spacing_m'] / 2:g} m from "
                  f"the pivot): one arm's mean axial force at ψ = {far['offset_deg']:g}° is "
                  f"{far['arm_axial_force_cfd_N'] * 1e3:.3f} mN"
                  + ("" if iso is None else f", the isolated arm's ({far['isolated_case']}) {iso * 1e3:.3f} mN "
                     f"({100 * (far['arm_axial_force_cfd_N'] / iso - 1):+.1f} %)") + "."]
    for curve in two_arm["series"]:
        lines += ["", f"A = {curve['amplitude_deg']:g}° ({curve['resolution']}): over ψ = "
                  f"{', '.join(f'{v:g}' for v in curve['offsets_deg'])}° the pair's CFD force is largest at ψ = "
                  f"{curve['peak_offset_deg']:g}°: {peak_words(curve)}."]
        factors = [(o, f, like) for o, f, like in zip(curve["offsets_deg"], curve.get("interaction", []),
                                                      curve.get("isolated_like_for_like", [])) if f is not None]
        if factors:
            lines += ["", "Interaction factor (the pair over twice the isolated arm"
                      + (", like for like: the same arm and level" if all(like for _, _, like in factors)
                         else "; not like for like where marked *") + "): "
                      + ", ".join(f"ψ = {o:g}° {f:.3f}{'' if like else '*'}" for o, f, like in factors) + "."]
    if figure:
        lines += ["", f"![two-arm rig]({figure})"]
    return lines + [""]


def plot_towed(study: dict, path) -> Path:
    """Write a towed series' figure: one arm's thrust T(U) [mN] over the towing speed U [m/s] for the CFD
    and every model, and the whole swimmer's force n_arms T + F_body with each self-propulsion speed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.3))
    U = np.asarray(study["speeds_m_s"])
    n = study["n_arms"]
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    ax.plot(U, np.asarray(study["thrust_N"]["cfd"]) * 1e3, "ko-", lw=1.8, ms=6, label="CFD (towed runs)", zorder=5)
    cfd = study["cfd"]
    bx.plot(U, np.asarray(cfd["whole_N"]) * 1e3, "ko-", lw=1.8, ms=6, label="CFD", zorder=5)
    for colour, (name, curve) in zip(colours, study["models"].items()):
        label = MODEL_NAMES.get(name, name)
        u = np.asarray(curve["speed_m_s"])
        keep = u <= 1.15 * U.max()
        ax.plot(u[keep], np.asarray(curve["arms_N"])[keep] / n * 1e3, "-", color=colour, lw=1.1,
                label=f"{label}: simulator, towed")
        ax.plot(U, np.asarray(study["thrust_N"][name]) * 1e3, "s", color=colour, ms=5, mfc="none",
                label=f"{label}: on the CFD's kinematics")
        bx.plot(u[keep], np.asarray(curve["whole_N"])[keep] * 1e3, "-", color=colour, lw=1.1, label=label)
        free = curve["free"]["V_m_s"]
        bx.axvline(free, color=colour, ls=":", lw=1.0)
    if cfd["crossing"] is not None:
        bx.axvline(cfd["crossing"]["speed_m_s"], color="k", ls="--", lw=1.2,
                   label=f"V_CFD = {cfd['crossing']['speed_m_s'] * 1e3:.1f} mm/s")
    for axis in (ax, bx):
        axis.axhline(0.0, color="0.5", lw=0.8)
        axis.set_xlabel("towing speed U [m/s]")
        axis.grid(alpha=0.3)
    ax.set_ylabel("one arm's cycle-mean axial force T(U) [mN]")
    bx.set_ylabel(f"whole swimmer: {n} T(U) − {study['body_lambda_kg_m']:g} U² [mN]")
    ax.legend(fontsize=6.5, ncol=1)
    bx.legend(fontsize=7, title="dotted: each model's free-swimming V", title_fontsize=7)
    fig.suptitle(f"towed sculling arm: A = {study['amplitude_deg']:g}°, ψ = {study['offset_deg']:g}°, "
                 f"ω = {study['omega_rad_s']:g} rad/s (level {study['resolution'] or 'n/a'})", fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def towed_markdown(study: dict, figure: str | None) -> list[str]:
    """Return the Markdown lines of one towed series: T(U) of the CFD and every model, the self-propulsion speeds."""
    models = list(study["models"])
    names = [MODEL_NAMES.get(m, m) for m in models]
    lines = [f"## The towed arm: thrust against towing speed (A = {study['amplitude_deg']:g}°, "
             f"ψ = {study['offset_deg']:g}°, ω = {study['omega_rad_s']:g} rad/s, level {study['resolution'] or 'n/a'})", "",
             "One arm's cycle-mean axial force T(U) (positive forward; cycles after the first) of the towed CFD runs "
             "and of every model on each run's own kinematics (the segments' velocities relative to the water), "
             "with the model over the CFD − 1 in brackets.", ""]
    rows = []
    for k, (u, case) in enumerate(zip(study["speeds_m_s"], study["cases"])):
        cells = [f"{u:g}", case["case"], f"{study['thrust_N']['cfd'][k] * 1e3:.3f}"]
        for m in models:
            e = study["errors"][m][k]
            cells.append(f"{study['thrust_N'][m][k] * 1e3:.3f}" + ("" if e is None else f" ({100 * e:+.0f} %)"))
        change = case["cycle_change_relative"]
        cells.append("n/a" if change is None else f"{100 * change:.1f} %")
        rows.append(cells)
    lines += pipe_table(["U [m/s]", "case", "CFD T [mN]", *(f"{n} [mN]" for n in names), "last two cycles differ"],
                        rows)
    cfd = study["cfd"]["crossing"]
    body = study["body_lambda_kg_m"]
    lines += ["", f"The self-propulsion speed: where {study['n_arms']} T(U) − {body:g} U² = 0 (the simulator's body "
              "law, docs/model.md section 5), linear between the bracketing towed speeds (the quadratic through "
              "three in brackets).", ""]
    if cfd is None:
        lines += ["The CFD's whole force does not change sign over the towed speeds: no self-propulsion speed inside "
                  "them.", ""]
    rows = [["CFD", "—", _speed(cfd), "—", "—"]]
    for m, n in zip(models, names):
        curve = study["models"][m]
        own, towed, free = curve["on_cfd_kinematics"]["crossing"], curve["towed_crossing"], curve["free"]
        error = None if cfd is None or own is None else own["speed_m_s"] / cfd["speed_m_s"] - 1
        rows.append([n, "n/a" if error is None else f"{100 * error:+.1f} %", _speed(own), _speed(towed),
                     f"{free['V_m_s']:.4f} (surge {free['surge_min_m_s']:.3f} to {free['surge_max_m_s']:.3f})"])
    lines += pipe_table(["", "V over V_CFD − 1", "V on the CFD's kinematics [m/s]", "V, simulator towed [m/s]",
                         "V, free swimmer [m/s]"], rows)
    lines += ["", "The simulator's towed V differs from the one on the CFD's kinematics by the stroke's rate "
              "ramps (the CFD's reversals take 5 % of the power stroke, the simulator's are instant) and the "
              "wake state; the free swimmer's V differs from the towed V by its surge within a cycle (a constant "
              "speed is what the towed construction assumes)."]
    if figure:
        lines += ["", f"![towed arm]({figure})"]
    return lines + [""]


def _speed(crossing: dict | None) -> str:
    if crossing is None:
        return "none in range"
    quadratic = crossing.get("quadratic_m_s")
    return f"{crossing['speed_m_s']:.4f}" + ("" if quadratic is None else f" ({quadratic:.4f})")


def peak_words(curve: dict) -> str:
    """Return where a two-arm curve peaks, in words: the located peak and its band, or the grid's edge."""
    peak = curve.get("peak")
    if peak is None:
        return f"largest at ψ = {curve['peak_offset_deg']:g}°, the grid's edge: no peak"
    band = peak.get("band_deg")
    return (f"peak at ψ = {peak['offset_deg']:.1f}°"
            + ("" if band is None else f" ({band[0]:.1f}–{band[1]:.1f}° with the level's ±"
                                       f"{100 * curve['thrust_band']:.1f} % thrust band)"))


def sculling_markdown(result: dict, figure: str) -> list[str]:
    """Return the Markdown lines of one sculling case."""
    mean, models = result["cycle_mean_force_cfd_N"], result["cycle_mean_force_model_N"]
    peak, at = result["thrust_peak_offset_deg"], result["thrust_at_cfd_peak_N"]
    lines = [f"## Sculling: {result['case']} (A = {result['motion']['amplitude_deg']:g}°, "
             f"ω = {result['motion']['omega_rad_s']:g} rad/s, {result['motion']['cycles']} cycles)", "",
             f"Compared over cycles {result['cycles_compared']}; added mass: {result['added_mass_source']}.", ""]
    keys = ("cfd", *models)
    rows = [["cycle-mean force F_x, F_y [mN]", *(f"{v[0] * 1e3:.4g}, {v[1] * 1e3:.4g}" for v in (mean, *models.values()))],
            ["thrust peak offset in 0-60° [deg]", *(peak_cell(peak[k], result["thrust_offsets_deg"]) for k in keys)],
            ["thrust maximum over all ψ [deg]", *(f"{result['thrust_max_offset_deg'][k]:.1f}" for k in keys)],
            [f"thrust at ψ = {peak['cfd']:g}° [mN]", *(f"{at[k] * 1e3:.4g}" for k in keys)]]
    rows += [[f"{stroke} stroke impulse J_x, J_y [mN s]", *(f"{values[k][0] * 1e3:.4g}, {values[k][1] * 1e3:.4g}"
                                                            for k in keys)]
             for stroke, values in result["impulse_per_stroke_N_s"].items()]
    # the whole force, model against CFD (docs/force-model-protocol.md section 6): each term's increment reads down a column
    errors = {k: v["errors"] for k, v in prediction(result)["models"].items()}
    rows += [[label, "–", *(f"{100 * errors[k][key]:.0f} %" for k in models)]
             for label, key in (("mean force error |ΔF| / |F_CFD|", "force_relative"),
                                ("power impulse error", "impulse_power_relative"),
                                ("recovery impulse error", "impulse_recovery_relative"),
                                ("thrust T(ψ) worst error, ψ = 0–90°", "thrust_worst_relative"))]
    lines += pipe_table(["", "CFD", *(MODEL_NAMES.get(k, k) for k in models)], rows)
    lines += ["", f"Axial thrust: {result['thrust_mapping']}.", ""]
    lines += pipe_table(["segment", *(f"NRMSE {c} {MODEL_NAMES.get(k, k)}" for c in ("F_N", "F_T") for k in models)],
                   [[s["segment"], *(_fmt(s[c][f"nrmse_{k}"]) for c in ("F_N", "F_T") for k in models)]
                    for s in result["segments"]])
    return lines + ["", f"![{result['case']}]({figure})", ""]


def _save(fig, path) -> Path:
    return save(fig, path)


def markdown(result: dict, figures: dict[str, str]) -> str:
    """Return the validation report as Markdown (figures referenced by relative path)."""
    lines = ["# Validation of the drag model against the CFD forces", "",
             f"Coefficient table: `{result['table']}`; transient window {result['transient_window_s']:g} s.",
             "Per segment: uncentred R² = 1 − Σres²/ΣF² (the centred R² of a nearly constant force is "
             "undefined), NRMSE = RMS(model − CFD)/RMS(CFD), bias = mean((model − CFD) sgn CFD)/RMS(CFD) (+: the model over-predicts the magnitude); "
             "coupling = mean|F_T,CFD − F_T,model| / mean|F_N,CFD|, the tangential force the decoupled "
             "law (1) cannot represent (Section IV-A).", ""]
    if result["leave_one_out"]:
        lines += ["## Out of sample: leave one case out (the headline)", "",
                  "Each case predicted by the table identified from the other cases; skill = 1 − MSE_table / "
                  "MSE_strip against the strip-theory table, which uses no CFD (1: exact, 0: no better, < 0: worse).",
                  ""]
        lines += pipe_table(["held out", "trained on", "NRMSE in sample", "NRMSE held out", "R² held out", "ratio",
                        "skill F_N", "skill F_T", "skill pooled"],
                       [[e["case"], ", ".join(e["trained_on"]), f"{e['nrmse_in_sample']:.3f}", _fmt(e["nrmse_held_out"]),
                         _fmt(e.get("r2_held_out")), _fmt(e["ratio"]), *(_fmt((e.get("skill_vs_strip") or {}).get(k))
                                                                        for k in ("F_N", "F_T", "pooled"))]
                        for e in result["leave_one_out"]])
        for e in result["leave_one_out"]:
            if e.get("error"):
                lines.append(f"\n{e['case']}: not identified ({e['error']})")
            if e.get("fallback"):
                cost = "; ".join(f"{c['case']} {c['nrmse_full_table']:.3f} → {c['nrmse_fallback_table']:.3f}"
                                 for c in e["fallback_cost"])
                lines.append(f"\n{e['case']} held out: {e['fallback']}. Its cost, the in-sample NRMSE of the "
                             f"training cases with the full table → the fallback table: {cost}.")
        lines.append("")
    if result.get("tangential_held_out"):
        lines += ["## Out of sample: the tangential law (each case held out)", "",
                  "F_T of the held-out case predicted by each candidate fitted on the other cases only; skill = "
                  "1 − MSE / MSE_strip of F_T. The coupling is the straight arm's normal-to-tangential force "
                  "κ̃_c c v_N² (Section IV-A): without a straight case in training it is not measured (0).", ""]
        lines += pipe_table(["held out", *TANGENTIAL_NAMES.values()],  # escapes the | of |v_T|^1.5
                            [[e["case"], *(_fmt(e["skill_F_T"].get(k)) for k in TANGENTIAL_NAMES)]
                             for e in result["tangential_held_out"]])
        lines.append("")
    lines += ["## In sample: the table against the cases it was fitted to", ""]
    for case in result["cases"]:
        arm = case["whole_arm"]
        sk = case.get("skill_vs_strip") or {}
        lines += [f"### {case['case']} ({case['configuration']}, ω = {case['omega_rad_s']:g} rad/s), in sample", "",
                  f"Skill against strip theory (in sample): F_N {_fmt(sk.get('F_N'))}, F_T {_fmt(sk.get('F_T'))}, "
                  f"pooled {_fmt(sk.get('pooled'))}.", "",
                  f"Pooled R² {case['r2_pooled']:.4f}, NRMSE {case['nrmse_pooled']:.3f}; whole-arm moment "
                  f"about the axis: CFD {arm['moment_cfd_mean_N_m'] * 1e3:.4g} mN m, model "
                  f"{arm['moment_model_mean_N_m'] * 1e3:.4g} mN m ({arm['moment_relative_error'] * 100:+.1f} %).", ""]
        lines += pipe_table(["segment", "F_N CFD [mN]", "F_N model [mN]", "R²u F_N", "NRMSE F_N", "bias F_N", "F_T CFD [mN]",
                        "F_T model [mN]", "NRMSE F_T", "coupling"],
                       [[s["segment"], f"{s['F_N']['cfd_mean_N'] * 1e3:.4g}", f"{s['F_N']['model_N'] * 1e3:.4g}",
                         _fmt(s["F_N"]["r2_uncentred"]), _fmt(s["F_N"]["nrmse"]), _fmt(s["F_N"]["bias"]),
                         f"{s['F_T']['cfd_mean_N'] * 1e3:.4g}", f"{s['F_T']['model_N'] * 1e3:.4g}", _fmt(s["F_T"]["nrmse"]),
                         f"{s['coupling_ratio']:.3f}"] for s in case["segments"]])
        lines += ["", f"![{case['case']}]({figures[case['case']]})", ""]
    if result["cases"]:
        lines += ["## Errors per segment", "", f"![errors]({figures['errors']})", ""]
    for case in result.get("sculling", []):
        lines += sculling_markdown(case, figures[case["case"]])
    if "two_arm" in result:
        lines += pair_markdown(result["two_arm"], figures.get("two_arm"))
    for k, study in enumerate(result.get("towed", [])):
        lines += towed_markdown(study, figures.get(f"towed_{k}"))
    return "\n".join(lines)


def _fmt(value) -> str:
    return "n/a" if value is None else f"{value:.3f}"


#: The files of the report that every validation writes (the figures are named after the cases).
REPORT_FILES = ("validation.json", "validation.md")


def write_report(result: dict, datasets, table, out_dir) -> dict[str, Path]:
    """Write ``validation.json``, ``validation.md`` and the figures into ``out_dir``; return the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figures = {}
    written = {}
    by_case = {str(ds.attrs.get("case")): ds for ds in datasets}
    for case in result["cases"]:
        name = f"validation_{_slug(case['case'])}.png"
        written[name] = plot_histories(by_case[case["case"]], table.lambda_N, table.lambda_T, out / name)
        figures[case["case"]] = name
    if result["cases"]:
        written["errors"] = plot_errors(result, out / "validation_errors.png")
        figures["errors"] = "validation_errors.png"
    for case in result.get("sculling", []):
        name = f"sculling_{_slug(case['case'])}.png"
        written[name] = plot_sculling(case, by_case[case["case"]], table, out / name)
        figures[case["case"]] = name
    if result.get("two_arm", {}).get("series"):
        written["two_arm"] = plot_pair(result["two_arm"]["series"], out / "two_arm.png")
        figures["two_arm"] = "two_arm.png"
    for k, study in enumerate(result.get("towed", [])):
        name = f"towed_{k + 1}.png"
        written[name] = plot_towed(study, out / name)
        figures[f"towed_{k}"] = name
    with atomic_write(out / REPORT_FILES[0]) as handle:
        json.dump(result, handle, indent=2, allow_nan=False)
    written["json"] = out / REPORT_FILES[0]
    with atomic_write(out / REPORT_FILES[1]) as handle:
        handle.write(markdown(result, figures))
    written["markdown"] = out / REPORT_FILES[1]
    return written


#: The caption of every figure of the demo report, by file name (without .png): the paper's
#: figure it regenerates, a short title, and what it shows and how to read it. ``{case}`` is the
#: case name taken from the file name. The order is the report's.
CAPTIONS = (
    (r"fig5_forces_(?P<case>.+)", "Fig. 5", "segment forces, {case}",
     "Normal force F_N (top) and tangential force F_T (bottom) [mN] on each of the ten segments against the "
     "rotation angle θ [deg] of case {case}. Left: the impulsive start at full scale; right: the whole "
     "rotation, scaled to the part after the shaded transient window, which the identification leaves out. "
     "Colour runs from segment 1 (base, dark) to 10 (tip, yellow). F_N < 0: the force opposes the motion."),
    (r"fig6_lambda_N_(?P<case>.+)", "Fig. 6", "normal coefficient per angle, {case}",
     "λ_N = −sgn(v_N) F_N / v_N² [kg/m] of each segment at each rotation angle after the transient window "
     "(points; colour and the left-to-right order within a segment's slot give the angle) and its mean over "
     "the angles (dashed), case {case}. A flat run of points: λ_N does not depend on the angle. {spread}"),
    (r"fig7_lambda_N_norm", "Fig. 7", "normalised normal coefficients",
     "λ̃_N = λ_N / c_i [kg/m] per segment for every case (markers), their average (dashed: the published "
     "table) and the joint least-squares estimate with its 95 % bootstrap interval (grey bars, drawn beside "
     "each segment). Log scale: the values fall by two decades from base to tip. Cases on one curve support "
     "the normalisation by the aspect factor c_i."),
    (r"fig8_lambda_T_norm", "Fig. 8", "normalised tangential coefficients",
     "λ̃_T = λ_T / c_i [kg/m]: measured on the bent arms' segments whose tangential velocity is large enough "
     "(markers; solid line: their average), extrapolated as λ̃_N / r on the other segments (dotted), with the "
     "joint least-squares 95 % intervals (grey). Log scale."),
    (r"fig09a_snapshots", "Fig. 9a", "sculling, snapshots of one period",
     "The two-arm mechanism (grey body, dark arms) at three instants of the power stroke (top) and of the "
     "recovery (bottom) of its last, periodic period, sculling with A = 20°, ψ = 30°, ω = 40°/s; arrows: the "
     "velocity of each segment centre and of the body (scale in the title). x is measured from the body "
     "centre at the first snapshot, so the body's advance over the period reads off the x axis."),
    (r"fig09b_velocity", "Fig. 9b", "sculling, body velocity",
     "The body's forward velocity v_b / L [1/s] from rest to the periodic steady state (solid) and its "
     "steady cycle mean V / L (dashed), for the gait of Fig. 9a. Each period: a sharp rise in the fast "
     "inward power stroke (T/7), then a slow decay in the recovery; v_b stays positive."),
    (r"fig10_sculling_sweep", "Fig. 10", "sculling, mean velocity over the gait parameters",
     "Steady mean velocity V / L [1/s] of sculling against (a) the amplitude A at ω = 40°/s (one line per "
     "offset ψ), (b) the offset ψ (one line per A) and (c) the recovery angular speed ω (one line per ψ, "
     "at the middle A). The y axes start at zero, so the size of each effect reads directly: A changes V "
     "by about a tenth, ω nearly proportionally."),
    (r"fig11_undulation_sweep", "Fig. 11", "sculling with undulation",
     "Steady mean velocity V / L [1/s] of sculling with a travelling wave toward the tips (eq. 4) against "
     "the number of wavelengths k on the arm, one line per undulation amplitude B; dashed: sculling alone "
     "at the same A, ψ, ω. Points above the dashed line: the undulation adds speed."),
    (r"fig12_snapshots", "Fig. 12", "sculling with undulation, snapshots",
     "As Fig. 9a for the best undulating gait of the paper's Fig. 12 (parameters in the title): the wave "
     "travels along the arms during both strokes."),
    (r"fig14_two_arm_cfd", "Fig. 14", "the two-arm rig in CFD",
     "The pair's cycle-mean axial force [mN] (positive forward) against the offset ψ [deg], one panel per "
     "amplitude: the two-arm CFD (one arm beside the pair's symmetry plane, 25 mm between the pivots; black), "
     "twice the isolated arm's CFD at the same motion (orange) and twice law (1)'s (blue). The panel's title "
     "says where the CFD is largest and whether that is at the edge of the offsets computed."),
    (r"fig14_tethered_force", "Fig. 14", "tethered thrust against offset",
     "Cycle-mean axial force [mN] (positive forward) on the mechanism held in place, against the offset ψ "
     "[deg], for two amplitudes. The paper's peak at ψ = 30° is not reproduced: with rigid straight arms "
     "under law (1) the thrust grows as sin ψ over this range (see the findings table)."),
    (r"towed_thrust_(?P<n>\d+)", "Towed", "the sculling arm towed through the water",
     "Left: one arm's cycle-mean axial force T(U) [mN] (positive forward) against the towing speed U [m/s]: the "
     "towed CFD runs (black), each model on the runs' own kinematics (open squares) and in the simulator's "
     "towed mode (lines: its periodic state, the stroke's reversals instant). Right: the whole swimmer's force, "
     "two arms' thrust less the body's drag 0.19 U²; where a curve crosses zero is that model's (or the "
     "CFD's, dashed) self-propulsion speed; dotted: each model's free-swimming speed, below the towed balance by "
     "the surge within a cycle."),
    (r"wake_water_velocity", "Wake", "the water velocity law (1) needs on the sculling runs",
     "The velocity u of the water each segment meets, u = v_N + sgn(F) √(|F| / λ_N), from the CFD's normal "
     "force less the added mass, over the cycles after the first (points, segments 3, 6, 9), in units of the "
     "recovery's speed ω r, against the time within the cycle; lines: the same velocity from the force of the table's best model's memory. Right after "
     "the reversal (t/T = 1/7) the water moves at 2–4.5 ω r in the power stroke's direction and dies out over "
     "about a third of the recovery. The two amplitudes collapse in t/T (the present memory's relaxation is a "
     "fraction of the stroke); the inflow model's is a fixed length per segment, κ r, which the impulsive starts "
     "call for (docs/force-model-protocol.md section 1)."),
)


def caption(stem: str, facts: dict | None = None) -> tuple[int, str, str, str] | None:
    """Return ``(order, figure, title, caption)`` of a demo figure file name (no suffix), or None.

    facts : what the data say, for the captions that quote them (``spread`` of Fig. 6: how far
        lambda_N moves over the angles, :func:`dragfit.identify.figures.angle_spread_words`).
    """
    for order, (pattern, figure, title, text) in enumerate(CAPTIONS):
        if m := re.fullmatch(pattern, stem):
            fields = {"spread": "", **(facts or {}), **m.groupdict()}
            return order, figure, title.format(**fields), " ".join(text.format(**fields).split())
    return None
