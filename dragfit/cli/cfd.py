"""``dragfit cfd setup|run|collect``: write, run and collect an OpenFOAM v1912 case of a rotating segmented arm."""

from __future__ import annotations

import contextlib
import json
import warnings
from pathlib import Path

from dragfit.atomic import atomic_write
from dragfit.cfd.motion import KINDS, PAPER_POWER_RATIO, Oscillation, Sculling, to_record
from dragfit.cli._common import emit_json, parse_count, parse_float, progress
from dragfit.cli.units import ANGLE, RATE, RATE_UNIT, SPEED, SPEED_UNIT, in_unit, quantity, rate_warning
from dragfit.errors import DragfitWarning, InputError
from dragfit.outputs import check_outputs
from dragfit.geometry import CONFIGURATIONS, DEFAULT_BENDS, parse_overrides


def register(sub) -> None:
    p = sub.add_parser("cfd",
                       description="Write (setup) and run (run) a complete OpenFOAM v1912 case of the paper's "
                                   "experiment: the segmented arm rotating about its base axis in still water, "
                                   "impulsively through 90 deg (the paper's runs) or in a prescribed sculling "
                                   "stroke or oscillation.")
    actions = p.add_subparsers(dest="action", metavar="ACTION", parser_class=type(p))
    actions.required = True

    s = actions.add_parser("setup", help="write the case folder",
                           description="Write CASE: STL, blockMesh/snappyHexMesh dictionaries, fields, solver "
                                       "settings, one forces function object per segment, Allrun and "
                                       "dragfit-case.json. Lengths in m, omega in rad/s, angles in deg (or with "
                                       "a unit, as 'dragfit --help' says).")
    s.add_argument("configuration", metavar="CONFIG|DIR",
                   help=f"arm configuration (Fig. 3a: {', '.join(CONFIGURATIONS)}), or the folder of an arm "
                        "written by 'dragfit mesh import', or by 'dragfit mesh CONFIG --set ...' (its manifest's "
                        "parameters and bend are the case's)")
    s.add_argument("--motion", default="impulsive", choices=KINDS,
                   help="impulsive: constant rate --omega from rest (default); sculling: eq. (3), power stroke "
                        "0 -> 2A at 6 omega in T/7, recovery at omega in 6T/7, T = 7A/(3 omega); oscillation: "
                        "theta = A sin(2 pi f t)")
    s.add_argument("--omega", metavar="RAD_S", help="impulsive: the rate; sculling: the recovery rate omega "
                                                    "[rad/s], > 0, or with a unit: 1rad/s, 57.3deg/s (not for "
                                                    "oscillation)")
    s.add_argument("--amplitude", metavar="DEG", help="sculling: A (the stroke covers 2A); oscillation: the "
                                                      "amplitude [deg], in (0, 90]")
    s.add_argument("--frequency", metavar="HZ", help="oscillation: f [Hz], > 0")
    s.add_argument("--cycles", metavar="N", help="sculling, oscillation: whole cycles to simulate [-]; default 1")
    s.add_argument("--ramp", metavar="S", help="sculling: time each stroke takes to reach its plateau rate from "
                                               "rest [s]; default 5%% of the power stroke T/7")
    s.add_argument("--power-ratio", metavar="R", help="sculling: the power stroke's rate over the recovery's "
                                                      "[-], in [1, 20]; default 6 (eq. (3)): the power stroke "
                                                      "at R omega in T/(R+1), T = 2A(R+1)/(R omega)")
    s.add_argument("--max-co", metavar="CO", help="largest Courant number of the adaptive time step "
                                                  "(controlDict maxCo) [-], in (0, 2]; default 0.9")
    s.add_argument("--out", required=True, metavar="CASE", help="case folder to write")
    s.add_argument("--resolution", default="coarse", metavar="LEVEL",
                   help="smoke, coarse, medium, fine, or an integer ladder index k [-] (background cell "
                        "D * 2^(-k/3)); default coarse")
    s.add_argument("--mrf", action="store_true", help="impulsive: static mesh with a rotating reference frame "
                                                      "(MRF) instead of rotating the mesh")
    s.add_argument("--sweep", metavar="DEG", help="impulsive: rotation angle to simulate [deg], or with a unit: "
                                                  "90deg, 1.57rad; default 90")
    s.add_argument("--layers", default="3", metavar="N",
                   help="prism layers on the arm's walls (snappyHexMesh addLayers) [-]; default 3")
    s.add_argument("--layer-expansion", default="1.25", metavar="RATIO",
                   help="thickness ratio of neighbouring layers [-]; default 1.25")
    s.add_argument("--layer-final", default="0.4", metavar="FRACTION",
                   help="outermost layer's thickness over the local surface cell [-]; default 0.4")
    s.add_argument("--no-layers", action="store_true",
                   help="no prism layers (the meshes of the layer-less cases of cfd_data/): cheaper, but the stroke "
                        "impulses and per-segment forces move by 9-17 %% (docs/cfd.md, Prism layers)")
    s.add_argument("--np", default="1", metavar="N", help="MPI ranks the case is set up for (decomposeParDict) [-]; "
                                                      "default 1; 'cfd run' uses them unless told otherwise")
    s.add_argument("--force", action="store_true", help="replace CASE if it exists and is not empty")
    s.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override an ArmParameters field (n_sucker_pairs=0, D=0.03) or the bend "
                        "(bend_angle_deg=80, bend_start=0.6)")
    s.add_argument("--surface-output", action="store_true",
                   help="also write p and the wall shear stress on every wall face at every step "
                        "(postProcessing/armSurfaces, legacy VTK), for 'dragfit ingest CASE --surfaces'")
    s.add_argument("--arms", default="1", metavar="N",
                   help="arms [-]: 1 (the isolated arm, default) or 2, the paper's two-arm rig (Section VI), mirror images "
                        "counter-rotating about parallel axes --spacing apart, computed as one arm beside a "
                        "symmetry plane on a morphing mesh; sculling only (docs/cfd.md)")
    s.add_argument("--spacing", metavar="M", help="--arms 2: distance between the pivots [m]; default 0.025")
    s.add_argument("--offset", metavar="DEG", help="--arms 2, --tow: the sculling offset psi from the body's axis "
                                                   "[deg]; the rig needs psi >= A, psi + A <= 90")
    s.add_argument("--tow", metavar="U", help="sculling: tow the arm at U >= 0 [m/s] (or with a unit: 10cm/s): the "
                                              "water streams at U backward along the body's axis (set by --offset) "
                                              "past the fixed pivot, a free stream in the far field "
                                              "(docs/cfd.md, Towed cases); not in a --tank")
    s.add_argument("--checkpoint", metavar="S", help="simulated time between checkpoints [s] (the last two kept, for "
                                                     "'dragfit cfd run --resume'); default a quarter cycle, "
                                                     "'none': the fields at the end only")
    s.add_argument("--tank", metavar="LxWxH", help="--arms 2: no-slip tank walls of interior length (along the "
                                                   "body's axis) x width x height [m], e.g. 0.4x0.5x0.5 (the "
                                                   "paper's); default: open water")
    s.add_argument("--json", action="store_true", help="print one JSON object: the case and its manifest")
    s.set_defaults(func=run_setup, parameters={"n_ranks": "--np", "amplitude_deg": "--amplitude", "omega_rad_s": "--omega",
                                               "ramp_s": "--ramp", "frequency_hz": "--frequency", "pairs": "--set",
                                               "out": "--out"})

    r = actions.add_parser("run", help="mesh and run a case",
                           description="Run blockMesh, surfaceFeatureExtract, snappyHexMesh, checkMesh, "
                                       "decomposePar and pimpleFoam in CASE; logs stay in CASE/log.*; "
                                       "progress on stderr; summary in CASE/dragfit-run.json.")
    r.add_argument("case", metavar="CASE", help="a folder written by `dragfit cfd setup`")
    r.add_argument("--np", metavar="N", help="MPI ranks for the solver [-]; default: the ranks the case was set up "
                                             "for (cfd setup --np, 1 by default)")
    r.add_argument("--mesh-only", action="store_true", help="stop after checkMesh")
    r.add_argument("--resume", action="store_true",
                   help="continue a stopped run from its latest whole checkpoint, without meshing again "
                        "(docs/cfd.md, 'Checkpoints and resuming'); a finished run is left as it is")
    r.add_argument("--json", action="store_true", help="print the run summary as one JSON object")
    r.set_defaults(func=run_run, parameters={"n_ranks": "--np", "resume": "--resume", "mesh_only": "--mesh-only"})

    c = actions.add_parser("convergence", help="mesh convergence of the identified coefficients or of a sculling series",
                           description="Impulsive series: identify every level of a mesh series (straight cases, "
                                       "and optionally concave ones, on the ladder of --resolution) with the "
                                       "identification's own estimators, and report per segment and for the arm "
                                       "totals the observed order, Richardson extrapolation and grid convergence "
                                       "index (Celik et al. 2008), the shipped level's error and the cost per level. "
                                       "Sculling series (cases that differ only in --resolution): the same for the "
                                       "cycle-mean force (magnitude, direction), the thrust at psi = 30 deg, the "
                                       "stroke impulses and the per-segment mean F_N, with each level's error and "
                                       "the cheapest level that holds --target (and 2 deg on the direction).")
    c.add_argument("cases", nargs="+", metavar="CASE", help="run case folders of one series (any order)")
    c.add_argument("--shipped", default="k-1", metavar="LEVEL",
                   help="the level whose discretisation error is reported (a name or ladder index k [-]); default k-1")
    c.add_argument("--target", default="0.05", metavar="FRACTION",
                   help="discretisation error the shipped level should stay within [-]; default 0.05")
    c.add_argument("--window", default="0.2", metavar="S", help="impulsive: transient window left out [s]; "
                                                                "default 0.2 (sculling: the first cycle is left out)")
    c.add_argument("--out", metavar="FILE.json", help="write the report as JSON")
    c.add_argument("--json", action="store_true", help="print the report as one JSON object")
    c.set_defaults(func=run_convergence)

    c = actions.add_parser("collect", help="copy the kept files of a finished run into the cfd_data layout",
                           description="Copy the force files, dictionaries, manifest and a run summary (cells, "
                                       "checkMesh, steps, wall times, OpenFOAM build, STL sha256) of a finished "
                                       "CASE into DEST, the layout of cfd_data/; not the mesh or the fields.")
    c.add_argument("case", metavar="CASE", help="a folder after `dragfit cfd run`")
    c.add_argument("--out", required=True, metavar="DEST", help="folder to write: new, empty, or an earlier collect's "
                                                                 "copy (replaced); any other folder is refused")
    c.add_argument("--json", action="store_true", help="print the run summary as one JSON object")
    c.set_defaults(func=run_collect, parameters={"dest": "--out"})

    m = actions.add_parser("campaign", help="set up and run many cases on a Dask cluster, resumably",
                           description="Set up and run every case of a campaign file (TOML: [[case]] name, setup = "
                                       "the 'dragfit cfd setup' arguments, np, walltime, memory; [cluster] prologue, "
                                       "directives, max_attempts) into OUT/<name>, one case per Dask worker. Cases "
                                       "already finished are skipped and stopped ones resume from their latest "
                                       "checkpoint, so a campaign stopped at any point finishes on its next run; a job "
                                       "lost to its wall time is replaced. Progress on stderr (docs/cfd.md, "
                                       "'Campaigns'). Exit 0: every case done; 2: a case failed or bad input; "
                                       "130: Ctrl-C.")
    m.add_argument("campaign", metavar="FILE.toml", help="the campaign file")
    m.add_argument("--out", required=True, metavar="DIR", help="folder of the case folders")
    m.add_argument("--workers", default="1", metavar="N",
                   help="workers, i.e. cases at a time [-] (slurm, pbs: jobs at a time for each job shape of np, "
                        "walltime and memory); default 1 (each holds its case's np ranks)")
    m.add_argument("--cluster", default="local", choices=("local", "slurm", "pbs"),
                   help="local: a LocalCluster on this machine (default); slurm, pbs: one batch job per worker "
                        "through dask-jobqueue (pip install 'dragfit[cluster]')")
    m.add_argument("--queue", metavar="NAME", help="slurm, pbs: the partition or queue")
    m.add_argument("--account", metavar="NAME", help="slurm, pbs: the account to charge")
    m.add_argument("--walltime", metavar="HH:MM:SS",
                   help="slurm, pbs: each job's wall-time limit, for the cases whose campaign file gives none; default "
                        "01:00:00 (a case longer than that resumes in a new job from its latest checkpoint)")
    m.add_argument("--memory", metavar="SIZE", help="slurm, pbs: each job's memory, e.g. 8GB, for the cases whose "
                                                    "campaign file gives none; default 2GB a rank")
    m.add_argument("--collect", metavar="DIR", help="also 'dragfit cfd collect' each finished case into DIR/<name> "
                                                    "(the cases finished before too)")
    m.add_argument("--poll", default="30", metavar="S", help="seconds between progress reports [s], in [0.05, 3600]; "
                                                             "default 30")
    m.add_argument("--status", action="store_true",
                   help="print the table of the cases (state, simulated time and %% done, CPU seconds, attempts, "
                        "last error) and stop")
    m.add_argument("--dry-run", action="store_true",
                   help="print the table of what a run would do with each case (set up, resume from t, skip) and "
                        "its job, and stop: nothing is set up, run or queued")
    m.add_argument("--job-script", action="store_true",
                   help="slurm, pbs: print the batch job script of each job shape (its scheduler address a loopback "
                        "placeholder), and stop")
    m.set_defaults(func=run_campaign)


#: the motion options, and the motions they apply to
_MOTION_OPTIONS = {"omega": ("impulsive", "sculling"), "amplitude": ("sculling", "oscillation"),
                   "frequency": ("oscillation",), "cycles": ("sculling", "oscillation"), "ramp": ("sculling",),
                   "power_ratio": ("sculling",),
                   "mrf": ("impulsive",), "sweep": ("impulsive",)}
_REQUIRED = {"impulsive": ("omega",), "sculling": ("amplitude", "omega"), "oscillation": ("amplitude", "frequency")}


def _motion(args):
    """Return ``(omega [rad/s] or None, motion)`` for make_spec: a legacy name or a prescribed motion."""
    for option, kinds in _MOTION_OPTIONS.items():
        if getattr(args, option) not in (None, False) and args.motion not in kinds:
            raise InputError(f"--{option.replace('_', '-')}: applies to --motion {' or '.join(kinds)}, not {args.motion}")
    for option in _REQUIRED[args.motion]:
        if getattr(args, option) is None:
            raise InputError(f"--{option}: missing; --motion {args.motion} needs --{' --'.join(_REQUIRED[args.motion])}")
    omega = None if args.omega is None else quantity(args.omega, "--omega", RATE, RATE_UNIT)
    note = None if args.omega is None else rate_warning(args.omega, "--omega")
    if note:
        warnings.warn(note, DragfitWarning)  # printed after the set-up succeeds
    if args.motion == "impulsive":
        return omega, "mrf" if args.mrf else "mesh-rotation"
    cycles = 1 if args.cycles is None else parse_count(args.cycles, "--cycles")
    amplitude = parse_float(args.amplitude, "--amplitude")
    if args.motion == "sculling":
        ramp = None if args.ramp is None else parse_float(args.ramp, "--ramp")
        ratio = PAPER_POWER_RATIO if args.power_ratio is None else parse_float(args.power_ratio, "--power-ratio")
        return None, Sculling(amplitude, omega, cycles, ramp, ratio)
    return None, Oscillation(amplitude, parse_float(args.frequency, "--frequency"), cycles)


def _describe(motion) -> str:
    record = to_record(motion)
    return ", ".join([record.pop("kind")] + [f"{k} {v:.6g}" if isinstance(v, float) else f"{k} {v}"
                                             for k, v in record.items()])


def _rig(args):
    """Return the two-arm rig of ``--arms 2`` (or None), its options checked."""
    from dragfit.cfd.tethered_rig import PAPER_SPACING, TwoArmRig

    arms = parse_count(args.arms, "--arms")
    if arms not in (1, 2):
        raise InputError(f"--arms: expected 1 or 2, got {args.arms!r}")
    if arms == 1:
        for option in ("spacing", "tank") if args.tow is not None else ("spacing", "offset", "tank"):
            if getattr(args, option) is not None:
                raise InputError(f"--{option}: applies to --arms 2" + (" or --tow" if option == "offset" else ""))
        return None
    if args.motion != "sculling":
        raise InputError(f"--arms 2: the rig's arms scull; expected --motion sculling, got {args.motion}")
    if args.offset is None:
        raise InputError("--offset: missing; --arms 2 needs the sculling offset psi [deg]")
    tank = None
    if args.tank is not None:
        parts = args.tank.lower().split("x")
        if len(parts) != 3:
            raise InputError(f"--tank: expected LxWxH in m, e.g. 0.4x0.5x0.5, got {args.tank!r}")
        tank = tuple(parse_float(v, "--tank") for v in parts)
    spacing = PAPER_SPACING if args.spacing is None else parse_float(args.spacing, "--spacing")
    return TwoArmRig(offset_deg(args.offset), spacing, tank)


def offset_deg(text: str) -> float:
    """Return ``--offset`` in degrees, as the rig and the tow take it: a bare number in deg, or with a unit
    (30deg, 0.52rad), as simulate reads an angle."""
    return in_unit(quantity(text, "--offset", ANGLE, "deg"), ANGLE, "deg")


def _tow(args):
    """Return the towed case's stream of ``--tow U --offset PSI`` (or None), its options checked."""
    from dragfit.cfd.towing import Tow

    if args.tow is None:
        return None
    if args.motion != "sculling":
        raise InputError(f"--tow: the towed arm sculls; expected --motion sculling, got {args.motion}")
    if args.offset is None:
        raise InputError("--offset: missing; --tow needs the sculling offset psi [deg] that fixes the body's axis")
    speed = quantity(args.tow, "--tow", SPEED, SPEED_UNIT)
    if speed < 0:
        raise InputError(f"--tow: expected a towing speed >= 0 m/s (the body moving forward), got {args.tow!r}")
    return Tow(speed, offset_deg(args.offset))


def _checkpoint(text):
    """Return ``--checkpoint`` as make_spec takes it: "auto", None (``none``) or a time [s]."""
    if text is None:
        return "auto"
    if text.strip().lower() == "none":
        return None
    return parse_float(text, "--checkpoint")


def _mesh_folder(folder: Path):
    """Return ``(manifest, configuration, params, bend)`` of a folder written by ``dragfit mesh CONFIG``, else None.

    The folder's one JSON manifest of a configuration (not ``imported``) gives the geometry; the case
    rebuilds the same arm from it (the mesh is a function of the parameters). None for anything else
    (an imported arm's folder, which the case writer reads itself, or no folder).
    """
    from dragfit.geometry import read_geometry
    from dragfit.inputs import read_json

    if not folder.is_dir():
        return None
    found = []
    for path in sorted(folder.glob("*.json")):
        try:
            record = read_json(path, "a mesh manifest (JSON)")
        except InputError:  # another JSON file beside the arm's, or none of dragfit's
            continue
        if isinstance(record, dict) and record.get("configuration") in CONFIGURATIONS and "parameters" in record:
            found.append(path)
    if len(found) > 1:
        raise InputError(f"{folder}: {len(found)} manifests of 'dragfit mesh' ({', '.join(p.name for p in found)}); "
                         "expected one arm per folder")
    return (found[0], *read_geometry(found[0])) if found else None


def run_setup(args) -> int:
    from dragfit.cfd.openfoam_case import MAX_CO, Layers, make_spec, read_manifest, write_case

    omega, motion = _motion(args)
    rig = _rig(args)
    sweep = quantity("90" if args.sweep is None else args.sweep, "--sweep", ANGLE, "deg")
    mesh = _mesh_folder(Path(args.configuration)) if args.configuration not in CONFIGURATIONS else None
    if mesh is not None:
        if args.set:
            raise InputError(f"--set: not with {mesh[0]}, a folder of 'dragfit mesh' (its manifest is the geometry); "
                             f"expected 'dragfit cfd setup {mesh[1]}' with every --set, or the folder alone")
        args.configuration, params, bend = mesh[1:]
    elif args.configuration in CONFIGURATIONS:
        params, bend = parse_overrides(args.set, bend=DEFAULT_BENDS[args.configuration])
    elif Path(args.configuration).is_dir():
        if args.set:
            raise InputError("--set: not with an imported arm's folder (its files are the geometry)")
        params = bend = None
    else:
        raise InputError(f"configuration: invalid choice: {args.configuration!r} (choose from "
                         f"{', '.join(CONFIGURATIONS)}, or the folder of an arm written by 'dragfit mesh import')")
    out = Path(args.out)
    layers = None if args.no_layers else Layers(parse_count(args.layers, "--layers"),
                                                 parse_float(args.layer_expansion, "--layer-expansion"),
                                                 parse_float(args.layer_final, "--layer-final"))
    spec = make_spec(args.configuration, omega, params=params, bend=bend, resolution=args.resolution,
                     motion=motion, sweep=sweep, n_ranks=parse_count(args.np, "--np"), name=out.resolve().name, layers=layers,
                     surface_output=args.surface_output,
                     max_co=MAX_CO if args.max_co is None else parse_float(args.max_co, "--max-co"), rig=rig,
                     tow=_tow(args), checkpoint_s=_checkpoint(args.checkpoint))
    write_case(spec, out, force=args.force)
    if args.no_layers:
        warnings.warn(NO_LAYERS, DragfitWarning)
    progress(f"dragfit cfd setup: {spec.configuration}, {_describe(spec.motion)}, resolution "
             f"{args.resolution} (background {spec.mesh.background_D:.4g} D), end time {spec.end_time:.6g} s "
             f"-> {out}; next: dragfit cfd run {out} --np N")
    if args.json:
        emit_json({"case": str(out), "manifest": read_manifest(out)})
    return 0


#: What a mesh without prism layers costs, measured on the bundled plain-arm runs (cfd_data/plain-arm/, k = -1).
NO_LAYERS = ("--no-layers: no prism layers on the arm. Measured at k = -1 (cfd_data/plain-arm/): the sculling thrust "
             "at psi = 30 deg and the cycle-mean force stay within 2 % of the layered mesh's, but the stroke impulses "
             "are 9 % (power) and 17 % (recovery) lower and the impulsive lambda_N of single segments differ by up to "
             "15 %; coarser layer-less meshes were not measured. Keep the layers for coefficients and validation "
             "(docs/cfd.md, Prism layers)")


def run_run(args) -> int:
    from dragfit.cfd.openfoam_run import RunInterrupted, run_case

    from dragfit.cfd.case_manifest import check_runnable

    ranks = None if args.np is None else parse_count(args.np, "--np")
    if Path(args.case).is_dir() and (Path(args.case) / "dragfit-case.json").exists():
        check_runnable(Path(args.case) / "dragfit-case.json")  # before the tools are looked for
    try:
        summary = run_case(args.case, n_ranks=ranks, report=progress, mesh_only=args.mesh_only, resume=args.resume)
    except RunInterrupted as exc:
        if "resumable" not in str(exc):
            raise
        raise RunInterrupted(f"{exc}: dragfit cfd run {args.case} --resume") from None
    progress(f"dragfit cfd run: {args.case}: {summary['cells']} cells, "
             + (f"{summary['steps']} steps, " if "steps" in summary else "")
             + f"{summary['wall_total_s']:.0f} s wall; "
             + (f"the mesh only (no solver run, no forces); next: dragfit cfd run {args.case}" if args.mesh_only
                else f"forces in {Path(args.case) / 'postProcessing'}"))
    if args.json:
        emit_json(summary)
    return 0


def run_convergence(args) -> int:
    from dragfit.cfd.openfoam_case import resolution_mesh
    from dragfit.identify.grid_convergence import analyse_series
    from dragfit.validate.sculling_convergence import analyse_series as analyse_sculling, is_sculling_case

    target = parse_float(args.target, "--target")
    if not 0 < target < 1:
        raise InputError(f"--target: expected a fraction in (0, 1), got {args.target!r}")
    window = parse_float(args.window, "--window")
    check_outputs(args.cases, [("--out", args.out)])
    sculling = [is_sculling_case(case) for case in args.cases]
    if any(sculling) and not all(sculling):
        raise InputError("cfd convergence: a series is either sculling cases or impulsive ones; got both: "
                         + ", ".join(f"{c} ({'sculling' if s else 'impulsive'})" for c, s in zip(args.cases, sculling)))
    if all(sculling):
        report = analyse_sculling(args.cases, resolution_mesh(args.shipped).k, target)
    else:
        report = analyse_series(args.cases, resolution_mesh(args.shipped).k, target, window)
    if args.out:
        with atomic_write(args.out) as handle:
            json.dump(report, handle, indent=1, allow_nan=False)
            handle.write("\n")
    (_progress_sculling if all(sculling) else _progress_impulsive)(report, target)
    if args.json:
        emit_json(report)
    return 0


def _progress_impulsive(report: dict, target: float) -> None:
    shipped, goal = report["shipped"], report["goal"]
    for name in ("arm_F_N", "arm_F_T", "r"):
        g = goal.get(name)
        progress(f"dragfit cfd convergence: {name} at {shipped['level']}: " + (
            "not assessed" if g is None else
            f"error {100 * g['shipped_error']:.1f} % against the {g['reference']} value (bound "
            f"{100 * g['shipped_error_bound']:.1f} %), target {100 * target:g} % "
            + ("met" if g["met"] else f"not met; level k = {g['level_needed']:.1f} would reach it")))


def _progress_sculling(report: dict, target: float) -> None:
    shipped, goal = report["shipped"], report["goal"]
    for key in ("thrust_30deg_N", "force_magnitude_N", "force_direction_deg", "power_impulse_N_s",
                "recovery_impulse_N_s"):
        s = shipped[key]
        size = (f"{s['error']:.2f} deg (bound {s['error_bound']:.2f} deg)" if s["unit"] == "deg" else
                f"{100 * s['error']:.1f} % (bound {100 * s['error_bound']:.1f} %)")
        progress(f"dragfit cfd convergence: {key} at {shipped['level']}: error {size} against the "
                 f"{s['reference']} value; " + ("met" if goal[key]["met"] else "not met"))
    progress(f"dragfit cfd convergence: cheapest level holding {100 * target:g} % and "
             f"{goal['angle_target_deg']:g} deg: {goal['cheapest_level'] or 'none of the series'}")


def run_collect(args) -> int:
    from dragfit.cfd.collect import collect

    dest = collect(args.case, args.out)
    kept = sorted(p.relative_to(dest).as_posix() for p in dest.rglob("*") if p.is_file())
    progress(f"dragfit cfd collect: {args.case} -> {dest} ({len(kept)} files)")
    if args.json:
        emit_json({"case": str(args.case), "out": str(dest), "files": kept,
                   "summary": json.loads((dest / "run-summary.json").read_text())})
    return 0


def _setup_args(case, folder):
    """Return the parsed ``dragfit cfd setup`` arguments of a campaign case (InputError naming it if bad)."""
    from dragfit.cli import build_parser, negative_values

    argv = negative_values(["cfd", "setup", *case.setup, "--out", str(folder), "--np", str(case.n_ranks)])
    try:
        return build_parser(("cfd",)).parse_args(argv)
    except InputError as exc:
        raise InputError(f"campaign case {case.name}: setup: {exc}") from None
    except SystemExit:  # an argument that prints and exits (--help, --version) sets up no case
        raise InputError(f"campaign case {case.name}: setup: {' '.join(case.setup)!r} sets up no case; expected the "
                         "arguments of a set-up") from None


def campaign_setup(case, folder) -> None:
    """Write one campaign case with ``dragfit cfd setup`` (a module-level function: Dask pickles it)."""
    run_setup(_setup_args(case, folder))


def _campaign_options(args):
    """Return the campaign's job options from the command line, checked (one line naming the option if bad)."""
    from dragfit.cfd.campaign import memory_bytes, plain, walltime_seconds

    options = {key: value for key in ("queue", "account", "walltime", "memory")
               if (value := getattr(args, key)) is not None}
    if options and args.cluster == "local":
        raise InputError(f"--{next(iter(options))}: applies to --cluster slurm or pbs")
    if args.job_script and args.cluster == "local":
        raise InputError("--job-script: applies to --cluster slurm or pbs")
    for key in ("queue", "account"):
        if key in options and any(c.isspace() for c in plain(options[key], f"--{key}")):
            raise InputError(f"--{key}: {options[key]!r} holds white space; expected one name")
    if "walltime" in options:
        walltime_seconds(options["walltime"], "--walltime")
    if "memory" in options:
        memory_bytes(options["memory"], "--memory")
    if sum((args.status, args.dry_run, args.job_script)) > 1:
        raise InputError("--status, --dry-run, --job-script: one at a time")
    return options


def _parse_poll(text) -> float:
    poll = parse_float(text, "--poll")
    if not 0.05 <= poll <= 3600:
        raise InputError(f"--poll: expected seconds in [0.05, 3600], got {text!r}")
    return poll


def run_campaign(args) -> int:
    from dragfit.cfd import batch_cluster, campaign, campaign_run

    plan = campaign.read_campaign(args.campaign)
    workers = parse_count(args.workers, "--workers")
    poll = _parse_poll(args.poll)
    options = _campaign_options(args)
    plan = campaign.with_defaults(plan, options.pop("walltime", None), options.pop("memory", None))
    for case in plan.cases:  # a typo fails here, before any case runs
        _setup_args(case, Path(args.out) / case.name)
    if args.status or args.dry_run:
        rows = [campaign.case_status(Path(args.out) / c.name, c, plan.max_attempts) for c in plan.cases]
        if args.dry_run:
            rows = [_planned(row, Path(args.out) / c.name, c, args.cluster) for row, c in zip(rows, plan.cases)]
        print(campaign.status_table(rows), end="")
        return 0
    if args.cluster != "local" and not args.job_script:
        batch_cluster.check_submit(args.cluster)
    try:
        import dask
        from dask.distributed import Client
    except ImportError:
        raise InputError("dragfit cfd campaign: needs dask[distributed] (pip install 'dragfit[dask]')") from None
    if args.cluster != "local":
        batch_cluster.import_jobqueue()  # before the clusters: keep this process's Ctrl-C
    if args.job_script:  # nothing connects to a printed script's scheduler: keep it on the loopback
        options["scheduler_options"] = {"host": "127.0.0.1"}
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}), contextlib.ExitStack() as stack:
        # a lost worker is the campaign's to count (campaign-attempts.json), not retried unseen by Dask
        clients = _clients(args, plan, workers, options, stack, Client)
        if args.job_script:
            return 0
        if args.cluster == "local":
            progress(f"dragfit cfd campaign: {len(plan.cases)} cases on a local cluster of {workers} worker(s)")
        results = campaign_run.run_campaign(list(plan.cases), args.out, clients, campaign_setup, report=progress,
                                            collect_to=args.collect, poll=poll, max_attempts=plan.max_attempts)
    progress(f"dragfit cfd campaign: {len(results)} of {len(plan.cases)} cases done in {args.out}")
    return 0


def _clients(args, plan, workers: int, options: dict, stack, Client):
    """Return the campaign's Dask client(s): one LocalCluster, or a batch cluster per job shape (adapted)."""
    from dragfit.cfd import batch_cluster, campaign

    if args.cluster == "local":
        cluster = stack.enter_context(batch_cluster.make_cluster("local", workers))
        return stack.enter_context(Client(cluster))
    clients, todo = {}, {}
    for case in plan.cases:
        if args.job_script or campaign.case_state(Path(args.out) / case.name, case) != "done":
            todo.setdefault(case.resources, []).append(case)
    for shape, cases in todo.items():
        n_ranks, walltime, memory = shape
        cluster = stack.enter_context(batch_cluster.job_cluster(
            args.cluster, n_ranks, walltime, memory, prologue=plan.prologue, directives=plan.directives,
            **({"interface": plan.interface} if plan.interface else {}),
            **({} if args.job_script else {"log_directory": str(Path(args.out) / batch_cluster.JOB_LOGS)}), **options))
        if args.job_script:
            print(f"# {', '.join(c.name for c in cases)}: np {n_ranks}, walltime "
                  f"{walltime or batch_cluster.DEFAULT_WALLTIME}")
            print(cluster.job_script(), end="")
            continue
        jobs = min(workers, len(cases))
        # adapt, not scale: a job that ends (its wall time) is replaced while cases are left
        cluster.adapt(minimum_jobs=jobs, maximum_jobs=jobs)
        progress(f"dragfit cfd campaign: {len(cases)} case(s) of np {n_ranks}: {jobs} {args.cluster} job(s) at a time, "
                 f"walltime {walltime or batch_cluster.DEFAULT_WALLTIME}"
                 + ("" if walltime else " (the default)") + f", memory {memory or f'{2 * n_ranks}GB'}")
        clients[shape] = stack.enter_context(Client(cluster))
    return clients


def _planned(row: dict, folder: Path, case, cluster: str) -> dict:
    """Return a ``--status`` row with what a run would do with the case as its state (``--dry-run``)."""
    from dragfit.cfd import batch_cluster, campaign_run
    from dragfit.cfd.campaign import progress_s

    if row["state"] == "done":
        action = "done: skip"
    elif row["state"] == "stalled":
        action = "stalled: fail"
    elif row["state"] == "new":
        action = "set up, run"
    elif campaign_run.resumable(folder):
        action = f"resume from {progress_s(folder):.5g} s"
    else:
        action = "run from the start"
    if cluster != "local":
        action += (f" (np {case.n_ranks}, {case.walltime or batch_cluster.DEFAULT_WALLTIME}, "
                   f"{case.memory or f'{2 * case.n_ranks}GB'})")
    return row | {"state": action}
