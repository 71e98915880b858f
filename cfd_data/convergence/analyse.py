"""Mesh convergence of lambda_N per segment, straight suckered arm at 1 rad/s.

    python3 cfd_data/convergence/analyse.py

Reads the collected cases of the series (the bundled cfd_data/straight-1rad is one level; the
others are in this folder as straight-k<k>), and writes lambda_N.csv (one row per segment, one column
per level) and convergence.json (observed order, Richardson estimate and grid convergence
index per segment, from the three finest levels).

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
    """Return (p, f_exact, gci_fine) from the fine, medium and coarse values (arrays).

    p = ln((f3 - f2) / (f2 - f1)) / ln r where the differences have one sign (monotone
    convergence), else NaN; f_exact = f1 + (f1 - f2) / (r^p - 1); GCI = 1.25 |f1 - f2| / |f1| / (r^p - 1).
    """
    f1, f2, f3 = (np.asarray(v, dtype=float) for v in (f1, f2, f3))
    e21, e32 = f2 - f1, f3 - f2
    monotone = e21 * e32 > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        p = np.where(monotone, np.log(np.abs(e32 / e21)) / math.log(r), np.nan)
        f_exact = np.where(monotone, f1 - e21 / (r ** p - 1), np.nan)
        gci = np.where(monotone, 1.25 * np.abs(e21 / f1) / (r ** p - 1), np.nan)
    return p, f_exact, gci


def main() -> dict:
    series = levels()
    table, spread, runs = {}, {}, {}
    for k, case in series.items():
        lam, std, summary = lambda_n(case)
        table[f"k{k}"], spread[f"k{k}"] = lam, std
        runs[f"k{k}"] = {"case": str(case.relative_to(HERE.parent)), "cells": summary["cells"],
                         "steps": summary["steps"], "wall_total_s": summary["wall_total_s"],
                         "background_D": 2.0 ** (-k / 3.0)}
    n = len(next(iter(table.values())))
    frame = pd.DataFrame({"segment": np.arange(1, n + 1),
                          **{f"lambda_N_{key}_kg_m": v for key, v in table.items()},
                          **{f"lambda_N_std_{key}_kg_m": v for key, v in spread.items()}})
    result = {"window_s": WINDOW, "ratio": RATIO, "levels": runs}
    keys = list(table)
    if len(keys) >= 3:
        fine, medium, coarse = (table[k] for k in keys[-1:-4:-1])
        p, f_exact, gci = observed_order(fine, medium, coarse)
        frame["observed_order"] = p
        frame["lambda_N_richardson_kg_m"] = f_exact
        frame["gci_fine"] = gci
        result.update({"from_levels": keys[-3:], "observed_order": p.tolist(),
                       "lambda_N_richardson_kg_m": f_exact.tolist(), "gci_fine": gci.tolist(),
                       "observed_order_median": float(np.nanmedian(p)) if np.isfinite(p).any() else None,
                       "monotone_segments": int(np.isfinite(p).sum())})
    with atomic_write(HERE / "lambda_N.csv") as handle:
        frame.to_csv(handle, index=False, float_format="%.6g")
    with atomic_write(HERE / "convergence.json") as handle:
        json.dump(result, handle, indent=1, allow_nan=True)
        handle.write("\n")
    return result


if __name__ == "__main__":
    print(json.dumps(main(), indent=1))
