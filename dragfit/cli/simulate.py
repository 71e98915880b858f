"""``dragfit simulate``: run the planar two-arm swimmer to steady state (docs/model.md sections 5-6)."""

from __future__ import annotations

import argparse
import math
import os
import warnings
from pathlib import Path

import numpy as np

from dragfit import limits
from dragfit.atomic import all_or_nothing
from dragfit.cli._common import emit_json, parse_float, progress, require_finite
from dragfit.cli.units import ANGLE, RATE, RATE_UNIT, SPEED, SPEED_UNIT, in_unit, quantity, rate_warning
from dragfit.errors import DragfitWarning, InputError
from dragfit.outputs import check_folder_target, check_outputs

COEFFICIENTS_HELP = ("coefficient table: a dragfit.coefficients/1 file (JSON, CSV or NetCDF) or a bundled name: "
                     "'bundled' (identified from cfd_data/, the default) or 'strip' (the strip-theory estimate)")


def law_name(text: str) -> str:
    """Return a ``--law`` name; an empty one is refused (it once ran the default model in silence)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("empty; expected a model's name: law1, law1+added_mass, law_n or one the "
                                         "table carries")
    return text


def add_run_options(p) -> None:
    """Options shared by simulate and sweep: table, integration step and tolerances."""
    from dragfit.sim.forces import ADDED_MASS
    from dragfit.sim.swim import DEFAULT_MAX_CYCLES, DEFAULT_RTOL, DEFAULT_STEPS

    p.add_argument("--coefficients", default="bundled", metavar="FILE|NAME", help=COEFFICIENTS_HELP)
    p.add_argument("--gait", choices=("sculling", "undulation"), default="sculling",
                   help="sculling (eq. 3) or sculling with undulation (eq. 4); default sculling")
    p.add_argument("--direction", choices=("tip", "base"), default="tip",
                   help="undulation wave toward the tips (the paper's text, default) or the base (eq. 4 as printed)")
    p.add_argument("--tethered", action="store_true",
                   help="hold the body fixed and report the period-mean axial force [N] (positive forward)")
    p.add_argument("--steps", type=int, metavar="N",
                   help=f"RK4 steps per gait period [-], a multiple of 7 (default {DEFAULT_STEPS}, more where a "
                        "memory's relaxation needs it)")
    p.add_argument("--rtol", default=str(DEFAULT_RTOL), metavar="TOL",
                   help=f"steady state when |V_k - V_(k-1)| <= TOL |V_k| + 1e-9 m/s, TOL [-] "
                        f"(default {DEFAULT_RTOL:g})")
    p.add_argument("--max-cycles", type=int, default=DEFAULT_MAX_CYCLES, metavar="N",
                   help=f"give up (converged: false) after N periods [-] (default {DEFAULT_MAX_CYCLES})")
    p.add_argument("--added-mass", nargs="?", const="strip", default=None, choices=ADDED_MASS, metavar="KIND",
                   help="added mass of the segments, in the locked inertia: none (nothing added to the model, "
                        "the default: law1 has none, a memory model keeps its own, the table's), strip (strip "
                        "theory, C_a = 1; also --added-mass alone) or table (added_mass_N of the coefficient table, "
                        "identified from a sculling or oscillation case), either in place of the model's own; "
                        "simulate says what the run had")
    p.add_argument("--law", metavar="NAME", type=law_name,
                   help="the force-law model: law1 (eq. 1), law1+added_mass (with the table's added mass), "
                        "law_n (with --exponent), or one the table carries (the bundled table: the sums of terms of "
                        "docs/force-model-protocol.md, e.g. law1+coupling+added_mass, inflow, wake); default the "
                        "table's best (its laws.best; law1 for one that carries no laws). --added-mass strip|table "
                        "puts that added mass in place of the model's own")
    p.add_argument("--exponent", metavar="FILE",
                   help="drag law with the fitted speed exponents of FILE (dragfit.exponent/1, written by "
                        "dragfit identify --exponent): |F| = lambda_n |v|^n per segment; segments not fitted "
                        "keep the table's quadratic law (the model law_n, the default with this option)")
    p.add_argument("--json", action="store_true", help="print one JSON object with the results on stdout")


def load_exponents(args) -> dict | None:
    """Return the ``dragfit.exponent/1`` document of ``--exponent``, checked (None without the option)."""
    from dragfit.laws.power import read_exponents

    return None if args.exponent is None else read_exponents(args.exponent)


def load_run_table(args):
    """Return ``(table, exponents)``: the table of ``--coefficients`` and ``--exponent``'s document (or None)."""
    from dragfit.coefficients import load_table

    return load_table(args.coefficients), load_exponents(args)


def register(sub) -> None:
    p = sub.add_parser("simulate",
                       description="Run the planar two-arm swimmer (docs/model.md sections 5-6) from rest to steady "
                                   "state, or tethered. Angles in deg, the angular speed in rad/s (the recovery "
                                   "stroke's; the power stroke is 6x faster), or with a unit: the paper's Fig. 9 "
                                   "gait is --amplitude 20 --offset 30 --omega 40deg/s. Reports V (m/s), V/L (1/s), "
                                   "the number of periods, and for --tethered the mean axial force (N).")
    p.add_argument("--amplitude", required=True, metavar="DEG",
                   help="sculling amplitude A [deg], or with a unit: 20deg, 0.35rad")
    p.add_argument("--offset", required=True, metavar="DEG",
                   help="sculling offset psi [deg], or with a unit: 20deg, 0.35rad")
    p.add_argument("--omega", required=True, metavar="RAD_PER_S",
                   help="recovery-stroke angular speed [rad/s], or with a unit: 0.7rad/s, 40deg/s")
    p.add_argument("--B", metavar="DEG",
                   help="undulation amplitude [deg], or with a unit: 20deg, 0.35rad (--gait undulation)")
    p.add_argument("--k", metavar="WAVES", help="wavelengths along the arm [-] (--gait undulation)")
    p.add_argument("--chi", metavar="DEG",
                   help="undulation phase [deg], or with a unit: 20deg, 0.35rad (--gait undulation; default 0)")
    add_run_options(p)
    p.add_argument("--towed", metavar="U",
                   help="hold the body at the constant forward speed U >= 0 [m/s] (or with a unit: 8cm/s), the arms "
                        "sculling, and report the cycle-mean axial force of the arms, of the body and of the whole "
                        "[N] (positive forward) under every model the table carries (or --law's); U = 0 is "
                        "--tethered (docs/model.md, The towed swimmer)")
    p.add_argument("--out", metavar="RUN.nc", help="write the run (time series, cycle means) as NetCDF")
    p.add_argument("--plots", metavar="DIR", help="write the run's figures (velocity, snapshots or force) as PNG")
    p.set_defaults(func=run, parameters={"steps_per_cycle": "--steps", "exponents": "--exponent FILE"})


def check_run_options(args) -> None:
    """Raise InputError for run options the gaits cannot take (named as on the command line)."""
    if args.steps is not None and (args.steps < 7 or args.steps % 7):
        raise InputError(f"--steps: expected a multiple of 7 (stroke reversals at T/7 on step boundaries), "
                         f"got {args.steps}")
    if args.max_cycles < 2:
        raise InputError(f"--max-cycles: expected at least 2, got {args.max_cycles}")
    if parse_float(args.rtol, "--rtol") < 0:
        raise InputError(f"--rtol: expected a tolerance >= 0, got {args.rtol}")
    if args.steps is not None:
        limits.check("steps", args.steps, "--steps")
    limits.check("cycles", args.max_cycles, "--max-cycles")


def coefficient_inputs(args) -> list[Path]:
    """Return the files among the inputs: the coefficient table (none for a bundled name), the exponents."""
    names = (args.coefficients, getattr(args, "exponent", None))
    return [Path(name) for name in names if name is not None and os.path.lexists(name)]


def positive(value: float, field: str, unit: str) -> float:
    """Return ``value`` if positive, else raise InputError naming ``field`` (CLI units)."""
    if value <= 0:
        raise InputError(f"{field}: expected a positive value [{unit}], got {value:g}")
    return value


def undulation_options(args) -> bool:
    """Return True for --gait undulation; raise if --B/--k/--chi are missing for it or given to sculling."""
    extra = {"B": args.B, "k": args.k, "chi": args.chi}
    if args.gait == "sculling":
        given = [f"--{k}" for k, v in extra.items() if v is not None]
        if given:
            raise InputError(f"{', '.join(given)}: only for --gait undulation")
        return False
    for k in ("B", "k"):
        if extra[k] is None:
            raise InputError(f"--gait undulation: needs --{k}")
    return True


def gait_values(args) -> dict:
    """Return the gait parameters of ``args`` in SI, checking which belong to the gait."""
    check_run_options(args)
    values = {"amplitude": quantity(args.amplitude, "--amplitude", ANGLE, "deg"),
              "offset": quantity(args.offset, "--offset", ANGLE, "deg"),
              "omega": quantity(args.omega, "--omega", RATE, RATE_UNIT)}
    note = rate_warning(args.omega, "--omega")
    if note:
        warnings.warn(note, DragfitWarning)  # printed after the run succeeds
    positive(math.degrees(values["amplitude"]), "--amplitude", "deg")
    positive(values["omega"], "--omega", RATE_UNIT)
    if not undulation_options(args):
        return values
    values["B"] = quantity(args.B, "--B", ANGLE, "deg")
    values["k"] = parse_float(args.k, "--k")
    values["chi"] = quantity(args.chi, "--chi", ANGLE, "deg") if args.chi is not None else 0.0
    return values


def run(args) -> int:
    with all_or_nothing():  # every file of the command appears at its end, or none
        return _run(args)


def _run(args) -> int:
    from dragfit.sim.ranges import check_gait
    from dragfit.sim.sweep import make_gait
    from dragfit.sim.swim import DEFAULT_STEPS, tether

    gait = make_gait(args.gait, gait_values(args), args.direction)
    towed = towed_speed(args)
    warning = check_gait(gait)
    if not args.tethered:  # the whole time series is kept
        limits.check("samples", (args.steps or DEFAULT_STEPS) * args.max_cycles, "--steps x --max-cycles")
    check_outputs(coefficient_inputs(args), [("--out", args.out)])
    if args.plots:
        check_folder_target("--plots", args.plots)
    table, exponents = load_run_table(args)
    rtol = parse_float(args.rtol, "--rtol")
    if warning:
        warnings.warn(warning, DragfitWarning)  # printed after the run succeeds
    if towed is not None:
        return _report_towed(gait, table, args, towed, exponents)
    choice, notes = model_choice(table, args, exponents)
    for note in notes:
        warnings.warn(note, DragfitWarning)  # printed after the run succeeds
    if args.tethered:
        result = tether(gait, coefficients=table, added_mass=args.added_mass, law=args.law, exponents=exponents,
                        steps_per_cycle=args.steps)
    else:
        result = swim_once(gait, table, args, rtol, exponents)
    summary = {**result.summary(), **choice}
    require_finite(summary, "dragfit simulate")
    progress(f"dragfit simulate: model {result.law}: {choice['law_choice']}; added mass: {choice['added_mass_note']}")
    if args.tethered:
        progress(f"dragfit simulate: tethered, mean axial force {result.mean_axial_force:.6g} N")
    else:
        progress(f"dragfit simulate: V/L = {result.V_over_L:.6g} 1/s after {result.cycles} periods"
                 + ("" if result.converged else " (NOT converged)"))
    for key in [k for k in summary if k.endswith("_rad") or k.endswith("_rad_s")]:
        summary[key.replace("_rad", "_deg")] = in_unit(summary[key], ANGLE, "deg")
    if args.out:
        from dragfit.atomic import write_netcdf

        write_netcdf(result.to_xarray(), args.out)
        summary["out"] = str(args.out)
    if args.plots:
        summary["plots"] = [str(p) for p in write_plots(result, Path(args.plots))]
    if args.json:
        emit_json(summary)
    return 0


def model_choice(table, args, exponents=None) -> tuple[dict, list[str]]:
    """Return ``({"law_choice", "added_mass_note"}, notes)``: why the run's model is the one it is, what its
    added mass is, and a note for each ``--added-mass`` that leaves the model's own in place or changes
    nothing (docs/model.md section 4: the table's best model, law (1) without one)."""
    from dragfit.coefficients import best_model
    from dragfit.sim.forces import added_mass_kind, segment_model

    name = args.law or ("law_n" if exponents is not None else best_model(table))
    if args.law:
        why = "chosen by --law"
    elif exponents is not None:
        why = "chosen by --exponent, the fitted power law"
    elif getattr(table, "laws", None):
        why = "the table's best (its laws.best; law (1) alone: --law law1)"
    else:
        why = "law (1), the paper's: the table carries no other model"
    own = segment_model(table, name, "none", exponents).added_mass
    table_mass = getattr(table, "added_mass_N", None)
    is_table = own is not None and table_mass is not None and np.array_equal(own.m_N, table_mass)
    own_words = "none" if own is None else ("the model's own, the table's added_mass_N" if is_table
                                            else "the model's own")
    kind = added_mass_kind(args.added_mass)
    notes = []
    if kind == "none":
        note = own_words
        if args.added_mass == "none" and own is not None:
            notes.append(f"--added-mass none: nothing is added, and the {name} model keeps its own added mass"
                         + (" (the table's)" if is_table else "") + "; law1 is the model without any (--law law1)")
    elif kind == "strip":
        note = "strip theory (C_a = 1)" + ("" if own is None else ", in place of the model's own")
    else:
        note = "the table's added_mass_N" + ("" if own is None else ", in place of the model's own")
        if is_table:
            note = "the table's added_mass_N, the model's own already"
            notes.append(f"--added-mass table: the {name} model's own added mass is the table's already; the "
                         "option changes nothing for it")
    return {"law_choice": why, "added_mass_note": note}, notes


#: integration steps a single run gets on the numpy integrator before the compiled kernel takes it
#: over: numba's start-up in a fresh process (its import and the cached kernels' load, with scipy,
#: about 0.55 s) costs as much as some 19 periods of 140 steps on numpy (29 ms each). Fig. 9
#: settles in 8 periods, the Fig. 10 grid in 14 (median). Both engines give the same run to 1e-12
#: with the same period count (tests/sim/test_dynamics.py), so this only decides the start-up.
QUICK_STEPS = 16 * 140


def towed_speed(args) -> float | None:
    """Return ``--towed`` in m/s (None without it), checked: >= 0, finite, not with the free run's outputs."""
    if args.towed is None:
        return None
    if args.tethered:
        raise InputError("--towed: not with --tethered (--towed 0 is the tethered run)")
    speed = quantity(args.towed, "--towed", SPEED, SPEED_UNIT)
    if speed < 0:
        raise InputError(f"--towed: expected a towing speed >= 0 m/s (the body moving forward), got {args.towed!r}")
    for option in ("out", "plots"):
        if getattr(args, option) is not None:
            raise InputError(f"--{option}: not with --towed (it reports one cycle-mean force per model)")
    return speed


def _report_towed(gait, table, args, speed: float, exponents) -> int:
    """Print (and with --json emit) the towed swimmer's cycle-mean axial forces under each model."""
    from dragfit.coefficients import best_model, table_models
    from dragfit.sim.swim import tether

    names = [args.law] if args.law else [best_model(table), *(m for m in table_models(table) if m != best_model(table))]
    if exponents is not None and not args.law:
        names.append("law_n")
    rows = {}
    for name in names:
        result = tether(gait, coefficients=table, added_mass=args.added_mass, law=name, exponents=exponents,
                        steps_per_cycle=args.steps, towed=speed)
        rows[result.law] = {"whole_N": result.mean_force[0], "arms_N": result.mean_axial_parts["arms"],
                            "body_N": result.mean_axial_parts["body"]}
        require_finite(rows[result.law], "dragfit simulate --towed")
    progress(f"dragfit simulate: towed at U = {speed:.6g} m/s, cycle-mean axial force [N] (positive forward), "
             f"whole = arms + body:")
    for name, row in rows.items():
        progress(f"  {name:<24} whole {row['whole_N']: .6g}  arms {row['arms_N']: .6g}  body {row['body_N']: .6g}")
    if args.json:
        emit_json({"towed_speed": speed, "period_s": gait.period, "coefficients": str(getattr(table, "name", "table")),
                   "models": rows})
    return 0


def swim_once(gait, table, args, rtol: float, exponents=None):
    """Return one free run for ``dragfit simulate``: on numpy while it is short, else compiled.

    A model with a memory goes to the compiled kernel at once: its state's automatic steps (532 a
    period for the bundled inflow model on Fig. 9, against law (1)'s 140) each cost several of law
    (1)'s on numpy, so numba's start-up is repaid within the first periods.
    """
    from dragfit.sim.model import SwimmerParameters
    from dragfit.sim.swim import DEFAULT_STEPS, resolve_fluid, swim

    options = dict(coefficients=table, added_mass=args.added_mass, law=args.law, exponents=exponents,
                   steps_per_cycle=args.steps, rtol=rtol)
    model, _ = resolve_fluid(SwimmerParameters(), table, None, args.added_mass, args.law, exponents)
    if model.memory_law is not None:
        return swim(gait, max_cycles=args.max_cycles, **options)
    quick = max(2, QUICK_STEPS // (args.steps or DEFAULT_STEPS))
    if args.max_cycles <= quick:
        return swim(gait, max_cycles=args.max_cycles, engine="numpy", **options)
    result = swim(gait, max_cycles=quick, engine="numpy", **options)
    return result if result.converged else swim(gait, max_cycles=args.max_cycles, **options)


def write_plots(result, directory: Path) -> list[Path]:
    from dragfit.sim import figures

    if result.tethered:
        return [figures.plot_tethered_force(result, directory / "tethered_force.png")]
    return [figures.plot_velocity(result, directory / "velocity.png"),
            figures.plot_snapshots(result, directory / "snapshots.png")]
