"""Mesh convergence of lambda_N per segment, straight suckered arm at 1 rad/s.

    python3 cfd_data/convergence/analyse.py

Reads the collected cases of the series (the bundled cfd_data/straight-1rad is one level; the
others are in this folder as straight-k<k>), and writes lambda_N.csv (one row per segment, one column
per level) and convergence.json (per segment from the three finest levels: the kind of
convergence, observed order, Richardson estimate and grid convergence index where it is
monotone, and the relative band max - min over mean; the same for the whole arm's drag torque).

lambda_N,i = mean over t >= WINDOW of |F_N,i| / (omega z_c,i)^2 [kg/m], F_N,i the force along
the segment normal rotated with the arm (the arm-frame y component for the straight arm) and
z_c,i the distance of the segment centre from the rotation axis (MODEL.md section 3).
Ladder level k has cells of size h_k = h_0 2^(-k/3), so neighbouring levels have the constant
refinement ratio r = 2^(1/3) that Richardson extrapolation needs.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from dragfit.atomic import atomic_write
from dragfit.cfd import ingest, to_arm_frame

HERE = Path(__file__).resolve().parent
WINDOW = 0.2  # [s] impulsive-start transient left out (the identify default, 11.5 deg at 1 rad/s)
RATIO = 2.0 ** (1.0 / 3.0)  # [-] cell-size ratio between neighbouring levels


def levels() -> dict[int, Path]:
    """Return ``{k: case folder}`` of the series (ladder index from each manifest), coarsest first."""
    from dragfit.cfd.openfoam_case import resolution_mesh

    found = {}
    for case in [*HERE.glob("straight-k*"), HERE.parent / "straight-1rad"]:
        path = case / "dragfit-case.json"
        if path.is_file():
            resolution = json.loads(path.read_text())["resolution"]
            found[resolution_mesh(resolution.removeprefix("k")).k] = case
    return dict(sorted(found.items()))


def lambda_n(case: Path) -> tuple[np.ndarray, np.ndarray, dict]:
    """Return (lambda_N (n,) [kg/m], its std over time (n,) [kg/m], run summary) of one case."""
    ds = ingest([case])
    omega = float(ds.attrs["omega_rad_s"])
    geometry = json.loads(ds.attrs["arm_geometry"])
    from dragfit.geometry import parse_geometry_record, segment_frames
    _, params, bend = parse_geometry_record(geometry)
    centres, _, _ = segment_frames(params, bend)
    z_c = np.linalg.norm(centres[:, :2], axis=1)  # distance from the +z axis through the origin
    f_n = to_arm_frame(ds).sel(component="y").values  # (n_time, n_segment) [N]
    late = ds["time"].values >= WINDOW
    lam = np.abs(f_n[late]) / (omega * z_c) ** 2
    summary = json.loads((case / "run-summary.json").read_text())
    return lam.mean(axis=0), lam.std(axis=0), summary


def observed_order(f1, f2, f3, r: float = RATIO):
    """Return (p, f_exact, gci_fine, kind) from the fine, medium and coarse values (arrays).

    kind is ``monotone`` where the differences e21 = f2 - f1, e32 = f3 - f2 have one sign and
    shrink with refinement (|e21| < |e32|), ``oscillatory`` where they change sign and
    ``diverging`` where they grow; only ``monotone`` entries get p = ln(e32 / e21) / ln r,
    f_exact = f1 - e21 / (r^p - 1) and GCI = 1.25 |e21 / f1| / (r^p - 1) (Roache), else NaN.
    """
    f1, f2, f3 = (np.asarray(v, dtype=float) for v in (f1, f2, f3))
    e21, e32 = f2 - f1, f3 - f2
    kind = np.where(e21 * e32 < 0, "oscillatory", np.where(np.abs(e21) < np.abs(e32), "monotone", "diverging"))
    ok = kind == "monotone"
    with np.errstate(divide="ignore", invalid="ignore"):
        p = np.where(ok, np.log(np.abs(e32 / e21)) / math.log(r), np.nan)
        f_exact = np.where(ok, f1 - e21 / (r ** p - 1), np.nan)
        gci = np.where(ok, 1.25 * np.abs(e21 / f1) / (r ** p - 1), np.nan)
    return p, f_exact, gci, kind


def arm_torque(lam: np.ndarray, case: Path) -> float:
    """Return the whole arm's drag torque about the axis, sum_i lambda_N,i (omega z_c,i)^2 z_c,i. [N m]"""
    from dragfit.geometry import parse_geometry_record, segment_frames
    manifest = json.loads((case / "dragfit-case.json").read_text())
    _, params, bend = parse_geometry_record(manifest["geometry"])
    z_c = np.linalg.norm(segment_frames(params, bend)[0][:, :2], axis=1)
    return float(np.sum(lam * (manifest["omega_rad_s"] * z_c) ** 2 * z_c))


def main() -> dict:
    series = levels()
    table, spread, runs, torque = {}, {}, {}, {}
    for k, case in series.items():
        lam, std, summary = lambda_n(case)
        key = f"k{k}"
        table[key], spread[key] = lam, std
        torque[key] = arm_torque(lam, case)
        runs[key] = {"case": str(case.relative_to(HERE.parent)), "cells": summary["cells"],
                     "steps": summary["steps"], "wall_total_s": summary["wall_total_s"],
                     "background_D": 2.0 ** (-k / 3.0), "arm_torque_N_m": torque[key]}
    n = len(next(iter(table.values())))
    frame = pd.DataFrame({"segment": np.arange(1, n + 1),
                          **{f"lambda_N_{key}_kg_m": v for key, v in table.items()},
                          **{f"lambda_N_std_{key}_kg_m": v for key, v in spread.items()}})
    result = {"window_s": WINDOW, "ratio": RATIO, "levels": runs}
    keys = list(table)
    if len(keys) >= 3:
        finest = keys[-3:]
        coarse, medium, fine = (table[k] for k in finest)
        p, f_exact, gci, kind = observed_order(fine, medium, coarse)
        stack = np.vstack([table[k] for k in finest])
        band = (stack.max(axis=0) - stack.min(axis=0)) / stack.mean(axis=0)
        frame["convergence"] = kind
        frame["observed_order"] = p
        frame["lambda_N_richardson_kg_m"] = f_exact
        frame["gci_fine"] = gci
        frame["relative_band_3_finest"] = band
        tp, tf, tg, tk = observed_order(*(np.array([torque[k]]) for k in finest[::-1]))
        result.update({"from_levels": finest, "convergence": kind.tolist(), "observed_order": p.tolist(),
                       "lambda_N_richardson_kg_m": f_exact.tolist(), "gci_fine": gci.tolist(),
                       "relative_band_3_finest": band.tolist(),
                       "monotone_segments": int((kind == "monotone").sum()),
                       "arm_torque": {"convergence": str(tk[0]), "observed_order": float(tp[0]),
                                      "richardson_N_m": float(tf[0]), "gci_fine": float(tg[0])}})
    with atomic_write(HERE / "lambda_N.csv") as handle:
        frame.to_csv(handle, index=False, float_format="%.6g")
    with atomic_write(HERE / "convergence.json") as handle:
        json.dump(result, handle, indent=1, allow_nan=True)
        handle.write("\n")
    return result


if __name__ == "__main__":
    print(json.dumps(main(), indent=1))
