"""``dragfit sweep``: run every combination of a grid of gait parameters to steady state."""

from __future__ import annotations

import math
import sys
import warnings

from dragfit import limits
from dragfit.atomic import all_or_nothing
from dragfit.cli._common import emit_json, parse_float, progress, require_finite
from dragfit.cli.simulate import (add_run_options, check_run_options, coefficient_inputs, load_run_table, positive,
                                  undulation_options)
from dragfit.cli.units import ANGLE, ANGLE_UNIT, RATE, RATE_UNIT, rate_warning, rounded, split_unit, to_si
from dragfit.errors import DragfitWarning, InputError
from dragfit.outputs import check_folder_target, check_outputs

LIST_HELP = ("comma-separated values or START:STOP:STEP (inclusive), optionally followed by one unit for all "
             "(5:25:5deg, 0.7:1.3:0.1rad/s)")


def register(sub) -> None:
    p = sub.add_parser("sweep",
                       description="Run all combinations of the gait parameters (docs/model.md sections 5-6) and write "
                                   "an xarray Dataset (one dimension per parameter, SI coordinates: rad, rad/s) "
                                   f"as NetCDF. Each LIST is {LIST_HELP}, in deg (A, psi, B, chi) and rad/s (omega), "
                                   "as every command reads a bare number; the paper's Fig. 10 grid of omega is "
                                   "--omega 40:75:5deg/s.")
    p.add_argument("--amplitude", required=True, metavar="LIST", help="sculling amplitudes A [deg]")
    p.add_argument("--offset", required=True, metavar="LIST", help="sculling offsets psi [deg]")
    p.add_argument("--omega", required=True, metavar="LIST", help="recovery angular speeds [rad/s], or with a "
                                                                  "unit for all: 40:75:5deg/s")
    p.add_argument("--B", metavar="LIST", help="undulation amplitudes [deg] (--gait undulation)")
    p.add_argument("--k", metavar="LIST", help="wavelengths along the arm [-] (--gait undulation)")
    p.add_argument("--chi", metavar="LIST", help="undulation phases [deg] (--gait undulation; default 0)")
    add_run_options(p)
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=1, metavar="N",
                       help="local worker processes [-] (default 1: this process, threads over runs)")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="run on a Dask distributed cluster at ADDRESS (tcp://host:8786); needs dask[distributed]")
    p.add_argument("--max-runs", type=int, default=limits.LIMITS["runs"].default, metavar="N",
                   help=f"refuse a grid of more runs than N [-] (default {limits.LIMITS['runs'].default:,})")
    p.add_argument("--out", required=True, metavar="SWEEP.nc", help="output NetCDF file")
    p.add_argument("--plots", metavar="DIR", help="write the figure that fits the grid (Fig. 10, 11, tethered force)")
    p.set_defaults(func=run, parameters={"steps_per_cycle": "--steps", "exponents": "--exponent FILE"})


def grid_values(args) -> dict:
    """Return the grid of ``args`` in SI (rad, rad/s), checking which lists belong to the gait."""
    check_run_options(args)
    if args.workers < 1:
        raise InputError(f"--workers: expected at least 1, got {args.workers}")
    raw = {name: getattr(args, name) for name in ("amplitude", "offset", "omega", "B", "k", "chi")}
    sizes = {name: count_values(split_unit(text)[0], f"--{name}") for name, text in raw.items() if text is not None}
    limits.check("runs", math.prod(sizes.values()), "the sweep grid (" + " x ".join(
        f"{n} {name}" for name, n in sizes.items()) + ")", "--max-runs", args.max_runs)
    grid = {name: _si(getattr(args, name), f"--{name}") for name in ("amplitude", "offset", "omega")}
    note = rate_warning(args.omega, "--omega")
    if note:
        warnings.warn(note, DragfitWarning)  # printed after the sweep succeeds
    for v in grid["amplitude"]:
        positive(math.degrees(v), "--amplitude", ANGLE_UNIT)
    for v in grid["omega"]:
        positive(v, "--omega", RATE_UNIT)
    if not undulation_options(args):
        return grid
    grid["B"] = _si(args.B, "--B")
    grid["k"] = parse_values(args.k, "--k")
    grid["chi"] = _si(args.chi, "--chi") if args.chi is not None else [0.0]
    return grid


def _si(text: str, field: str) -> list[float]:
    """Return the LIST ``text`` of an angle [deg] or, for --omega, angular speed [rad/s] in SI (rad, rad/s)."""
    numbers, unit = split_unit(text)
    units, default = (RATE, RATE_UNIT) if field == "--omega" else (ANGLE, ANGLE_UNIT)
    return [to_si(v, unit, field, units, default) for v in parse_values(numbers, field)]


def count_values(text: str, field: str) -> int:
    """Return how many values ``text`` (as :func:`parse_values`) gives, without making them (a grid check)."""
    text = str(text).strip()
    if ":" not in text:
        return text.count(",") + 1
    parts = text.split(":")
    if len(parts) != 3:
        raise InputError(f"{field}: expected START:STOP:STEP, got {text!r}")
    start, stop, step = (_number(p, field, text) for p in parts)
    if step <= 0 or stop < start:
        raise InputError(f"{field}: expected STEP > 0 and STOP >= START in {text!r}")
    count = (stop - start) / step
    if not math.isfinite(count) or count > 1e15:  # beyond any --max-runs, and beyond counting exactly in a float
        raise InputError(f"{field}: {text!r} gives more than 10^15 values; expected a grid within --max-runs")
    return int(math.floor(count + 1e-9)) + 1


def parse_values(text: str, field: str) -> list[float]:
    """Return the numbers of ``text``: comma-separated values or START:STOP:STEP (inclusive).

    Units are the option's (:func:`_si` converts them); an InputError names ``field`` on anything else.
    The grid's size is checked before, against --max-runs (:func:`grid_values`).
    """
    text = str(text).strip()
    if not text:
        raise InputError(f"{field}: expected a comma-separated list or START:STOP:STEP, got an empty value")
    if ":" in text:
        count = count_values(text, field)  # checks the three parts
        start, _, step = (_number(p, field, text) for p in text.split(":"))
        return [start + step * k for k in range(count)]
    values = [_number(p, field, text) for p in text.split(",")]
    if len(set(values)) != len(values):
        raise InputError(f"{field}: repeated values in {text!r}")
    return values


def _number(part: str, field: str, text: str) -> float:
    """Return one number of the list ``text`` of ``field`` (the message names both)."""
    return parse_float(part.strip(), f"{field} {text!r}")


def _report_runs(done: int, total: int) -> None:
    """The sweep's progress callback on a terminal: runs done of the total."""
    progress(f"dragfit sweep: {done}/{total} runs")


def run(args) -> int:
    with all_or_nothing():  # every file of the command appears at its end, or none
        return _run(args)


def _run(args) -> int:
    from dragfit.sim.ranges import check_grid
    from dragfit.sim.sweep import run_sweep, runs_list, write_sweep

    grid = grid_values(args)
    warning = check_grid(grid, args.gait, args.direction)
    if warning:
        warnings.warn(warning, DragfitWarning)  # printed after the sweep succeeds
    check_outputs(coefficient_inputs(args), [("--out", args.out)])
    if args.plots:
        check_folder_target("--plots", args.plots)
    table, exponents = load_run_table(args)
    rtol = parse_float(args.rtol, "--rtol")
    if args.scheduler:
        from dragfit.sim.sweep import check_scheduler

        check_scheduler(args.scheduler)  # before the first progress line: an address that cannot work
    total = math.prod(len(v) for v in grid.values())
    tty = sys.stderr.isatty()
    progress(f"dragfit sweep: {total} runs" + (f" on {args.scheduler}" if args.scheduler else
                                              f" with {args.workers} workers" if args.workers > 1 else ""))
    report = _report_runs if tty else None
    ds = run_sweep(grid, args.gait, None, table, tethered=args.tethered, direction=args.direction,
                   steps_per_cycle=args.steps, rtol=rtol, max_cycles=args.max_cycles, workers=args.workers,
                   scheduler=args.scheduler, progress=report, added_mass=args.added_mass, law=args.law,
                   exponents=exponents)
    runs = runs_list(ds)
    require_finite(runs, "dragfit sweep")  # before anything is written
    write_sweep(ds, args.out)
    if "converged" in ds and not bool(ds["converged"].all()):
        progress(f"dragfit sweep: {int((ds['converged'] == 0).sum())} runs did not converge in {args.max_cycles} periods")
    out = {"out": str(args.out), "gait": args.gait, "tethered": args.tethered, "n_runs": total, "law": ds.attrs["law"],
           "omega_axis": ds.attrs["omega_axis"]}
    if args.plots:
        from dragfit.sim.figures import plot_sweep

        out["plots"] = [str(p) for p in plot_sweep(ds, args.plots)]
    progress(f"dragfit sweep: wrote {args.out}")
    if args.json:
        runs = [{k: rounded(v) if k.endswith(("_deg", "_deg_s")) else v for k, v in run.items()}
                for run in runs_list(ds)]
        emit_json({**out, "runs": runs})
    return 0
