"""``dragfit ingest``: per-zone CFD force exports -> the forces dataset (NetCDF), docs/cli.md."""

from __future__ import annotations

import warnings
from pathlib import Path

from dragfit.cli._common import emit_json, parse_count, parse_float, progress
from dragfit.cli.units import RATE, RATE_UNIT, quantity, rate_warning
from dragfit.errors import InputError
from dragfit.outputs import check_outputs
from dragfit.geometry import CONFIGURATIONS
from dragfit.outputs import package_data

#: the layouts of dragfit.cfd.registry.FORMATS, spelled out so that building the parser of every
#: subcommand does not import pandas and xarray (tests/cfd/test_cli.py checks they agree)
FORMAT_CHOICES = ("auto", "fluent-xy", "fluent-report", "openfoam", "fluent-forces", "csv")


def register(sub) -> None:
    p = sub.add_parser("ingest",
                       description="Read per-zone force exports (files, or an OpenFOAM case / postProcessing "
                                   "folder) into force(time, segment, component) [N], theta(time) [rad] and the "
                                   "case metadata. A case written by 'dragfit cfd setup' supplies --config, "
                                   "--omega, --frame, the geometry and the patch map from its dragfit-case.json.")
    p.add_argument("paths", nargs="*", metavar="PATH", help="force files, or an OpenFOAM case/postProcessing folder")
    p.add_argument("--bundled", metavar="NAME",
                   help="instead of PATH: a CFD case bundled with dragfit, by its folder in a source checkout's "
                        "cfd_data/ (e.g. sculling-A20, convergence/straight-k-2); no checkout needed")
    p.add_argument("--list-bundled", action="store_true", help="list the bundled CFD cases (NAME, case, motion, "
                                                                "steps) and exit")
    p.add_argument("--case", metavar="NAME", help="case name (default: the case folder's name, else the first path's "
                                                  "name)")
    p.add_argument("--config", choices=(*CONFIGURATIONS, "imported"), help="arm configuration (required without a case manifest)")
    p.add_argument("--omega", metavar="RAD_PER_S",
                   help="rotation rate [rad/s], or with a unit: 1rad/s, 57.3deg/s (required without a case manifest)")
    p.add_argument("--format", default="auto", choices=FORMAT_CHOICES, help="input layout (default: sniff the header)")
    p.add_argument("--map", action="append", default=[], metavar="ZONE=SEGMENT",
                   help="zone (patch, function object, report or curve name) to segment 1..n; "
                        "ZONE=SEGMENT:x|y|z for a scalar report, ZONE=none for a zone that is no segment")
    p.add_argument("--map-pattern", action="append", default=[], metavar="REGEX",
                   help="map zone names by a regular expression with groups (?P<segment>...) and optionally "
                        "(?P<component>...), e.g. '(?P<component>f[xyz])-wall(?P<segment>\\d+)'")
    p.add_argument("--frame", choices=("inertial", "rotating"),
                   help="frame of the force components: inertial (moving mesh) or rotating (MRF); "
                        "default: the manifest's, else inertial")
    p.add_argument("--geometry", metavar="MANIFEST.json", help="mesh or case manifest of the arm")
    p.add_argument("--kinematic", action="store_true",
                   help="the OpenFOAM forces are kinematic (run without 'rho rhoInf'): multiply by --rho once")
    p.add_argument("--rho", metavar="KG_PER_M3", help="density for --kinematic [kg/m^3] (default: manifest, else 1000)")
    p.add_argument("--cumulative-bins", action="store_true",
                   help="OpenFOAM forceBin.dat was written with 'cumulative yes' (running sums over the bins)")
    p.add_argument("--surfaces", action="store_true",
                   help="integrate per-face p and wall shear stress over dragfit's segments: an OpenFOAM case set "
                        "up with --surface-output, or Fluent ASCII surface exports (flow time in the names)")
    p.add_argument("--segments", metavar="N", help="with --surfaces: cut the arm into N segments [-] (default: the "
                                                   "geometry's), no new run needed")
    p.add_argument("--out", metavar="FORCES.nc", help="output NetCDF file (required, except with --list-bundled)")
    p.add_argument("--json", action="store_true", help="print one JSON object summarising the dataset")
    p.set_defaults(func=run, parameters={"fmt": "--format", "mapping": "--map", "patterns": "--map-pattern",
                                         "n_segments": "--segments", "omega_rad_s": "--omega"})


#: The reading options, which a bundled case (ingested already, from its manifest) does not take.
READING = ("case", "config", "omega", "map", "map_pattern", "frame", "geometry", "kinematic", "rho",
           "cumulative_bins", "surfaces", "segments")


def run(args) -> int:
    from dragfit.cfd import ingest, write_forces
    from dragfit.cfd.dataset import unmapped_zones

    if args.list_bundled:
        return _list_bundled(args.json)
    if not args.paths and args.bundled is None:
        raise InputError("PATH: missing; expected force files or an OpenFOAM case folder, or --bundled NAME")
    if args.out is None:
        raise InputError("--out: missing; expected the output NetCDF file")
    omega = None if args.omega is None else quantity(args.omega, "--omega", RATE, RATE_UNIT)
    note = None if args.omega is None else rate_warning(args.omega, "--omega")  # 57.3 is deg/s, read as rad/s
    check_outputs([*args.paths, *package_data()], [("--out", args.out)])
    rho = None if args.rho is None else parse_float(args.rho, "--rho")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ds = _bundled(args) if args.bundled is not None else ingest(
            args.paths, case=args.case, config=args.config, omega=omega, fmt=args.format, mapping=args.map,
            frame=args.frame, geometry=args.geometry, rho=rho, kinematic=args.kinematic,
            cumulative_bins=args.cumulative_bins, patterns=args.map_pattern, surfaces=args.surfaces,
            n_segments=None if args.segments is None else parse_count(args.segments, "--segments"))
    out = write_forces(ds, Path(args.out))
    for w in caught:  # after the write: a failed one prints its error line alone
        progress(f"dragfit ingest: warning: {w.message}")
    if note:
        progress(f"dragfit ingest: warning: {note}")
    progress(f"dragfit ingest: {ds.attrs['case']}: {ds.sizes['time']} times x {ds.sizes['segment']} segments "
             f"({ds.attrs['format']}, frame {ds.attrs['frame']}) -> {out}")
    if args.json:
        time = ds["time"].values
        emit_json({"out": str(out), "case": ds.attrs["case"], "configuration": ds.attrs["configuration"],
                   "omega_rad_s": ds.attrs["omega_rad_s"], "frame": ds.attrs["frame"], "format": ds.attrs["format"],
                   "solver": ds.attrs["solver"], "n_time": int(time.size), "n_segments": int(ds.sizes["segment"]),
                   "time_s": [float(time[0]), float(time[-1])], "variables": sorted(ds.data_vars),
                   "complete": None if "complete" not in ds.attrs else bool(ds.attrs["complete"]),
                   "unmapped": unmapped_zones(ds)})
    return 0


def _bundled(args):
    """Return the bundled case ``args.bundled``; InputError for paths or reading options beside it."""
    from dragfit import cfd_data

    given = [f"--{name.replace('_', '-')}" for name in READING if getattr(args, name) not in (None, False, [])]
    if args.paths or given or args.format != "auto":
        extra = ", ".join([*(["PATH"] if args.paths else []), *given, *(["--format"] if args.format != "auto" else [])])
        raise InputError(f"--bundled: takes only --out and --json, not {extra}; the bundled case was ingested from "
                         "its manifest already")
    if args.bundled not in cfd_data.names():
        raise InputError(f"--bundled {args.bundled}: unknown bundled case; expected one of "
                         f"{', '.join(cfd_data.names())} (dragfit ingest --list-bundled)")
    return cfd_data.load(args.bundled)


def _list_bundled(as_json: bool) -> int:
    """Print the bundled CFD cases, one line each (or one JSON object); return 0."""
    from dragfit import cfd_data

    rows = [cfd_data.describe(name) for name in cfd_data.names()]
    if as_json:
        emit_json({"bundled": rows})
        return 0
    keys = ("name", "case", "set_up_as", "configuration", "frame", "resolution", "steps", "motion")
    table = [[str(r[k]) if k != "motion" else _motion_text(r[k]) for k in keys] for r in rows]
    widths = [max(len(k), *(len(line[i]) for line in table)) for i, k in enumerate(keys)]
    for line in [list(keys), *table]:
        print("  ".join(cell.ljust(w) for cell, w in zip(line, widths)).rstrip())
    return 0


def _motion_text(record: dict) -> str:
    """Return a motion record as one cell: its kind, then name=value (numbers in %g)."""
    rest = [f"{k}={v:g}" if isinstance(v, (int, float)) else f"{k}={v}" for k, v in record.items() if k != "kind"]
    return " ".join([record["kind"], *rest])
