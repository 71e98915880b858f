"""Make the bundled table, ``dragfit/coefficients/data/bundled.json``, from the CFD cases in ``cfd_data/``.

    python3 -m dragfit.coefficients.bundle [CFD_DATA] [--out PATH] [--plots DIR]

Every folder of CFD_DATA (default ``cfd_data``) that holds a case manifest ``dragfit-case.json``
is one case: it is ingested as ``dragfit ingest CASE`` would (configuration, omega, frame,
geometry and patch map from the manifest), and all cases are identified together as
``dragfit identify`` would, with the default transient window. The same as running those two
commands, without the intermediate NetCDF files; the table's provenance lists every force file
(path relative to CFD_DATA's parent, sha256, case).
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path

MANIFEST = "dragfit-case.json"


def case_folders(root) -> list[Path]:
    """Return the case folders under ``root`` (those with a ``dragfit-case.json``), sorted by name."""
    root = Path(root)
    return sorted(p.parent for p in root.glob(f"*/{MANIFEST}"))


def _relative(path: str, base: Path) -> str:
    try:
        return str(Path(path).resolve().relative_to(base.resolve()))
    except ValueError:
        return str(path)


def identify_cases(root, *, transient_window: float | None = None, name: str = "bundled-cfd_data"):
    """Return the :class:`~dragfit.identify.Identification` of every case under ``root``."""
    from dragfit.cfd import ingest
    from dragfit.errors import InputError
    from dragfit.identify import identify
    from dragfit.identify.pipeline import DEFAULT_WINDOW

    root = Path(root)
    folders = case_folders(root)
    if not folders:
        raise InputError(f"{root}: no case folders (with {MANIFEST}); expected the finished CFD cases")
    datasets, inputs = [], []
    for folder in folders:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the base patch is kept apart on purpose
            ds = ingest([folder])
        datasets.append(ds)
        for item in json.loads(ds.attrs["inputs"]):
            inputs.append({"path": _relative(item["path"], root.parent), "sha256": item["sha256"],
                           "case": ds.attrs["case"]})
    window = DEFAULT_WINDOW if transient_window is None else transient_window
    return identify(datasets, transient_window=window, name=name, inputs=inputs)


def make_bundled(root="cfd_data", out=None, plots=None) -> Path:
    """Identify the cases under ``root`` and write the table to ``out`` (default: the bundled path)."""
    from dragfit.coefficients import bundled_path, write_table

    result = identify_cases(root)
    path = write_table(result.table, out or bundled_path())
    if plots:
        from dragfit.identify.figures import write_figures

        write_figures(result, plots)
    print(f"{path}: {len(result.cases)} cases ({', '.join(c.case for c in result.cases)}), r = {result.ratio:.4g} "
          f"({result.ratio_source}), {len(result.disagreements)} disagreements", file=sys.stderr)
    return path


def main(argv=None) -> int:
    from dragfit.errors import DragfitError

    parser = argparse.ArgumentParser(prog="python3 -m dragfit.coefficients.bundle", description=__doc__.splitlines()[0])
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
