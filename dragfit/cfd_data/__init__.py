"""The bundled CFD results: every case of the source tree's ``cfd_data/``, ingested, inside the package.

A checkout's ``cfd_data/`` holds the OpenFOAM runs as the solver wrote them (over 100 MB of text: the
provenance). An installed dragfit carries their compact copy here, so that ``dragfit demo``,
the notebooks and ``dragfit ingest --bundled NAME`` need no checkout (docs/data-model.md section 3):

- ``NAME/forces.nc``: the forces dataset that ``dragfit ingest cfd_data/NAME`` makes, reduced to
  what every analysis reads: ``force(time, segment, component)`` and ``unmapped_force(time, zone,
  component)`` [N] exactly as parsed (the pressure and viscous parts and the moments stay in the
  raw files). ``theta``, ``omega``, ``omega_dot`` are not stored: :func:`load` derives them from
  the ``motion`` attribute as ``ingest`` does, so no computed number is written and the file is
  the same bytes on any CPU (for the same HDF5 and zlib builds); input paths are relative to the
  source tree (``cfd_data/NAME/postProcessing/...``, with their SHA-256) and no time is recorded.
- ``NAME/dragfit-case.json`` and ``NAME/run-summary.json``: the case manifest and the run summary,
  byte for byte.
- ``convergence/convergence.json``, ``convergence/no-layers.json``: the convergence analyses.

NAME is the folder relative to ``cfd_data/`` (``straight-1rad``, ``convergence/straight-k-2``),
not the case name in the manifest (``straight-k-1``), which need not be unique. The developer
command ``python3 -m tools.bundle_cfd_data`` of the source tree regenerates this folder, and
``tests/cfd/test_bundled_cfd_data.py`` proves it equal to a fresh ingest of ``cfd_data/``.

>>> from dragfit import cfd_data
>>> "sculling-A20" in cfd_data.names()
True
>>> cfd_data.load("straight-1rad").attrs["case"]
'straight-k-1'
"""

from __future__ import annotations

import json
from pathlib import Path

import xarray as xr

from dragfit.cfd.case_manifest import COLLECTED_SUMMARY, MANIFEST
from dragfit.cfd.dataset import add_motion, validate
from dragfit.cfd.motion import from_record, to_record
from dragfit.errors import InputError
from dragfit.netcdf import load_netcdf

#: The folder of the compact data, inside the installed package.
ROOT = Path(__file__).resolve().parent
#: The forces dataset of each bundled case, in its folder.
FORCES = "forces.nc"
#: The variables a compact forces dataset keeps (with their coordinates). [N]
KEPT = ("force", "unmapped_force")
#: The attribute that names the raw folder a compact dataset was ingested from (``cfd_data/NAME``).
SOURCE = "bundled_from"


def names(folder: str | None = None) -> list[str]:
    """Return the bundled case names, sorted: all of them, or those directly in ``folder`` ('' the top level)."""
    found = sorted(p.parent.relative_to(ROOT).as_posix() for p in ROOT.rglob(FORCES))
    if folder is None:
        return found
    prefix = f"{folder.strip('/')}/" if folder.strip("/") else ""
    return [n for n in found if n.startswith(prefix) and "/" not in n[len(prefix):]]


def _folder(name: str) -> Path:
    if name not in names():
        raise InputError(f"bundled CFD case {name!r}: unknown; expected one of {', '.join(names())}")
    return ROOT / name


def load(name: str) -> xr.Dataset:
    """Return the forces dataset (docs/data-model.md section 3) of the bundled case ``name``, in memory.

    The same numbers as ``dragfit ingest cfd_data/NAME`` of a checkout: ``force`` and
    ``unmapped_force`` [N] as stored, ``theta`` [rad], ``omega`` [rad/s], ``omega_dot`` [rad/s^2]
    from the ``motion`` attribute by the function ``ingest`` uses.
    """
    path = _folder(name) / FORCES
    ds = load_netcdf(path, "a bundled forces dataset")
    for coord in ("component", "zone"):  # HDF5 gives back fixed or variable strings; ingest makes str objects
        if coord in ds.coords:
            ds.coords[coord] = ds[coord].astype(object)
    add_motion(ds, from_record({"motion": json.loads(ds.attrs["motion"])}, f"{path}: attribute"))
    return validate(ds, str(path))


def manifest(name: str) -> dict:
    """Return the case manifest ``dragfit-case.json`` of the bundled case ``name`` (docs/data-model.md section 2)."""
    return json.loads((_folder(name) / MANIFEST).read_text(encoding="utf-8"))


def run_summary(name: str) -> dict:
    """Return the ``run-summary.json`` of the bundled case ``name`` (cells, steps, wall and CPU time, ...)."""
    return json.loads((_folder(name) / COLLECTED_SUMMARY).read_text(encoding="utf-8"))


def analysis(relative: str) -> Path:
    """Return the path of a bundled analysis file, e.g. ``convergence/convergence.json``."""
    path = ROOT / relative
    if path.suffix != ".json" or not path.is_file() or (path.parent / FORCES).is_file():
        known = sorted(p.relative_to(ROOT).as_posix() for p in ROOT.rglob("*.json")
                       if not (p.parent / FORCES).is_file())
        raise InputError(f"bundled analysis {relative!r}: unknown; expected one of {', '.join(known)}")
    return path


def describe(name: str) -> dict:
    """Return one row of the listing of the bundled cases: name, case, set_up_as, configuration, motion, level, steps.

    ``case`` is the name the forces dataset carries, its folder's (as ``dragfit ingest`` names a case
    folder); ``set_up_as`` the manifest's name, the one the case was set up under before it was
    collected into ``cfd_data/`` (``concave-1rad`` was set up as ``concave-k-1``).
    """
    record = manifest(name)
    return {"name": name, "case": name.rsplit("/", 1)[-1], "set_up_as": record["case"],
            "configuration": record["configuration"],
            "frame": record["frame"], "motion": to_record(from_record(record, name)),
            "resolution": record.get("resolution"), "steps": run_summary(name).get("steps")}
