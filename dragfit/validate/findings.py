"""The paper's findings (docs/model.md section 7) checked against dragfit's own results.

Each check returns ``{"id", "figure", "paper", "measured", "criterion", "reproduced", "kind",
"why"}``: what the paper reports, the number dragfit got, the stated criterion that decides
"reproduced", and what the check tests. ``kind`` is ``"data"`` where the outcome depends on the
CFD (the coefficient table), ``"structural"`` where it holds, or fails, for any positive table by
the model's symmetry or scaling (``why`` says which): those say nothing about the CFD. The
criteria are bands around the paper's words, chosen once and written here, not tuned to a run.
"""

from __future__ import annotations

import math

import numpy as np

from dragfit.validate.metrics import describe_maximum, grid_maximum


#: Why a structural check cannot depend on the table.
MIRROR = "mirror symmetry: two counter-rotating arms cancel every lateral force and yaw moment, for any table"
SCALING = ("time-scaling invariance: quadratic drag plus inertia make the gait at s omega the gait at omega run "
           "s times faster, so V / omega is constant for any table")
TETHER = ("closed form: a rigid straight arm's tethered thrust under law (1) is 60 K omega^2 sin(psi) sin(A) / (7 A), "
          "K = sum lambda_N r^2, so it rises with psi over 0-90 deg for any table")


def _finding(id_, figure, paper, measured, criterion, reproduced, why=None) -> dict:
    """Return one finding; ``why`` given: a structural check (the reason), else a data check."""
    return {"id": id_, "figure": figure, "paper": paper, "measured": measured, "criterion": criterion,
            "reproduced": bool(reproduced), "kind": "structural" if why else "data",
            "why": why or "depends on the coefficient table, i.e. on the CFD"}


def score(findings, kind: str | None = None) -> str:
    """Return ``"k of n"`` reproduced among the findings of ``kind`` (None: all)."""
    chosen = [f for f in findings if kind is None or f["kind"] == kind]
    return f"{sum(f['reproduced'] for f in chosen)} of {len(chosen)}"


def identification_findings(ident) -> list[dict]:
    """Return the checks of Figs. 5-8 on an :class:`~dragfit.identify.Identification`."""
    out = []
    straight = [r for r in ident.cases if r.configuration == "straight"]
    if straight:
        r = straight[0]
        window = float(ident.table.method["transient_window_s"])
        kin = r.kinematics.isel(time=r.kinematics["time"].values >= window)
        F_N = np.abs(kin["F_N"].mean("time").values)
        F_T = np.abs(kin["F_T"].mean("time").values)
        n = len(F_N)
        peak = int(np.argmax(F_N)) + 1
        from_tip = (n - peak + 0.5) / n
        out.append(_finding("fig5-peak", "Fig. 5", "F_N peaks about one third from the tip",
                            f"peak at segment {peak} of {n} ({from_tip:.2f} L from the tip)",
                            "peak centre within 0.2-0.5 L of the tip", 0.2 <= from_tip <= 0.5))
        ratio = float(F_N.max() / F_T.max())
        out.append(_finding("fig5-ratio", "Fig. 5", "max F_N about 9 x max F_T",
                            f"max F_N / max F_T = {ratio:.2f}", "within a factor 1.5 of 9 (6 to 13.5)",
                            6.0 <= ratio <= 13.5))
        spread = r.lambda_N_std / r.lambda_N_mean
        median = float(np.median(spread))
        out.append(_finding("fig6-angle", "Fig. 6", "lambda_N varies little with the rotation angle",
                            f"median over segments of std/mean over angles = {median:.3f}",
                            "median relative spread below 0.1", median < 0.1))
    norms = np.array([r.lambda_N_norm for r in ident.cases])
    if len(norms) > 1:
        cv = norms.std(axis=0, ddof=1) / norms.mean(axis=0)
        median = float(np.median(cv))
        out.append(_finding("fig7-collapse", "Fig. 7", "normalised lambda~_N of all cases collapse to one curve",
                            f"median over segments of the across-case coefficient of variation = {median:.3f}",
                            "median coefficient of variation below 0.2", median < 0.2))
    if ident.ratio_source.startswith("data"):  # the paper's 3.2 as a fallback checks nothing
        both = "; ".join(f"{name.replace('_', ' ')} {value:.2f}" for name, value in ident.ratio_estimates.items())
        out.append(_finding("fig8-ratio", "Fig. 8", "r = lambda~_N / lambda~_T = 3.2 on the fully bent arm",
                            f"r = {ident.ratio:.2f} ({ident.ratio_source}); both estimators: {both}",
                            "the default estimate within 30 % of 3.2 (2.24 to 4.16)",
                            0.7 * 3.2 <= ident.ratio <= 1.3 * 3.2))
    return out


def swimming_findings(run9, fig10, fig11, sculling_fig11: float, tethered, fig10_full=None,
                      fig10_offsets=None) -> list[dict]:
    """Return the checks of Figs. 9-11 and 14 on the simulator's results.

    run9 : SwimResult of the Fig. 9 gait (free swimming).
    fig10 : Dataset of the Fig. 10 sweep (dims amplitude, offset, omega; ``V_over_L`` [1/s]).
    fig10_full : Dataset, optional
        The same grid run point by point with a scale-free steady-state test (atol = 0,
        ``scale_omega=False``), for the exact V / omega check; default ``fig10`` (which, when it was
        itself rescaled over omega, makes that check hold by construction).
    fig10_offsets : Dataset, optional
        A sculling sweep over a wider range of psi than Fig. 10's 10-30 deg (dims amplitude, offset,
        omega), where the psi of the largest V is looked for: on Fig. 10's own grid it sits at the
        grid's edge, which locates no peak. Default ``fig10``.
    fig11 : Dataset of the Fig. 11 sweep (undulation; dims include B, k).
    sculling_fig11 : V/L of sculling alone at Fig. 11's A, psi, omega. [1/s]
    tethered : Dataset of the tethered sweep (dims amplitude, offset; ``mean_axial_force`` [N]).
    """
    out = []
    n = run9.steps_per_cycle
    last = run9.velocity[-n:, 0]
    L = run9.params.L
    drift = float(np.max(np.abs(run9.pose[:, 1])) / L)
    out.append(_finding("fig9-mean", "Fig. 9", "positive mean velocity in steady state (A 20, psi 30, omega 40 deg/s)",
                        f"V/L = {run9.V_over_L:.4f} 1/s after {run9.cycles} cycles", "V > 0", run9.V > 0))
    out.append(_finding("fig9-positive", "Fig. 9", "v_b stays positive throughout the cycle",
                        f"min v_b/L over the last cycle = {last.min() / L:.4f} 1/s", "min v_b > 0", last.min() > 0))
    out.append(_finding("fig9-straight", "Fig. 9", "straight path", f"max lateral drift / L = {drift:.2e}",
                        "drift below 1e-9 L", drift < 1e-9, MIRROR))
    V = fig10["V_over_L"]
    rel_range = ((V.max("amplitude") - V.min("amplitude")) / abs(V.mean("amplitude"))).values
    median = float(np.median(rel_range))
    out.append(_finding("fig10-amplitude", "Fig. 10a", "A has a very limited effect on V",
                        f"median over (psi, omega) of (max - min)/mean over A = {median:.2f}",
                        "below 0.5", median < 0.5))
    mean_V = (V if fig10_offsets is None else fig10_offsets["V_over_L"]).mean(["amplitude", "omega"])
    offsets = np.degrees(mean_V["offset"].values)
    best, edge = grid_maximum(offsets, mean_V.values)
    out.append(_finding("fig10-offset", "Fig. 10", "V is largest near psi = 30 deg",
                        f"V/L averaged over A and omega on psi = {offsets.min():g}-{offsets.max():g} deg: "
                        f"{describe_maximum(offsets, mean_V.values, 'deg', 'psi')}",
                        "a peak inside the grid, within one grid step (5 deg) of 30 deg",
                        edge is None and abs(best - 30.0) <= 5.0 + 1e-9))
    full = (fig10 if fig10_full is None else fig10_full)["V_over_L"]
    per_omega = (full / full["omega"]).transpose("amplitude", "offset", "omega").values
    spread = float(np.max(np.abs(per_omega / per_omega[..., :1] - 1.0)))
    out.append(_finding("fig10-omega", "Fig. 10b", "V rises with omega",
                        f"V/omega over the omega grid varies by at most {spread:.1e} (relative), every (A, psi)",
                        "V/omega constant to 1e-9 (so V is proportional to omega)", spread < 1e-9, SCALING))
    U = fig11["V_over_L"]
    peak = U.where(U == U.max(), drop=True)
    gain = float(U.max() / sculling_fig11) if sculling_fig11 > 0 else math.inf
    where = ", ".join(f"{d} = {np.degrees(float(peak[d].values[0])) if d in ('B', 'chi', 'amplitude', 'offset') else float(peak[d].values[0]):.3g}"
                      for d in ("B", "k"))
    out.append(_finding("fig11-gain", "Fig. 11", "undulation adds speed over sculling alone (A 5, psi 20 deg)",
                        f"best V/L {float(U.max()):.4f} 1/s at {where} vs sculling {sculling_fig11:.4f} 1/s "
                        f"(x{gain:.2f})", "best undulation V/L > sculling V/L", float(U.max()) > sculling_fig11))
    return out + tethered_findings(tethered)


def tethered_findings(tethered) -> list[dict]:
    """Return the Fig. 14 check of the simulator: where the tethered mean axial force peaks over psi.

    tethered : a sweep over amplitude and offset with ``mean_axial_force`` [N]. A maximum at the
    grid's edge is said to be one (the curve may rise beyond it), never reported as a peak.
    """
    out = []
    F = tethered["mean_axial_force"]
    for a in F["amplitude"].values:
        row = F.sel(amplitude=a).squeeze(drop=True)
        offsets = np.degrees(row["offset"].values)
        peak_offset, edge = grid_maximum(offsets, row.values)
        out.append(_finding(f"fig14-A{np.degrees(a):.0f}", "Fig. 14",
                            f"tethered mean axial force peaks at 30 deg offset (A = {np.degrees(a):.0f} deg)",
                            f"{float(row.max()) * 1e3:.3f} mN, {describe_maximum(offsets, row.values, 'deg', 'offset')} "
                            f"(offsets {', '.join(f'{o:.0f}' for o in offsets)} deg)",
                            "a peak inside the grid, at 30 deg", edge is None and abs(peak_offset - 30) < 1e-6, TETHER))
    return out


def sculling_findings(sculling) -> list[dict]:
    """Return the Fig. 14 check on the CFD of sculling arms (issue 15): where the tethered thrust peaks.

    sculling : list of :func:`~dragfit.validate.sculling.validate_sculling` results. The CFD's
    cycle-mean force of one sculling case gives the isolated arm's thrust at every offset psi; the
    paper's experiment (two arms) peaks at psi = 30 deg. A data check: law (1)'s answer (rising with
    psi for any table, :data:`TETHER`) is quoted beside it, not tested.
    """
    out = []
    for case in sculling:
        offsets, thrust = case["thrust_offsets_deg"], case["thrust_N"]
        A = case["motion"]["amplitude_deg"]
        peak, edge = grid_maximum(offsets, thrust["cfd"])
        out.append(_finding(f"fig14-cfd-A{A:g}", "Fig. 14",
                            f"tethered mean axial force peaks near 30 deg offset (A = {A:g} deg)",
                            f"CFD ({case['case']}): {describe_maximum(offsets, thrust['cfd'], 'deg', 'psi')}"
                            + (f" (maximum over all psi at {case['thrust_max_offset_deg']['cfd']:.1f} deg)"
                               if "thrust_max_offset_deg" in case else "")
                            + "; " + ", ".join(f"{name} {describe_maximum(offsets, thrust[key], 'deg', 'psi')}"
                                               for key, name in (("law1", "law (1)"),
                                                                 ("law1+added_mass", "law (1) + added mass"))),
                            "a CFD peak inside the grid, within 5 deg of 30 deg",
                            edge is None and abs(peak - 30.0) <= 5.0 + 1e-9))
    return out


def two_arm_findings(series) -> list[dict]:
    """Return the Fig. 14 check on the two-arm CFD: where the pair's mean axial force peaks.

    series : the ``two_arm["series"]`` of :func:`dragfit.validate.validate` (open water, per amplitude).
    A data check, one finding for both amplitudes, as the paper states it: reproduced if, at every
    amplitude computed, the pair's CFD force has an interior maximum (offsets on both sides of its
    largest value) whose located peak (:func:`dragfit.validate.two_arm.located_peak`, the vertex
    of the parabola through the largest value and its neighbours) lies within its band of psi = 30
    deg, or within half the grid's spacing of it where the level has no band. A largest value at
    the edge of the offsets computed locates no peak.
    """
    if not series:
        return []
    # per amplitude, the series of the most offsets (a tie: the finer level, the larger k)
    best = {}
    for curve in series:
        level = curve.get("resolution") or ""
        rank = (len(curve["offsets_deg"]), int(level[1:]) if level[1:].lstrip("-").isdigit() else -99)
        if curve["amplitude_deg"] not in best or rank > best[curve["amplitude_deg"]][0]:
            best[curve["amplitude_deg"]] = (rank, curve)
    series = [curve for _, curve in sorted(best.values(), key=lambda rc: rc[1]["amplitude_deg"])]
    parts, ok = [], []
    for curve in series:
        peak = curve.get("peak")
        text = (f"A = {curve['amplitude_deg']:g} deg ({curve.get('resolution')}): largest at psi = "
                f"{curve['peak_offset_deg']:g} deg of {', '.join(f'{v:g}' for v in curve['offsets_deg'])}")
        if peak is None:
            parts.append(text + " (grid edge: no peak)")
            ok.append(False)
            continue
        band = peak.get("band_deg")
        if band is None:
            spacing = float(np.min(np.diff(curve["offsets_deg"])))
            band = [peak["offset_deg"] - spacing / 2, peak["offset_deg"] + spacing / 2]
            how = f"+-{spacing / 2:g} deg, half the grid's spacing: no mesh band at this level"
        else:
            how = f"the level's thrust band +-{100 * curve['thrust_band']:.1f} % on each offset"
        parts.append(text + f"; peak located at {peak['offset_deg']:.1f} deg, {band[0]:.1f}-{band[1]:.1f} deg ({how})")
        ok.append(band[0] <= 30.0 <= band[1])
    both = {c["amplitude_deg"] for c in series} >= {10.0, 20.0}
    return [_finding("fig14-two-arm-cfd", "Fig. 14",
                     "the mean force peaks at psi = 30 deg for both amplitudes (A = 10, 20 deg; two arms 25 mm apart)",
                     "two-arm CFD: " + "; ".join(parts) + ("" if both else " (not both amplitudes computed)"),
                     "at A = 10 and 20 deg, an interior maximum of the pair's CFD force whose located peak's band "
                     "holds psi = 30 deg",
                     both and all(ok))]
