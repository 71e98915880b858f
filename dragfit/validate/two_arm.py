"""The two-arm rig's thrust over the offset psi (Fig. 14) from the CFD of the pair (issue 21).

A two-arm case (``dragfit cfd setup --arms 2``, :mod:`dragfit.cfd.tethered_rig`) computes one arm
beside the symmetry plane of the pair; its mirror image carries the mirrored force, so the pair's
axial (forward) force is twice the arm's and the lateral forces cancel:

    F_pair(psi) = 2 (-cos(psi + A) F_x - sin(psi + A) F_y)

of the arm's cycle-mean CFD-frame force over the cycles after the first
(:func:`~dragfit.validate.sculling.validate_sculling`). Beside it, for the same motion: twice the
isolated arm's (an isolated sculling case of the same A, omega and stroke ratio, whose thrust at
any psi is one case's force turned, docs/prescribed-motions.md section 5) and twice law (1)'s
(which cannot see the second arm). Where they differ, the stroke impulses along the body's axis
and the per-segment cycle-mean axial force say which stroke and which part of the arm changed.
"""

from __future__ import annotations

import json
import math

import numpy as np

from dragfit.cfd.tethered_rig import body_axes, pair_axial_force
from dragfit.identify import case_kinematics, rotation_about_z
from dragfit.validate.sculling import axial_thrust, window_integral


def rig_of(ds) -> dict | None:
    """Return a dataset's rig record (the manifest's ``rig``), or None for an isolated arm."""
    text = ds.attrs.get("rig")
    return None if text is None else json.loads(text)


#: A rig whose symmetry plane is at least this far from the pivot counts as an isolated arm. [D]
FAR_PLANE_D = 10.0


def motion_key(result: dict) -> tuple:
    """Return what makes two sculling cases the same motion: (A [deg], omega [rad/s], ramp [s])."""
    m = result["motion"]
    return (m["amplitude_deg"], m["omega_rad_s"], round(m["ramp_s"], 12))


def mesh_key(ds) -> tuple:
    """Return what makes two cases the same arm on the same mesh level: (geometry record, resolution)."""
    return (ds.attrs.get("arm_geometry"), ds.attrs.get("resolution"))


def is_far(ds) -> bool:
    """Return whether a case is an isolated arm: no rig, or a rig's plane at least FAR_PLANE_D base diameters away."""
    rig = rig_of(ds)
    if rig is None:
        return True
    D = json.loads(ds.attrs["arm_geometry"])["parameters"]["D"]
    return rig["spacing_m"] / 2 >= FAR_PLANE_D * D


def isolated_reference(ds, result, candidates):
    """Return ``(result, dataset, like_for_like)`` of the isolated arm to set beside a rig case, or Nones.

    candidates : ``[(dataset, result)]`` of isolated arms (:func:`is_far`). The same motion is
    required; the same arm and mesh level is preferred (``like_for_like`` True), a far-plane rig
    case (the same mesh method) first.
    """
    same = [(d, r) for d, r in candidates if motion_key(r) == motion_key(result) and d is not ds]
    twins = [(d, r) for d, r in same if mesh_key(d) == mesh_key(ds)]
    twins.sort(key=lambda dr: rig_of(dr[0]) is None)  # a far-plane rig first
    if twins:
        return twins[0][1], twins[0][0], True
    if same:
        return same[0][1], same[0][0], False
    return None, None, False


def segment_axial_means(ds, offset: float, amplitude: float, period: float, end: float) -> np.ndarray:
    """Return each segment's cycle-mean axial force over [period, end] : (segment,) float, one arm. [N]

    The segment's F_N n + F_T t turned into the CFD frame and projected on the body's forward
    axis at offset psi, amplitude A [rad]; time-weighted (trapezoid rule) over the cycles after
    the first.
    """
    kin = case_kinematics(ds)
    t = kin["time"].values
    n = np.stack([kin["normal_x"].values, kin["normal_y"].values, np.zeros(kin.sizes["segment"])], axis=-1)
    tg = np.stack([kin["tangent_x"].values, kin["tangent_y"].values, np.zeros(kin.sizes["segment"])], axis=-1)
    local = kin["F_N"].values[..., None] * n[None] + kin["F_T"].values[..., None] * tg[None]
    cfd = np.einsum("kab,ksb->ksa", rotation_about_z(kin["theta"].values), local)
    axial = cfd @ body_axes(offset, amplitude)[0]
    return window_integral(t, axial, period, end) / (end - period)


def pair_result(ds, result: dict, isolated: dict | None, isolated_ds=None, like_for_like: bool = False) -> dict:
    """Return the pair's thrust of one rig case beside twice the isolated arm's and law (1)'s.

    ds, result : the rig case's dataset and its :func:`validate_sculling` result.
    isolated, isolated_ds : an isolated sculling case of the same motion (its result and dataset),
        or None: then the isolated columns are None.
    like_for_like : the isolated case is the same arm on the same mesh level (recorded as
        ``isolated_like_for_like``; otherwise the ratio mixes the interaction with a mesh change).
    """
    rig = rig_of(ds)
    psi, A = math.radians(rig["offset_deg"]), math.radians(result["motion"]["amplitude_deg"])
    T, end = result["period_s"], result["period_s"] * result["motion"]["cycles"]

    def pair(mean):
        return float(pair_axial_force(np.asarray(mean), psi, A))

    def strokes(res):
        return {stroke: pair(value["cfd"]) for stroke, value in res["impulse_per_stroke_N_s"].items()}

    out = {"case": result["case"], "resolution": ds.attrs.get("resolution"), "offset_deg": rig["offset_deg"], "amplitude_deg": result["motion"]["amplitude_deg"],
           "spacing_m": rig["spacing_m"], "tank_m": rig["tank_m"],
           "pair_axial_force_cfd_N": pair(result["cycle_mean_force_cfd_N"]),
           "pair_axial_force_law1_N": pair(result["cycle_mean_force_model_N"]["law1"]),
           "pair_stroke_axial_impulse_cfd_N_s": strokes(result),
           "pair_segment_axial_force_cfd_N": (2.0 * segment_axial_means(ds, psi, A, T, end)).tolist(),
           "isolated_case": None, "twice_isolated_axial_force_cfd_N": None,
           "twice_isolated_stroke_axial_impulse_cfd_N_s": None, "twice_isolated_segment_axial_force_cfd_N": None}
    if isolated is not None:
        out.update({"isolated_case": isolated["case"], "isolated_like_for_like": like_for_like,
                    "twice_isolated_axial_force_cfd_N": pair(isolated["cycle_mean_force_cfd_N"]),
                    "twice_isolated_stroke_axial_impulse_cfd_N_s": strokes(isolated)})
        if isolated_ds is not None:
            iT, iend = isolated["period_s"], isolated["period_s"] * isolated["motion"]["cycles"]
            out["twice_isolated_segment_axial_force_cfd_N"] = (
                2.0 * segment_axial_means(isolated_ds, psi, A, iT, iend)).tolist()
        out["pair_over_twice_isolated"] = out["pair_axial_force_cfd_N"] / out["twice_isolated_axial_force_cfd_N"]
    return out


def located_peak(offsets, values, band: float | None = None) -> dict | None:
    """Return the peak of a curve sampled at ``offsets`` [deg]: the vertex of the parabola through its largest
    sample and the two beside it, and the range of vertices the band allows; None at the grid's edge.

    values : (k,) float;  band : relative error of each value [-] (None: no band). The band's range
    scales each of the three values by 1 -+ band independently (8 combinations; a common scale
    moves no peak, so this is the conservative side) and keeps vertices inside the three offsets.
    """
    x, y = np.asarray(offsets, dtype=float), np.asarray(values, dtype=float)
    b = int(np.argmax(y))
    if x.size < 3 or b in (0, x.size - 1):
        return None

    def vertex(yy):
        c = np.polyfit(x[b - 1:b + 2], yy, 2)
        return float(np.clip(-c[1] / (2 * c[0]), x[b - 1], x[b + 1])) if c[0] < 0 else float(x[b - 1:b + 2][np.argmax(yy)])

    peak = vertex(y[b - 1:b + 2])
    out = {"offset_deg": peak, "band_deg": None}
    if band:
        ends = [vertex(y[b - 1:b + 2] * (1 + np.array(signs) * band))
                for signs in np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).T.reshape(-1, 3)]
        out["band_deg"] = [min(ends), max(ends)]
    return out


def pair_series(pairs: list[dict], band: dict | None = None) -> list[dict]:
    """Return the pair's thrust over psi per amplitude and mesh level (open water only): the curve, its peak.

    Each entry: ``amplitude_deg``, ``resolution``, ``offsets_deg`` (sorted), the pair's CFD force,
    twice the isolated arm's and law (1)'s at those offsets, the interaction factor (the pair over
    twice the isolated arm, where one of the same motion exists), ``peak_offset_deg`` (the CFD's
    largest) and ``peak_at_edge`` (the largest at the smallest or largest offset computed, or
    fewer than 3 offsets: a maximum of the grid, not a located peak), ``peak`` (:func:`located_peak`
    with the level's thrust band ``thrust_band``, from the sculling series ``band``'s levels, an
    assumption carried from the series' arm to the rig's).
    """
    from dragfit.validate.cfd_band import level_band

    out = []
    groups = sorted({(p["amplitude_deg"], str(p.get("resolution"))) for p in pairs if p["tank_m"] is None})
    for A, level in groups:
        rows = sorted((p for p in pairs if p["amplitude_deg"] == A and str(p.get("resolution")) == level
                       and p["tank_m"] is None), key=lambda p: p["offset_deg"])
        offsets = [p["offset_deg"] for p in rows]
        cfd = [p["pair_axial_force_cfd_N"] for p in rows]
        best = int(np.argmax(cfd))
        thrust_band = level_band(band, level)
        out.append({"amplitude_deg": A, "resolution": level, "offsets_deg": offsets, "pair_cfd_N": cfd,
                    "twice_isolated_cfd_N": [p["twice_isolated_axial_force_cfd_N"] for p in rows],
                    "twice_law1_N": [p["pair_axial_force_law1_N"] for p in rows],
                    "interaction": [p.get("pair_over_twice_isolated") for p in rows],
                    "isolated_like_for_like": [p.get("isolated_like_for_like", False) for p in rows],
                    "cases": [p["case"] for p in rows], "peak_offset_deg": offsets[best],
                    "peak_at_edge": len(rows) < 3 or best in (0, len(rows) - 1),
                    "thrust_band": thrust_band, "peak": located_peak(offsets, cfd, thrust_band)})
    return out


def far_plane_result(ds, result: dict, isolated: dict | None) -> dict:
    """Return a far-plane rig case (an isolated arm on the rig's mesh) beside an isolated case's thrust.

    The thrust of one arm at the case's offset [N], CFD, and the isolated case's at the same
    offset (same motion; any mesh), or None.
    """
    rig = rig_of(ds)
    psi, A = math.radians(rig["offset_deg"]), math.radians(result["motion"]["amplitude_deg"])

    def arm(res):
        return float(axial_thrust(np.asarray(res["cycle_mean_force_cfd_N"]), A, [psi])[0])

    return {"case": result["case"], "resolution": ds.attrs.get("resolution"), "offset_deg": rig["offset_deg"],
            "amplitude_deg": result["motion"]["amplitude_deg"], "spacing_m": rig["spacing_m"],
            "arm_axial_force_cfd_N": arm(result), "isolated_case": None if isolated is None else isolated["case"],
            "isolated_arm_axial_force_cfd_N": None if isolated is None else arm(isolated)}
