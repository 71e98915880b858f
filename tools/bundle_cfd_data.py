"""Regenerate the package's compact CFD data, ``dragfit/cfd_data/``, from the raw runs in ``cfd_data/``.

    python3 -m tools.bundle_cfd_data          # after a new run is collected into cfd_data/
    python3 -m tools.bundle_cfd_data --check  # write nothing; exit 1 if the compact data are out of date

Run from the root of the source tree. When a case the demo reads changed (the folders of
:data:`dragfit.demo.GROUPS`: the top level, ``rates/``, ``high-kc/``, ``two-arm/``, ``held-out/``, ``plain-arm/``,
``towed/``; the sculling series' other levels of the model-form band; ``convergence/convergence.json`` and
``convergence/sculling.json``), the demo is rerun on the new data and
its expected numbers rewritten (``tests/demo/expected_results.json``, docs/results.md and README.md's summary,
:mod:`tools.expected_results`; ``--no-expected`` skips that): one command after a new run.

Developer tooling of the source tree (not installed with the package). Every folder under
``cfd_data/`` holding a ``dragfit-case.json`` is one case, NAME its path relative to ``cfd_data/``:
it is ingested as ``dragfit ingest cfd_data/NAME`` does, and ``dragfit/cfd_data/NAME/`` gets
``forces.nc`` (the variables of :data:`dragfit.cfd_data.KEPT`, input paths relative to the source
tree, no creation time, the motion variables left to the reader), the manifest and the run
summary byte for byte. The convergence analyses (every other ``.json`` under ``cfd_data/``) are
copied as they are. A compact case whose raw folder is gone is removed.

Byte stability: the NetCDF holds only parsed numbers (no arithmetic) and JSON text, written with
fixed settings (gzip level 9 with byte shuffle, one chunk per force series), so the same inputs give
the same bytes on any CPU with the same h5py/HDF5/zlib builds. A file is rewritten only when its
content changes: a newer HDF5 that lays out the same data differently leaves the committed files
alone. ``tests/cfd/test_bundled_cfd_data.py`` checks the result against a fresh ingest.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import warnings
from pathlib import Path

import xarray as xr

from dragfit import cfd_data
from dragfit.atomic import atomic_write
from dragfit.cfd import UnmappedZoneWarning, ingest
from dragfit.cfd.case_manifest import COLLECTED_SUMMARY, MANIFEST
from dragfit.demo import GROUPS, SCULLING_SERIES
from dragfit.errors import DragfitError
from dragfit.identify.bundle import CONVERGENCE, SCULLING_LEVELS
from tools.expected_results import write_expected

REPO = Path(__file__).resolve().parents[1]
#: The raw runs, as ``dragfit cfd collect`` keeps them.
RAW = REPO / "cfd_data"
#: The command that regenerates the compact data (named by the consistency test).
COMMAND = "python3 -m tools.bundle_cfd_data"
#: HDF5 filters of every stored variable: lossless, deterministic.
COMPRESSION = {"compression": "gzip", "compression_opts": 9, "shuffle": True}


def cases(root: Path, marker: str = MANIFEST) -> list[str]:
    """Return the folders under ``root`` that hold ``marker`` (raw cases: a manifest; compact ones: forces.nc),
    as sorted paths relative to ``root``."""
    return sorted(p.parent.relative_to(root).as_posix() for p in root.rglob(marker))


def analyses(raw: Path = RAW) -> list[str]:
    """Return the analysis files under ``raw``: every ``.json`` outside the case folders, relative paths."""
    return sorted(p.relative_to(raw).as_posix() for p in raw.rglob("*.json") if not (p.parent / MANIFEST).is_file())


def compact_dataset(raw: Path, name: str) -> xr.Dataset:
    """Return the compact forces dataset of the case ``raw/name``: its fresh ingest, reduced and made path-free."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnmappedZoneWarning)  # the base cap maps to no segment on purpose
        return compact(ingest([raw / name]), raw, name)


def compact(ds: xr.Dataset, raw: Path, name: str) -> xr.Dataset:
    """Return the ingest ``ds`` of ``raw/name`` reduced to :data:`dragfit.cfd_data.KEPT`, without the
    creation time, its paths relative to the folder above ``raw``, and named by :data:`dragfit.cfd_data.SOURCE`."""
    base = raw.resolve().parent
    ds = ds[[v for v in cfd_data.KEPT if v in ds]]
    ds.attrs = {k: v for k, v in ds.attrs.items() if k != "created"}
    inputs = json.loads(ds.attrs["inputs"])
    ds.attrs["inputs"] = json.dumps([{**i, "path": _relative(i["path"], base)} for i in inputs])
    if "case_manifest" in ds.attrs:
        ds.attrs["case_manifest"] = _relative(ds.attrs["case_manifest"], base)
    ds.attrs[cfd_data.SOURCE] = f"{raw.name}/{name}"
    return ds


def _relative(path: str, base: Path) -> str:
    return Path(path).resolve().relative_to(base).as_posix()


def to_bytes(ds: xr.Dataset) -> bytes:
    """Return the NetCDF-4 bytes of a compact dataset: every variable compressed, one chunk per series."""
    encoding = {}
    for name, var in ds.variables.items():
        if var.dtype.kind == "f":
            chunks = tuple(n if dim == "time" else 1 for dim, n in zip(var.dims, var.shape))
            encoding[name] = {**COMPRESSION, "chunksizes": chunks}
    return ds.to_netcdf(engine="h5netcdf", encoding=encoding)


def _same_content(path: Path, ds: xr.Dataset) -> bool:
    if not path.is_file():
        return False
    with xr.open_dataset(path, engine="h5netcdf") as old:
        return old.load().identical(ds)


def plan(raw: Path = RAW, out: Path = cfd_data.ROOT) -> list[tuple[str, str, bytes | None]]:
    """Return ``[(action, path relative to out, content)]``: ``write`` (new or changed) or ``remove``."""
    todo = []
    for name in cases(raw):
        ds = compact_dataset(raw, name)
        if not _same_content(out / name / cfd_data.FORCES, ds):
            todo.append(("write", f"{name}/{cfd_data.FORCES}", to_bytes(ds)))
        for kept in (MANIFEST, COLLECTED_SUMMARY):
            todo += _copy(raw / name / kept, out / name / kept, f"{name}/{kept}")
    for relative in analyses(raw):
        todo += _copy(raw / relative, out / relative, relative)
    for name in sorted(set(cases(out, cfd_data.FORCES)) - set(cases(raw))):
        todo.append(("remove", name, None))
    return todo


def _copy(source: Path, dest: Path, relative: str) -> list[tuple[str, str, bytes]]:
    data = source.read_bytes()
    return [] if dest.is_file() and dest.read_bytes() == data else [("write", relative, data)]


def demo_reads(relative: str) -> bool:
    """Return True if the compact file ``relative`` is one ``dragfit demo`` reads (its cases or mesh errors)."""
    case, _, name = relative.rpartition("/")
    if name not in (cfd_data.FORCES, MANIFEST, COLLECTED_SUMMARY):  # an analysis: the demo reads two
        return relative in (CONVERGENCE.as_posix(), SCULLING_SERIES)
    return case.rpartition("/")[0] in GROUPS or case in SCULLING_LEVELS


def apply(todo, out: Path = cfd_data.ROOT) -> None:
    """Carry out :func:`plan` in ``out``: each file written atomically, removed cases deleted."""
    for action, relative, data in todo:
        if action == "remove":
            shutil.rmtree(out / relative)
            continue
        (out / relative).parent.mkdir(parents=True, exist_ok=True)
        with atomic_write(out / relative, "wb") as handle:
            handle.write(data)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog=COMMAND, description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="write nothing; exit 1 if anything would change")
    parser.add_argument("--no-expected", action="store_true", help="do not rerun the demo for its expected numbers")
    args = parser.parse_args(argv)
    try:
        todo = plan()
    except DragfitError as exc:
        print(f"bundle_cfd_data: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    for action, relative, _ in todo:
        print(f"{'would ' if args.check else ''}{action} dragfit/cfd_data/{relative}", file=sys.stderr)
    if args.check:
        return 1 if todo else 0
    apply(todo)
    total = sum(p.stat().st_size for p in cfd_data.ROOT.rglob("*") if p.is_file() and p.suffix != ".py")
    print(f"dragfit/cfd_data: {len(cfd_data.names())} cases, {total / 1e6:.2f} MB; {len(todo)} files changed",
          file=sys.stderr)
    if any(map(demo_reads, (relative for _, relative, _ in todo))) and not args.no_expected:
        expected = write_expected()
        print(f"tests/demo/expected_results.json, docs/results.md and README.md rewritten from the demo on them "
              f"({len(expected['cases'])} cases)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
