"""``dragfit export mujoco|elastica``: the table for another simulator (docs/elsewhere.md).

``mujoco``: the two-arm swimmer as MJCF with the table's drag law, and its simulate.py;
``elastica``: one arm's PyElastica forcing (table.json, arm_forcing.py) and its sculling example.
"""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import Iterator

from dragfit.atomic import all_or_nothing
from dragfit.cli._common import emit_json, progress
from dragfit.cli.simulate import coefficient_inputs, law_name
from dragfit.outputs import check_folder_target, check_outputs


def register(sub) -> None:
    p = sub.add_parser("export", description="Write a coefficient table for another simulator: the two-arm "
                                             "swimmer of docs/model.md section 5 for MuJoCo, one soft arm for "
                                             "PyElastica (docs/elsewhere.md).")
    targets = p.add_subparsers(dest="target", metavar="TARGET", parser_class=type(p))
    targets.required = True
    m = targets.add_parser("mujoco", help="MJCF model and simulate.py (MuJoCo's passive-force callback)",
                           description="Write DIR/swimmer.xml (body, capsule segments with the swimmer's masses "
                                       "and inertias, planar joints, the model's force laws as body user data) and "
                                       "DIR/simulate.py (with dragfit_formulas.py, dragfit_stroke.py), which "
                                       "drives the prescribed sculling gait exactly and "
                                       "prints one JSON object with V_over_L: python3 DIR/simulate.py "
                                       "--amplitude DEG --offset DEG --omega RAD_S --json (or --omega 40deg/s). Needs 'pip install "
                                       "dragfit[mujoco]' (or mujoco) to run, not to export.")
    m.add_argument("--coefficients", required=True, metavar="TABLE",
                   help="a coefficient table file, or 'bundled' / 'strip'")
    m.add_argument("--law", metavar="NAME", type=law_name,
                   help="the force-law model to export: law1, law1+added_mass or one the table carries (inflow, wake, ...); "
                        "default the table's best")
    m.add_argument("--out", required=True, metavar="DIR", help="output folder")
    m.add_argument("--json", action="store_true", help="print one JSON object with the files written")
    m.set_defaults(func=run_mujoco, parameters={"exponents": "--exponent FILE of simulate or sweep (export takes none)"})
    e = targets.add_parser("elastica", help="PyElastica forcing module and a sculling-arm example (one soft arm)",
                           description="Write DIR/table.json, DIR/arm_forcing.py (a thin module: TABLE and "
                                       "dragfit's TableForcing, which applies each segment's law (1) to a Cosserat "
                                       "rod's elements by arclength, PrescribedBaseRotation and lump_added_mass), "
                                       "DIR/sculling_arm.py (one arm, its base driven through eq. 3, tethered; "
                                       "prints one JSON object with the cycle-mean base force and the thrust: "
                                       "python3 DIR/sculling_arm.py --offset 30) and DIR/README.md. Needs 'pip "
                                       "install dragfit[elastica]' (pyelastica) to run, not to export; "
                                       "docs/elsewhere.md.")
    e.add_argument("--coefficients", required=True, metavar="TABLE",
                   help="a coefficient table file, or 'bundled' / 'strip'")
    e.add_argument("--out", required=True, metavar="DIR", help="output folder")
    e.add_argument("--json", action="store_true", help="print one JSON object with the files written")
    e.set_defaults(func=run_elastica)


@contextlib.contextmanager
def exported(out: str) -> Iterator[None]:
    """Within the block, the export's files into ``out`` appear together at its end, or none (a refused
    file, a full disk or a signal between two files leaves none of them), and a folder the block made
    is gone again after a failure."""
    folder = Path(out)
    made = not folder.exists()
    try:
        with all_or_nothing():
            yield
    except BaseException:
        if made and folder.is_dir() and not any(folder.iterdir()):
            folder.rmdir()
        raise


def run_mujoco(args) -> int:
    from dragfit.coefficients import load_table
    from dragfit.sim.mujoco_export import MODEL, MODULES, SCRIPT, export_mujoco

    check_folder_target("--out", args.out)
    names = (MODEL, SCRIPT, *MODULES)
    check_outputs(coefficient_inputs(args), [("--out", Path(args.out) / name) for name in names])
    table = load_table(args.coefficients)
    with exported(args.out):
        written = export_mujoco(table, args.out, law=args.law)
    progress(f"dragfit export mujoco: {table.name}, model {args.law or 'the table best'}, "
             f"{len(table.lambda_N)} segments per arm -> "
             f"{', '.join(str(p) for p in written.values())}; run: python3 {written['script']} "
             "--amplitude 20 --offset 30 --omega 40deg/s --json")
    if args.json:
        emit_json({"coefficients": table.name, "law": args.law, "files": {k: str(v) for k, v in written.items()}})
    return 0


def run_elastica(args) -> int:
    from dragfit.coefficients import load_table
    from dragfit.sim.elastica_export import MODULE, README, SCRIPT, TABLE, export_elastica

    check_folder_target("--out", args.out)
    names = (TABLE, MODULE, SCRIPT, README)
    check_outputs(coefficient_inputs(args), [("--out", Path(args.out) / name) for name in names])
    table = load_table(args.coefficients)
    with exported(args.out):
        written = export_elastica(table, args.out)
    progress(f"dragfit export elastica: {table.name}, {table.n_segments} segments -> "
             f"{', '.join(str(p) for p in written.values())}; run: python3 {written['script']} --offset 30")
    if args.json:
        emit_json({"coefficients": table.name, "files": {k: str(v) for k, v in written.items()}})
    return 0
