"""Make the bundled table, ``dragfit/coefficients/data/bundled.json``, from the CFD cases in ``cfd_data/``.

    python3 -m dragfit.identify.bundle [CFD_DATA] [--out PATH] [--plots DIR]

Every folder of CFD_DATA (default ``cfd_data``) that holds a case manifest ``dragfit-case.json``
is one case: it is ingested as ``dragfit ingest CASE`` would (configuration, omega, frame,
geometry and patch map from the manifest), and all cases are identified together as
``dragfit identify --convergence CFD_DATA/convergence/convergence.json`` would, with the default
transient window and the paper's tangential segments: the impulsive cases give law (1)'s
coefficients, an oscillation case the added mass; sculling cases are validation data (``dragfit
validate``) and stay out of law (1)'s identification, so its sculling validation is out of
sample; the two bundled sculling runs (:data:`WAKE_TRAINING`) then fit the memories of the models
the table carries (``laws``, :mod:`dragfit.identify.wake`; every other sculling run stays held out
for them, docs/force-model-protocol.md), refitted for the model-form band on each alone and on the
sculling series' other levels (:data:`SCULLING_LEVELS`), and the protocol's rule picks the best
(:mod:`dragfit.validate.choice`). The same as running those two commands on the cases of the table,
without the intermediate NetCDF files; the table's provenance lists every force file (path
relative to CFD_DATA's parent, sha256, case), and its uncertainty budget the mesh errors of the
level the cases were run at (the ``shipped`` block of the convergence series, when there is one).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import warnings
from pathlib import Path

from dragfit.cfd import ingest
from dragfit.coefficients import bundled_path, write_table
from dragfit.errors import DragfitError, InputError
from dragfit.geometry import ArmParameters, geometry_from_attrs
from dragfit.identify.kinematics import motion_kind
from dragfit.identify.pipeline import DEFAULT_WINDOW, identify
from dragfit.identify.wake import carry_models
from dragfit.identify.uncertainty import discretisation_errors
from dragfit.validate.choice import choose

MANIFEST = "dragfit-case.json"

#: The motions whose cases identify the table; sculling cases validate it.
TABLE_MOTIONS = ("impulsive", "oscillation")

#: The sculling runs the bundled table's memories are fitted on (docs/force-model-protocol.md section 4): the
#: two of the bundled arm at A = 10 and 20 deg, 1 rad/s; any other sculling run is held out.
WAKE_TRAINING = ("sculling-A10", "sculling-A20")

#: The convergence series beside the cases, relative to CFD_DATA.
CONVERGENCE = Path("convergence") / "convergence.json"
#: The sculling series' other levels (the training run sculling-A10 is its k = -1), relative to
#: CFD_DATA: the memories refitted on each give the model-form band (docs/force-model-protocol.md section 4).
SCULLING_LEVELS = ("convergence/sculling/sculling-A10-k-3", "convergence/sculling/sculling-A10-k-2")


def case_folders(root) -> list[Path]:
    """Return the case folders under ``root`` (those with a ``dragfit-case.json``), sorted by name."""
    root = Path(root)
    return sorted(p.parent for p in root.glob(f"*/{MANIFEST}"))


def bundled_arm(ds) -> bool:
    """Return True for a case of the bundled arm (the default suckered arm, ``ArmParameters()``); a case of
    another arm (the plain arm without suckers) is another table's, and a held-out run here."""
    return geometry_from_attrs(ds.attrs)[1] == ArmParameters()


def table_cases(datasets) -> list:
    """Return the datasets that identify the table (motions :data:`TABLE_MOTIONS`, the bundled arm), in order."""
    return [ds for ds in datasets if motion_kind(ds) in TABLE_MOTIONS and bundled_arm(ds)]


def wake_cases(datasets) -> list:
    """Return the sculling datasets the bundled memories are fitted on (:data:`WAKE_TRAINING`), in order."""
    return [ds for ds in datasets
            if motion_kind(ds) == "sculling" and ds.attrs.get("case") in WAKE_TRAINING and bundled_arm(ds)]


def _relative(path: str, base: Path) -> str:
    try:
        return str(Path(path).resolve().relative_to(base.resolve()))
    except ValueError:
        return str(path)


def identify_cases(root, *, transient_window: float | None = None, name: str = "bundled-cfd_data", n_boot: int = 200):
    """Return the :class:`~dragfit.identify.Identification` of every case under ``root``, its table
    carrying the protocol's models fitted on the :data:`WAKE_TRAINING` runs, its best by the protocol's rule
    (:func:`carry_and_choose`).

    The discretisation component comes from ``root/convergence/convergence.json`` when that file
    exists (not assessed otherwise).
    """
    root = Path(root)
    folders = case_folders(root)
    if not folders:
        raise InputError(f"{root}: no case folders (with {MANIFEST}); expected the finished CFD cases")
    datasets, inputs, sculling, sculling_inputs = [], [], [], []
    for folder in folders:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the base patch is kept apart on purpose
            ds = ingest([folder])
        if table_cases([ds]):
            datasets.append(ds)
            files = inputs
        elif wake_cases([ds]):
            sculling.append(ds)
            files = sculling_inputs
        else:
            continue
        for item in json.loads(ds.attrs["inputs"]):
            files.append({"path": _relative(item["path"], root.parent), "sha256": item["sha256"],
                          "case": ds.attrs["case"]})
    window = DEFAULT_WINDOW if transient_window is None else transient_window
    series = root / CONVERGENCE
    disc = discretisation_errors(series) if series.is_file() else None
    if disc is not None:
        disc["source"] = _relative(disc["source"], root.parent)
    result = identify(datasets, transient_window=window, name=name, inputs=inputs, discretisation=disc, n_boot=n_boot)
    return dataclasses.replace(result, table=carry_and_choose(result.table, datasets, sculling, sculling_inputs,
                                                              level_cases(root)))


def level_cases(root) -> list:
    """Return the forces datasets of the sculling series' other levels under ``root`` (:data:`SCULLING_LEVELS`; those present)."""
    out = []
    for name in SCULLING_LEVELS:
        folder = Path(root) / name
        if (folder / MANIFEST).is_file():
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # the base patch is kept apart on purpose
                out.append(ingest([folder]))
    return out


def carry_and_choose(table, cases, sculling, inputs=(), levels=()):
    """Return ``table`` carrying the protocol's models fitted on ``sculling`` and its best by the protocol's rule.

    cases : the table's own cases (its impulsive ones are the rule's check); levels : the sculling
    series' other levels, for the model-form band.
    """
    carried = carry_models(table, sculling, inputs, levels=levels)
    impulsive = [ds for ds in cases if motion_kind(ds) == "impulsive"]
    return choose(carried, impulsive, sculling) if len(sculling) == 2 else carried


def make_bundled(root="cfd_data", out=None, plots=None) -> Path:
    """Identify the cases under ``root`` and write the table to ``out`` (default: the bundled path)."""

    result = identify_cases(root)
    path = write_table(result.table, out or bundled_path())
    if plots:
        from dragfit.identify.figures import write_figures

        write_figures(result, plots)
    print(f"{path}: {len(result.cases)} cases ({', '.join(c.case for c in result.cases)}), r = {result.ratio:.4g} "
          f"({result.ratio_source}), {len(result.disagreements)} disagreements"
          + (f"; added mass from {', '.join(result.added_mass.cases)}" if result.added_mass is not None else ""),
          file=sys.stderr)
    return path


def main(argv=None) -> int:

    parser = argparse.ArgumentParser(prog="python3 -m dragfit.identify.bundle", description=__doc__.splitlines()[0])
    parser.add_argument("root", nargs="?", default="cfd_data", help="folder of case folders (default cfd_data)")
    parser.add_argument("--out", help="table path (default dragfit/coefficients/data/bundled.json)")
    parser.add_argument("--plots", metavar="DIR", help="also write Figs. 5-8 into DIR")
    args = parser.parse_args(argv)
    try:
        make_bundled(args.root, args.out, args.plots)
    except DragfitError as exc:
        print(f"dragfit: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
