"""Do the identification's intervals cover? Synthetic cases on a known table, through real files.

The four cases of the paper (Section IV) are made from a known table (:func:`synthetic_case`)
with AR(1) noise whose correlation time is a stated fraction of each run (CFD force histories
are correlated over a good part of a run, not white), written in real export formats (OpenFOAM
``forces`` output, a Fluent report file, a CSV), ingested by the cfd readers, read back from
NetCDF and identified. Per seed, each of the 2n coefficients is covered or not by its nominal
interval; the study reports the fraction covered and the median relative half-width (an
interval that covers by being vacuous says nothing).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from dragfit.cfd import csv_forces, fluent_report, ingest, openfoam_forces, read_forces, write_forces
from dragfit.coefficients import strip_theory_table
from dragfit.errors import FitError
from dragfit.identify.pipeline import identify
from dragfit.identify.synthetic import synthetic_case

#: (configuration, omega [rad/s], export format, frame) of the paper's four cases (Section IV).
PAPER_CASES = (("straight", 1.0, "openfoam", "inertial"), ("concave", 1.0, "fluent-report", "inertial"),
               ("convex", 1.0, "openfoam", "inertial"), ("convex", 2.0, "csv", "rotating"))

#: The known table's r, chosen so it cannot be confused with the paper's 3.2. [-]
TRUE_RATIO = 2.5


def _zones(ds) -> dict:
    return {f"seg{i + 1:02d}": ds["force"].values[:, i, :] for i in range(ds.sizes["segment"])}


def through_files(ds, folder, fmt: str):
    """Return ``ds`` written in export format ``fmt``, ingested by the cfd readers, and read back from NetCDF.

    fmt : str
        ``"openfoam"``, ``"fluent-report"`` or ``"csv"``.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    time = ds["time"].values
    if fmt == "openfoam":
        openfoam_forces.write(folder, time, _zones(ds))
        paths = [folder]
    elif fmt == "fluent-report":
        paths = [fluent_report.write(folder / "forces.out", time, _zones(ds))]
    elif fmt == "csv":
        paths = [csv_forces.write(folder / "forces.csv", time, _zones(ds))]
    else:
        raise ValueError(f"fmt: expected openfoam, fluent-report or csv, got {fmt!r}")
    ingested = ingest(paths, case=ds.attrs["case"], config=ds.attrs["configuration"], omega=ds.attrs["omega_rad_s"],
                      frame=ds.attrs["frame"], geometry=json.loads(ds.attrs["arm_geometry"]))  # the arm it was made on
    return read_forces(write_forces(ingested, folder / "forces.nc"))


def noisy_cases(table, folder, seed: int, *, noise: float, correlation: float, kappa_fraction: float = 0.1,
                cases=PAPER_CASES) -> list:
    """Return the ``cases`` made from ``table`` with AR(1) noise, through files under ``folder``.

    noise : float
        Noise standard deviation relative to each segment's steady force. [-]
    correlation : float
        Noise correlation time as a fraction of each run's duration (90 deg of rotation). [-]
    kappa_fraction : float
        Straight-arm coupling kappa = kappa_fraction lambda_N (Section IV-A). [-]
    """
    out = []
    for k, (configuration, omega, fmt, frame) in enumerate(cases):
        run = (np.pi / 2) / abs(omega)
        ds = synthetic_case(table.lambda_N, table.lambda_T, configuration, omega,
                            kappa=kappa_fraction * table.lambda_N, frame=frame, noise=noise,
                            noise_correlation_s=correlation * run, seed=1000 * seed + k)
        out.append(through_files(ds, Path(folder) / f"seed{seed}" / f"{configuration}-{omega:g}", fmt))
    return out


def coverage_study(seeds, folder, *, noise: float = 0.03, correlation: float = 0.1, n_boot: int = 200,
                   table=None) -> dict:
    """Return the coverage of the nominal 95 % intervals over ``seeds`` (JSON-ready).

    seeds : iterable of int
    folder : path
        Where the case files are written.
    table : CoefficientTable, optional
        The truth; default the strip-theory table with r = :data:`TRUE_RATIO`.
    Returns ``{"seeds", "coefficients", "covered", "covered_fraction", "median_relative_half_width"
    {"lambda_N", "lambda_T", "all"}, "failed_seeds": [{"seed", "error"}], "per_seed": [{"seed",
    "covered", "of"}]}``; a seed whose identification fails counts as covering nothing.
    """
    table = table or strip_theory_table(ratio=TRUE_RATIO)
    hits, widths, per_seed = [], {"N": [], "T": []}, []
    failed = []
    for seed in seeds:
        try:
            result = identify(noisy_cases(table, folder, seed, noise=noise, correlation=correlation), n_boot=n_boot,
                              seed=seed)
        except FitError as exc:
            # the noise made a coefficient non-positive (segment 8 of the convex arm, where v_T is
            # smallest): no table, so every coefficient of this seed counts as not covered
            failed.append({"seed": int(seed), "error": str(exc)})
            hits.extend([False] * 2 * table.n_segments)
            per_seed.append({"seed": int(seed), "covered": 0, "of": 2 * table.n_segments})
            continue
        covered = 0
        for kind in ("N", "T"):
            ci, true = result.table.ci(kind), getattr(table, f"lambda_{kind}")
            inside = (ci[:, 0] <= true) & (true <= ci[:, 1])
            hits.extend(inside.tolist())
            covered += int(inside.sum())
            widths[kind].extend(((ci[:, 1] - ci[:, 0]) / 2 / true).tolist())
        per_seed.append({"seed": int(seed), "covered": covered, "of": 2 * table.n_segments})
    return {"seeds": len(per_seed), "noise": noise, "correlation_fraction_of_run": correlation,
            "coefficients": len(hits), "covered": int(sum(hits)), "covered_fraction": float(np.mean(hits)),
            "median_relative_half_width": {"lambda_N": float(np.median(widths["N"])),
                                           "lambda_T": float(np.median(widths["T"])),
                                           "all": float(np.median(widths["N"] + widths["T"]))},
            "failed_seeds": failed, "per_seed": per_seed}
