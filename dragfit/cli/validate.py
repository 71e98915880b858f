"""``dragfit validate``: the drag model with a coefficient table against the CFD forces (docs/cli.md)."""

from __future__ import annotations

import math
from pathlib import Path

from dragfit.atomic import all_or_nothing
from dragfit.cli._common import emit_json, parse_float, progress
from dragfit.errors import InputError
from dragfit.outputs import check_folder_target, check_outputs


def register(sub) -> None:
    p = sub.add_parser("validate",
                       description="Predict each segment's F_N, F_T [N] with the drag law (1) and a coefficient "
                                   "table, compare with the CFD forces case by case (uncentred R^2, NRMSE, bias, "
                                   "whole-arm force and moment about the rotation axis), leave one case out, and "
                                   "quantify the normal-to-tangential coupling the model cannot represent. On a "
                                   "sculling case (dragfit cfd setup --motion sculling): law (1) with and without "
                                   "added mass over the cycles after the first, stroke impulses, the cycle-mean "
                                   "force and the arm's tethered thrust over the offset psi = 0..60 deg. On two-arm "
                                   "cases (dragfit cfd setup --arms 2): the pair's mean axial force over psi beside "
                                   "twice the isolated arm's (a sculling case of the same motion) and law (1)'s. On towed cases (dragfit cfd "
                                   "setup --tow): each model's cycle-mean force vector and axial force against the "
                                   "CFD's, T(U) over the towing speeds and the self-propulsion speed where the arms' "
                                   "thrust meets the body's drag (docs/model.md, The towed swimmer).")
    p.add_argument("forces", nargs="+", metavar="FORCES.nc", help="forces datasets written by 'dragfit ingest'")
    p.add_argument("--coefficients", required=True, metavar="FILE|NAME",
                   help="coefficient table (JSON) or a bundled name: 'bundled' or 'strip'")
    p.add_argument("--out", metavar="DIR", help="write validation.json, validation.md and the figures into DIR")
    p.add_argument("--transient-window", metavar="SECONDS",
                   help="leave out samples before this flow time [s] (default: the table's own window)")
    p.add_argument("--no-leave-one-out", action="store_true", help="skip the leave-one-case-out study")
    p.add_argument("--exponent", metavar="FILE",
                   help="on sculling cases, also compare the law with the fitted speed exponents of FILE "
                        "(dragfit.exponent/1, from dragfit identify --exponent)")
    p.add_argument("--cfd-band", metavar="SERIES.json",
                   help="a sculling series' analysis (dragfit cfd convergence --out) whose band the sculling cases "
                        "of its level carry beside every model's error (e.g. cfd_data/convergence/sculling.json)")
    p.add_argument("--json", action="store_true", help="print one JSON object with every metric")
    p.set_defaults(func=run)


def _mN(values) -> str:
    """Return forces [N] as a list in mN for a progress line."""
    return ", ".join("n/a" if v is None else f"{v * 1e3:.2f}" for v in values)


def _skill(skill) -> str:
    return ", ".join(f"{k} {'n/a' if v is None else f'{v:+.3f}'}" for k, v in (skill or {}).items())


def run(args) -> int:
    with all_or_nothing():  # every file of the command appears at its end, or none
        return _run(args)


def check_same_arm(path, ds, table, name) -> None:
    """Raise InputError if a case's arm (its D and L) is not the table's: a table of a 0.4 m arm once scored
    the 0.2 m arm's runs as if it were theirs."""
    from dragfit.geometry import geometry_from_attrs
    from dragfit.sim.forces import SAME_ARM_RTOL

    params = geometry_from_attrs(ds.attrs, str(path))[1]
    for what, mine, theirs in (("D", params.D, float(table.D)), ("L", params.L, float(table.L))):
        if not math.isclose(mine, theirs, rel_tol=SAME_ARM_RTOL):
            raise InputError(f"{path}: the arm's {what} is {mine:g} m, the table {name}'s {theirs:g} m; expected a table "
                             "of the same arm")


def _run(args) -> int:
    from dragfit.cfd import read_forces
    from dragfit.cli.simulate import coefficient_inputs, load_exponents
    from dragfit.coefficients import load_table
    from dragfit.validate import validate
    from dragfit.validate.cfd_band import describe, read_sculling_band
    from dragfit.validate.metrics import peak_cell
    from dragfit.validate.report import REPORT_FILES, write_report

    if args.out:
        check_folder_target("--out", args.out)
    check_outputs([*args.forces, *coefficient_inputs(args), *([args.cfd_band] if args.cfd_band else [])],
                  [("--out", Path(args.out) / name) for name in REPORT_FILES] if args.out else [])
    table = load_table(args.coefficients)
    exponents = load_exponents(args)
    window = None if args.transient_window is None else parse_float(args.transient_window, "--transient-window")
    datasets = [read_forces(Path(p)) for p in args.forces]
    band = read_sculling_band(args.cfd_band) if args.cfd_band else None
    for path, ds in zip(args.forces, datasets):
        if ds.sizes["segment"] != table.n_segments:
            raise InputError(f"{path}: {ds.sizes['segment']} segments, but the table {args.coefficients} has "
                             f"{table.n_segments}; expected a table of the same arm")
        check_same_arm(path, ds, table, args.coefficients)
    result = validate(datasets, table, transient_window=window, leave_out=not args.no_leave_one_out,
                      table_name=str(args.coefficients), exponents=exponents, cfd_band=band)
    for case in result["cases"]:
        progress(f"dragfit validate: {case['case']} (in sample): pooled R^2 {case['r2_pooled']:.4f}, "
                 f"NRMSE {case['nrmse_pooled']:.3f}, skill vs strip {_skill(case['skill_vs_strip'])}, "
                 f"moment error {case['whole_arm']['moment_relative_error']:+.1%}")
    for entry in result["leave_one_out"]:
        if entry.get("error"):
            progress(f"dragfit validate: {entry['case']} held out: not identified ({entry['error']})")
            continue
        progress(f"dragfit validate: {entry['case']} held out: pooled R^2 {entry['r2_held_out']:.4f}, "
                 f"NRMSE {entry['nrmse_held_out']:.3f}, skill vs strip {_skill(entry['skill_vs_strip'])}"
                 + (" (fallback: no coupling kappa)" if entry.get("fallback") else ""))
    for case in result["sculling"]:
        names = {"cfd": "CFD", "law1": "law 1", "law1+added_mass": "law 1 + added mass", "law_n": "fitted |v|^n law"}
        where = ", ".join(f"{peak_cell(case['thrust_peak_offset_deg'][k], case['thrust_offsets_deg'], 'deg')} ({name})"
                          for k, name in names.items() if k in case["thrust_peak_offset_deg"])
        progress(f"dragfit validate: {case['case']} (sculling): thrust largest at psi = {where}")
        over = case["thrust_at_30deg_over_cfd"]
        progress(f"dragfit validate: {case['case']} (sculling): thrust at psi = 30 deg over the CFD's: " + ", ".join(
            f"{names.get(k, k)} {v['ratio']:.1%}" + ("" if v["interval"] is None else
                                                     f" ({v['interval'][0]:.1%} - {v['interval'][1]:.1%} in the CFD's band)")
            for k, v in over.items()) + f"; the CFD's band: {describe(case['mesh_band'])}")
    for curve in result.get("two_arm", {}).get("series", []):
        progress(f"dragfit validate: two-arm rig, A = {curve['amplitude_deg']:g} deg, psi = "
                 f"{', '.join(f'{v:g}' for v in curve['offsets_deg'])} deg: the pair's mean axial force "
                 f"{_mN(curve['pair_cfd_N'])} mN (2 x isolated arm {_mN(curve['twice_isolated_cfd_N'])}; "
                 f"2 x law (1) {_mN(curve['twice_law1_N'])}); largest at psi = "
                 + peak_cell(curve['peak_offset_deg'], curve['offsets_deg'], 'deg'))
    if args.out:
        written = write_report(result, datasets, table, args.out)
        progress(f"dragfit validate: report -> {written['markdown']}")
    if args.json:
        emit_json(result)
    return 0
