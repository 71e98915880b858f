"""``dragfit identify``: forces datasets of rotation cases -> the coefficient table (docs/cli.md, docs/model.md 3)."""

from __future__ import annotations

import json
import os
from pathlib import Path

from dragfit import limits
from dragfit.atomic import all_or_nothing
from dragfit.cli._common import emit_json, parse_float, progress
from dragfit.errors import InputError
from dragfit.outputs import check_folder_target, check_outputs


def register(sub) -> None:
    from dragfit.identify.pipeline import DEFAULT_WINDOW
    from dragfit.identify.tangential import DEFAULT_RATIO_ESTIMATOR, RATIO_ESTIMATORS

    p = sub.add_parser("identify",
                       description="Identify the per-segment drag coefficients lambda_N, lambda_T [kg/m] of "
                                   "F = lambda v^2 from one or more rotation cases (the paper's Section IV: "
                                   "per-angle coefficients, normalised by c_i and averaged over cases; lambda_T "
                                   "from the bent arms; a joint least-squares cross-check with bootstrap "
                                   "intervals) and write the coefficient table (dragfit.coefficients/1). Cases "
                                   "with a prescribed motion (dragfit cfd setup --motion sculling|oscillation) "
                                   "give the per-segment added mass of the Morison form F_N = -lambda_N v_N|v_N| "
                                   "- m_a dv_N/dt instead, which the table then carries; given alone, they "
                                   "give lambda_N and the added mass (dragfit.added-mass/1 JSON).")
    p.add_argument("forces", nargs="+", metavar="FORCES.nc", help="forces datasets written by 'dragfit ingest'")
    p.add_argument("--out", required=True, metavar="COEFFICIENTS.json", help="the coefficient table (JSON)")
    p.add_argument("--csv", metavar="PATH", help="also write the table as CSV: one row per segment after a first "
                                                  "'#' line holding the rest as JSON (pandas.read_csv(PATH, skiprows=1))")
    p.add_argument("--netcdf", metavar="PATH", help="also write the table as NetCDF")
    p.add_argument("--transient-window", default=str(DEFAULT_WINDOW), metavar="SECONDS",
                   help=f"leave out samples before this flow time, the impulsive-start transient [s] "
                        f"(default {DEFAULT_WINDOW:g})")
    p.add_argument("--tangential-segments", action="append", default=[], metavar="CASE=LIST",
                   help="segments with tangential data for a case name or a configuration, e.g. concave=6-10 or "
                        "convex-2rad=9,10 (repeatable); default the paper's: concave 6-10, convex 8-10, used "
                        "when a straight-arm case is given to subtract the coupling from (without one, none: "
                        "lambda_T = lambda~_N/3.2; named lists are then used uncorrected, with a warning)")
    p.add_argument("--tangential-threshold", metavar="RATIO",
                   help="instead of the paper's lists (for cases without --tangential-segments): tangential data "
                        "where |v_T|/|v| exceeds RATIO [-], e.g. 0.3")
    p.add_argument("--ratio-estimator", choices=RATIO_ESTIMATORS, default=DEFAULT_RATIO_ESTIMATOR,
                   help="how r = lambda~_N / lambda~_T is formed for the extrapolation (both are recorded); "
                        f"default {DEFAULT_RATIO_ESTIMATOR}")
    p.add_argument("--convergence", metavar="CONVERGENCE.json",
                   help="mesh-convergence series whose 'shipped' block gives the discretisation error of the "
                        "cases' mesh level (default: not assessed)")
    p.add_argument("--plots", metavar="DIR", help="write Figs. 5-8 (PNG, 300 dpi) into DIR")
    p.add_argument("--allow-incomplete", action="store_true",
                   help="accept datasets of runs that ended before their case's end time (ingest records complete = 0)")
    p.add_argument("--exponent", metavar="PATH",
                   help="also fit the speed exponent n of |F| = lambda_n |v|^n per segment and component over "
                        "the cases (different rates; sculling plateaus) and write it as JSON to PATH")
    p.add_argument("--wake", action="append", default=[], metavar="SCULLING.nc",
                   help="a sculling case (forces dataset) to fit the memories on (repeatable): the table then "
                        "carries the models of docs/force-model-protocol.md in its laws field, its best by that "
                        "protocol's rule (two cases: the inflow model if it passes, else law (1) + coupling + "
                        "added mass); sculling cases given here stay out of the added-mass fit")
    p.add_argument("--json", action="store_true", help="print one JSON object: the table path and its segments")
    p.set_defaults(func=run)


def parse_segment_lists(items) -> dict:
    """Return ``{case or configuration: [segments]}`` from ``KEY=6-10`` / ``KEY=8,9,10`` options."""
    out = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key.strip():
            raise InputError(f"--tangential-segments {item!r}: expected CASE=LIST, e.g. concave=6-10")
        segments = []
        most = limits.limit("segments")
        for part in text.split(","):
            lo, dash, hi = part.strip().partition("-")
            try:
                first, last = int(lo), int(hi) if dash else int(lo)
            except ValueError:
                raise InputError(f"--tangential-segments {item!r}: expected segment numbers such as 6-10 or "
                                 f"8,9,10, got {part.strip()!r}") from None
            if not 1 <= first <= last <= most:  # 1-100000000000 once built a list of 1e11 numbers
                raise InputError(f"--tangential-segments {item!r}: {part.strip()!r}; expected segments from 1 to at "
                                 f"most {most} (the segments limit), the first of a range not after its last")
            segments += list(range(first, last + 1))
        if not segments:
            raise InputError(f"--tangential-segments {item!r}: the list is empty; expected e.g. {key}=6-10")
        out[key.strip()] = segments
    return out


def run(args) -> int:
    with all_or_nothing():  # the table, its exports, the plots and the exponents appear together or not at all
        return _run(args)


def _run(args) -> int:
    from dragfit.atomic import sha256_file
    from dragfit.cfd import read_forces
    from dragfit.cfd.dataset import check_complete, check_distinct_runs
    from dragfit.coefficients import write_csv, write_netcdf, write_table
    from dragfit.identify import dataset_motion, identify
    from dragfit.identify.uncertainty import discretisation_errors

    window = parse_float(args.transient_window, "--transient-window")
    convergence = [args.convergence] if args.convergence else []
    outputs = [("--out", args.out), ("--csv", args.csv), ("--netcdf", args.netcdf), ("--exponent", args.exponent)]
    check_outputs([*args.forces, *args.wake, *convergence], outputs)
    if args.plots:
        check_folder_target("--plots", args.plots)
    datasets, inputs = [], []
    for path in map(Path, args.forces):
        ds = read_forces(path)
        check_complete(ds, path, args.allow_incomplete)
        datasets.append(ds)
        # the forces file, and the solver files it was ingested from (their sha256 as ingest recorded them)
        inputs.append({"path": str(path), "sha256": sha256_file(path), "case": str(ds.attrs.get("case")),
                       "upstream": json.loads(ds.attrs["inputs"])})
    check_distinct_runs(inputs)
    # the solver files the datasets were ingested from are inputs too: never written over
    check_outputs([str(u["path"]) for item in inputs for u in item["upstream"] if os.path.lexists(str(u["path"]))],
                  outputs)
    if args.exponent:
        _write_exponent(args.exponent, datasets, window, inputs)
    if all(dataset_motion(ds.attrs, str(path)).kind != "impulsive" for ds, path in zip(datasets, args.forces)):
        return _run_added_mass(args, datasets, inputs, window)
    threshold = None if args.tangential_threshold is None else parse_float(args.tangential_threshold,
                                                                            "--tangential-threshold")
    result = identify(datasets, transient_window=window, inputs=inputs,
                      tangential_segments=parse_segment_lists(args.tangential_segments),
                      tangential_threshold=threshold, ratio_estimator=args.ratio_estimator,
                      discretisation=discretisation_errors(args.convergence))
    if args.wake:
        result = _with_wake(result, args.wake, datasets)
    written = {"coefficients": str(write_table(result.table, args.out))}
    if args.csv:
        written["csv"] = str(write_csv(result.table, args.csv))
    if args.netcdf:
        written["netcdf"] = str(write_netcdf(result.table, args.netcdf))
    if args.plots:
        from dragfit.identify.figures import write_figures

        written["plots"] = [str(p) for p in write_figures(result, args.plots)]
    both = "".join(f"; {k} {v:.4g}" for k, v in result.ratio_estimates.items())
    progress(f"dragfit identify: {len(datasets)} cases, {result.table.n_segments} segments, "
             f"r = {result.ratio:.4g} ({result.ratio_source}{both}), {len(result.disagreements)} disagreements "
             f"with the joint least squares beyond the combined interval -> {written['coefficients']}")
    for d in result.disagreements:
        progress(f"dragfit identify: segment {d['segment']} {d['coefficient']}: least squares "
                 f"{d['least_squares']:.4g} outside the interval [{d['ci'][0]:.4g}, {d['ci'][1]:.4g}] kg/m "
                 f"of the per-angle {d['per_angle']:.4g}")
    if args.json:
        emit_json({**written, **result.summary()})
    return 0


def _with_wake(result, paths, cases):
    """Return the identification with its table carrying the protocol's models, their memories fitted on the
    sculling cases ``paths``, and its best by the protocol's rule on ``cases`` (docs/force-model-protocol.md)."""
    import dataclasses

    from dragfit.atomic import sha256_file
    from dragfit.cfd import read_forces
    from dragfit.identify.bundle import carry_and_choose

    sculling = [read_forces(Path(path)) for path in paths]
    inputs = [{"path": str(path), "sha256": sha256_file(path), "case": str(ds.attrs.get("case"))}
              for path, ds in zip(paths, sculling)]
    table = carry_and_choose(result.table, cases, sculling, inputs)
    fit = table.laws["fits"]["inflow"]["segments"]
    progress("dragfit identify: inflow memory on " + ", ".join(i["case"] for i in inputs) + ": alpha = "
             + ", ".join(f"{r['alpha']:.2f}" for r in fit) + "; kappa = " + ", ".join(f"{r['kappa']:.3g}" for r in fit)
             + f"; the table's best model: {table.laws['best']}")
    return dataclasses.replace(result, table=table)


def _run_added_mass(args, datasets, inputs, window) -> int:
    """Prescribed-motion cases alone: write the Morison fit (lambda_N, m_a,N, C_a,N per segment) as JSON."""
    from dragfit.identify.pipeline import identify_added_mass
    from dragfit.laws.added_mass import added_mass_document

    for option in ("csv", "netcdf", "plots"):
        if getattr(args, option):
            raise InputError(f"--{option}: the inputs all have a prescribed motion, which give lambda_N and the added "
                             "mass (JSON), not a coefficient table; add impulsive cases for the table")
    fit = identify_added_mass(datasets, transient_window=window)
    _write_json(args.out, added_mass_document(fit, window, provenance={"inputs": inputs}))
    c_a = ", ".join(f"{v:.3g}" for v in fit.C_a_N)
    progress(f"dragfit identify: {len(datasets)} prescribed-motion cases: lambda_N and the added mass per segment, "
             f"C_a,N = {c_a} (potential flow: 1) -> {args.out}")
    if args.json:
        emit_json({"added_mass": str(args.out), **fit.summary()})
    return 0


def _write_exponent(path, datasets, window, inputs) -> None:
    """Fit and write the speed exponents of F_N and F_T (``dragfit.exponent/1`` JSON)."""
    from dragfit.identify import case_kinematics
    from dragfit.laws.power import exponent_document, fit_exponents

    fits = fit_exponents([case_kinematics(ds) for ds in datasets], window=window)
    _write_json(path, exponent_document(fits, window, provenance={"inputs": inputs}))
    for c, fit in fits.items():
        if isinstance(fit, Exception):
            continue
        rows = fit.summary()["segments"]
        progress(f"dragfit identify: exponent of F_{c}: n = " + ", ".join(f"{r['n']:.3g}" for r in rows)
                 + f" (segments {rows[0]['segment']}-{rows[-1]['segment']}; quadratic within the interval: "
                 f"{sum(r['quadratic'] for r in rows)} of {len(rows)}) -> {path}")


def _write_json(path, doc: dict) -> None:
    """Write ``doc`` as indented JSON to ``path`` (atomic: temp file then rename)."""
    from dragfit.atomic import atomic_write

    with atomic_write(Path(path)) as handle:
        handle.write(json.dumps(doc, indent=2, allow_nan=False) + "\n")
