"""``dragfit mesh``: write a configuration's segmented arm for CFD mesh tools, or import a user's arm."""

from __future__ import annotations

from dragfit.cli._common import emit_json, parse_count, parse_float, progress
from dragfit.errors import InputError
from dragfit.geometry import CONFIGURATIONS, DEFAULT_BENDS, build_arm, parse_overrides
from dragfit.geometry.export import FORMATS, arm_files, export_arm
from dragfit.geometry.imported import arm_name
from dragfit.outputs import check_folder_target, check_outputs

IMPORT = "import"
#: options of ``mesh import`` only, with their defaults (a configuration run refuses them)
_IMPORT_OPTIONS = {"centreline": None, "segments": "10", "axis": "centreline", "base_at": None, "normal": None,
                   "scale": "1"}


def register(sub) -> None:
    p = sub.add_parser("mesh",
                       description="Write DIR/<config>.stl (ASCII multi-solid), <config>.segments.csv and "
                                   "<config>.json. Lengths in m; angles in the --set values in rad, or in deg "
                                   "with a _deg suffix (bend_angle_deg=90). 'dragfit mesh import SURFACE "
                                   "--centreline LINE.csv --segments N' segments a user's closed surface "
                                   "(STL, OBJ, PLY, VTU, ...) instead and writes the same files, named after it.")
    p.add_argument("configuration", choices=(*CONFIGURATIONS, IMPORT),
                   help="arm configuration (Fig. 3a), or 'import' followed by a surface file")
    p.add_argument("surface", nargs="?", metavar="SURFACE", help="with import: the closed surface of the arm")
    p.add_argument("--out", default=".", metavar="DIR", help="output folder (default: current folder)")
    p.add_argument("--format", default="stl", metavar="LIST",
                   help=f"comma-separated extra formats among {','.join(FORMATS)} (STL, CSV, JSON always)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override an ArmParameters field (D=0.03, n_segments=8) or the bend "
                        "(bend_angle_deg=80, bend_start=0.6): a positive angle turns the tip toward the motion "
                        "(+y, concave), a negative one away (convex)")
    g = p.add_argument_group("import", "options of 'dragfit mesh import SURFACE' (lengths in m)")
    g.add_argument("--centreline", metavar="LINE.csv", help="centreline, columns x_m,y_m,z_m from base to tip")
    g.add_argument("--segments", metavar="N", help="number of equal-arclength segments [-] (default 10)")
    g.add_argument("--axis", choices=("centreline", "straight"),
                   help="straight: the surface's principal axis instead of a centreline file")
    g.add_argument("--base-at", metavar="X,Y,Z", help="with --axis straight: a point near the base end [m] "
                                                       "(default: the wider end)")
    g.add_argument("--normal", metavar="X,Y,Z", help="direction of motion in the surface's frame, made +y of the "
                                                      "CFD frame (default: toward the centreline's bend)")
    g.add_argument("--scale", metavar="FACTOR", help="multiply the surface and centreline coordinates to get m "
                                                      "(0.001 for mm); default 1")
    p.add_argument("--json", action="store_true", help="print one JSON object with the files and the segment table")
    p.set_defaults(func=run, parameters={"formats": "--format", "file_format": "--format", "pairs": "--set",
                                         "n_segments": "--segments"})


def _point(text, field: str):
    if text is None:
        return None
    parts = text.split(",")
    if len(parts) != 3:
        raise InputError(f"{field}: expected X,Y,Z (three comma-separated numbers), got {text!r}")
    return [parse_float(v, field) for v in parts]


def _imported(args):
    from dragfit.geometry.imported import import_files

    if args.set:
        raise InputError("--set: not with import (the surface file is the geometry)")
    opts = {k: (getattr(args, k) if getattr(args, k) is not None else v) for k, v in _IMPORT_OPTIONS.items()}
    return import_files(args.surface, opts["centreline"], parse_count(opts["segments"], "--segments"), axis=opts["axis"],
                        base_at=_point(opts["base_at"], "--base-at"), normal=_point(opts["normal"], "--normal"),
                        scale=parse_float(opts["scale"], "--scale"))


def run(args) -> int:
    check_folder_target("--out", args.out)
    formats = [f.strip() for f in args.format.split(",") if f.strip()]
    if args.configuration == IMPORT:
        if args.surface is None:
            raise InputError("mesh import: SURFACE missing; expected a closed surface file (STL, OBJ, PLY, VTU, ...)")
        inputs = [p for p in (args.surface, args.centreline) if p is not None]
        name = arm_name(args.surface)
    else:
        given = [f"--{k.replace('_', '-')}" for k in _IMPORT_OPTIONS if getattr(args, k) is not None]
        if args.surface is not None or given:
            raise InputError(f"{args.surface or ' '.join(given)}: only with 'dragfit mesh import SURFACE'")
        inputs, name = [], args.configuration
    # every file the command writes, checked against its inputs first: 'mesh import arm.stl' in the
    # folder of arm.stl would otherwise write arm.stl over its own input
    check_outputs(inputs, [(f"--out ({kind})", path) for kind, path in arm_files(name, args.out, formats).items()])
    if args.configuration == IMPORT:
        arm = _imported(args)
    else:
        params, bend = parse_overrides(args.set, bend=DEFAULT_BENDS[args.configuration])
        arm = build_arm(args.configuration, params, bend)
    written = export_arm(arm, args.out, formats)
    progress(f"dragfit mesh: {arm.name}: {len(arm.mesh.faces)} faces, "
             f"{arm.params.n_segments} segments -> {', '.join(str(p) for p in written.values())}")
    if args.json:
        emit_json({"configuration": arm.configuration, "name": arm.name,
                   "files": {kind: str(path) for kind, path in written.items()},
                   "segments": arm.segments.to_dict(orient="records")})
    return 0
