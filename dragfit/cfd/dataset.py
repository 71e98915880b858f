"""The forces dataset (docs/data-model.md section 3): build, validate, write, read, rotate.

``force(time, segment, component)`` [N] in the frame named by the ``frame`` attribute,
``theta(time)`` [rad], ``omega(time)`` [rad/s] and ``omega_dot(time)`` [rad/s^2] of the arm's
rotation about +z (theta = omega t for the impulsive motion; the prescribed motions of
:mod:`dragfit.cfd.motion`, recorded as the JSON attribute ``motion``), the parts and moments
where the files give them, and ``unmapped_force(time, zone, component)`` for zones that are no segment.
"""

from __future__ import annotations

import datetime as _dt
import json
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

from dragfit import __version__
from dragfit.atomic import write_netcdf
from dragfit.cfd.mapping import Target
from dragfit.cfd.motion import Impulsive, Motion, to_record
from dragfit.cfd.raw import COMPONENTS, QUANTITIES, check_time_axis
from dragfit.errors import FormatError, InputError
from dragfit.cfd.case_manifest import CONFIGURATION_NAMES
from dragfit.inputs import Field, check_fields, loads_json
from dragfit.limits import check
from dragfit.netcdf import load_netcdf

SCHEMA = "dragfit.forces/1"
FRAMES = ("inertial", "rotating")
UNITS = {"force": "N", "moment": "N m"}
#: The attributes of a forces dataset, with their types, ranges and units (docs/data-model.md section 3).
ATTRIBUTES = {
    "schema": Field("string", choices=(SCHEMA,), required=True),
    "case": Field("string", required=True),
    "configuration": Field("string", choices=CONFIGURATION_NAMES, required=True),
    "omega_rad_s": Field("number", "rad/s", low=0.0, open_low=True, required=True),
    "arm_geometry": Field("string", required=True),  # JSON text, read by dragfit.geometry.manifest
    "frame": Field("string", choices=FRAMES, required=True),
    "solver": Field("string", required=True),
    "format": Field("string", required=True),
    "inputs": Field("string", required=True),  # JSON text: [{"path", "sha256"}, ...]
    "motion": Field("string"),  # JSON text, read by dragfit.cfd.motion
    "density_kg_m3": Field("number", "kg/m^3", low=0.0, open_low=True),
    "complete": Field("integer", low=0, high=1),
    "case_manifest": Field("string"),
    "force_units": Field("string"),
}


def _assign(table: pd.DataFrame, targets: dict[tuple, Target], n_segments: int, source: str):
    """Return ``(cells, unmapped, scalars)``: column keys by (quantity, segment, component) and the rest."""
    cells: dict[tuple[str, int, str], tuple] = {}
    unmapped: dict[tuple[str, str, str], tuple] = {}
    scalars: dict[str, tuple] = {}
    for key in table.columns:
        target = targets[key]
        if target.segment is None:
            if target.component is None:
                scalars[target.zone] = key
            else:
                unmapped.setdefault((target.quantity, target.zone, target.component), key)
            continue
        if target.component is None:
            raise InputError(f"{source}: column {key[0]!r} maps to segment {target.segment} but its name gives no "
                             f"force component; expected a name such as fx-seg01, or mapping {key[0]}="
                             f"{target.segment}:x", options=("mapping",))
        if target.segment > n_segments:
            raise InputError(f"{source}: column {key[0]!r} maps to segment {target.segment}; the arm has segments "
                             f"1..{n_segments}")
        cell = (target.quantity, target.segment, target.component)
        if cell in cells:
            raise InputError(f"{source}: segment {target.segment} {target.quantity} {target.component} appears twice: "
                             f"columns {_name(cells[cell])!r} and {_name(key)!r}; expected one column per segment "
                             "and component (say which with mapping)", options=("mapping",))
        cells[cell] = key
    return cells, unmapped, scalars


def _name(key: tuple) -> str:
    return "/".join(part for part in key if part)


def _stack(values: np.ndarray, pos: dict, cells: dict, quantity: str, n_segments: int,
           source: str) -> np.ndarray | None:
    """Return ``(n_time, n_segment, 3)`` of one quantity, or None if absent; a partial set is an error."""
    present = {(s, c) for (q, s, c) in cells if q == quantity}
    if not present:
        return None
    wanted = {(s, c) for s in range(1, n_segments + 1) for c in COMPONENTS}
    missing = sorted(wanted - present)
    partial = quantity.startswith("moment")  # a planar report may give only M_z: NaN for the others
    if missing and not partial:
        found = sorted({s for s, _ in present})
        raise InputError(f"{source}: {quantity}: missing segment/component {_pairs(missing)}; found segments "
                         f"{found} of 1..{n_segments}; expected x, y, z of every segment")
    index = [pos[cells[(quantity, s, c)]] if (s, c) in present else -1
             for s in range(1, n_segments + 1) for c in COMPONENTS]
    out = values[:, index].reshape(len(values), n_segments, 3)  # one gather, not a loop over columns
    if missing:
        out[:, [s - 1 for s, _ in missing], [COMPONENTS.index(c) for _, c in missing]] = np.nan
    return out


def _pairs(pairs) -> str:
    text = ", ".join(f"{s}{c}" for s, c in pairs[:12])
    return text + (f" (+{len(pairs) - 12} more)" if len(pairs) > 12 else "")


def build_dataset(table: pd.DataFrame, targets: dict[tuple, Target], *, n_segments: int, omega: float,
                  attrs: dict, source: str = "input", scale: float = 1.0, motion: Motion | None = None) -> xr.Dataset:
    """Return the forces dataset from a merged raw table and the target of each of its columns.

    table : (n_time, n_column) float, index time [s]
    omega : the rotation rate of an impulsive motion [rad/s] (theta = omega t) when ``motion`` is None
    scale : factor applied to every force and moment (rho [kg/m^3] for kinematic input, else 1).
    motion : the prescribed motion (:mod:`dragfit.cfd.motion`) giving theta, omega, omega_dot
    """
    cells, unmapped, scalars = _assign(table, targets, n_segments, source)
    if not cells:
        zones = sorted({k[0] for k in table.columns})
        raise InputError(f"{source}: no column maps to a segment; zones found: {', '.join(zones)}; expected names "
                         "such as seg01, segment_1, arm-seg-1, fx-seg01, or mapping ZONE=SEGMENT", options=("mapping",))
    values = table.to_numpy(dtype=float)
    pos = {key: i for i, key in enumerate(table.columns)}
    used = [pos[cells[k]] for k in cells]
    holes = np.isnan(values).any(axis=0)  # whole-array reduction: no gathered copy of the columns
    if holes[used].any():
        first = next(i for i in used if holes[i])
        raise InputError(f"{source}: column {_name(table.columns[first])!r} lacks "
                         f"{int(np.isnan(values[:, first]).sum())} of the {len(table)} times the other inputs have; "
                         "expected every segment sampled at the same times")
    time = table.index.to_numpy(dtype=float)
    data = {}
    for quantity in QUANTITIES:
        arr = _stack(values, pos, cells, quantity, n_segments, source)
        if arr is not None:
            data[quantity] = arr * scale if scale != 1.0 else arr
    for base in ("force", "moment"):
        parts = [data[f"{base}_{p}"] for p in ("pressure", "viscous", "porous") if f"{base}_{p}" in data]
        if base not in data and len(parts) >= 2:
            data[base] = np.sum(parts, axis=0)  # Foundation files give only the parts
    if "force" not in data:
        raise InputError(f"{source}: no total force: found {sorted(data)}; expected total forces, or both "
                         "pressure and viscous parts")
    coords = {"time": ("time", time, {"units": "s", "long_name": "flow time"}),
              "segment": ("segment", np.arange(1, n_segments + 1), {"long_name": "segment index, base to tip"}),
              "component": ("component", np.array(COMPONENTS, dtype=object))}
    ds = xr.Dataset(coords={k: xr.Variable(*v) for k, v in coords.items()})
    for name, arr in data.items():
        meta = {"units": UNITS[name.split("_")[0]]}
        if name.startswith("moment"):
            meta["comment"] = "about the solver's centre of rotation; NaN for components the files do not give"
        ds[name] = xr.Variable(("time", "segment", "component"), arr, meta)
    add_motion(ds, Impulsive(omega) if motion is None else motion)
    _add_unmapped(ds, values, pos, unmapped, scalars, scale)
    ds.attrs.update(attrs)
    ds.attrs.setdefault("schema", SCHEMA)
    ds.attrs.setdefault("dragfit_version", __version__)
    ds.attrs.setdefault("created", _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"))
    validate(ds, source)
    return ds


#: The variables :func:`add_motion` derives from the time axis and the motion record.
MOTION_VARIABLES = ("theta", "omega", "omega_dot")


def add_motion(ds: xr.Dataset, motion: Motion) -> xr.Dataset:
    """Return ``ds`` with ``theta`` [rad], ``omega`` [rad/s], ``omega_dot`` [rad/s^2] of ``motion`` at its
    times and the ``motion`` attribute (JSON) that records it; ``ds`` is changed in place."""
    theta, rate, accel = motion.state(ds["time"].values)
    name = "omega t" if isinstance(motion, Impulsive) else f"of the {motion.kind} motion"
    ds["theta"] = xr.Variable("time", theta, {"units": "rad", "long_name": f"rotation angle {name}"})
    ds["omega"] = xr.Variable("time", rate, {"units": "rad/s", "long_name": "rotation rate d theta / dt"})
    ds["omega_dot"] = xr.Variable("time", accel, {"units": "rad/s^2", "long_name": "angular acceleration"})
    ds.attrs["motion"] = json.dumps(to_record(motion))
    return ds


def _add_unmapped(ds, values, pos, unmapped, scalars, scale) -> None:
    """Add ``unmapped_<quantity>(time, zone, component)`` and ``unmapped_report(time, report)``."""
    zones = sorted({z for (q, z, c) in unmapped})
    if zones:
        ds.coords["zone"] = xr.Variable("zone", np.array(zones, dtype=object))
    for quantity in [q for q in QUANTITIES if any(k[0] == q for k in unmapped)]:
        arr = np.full((len(values), len(zones), 3), np.nan)  # NaN: a part this zone's file does not give
        for (q, z, c), key in unmapped.items():
            if q == quantity:
                arr[:, zones.index(z), COMPONENTS.index(c)] = values[:, pos[key]] * scale
        ds[f"unmapped_{quantity}"] = xr.Variable(
            ("time", "zone", "component"), arr,
            {"units": UNITS[quantity.split("_")[0]], "long_name": f"{quantity} on zones mapped to no segment"})
    if scalars:
        ds.coords["report"] = xr.Variable("report", np.array(sorted(scalars), dtype=object))
        ds["unmapped_report"] = xr.Variable(
            ("time", "report"), values[:, [pos[scalars[r]] for r in sorted(scalars)]],
            {"long_name": "scalar reports mapped to no segment or component, as written (units unknown)"})


def unmapped_zones(ds: xr.Dataset) -> list[str]:
    """Return the names of the zones and reports kept apart because they map to no segment."""
    names = [str(z) for z in ds["zone"].values] if "zone" in ds.coords else []
    names += [str(r) for r in ds["report"].values] if "report" in ds.coords else []
    return sorted(set(names))


def validate(ds: xr.Dataset, source: str = "dataset") -> xr.Dataset:
    """Return ``ds`` if it is a forces dataset of schema ``dragfit.forces/1``; raise FormatError naming the field."""
    if ds.attrs.get("schema") != SCHEMA:
        raise FormatError(f"{source}: attribute 'schema' is {ds.attrs.get('schema')!r}; expected {SCHEMA!r}")
    missing = [a for a, spec in ATTRIBUTES.items() if spec.required and a not in ds.attrs]
    if missing:
        raise FormatError(f"{source}: attributes {missing} missing; expected {[a for a, f in ATTRIBUTES.items() if f.required]}")
    if ds.attrs["frame"] not in FRAMES:
        raise FormatError(f"{source}: attribute 'frame' is {ds.attrs['frame']!r}; expected one of {FRAMES}")
    check_fields(ds.attrs, ATTRIBUTES, source, what="attribute")
    if "force" not in ds or ds["force"].dims != ("time", "segment", "component"):
        raise FormatError(f"{source}: variable 'force' missing or not (time, segment, component)")
    check("segments", ds.sizes["segment"], f"{source}: dimension 'segment'")
    check_time_axis(ds["time"].values, f"{source}: coordinate 'time'")
    n = ds.sizes["segment"]
    if not np.array_equal(ds["segment"].values, np.arange(1, n + 1)):
        raise FormatError(f"{source}: coordinate 'segment' is {ds['segment'].values.tolist()}; expected 1..{n}")
    if [str(c) for c in ds["component"].values] != list(COMPONENTS):
        raise FormatError(f"{source}: coordinate 'component' is {ds['component'].values.tolist()}; expected x, y, z")
    for name in ("force", "force_pressure", "force_viscous", "theta", "omega", "omega_dot"):
        if name in ds and not np.all(np.isfinite(ds[name].values)):
            raise FormatError(f"{source}: variable {name!r} holds NaN or inf; expected finite values")
    if "moment" in ds and np.isinf(ds["moment"].values).any():
        raise FormatError(f"{source}: variable 'moment' holds inf; expected finite values (NaN: not given)")
    inputs = loads_json(ds.attrs["inputs"], f"{source}: attribute 'inputs'")
    if not isinstance(inputs, list) or not all(isinstance(i, dict) and {"path", "sha256"} <= set(i) for i in inputs):
        raise FormatError(f"{source}: attribute 'inputs': expected a list of {{path, sha256}}")
    return ds


def check_complete(ds: xr.Dataset, source, allow: bool = False) -> None:
    """Raise InputError if ingest recorded the run as incomplete (``complete = 0``), unless ``allow``."""
    if ds.attrs.get("complete", 1) == 0 and not allow:
        raise InputError(f"{source}: the run ended before its case's end time (attribute complete = 0); "
                         "expected a complete run, or pass allow_incomplete to use it anyway", options=("allow_incomplete",))


def check_distinct_runs(inputs: list[dict]) -> None:
    """Raise InputError if two forces datasets are one run: the same file, or ingested from the same solver files.

    inputs : ``[{"path", "sha256", "case", "upstream": [{"path", "sha256"}, ...]}, ...]``, the
        provenance identify records. Runs are the same when their sets of upstream digests are
        (single files may coincide between runs: a zero moment, a base patch).
    """
    seen: dict[object, dict] = {}
    for item in inputs:
        upstream = frozenset(u.get("sha256") for u in item["upstream"] if isinstance(u, dict))
        for key in (item["sha256"], upstream or None):
            if key is not None and key in seen:
                other = seen[key]
                raise InputError(f"{item['path']} (case {item['case']}): the same run as {other['path']} (case "
                                 f"{other['case']}): identical {'file' if isinstance(key, str) else 'solver files'} "
                                 "(sha256); expected each run once")
            seen[key] = item


def write_forces(ds: xr.Dataset, path) -> Path:
    """Write the dataset to NetCDF (h5netcdf) atomically; return the path. Validates first."""
    validate(ds, str(path))
    path = Path(path)
    write_netcdf(ds, path)
    return path


def read_forces(path) -> xr.Dataset:
    """Return a forces dataset read from NetCDF, loaded into memory and validated."""
    path = Path(path)
    ds = load_netcdf(path, "a NetCDF forces dataset (written by dragfit ingest)")
    for name in ("component", "zone", "report"):
        if name in ds.coords:  # NetCDF gives back fixed or variable strings; make them plain str objects
            ds.coords[name] = ds[name].astype(object)
    return validate(ds, str(path))


def to_arm_frame(ds: xr.Dataset, variable: str = "force") -> xr.DataArray:
    """Return ``force_arm(time, segment, component)``: the force in the arm (rotating) frame [N].

    For ``frame = inertial`` the components are rotated by -theta(t) about +z (docs/model.md
    section 2); for ``rotating`` (MRF) they already are in the arm frame.
    """
    force = ds[variable]
    frame = ds.attrs.get("frame")
    if frame == "rotating":
        out = force.copy()
    elif frame == "inertial":
        theta = ds["theta"].values[:, None]
        c, s = np.cos(theta), np.sin(theta)
        fx, fy, fz = (force.sel(component=k).values for k in COMPONENTS)
        out = force.copy(data=np.stack([c * fx + s * fy, -s * fx + c * fy, fz], axis=-1))
    else:
        raise FormatError(f"dataset: attribute 'frame' is {frame!r}; expected one of {FRAMES}")
    out.name = f"{variable}_arm"
    out.attrs = {**force.attrs, "frame": "arm (rotating with theta)"}
    return out
