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
from dragfit.cli.units import ANGLE, RATE, rounded, split_unit, to_si
from dragfit.errors import DragfitWarning, InputError
from dragfit.outputs import check_folder_target, check_outputs

LIST_HELP = ("comma-separated values or START:STOP:STEP (inclusive), optionally followed by one unit for all "
             "(5:25:5deg, 0.7:1.3:0.1rad/s)")


def register(sub) -> None:
    p = sub.add_parser("sweep",
                       description="Run all combinations of the gait parameters (docs/model.md sections 5-6) and write "
                                   "an xarray Dataset (one dimension per parameter, SI coordinates: rad, rad/s) "
                                   f"as NetCDF. Each LIST is {LIST_HELP}, in deg (A, psi, B, chi) and deg/s (omega).")
    p.add_argument("--amplitude", required=True, metavar="LIST", help="sculling amplitudes A [deg]")
    p.add_argument("--offset", required=True, metavar="LIST", help="sculling offsets psi [deg]")
    p.add_argument("--omega", required=True, metavar="LIST", help="recovery angular speeds [deg/s]")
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
    p.set_defaults(func=run)


def grid_values(args) -> dict:
    """Return the grid of ``args`` in SI (rad, rad/s), checking which lists belong to the gait."""
    from dragfit.sim.sweep import count_values

    check_run_options(args)
    if args.workers < 1:
        raise InputError(f"--workers: expected at least 1, got {args.workers}")
    raw = {name: getattr(args, name) for name in ("amplitude", "offset", "omega", "B", "k", "chi")}
    sizes = {name: count_values(split_unit(text)[0], f"--{name}") for name, text in raw.items() if text is not None}
    limits.check("runs", math.prod(sizes.values()), "the sweep grid (" + " x ".join(
        f"{n} {name}" for name, n in sizes.items()) + ")", "--max-runs", args.max_runs)
    grid = {name: _si(getattr(args, name), f"--{name}") for name in ("amplitude", "offset", "omega")}
    for name, unit in (("amplitude", "deg"), ("omega", "deg/s")):
        for v in grid[name]:
            positive(math.degrees(v), f"--{name}", unit)
    if not undulation_options(args):
        return grid
    grid["B"] = _si(args.B, "--B")
    grid["k"] = _parse_values(args.k, "--k")
    grid["chi"] = _si(args.chi, "--chi") if args.chi is not None else [0.0]
    return grid


def _si(text: str, field: str) -> list[float]:
    """Return the LIST ``text`` of an angle [deg] or, for --omega, angular speed [deg/s] in SI (rad, rad/s)."""
    numbers, unit = split_unit(text)
    units, default = (RATE, "deg/s") if field == "--omega" else (ANGLE, "deg")
    return [to_si(v, unit, field, units, default) for v in _parse_values(numbers, field)]


def _parse_values(text: str, field: str) -> list[float]:
    from dragfit.sim.sweep import parse_values  # with the simulator, not at start-up (dragfit.cli._chosen)

    return parse_values(text, field)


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
    table = load_run_table(args)
    rtol = parse_float(args.rtol, "--rtol")
    total = math.prod(len(v) for v in grid.values())
    tty = sys.stderr.isatty()
    progress(f"dragfit sweep: {total} runs" + (f" on {args.scheduler}" if args.scheduler else
                                              f" with {args.workers} workers" if args.workers > 1 else ""))
    report = (lambda done, n: progress(f"dragfit sweep: {done}/{n} runs")) if tty else None
    ds = run_sweep(grid, args.gait, None, table, tethered=args.tethered, direction=args.direction,
                   steps_per_cycle=args.steps, rtol=rtol, max_cycles=args.max_cycles, workers=args.workers,
                   scheduler=args.scheduler, progress=report, added_mass=args.added_mass)
    runs = runs_list(ds)
    require_finite(runs, "dragfit sweep")  # before anything is written
    write_sweep(ds, args.out)
    if "converged" in ds and not bool(ds["converged"].all()):
        progress(f"dragfit sweep: {int((ds['converged'] == 0).sum())} runs did not converge in {args.max_cycles} periods")
    out = {"out": str(args.out), "gait": args.gait, "tethered": args.tethered, "n_runs": total}
    if args.plots:
        from dragfit.sim.figures import plot_sweep

        out["plots"] = [str(p) for p in plot_sweep(ds, args.plots)]
    progress(f"dragfit sweep: wrote {args.out}")
    if args.json:
        runs = [{k: rounded(v) if k.endswith(("_deg", "_deg_s")) else v for k, v in run.items()}
                for run in runs_list(ds)]
        emit_json({**out, "runs": runs})
    return 0
