"""``ingest``: CFD force exports (files, an OpenFOAM case or postProcessing folder) -> forces dataset.

Metadata come from the command line, else the case manifest ``CASE/dragfit-case.json``
written by ``dragfit cfd setup`` (docs/data-model.md section 2), else defaults: the frame is
``inertial``, the geometry the default ArmParameters of the configuration.
"""

from __future__ import annotations

import json
import math
import os
import warnings
from pathlib import Path

import numpy as np
import xarray as xr

from dragfit.atomic import sha256_file
from dragfit.cfd import fluent_report, registry, surface_fields
from dragfit.cfd.dataset import FRAMES, build_dataset, unmapped_zones
from dragfit.cfd.mapping import parse_map, parse_patterns, resolve_column, split_report_name
from dragfit.cfd.raw import RawForces, merge_tables
from dragfit.cfd.case_manifest import MANIFEST, RUN_SUMMARY, read_case_manifest, load_run_summary
from dragfit.cfd.motion import Impulsive, from_record
from dragfit.errors import DragfitWarning, FormatError, InputError, ParameterError
from dragfit.inputs import read_json_object
from dragfit.water import DENSITY
from dragfit.geometry import CONFIGURATIONS, ArmParameters, geometry_to_attrs, parse_geometry_record, read_geometry
from dragfit.geometry.manifest import IMPORTED



class UnmappedZoneWarning(DragfitWarning):
    """Zones kept as extra variables because they map to no segment."""


class AssumedGeometryWarning(DragfitWarning):
    """No geometry given: the arm is taken as the configuration's default, whose c_i normalise lambda."""


class IncompleteRunWarning(DragfitWarning):
    """A run whose forces end before the case manifest's end time (recorded as ``complete = 0``)."""


def _agree(option: str, given, record: dict, field: str, manifest_path: Path | None, same=None):
    """Return ``given`` or else the manifest's ``field``; InputError naming both values if they disagree."""
    stored = record.get(field)
    if given is None or stored is None:
        return stored if given is None else given
    if not (same(given, stored) if same else given == stored):
        raise ParameterError(option, f" {given!r} contradicts the case manifest {manifest_path}: {field} is "
                             f"{stored!r}; drop {option} (the manifest describes the run) or ingest the files without "
                             "the manifest", (option,))
    return given


def _same_omega(a, b) -> bool:
    return isinstance(b, (int, float)) and math.isclose(float(a), float(b), rel_tol=1e-9, abs_tol=0.0)


def check_map_used(mapping: dict, zones: list[tuple[str, str, str]]) -> None:
    """Raise InputError if a ``--map`` zone names no column of the inputs, listing the zones that exist."""
    names = set()
    for zone, quantity, _ in zones:
        names.add(zone)
        if not quantity:
            names.add(split_report_name(zone)[2])
    unused = [zone for zone in mapping if zone not in names]
    if unused:
        raise ParameterError("mapping", f" {unused[0]}: matches no zone of the inputs; zones found: "
                             f"{', '.join(sorted({z for z, _, _ in zones}))}")


def check_distinct(digests: dict[Path, str]) -> None:
    """Raise InputError if two input files have the same content (the same export under two names).

    Only the files named on the command line: inside one OpenFOAM case two objects may write
    byte-identical files (zero moments of a symmetric arm) and both belong to the run.
    """
    seen: dict[str, Path] = {}
    for path, digest in sorted(digests.items()):
        if digest in seen:
            raise InputError(f"{path}: same content (sha256 {digest[:12]}...) as {seen[digest]}; expected each "
                             "run's files once")
        seen[digest] = path


def completeness(time, record: dict, source: str, warn: bool = True) -> int | None:
    """Return 1 if the forces reach the manifest's ``end_time_s``, 0 (and warn) if not, None without one.

    time : (n_time,) float [s]. A run counts as complete when its last sample is within two
    median steps of the end time (OpenFOAM's last step may stop short of it by rounding).
    """
    end = record.get("end_time_s")
    if not isinstance(end, (int, float)) or not math.isfinite(end) or end <= 0:
        return None
    last = float(time[-1])
    step = float(np.median(np.diff(time))) if len(time) > 1 else 0.0
    if last >= end - 2.0 * step - 1e-9 * end:
        return 1
    if not warn:  # already said (an interrupted run, :func:`_warn_incomplete`)
        return 0
    warnings.warn(f"{source}: the run ends at t = {last:.6g} s, {last / end:.0%} of the manifest's end time "
                  f"{end:.6g} s; recorded as complete = 0 (dragfit identify refuses it unless allowed explicitly)",
                  IncompleteRunWarning, stacklevel=3)
    return 0


def _case_folder(path: Path) -> Path | None:
    """Return the case folder holding the manifest: the path itself, or above its ``postProcessing``."""
    path = path.resolve()
    if path.is_dir() and (path / MANIFEST).is_file():
        return path
    parts = path.parts
    if "postProcessing" in parts:
        root = Path(*parts[: len(parts) - 1 - parts[::-1].index("postProcessing")])
        if (root / MANIFEST).is_file():
            return root
    return None


def find_manifest(paths: list[Path]) -> tuple[Path | None, dict | None]:
    """Return ``(path, record)`` of the case manifest of the inputs, or ``(None, None)``."""
    found = [folder / MANIFEST for folder in map(_case_folder, paths) if folder is not None]
    found = sorted(set(found))
    if not found:
        return None, None
    if len(found) > 1:
        raise InputError(f"inputs belong to several cases ({', '.join(map(str, found))}); expected one case per ingest")
    return found[0], read_case_manifest(found[0])


def _warn_incomplete(case_dir: Path) -> bool:
    """Return True, with a warning, when the case's run summary (``dragfit cfd run``) says it was interrupted."""
    summary = case_dir / RUN_SUMMARY
    if not summary.exists():  # no run by dragfit: nothing to say about it
        return False
    run = load_run_summary(summary)
    if run.get("complete") is False:
        warnings.warn(f"{case_dir}: the run is incomplete: interrupted at t = {run.get('interrupted_at_s', 0):.5g} s "
                      f"of {run.get('target_end_time_s', float('nan')):.5g} s ({summary}); the forces end there",
                      IncompleteRunWarning, stacklevel=3)
        return True
    return False


def _common_times(table):
    """Return ``table`` up to its last time that every column has: a killed solver leaves the
    last rows of some files unwritten (buffered), which are cut rather than reported as holes."""
    complete = table.notna().all(axis=1).to_numpy()
    return table.iloc[:complete.nonzero()[0][-1] + 1] if complete.any() else table


def _manifest_map(record: dict, source: Path) -> dict[str, tuple[int | None, str | None]]:
    patches = record.get("patches") or {}
    objects = record.get("function_objects") or {}
    if not isinstance(patches, dict) or not isinstance(objects, dict):
        raise FormatError(f"{source}: fields 'patches'/'function_objects': expected JSON objects")
    result = {patch: (seg, None) for patch, seg in patches.items()}
    for obj, patch in objects.items():
        if patch not in patches:
            raise FormatError(f"{source}: function object {obj!r} names patch {patch!r}, which 'patches' lacks")
        result[obj] = (patches[patch], None)
    return result


def _folder_name(path: Path) -> str:
    """Return the case name a path without a manifest gives: its name, or its case folder's for ``postProcessing``."""
    path = path.resolve()
    return path.parent.name if path.name == "postProcessing" and path.parent.name else path.name


def _geometry(config, geometry, record, manifest_path):
    if geometry is not None:
        if isinstance(geometry, dict):
            g = parse_geometry_record(geometry, "geometry")
        else:
            g = read_geometry(geometry)
    elif record is not None and "geometry" in record:
        g = parse_geometry_record(record["geometry"], f"{manifest_path}: field 'geometry'")
    else:
        if config is None:
            raise ParameterError("config", "missing; expected one of straight, concave, convex (no case manifest "
                                 f"{MANIFEST} found beside the inputs)")
        default = ArmParameters()
        warnings.warn(f"no case manifest and no geometry: the arm is taken as the default {config} arm (D = "
                      f"{default.D * 1000:g} mm, L = {default.length_ratio:g} D, {default.n_segments} segments), "
                      "whose segment lengths and diameters give the c_i that normalise lambda; for any other arm "
                      "pass its mesh or case manifest as the geometry", AssumedGeometryWarning, stacklevel=3)
        return config, geometry_to_attrs(config), None
    configuration, params, bend = g
    if config is not None and config != configuration:
        raise ParameterError("config", f" {config!r} differs from the geometry's configuration {configuration!r}")
    record = _record_of(geometry, record) if configuration == IMPORTED else None
    return configuration, geometry_to_attrs(configuration, params, bend, record), params


def _record_of(geometry, case_record) -> dict:
    """Return the full geometry record of an imported arm (its segment table travels with it)."""
    if isinstance(geometry, dict):
        return geometry
    if geometry is not None:
        found = read_json_object(geometry, "a mesh or case manifest (JSON)")
        return found.get("geometry", found)
    return case_record["geometry"]


def _expand(paths: list[Path], fmt: str) -> list[tuple[str, list[Path]]]:
    """Return ``[(layout, paths)]`` read units: a folder, a file, or a Fluent report with its siblings."""
    units, reports = [], {}
    for path in paths:
        layout = registry.detect(path) if fmt == "auto" else fmt
        if layout == fluent_report.NAME and path.is_file():
            reports.setdefault(fluent_report.sibling_key(path)[:2], set()).add(path)
        else:
            units.append((layout, [path]))
    for (folder, base), given in sorted(reports.items()):
        stem, suffix = (base.rsplit(".", 1) + [""])[:2] if "." in base else (base, "")
        dot = f".{suffix}" if suffix else ""
        siblings = set(given) | {p for p in folder.glob(f"{stem}_*{dot}")
                                 if fluent_report.sibling_key(p)[:2] == (folder, base)}
        if (folder / base).is_file():
            siblings.add(folder / base)
        units.append((fluent_report.NAME, sorted(siblings, key=lambda p: fluent_report.sibling_key(p)[2])))
    return units


def _read(layout: str, paths: list[Path], cumulative_bins: bool) -> list[RawForces]:
    module = registry.reader(layout)
    if layout == "openfoam":
        return module.read(paths[0], cumulative_bins=cumulative_bins)
    if layout == fluent_report.NAME:
        return [module.read(paths)]
    if paths[0].is_dir():
        raise InputError(f"{paths[0]}: is a folder; the format {layout} reads files (folders: openfoam)")
    return [module.read(paths[0])]


#: The densities a fluid around the arm may have [kg/m^3]: from a rarefied gas to ten times the densest
#: liquid (mercury, 1.35e4); beyond them a value is a unit error (1e300 overflowed every force to inf).
DENSITY_RANGE = (1e-3, 1e5)


def check_density(rho) -> float | None:
    """Return the density ``rho`` [kg/m^3] if it is a finite number in :data:`DENSITY_RANGE` (or None);
    ParameterError otherwise.

    A negative density flips every force it multiplies and zero erases them: refused on every
    path that uses one (kinematic forces, OpenFOAM surface fields).
    """
    low, high = DENSITY_RANGE
    if rho is not None and (isinstance(rho, bool) or not isinstance(rho, (int, float)) or not math.isfinite(rho)
                            or not low <= rho <= high):
        raise ParameterError("rho", f"expected a density of a fluid, {low:g} to {high:g} kg/m^3, got {rho!r}")
    return None if rho is None else float(rho)


def _density(record: dict, rho: float | None, kinematic: bool, manifest_path=None) -> tuple[float | None, float]:
    """Return ``(density [kg/m^3] to record or None, factor on the forces)``: rho multiplies only kinematic input.

    A rho that contradicts the case manifest's density is refused (1.2 against a water case once
    made its forces 833 times too small, exit 0).
    """
    if rho is not None:
        _agree("rho", rho, record, "density_kg_m3", manifest_path, _same_omega)
    density = record.get("density_kg_m3")
    if not kinematic:
        if rho is not None:
            raise ParameterError("rho", "given without kinematic; the density only converts kinematic OpenFOAM "
                                 "forces (N/(kg/m^3)) to N; forces already in N must not be multiplied again",
                                 ("kinematic",))
        return density, 1.0
    density = rho if rho is not None else (density or DENSITY)
    return float(density), float(density)


def ingest(paths, case: str | None = None, config: str | None = None, omega: float | None = None,
           fmt: str = "auto", mapping=None, frame: str | None = None, geometry=None, *,
           rho: float | None = None, kinematic: bool = False, cumulative_bins: bool = False,
           patterns: list[str] | None = None, surfaces: bool = False, n_segments: int | None = None) -> xr.Dataset:
    """Return the forces dataset (docs/data-model.md section 3) of CFD force exports.

    paths : files, an OpenFOAM case or ``postProcessing`` folder, or several of them
    omega : rotation rate [rad/s] of an impulsive motion, theta = omega t [rad] (default: the manifest's);
        a manifest's prescribed motion (sculling, oscillation) gives theta(t) itself
    mapping : ``["ZONE=SEGMENT[:COMPONENT]", ...]`` or ``{zone: segment}``, over the automatic names
    frame : ``inertial`` or ``rotating`` (default: the case manifest's, else inertial)
    geometry : a mesh/case manifest path or a geometry record (default: the case's, else of ``config``)
    rho : density [kg/m^3] that multiplies the forces when ``kinematic`` (default: the manifest's, else 1000)
    kinematic : the files hold OpenFOAM kinematic forces (no ``rho rhoInf``): convert to N once, here
    cumulative_bins : OpenFOAM ``forceBin.dat`` written with ``cumulative yes`` (running sums)
    patterns : regexes with groups ``(?P<segment>..)`` and optionally ``(?P<component>..)`` that map
        zone names the automatic rules do not know (``--map-pattern``)
    surfaces : integrate per-face pressure and wall shear stress over dragfit's segments instead of
        reading per-patch forces (:mod:`dragfit.cfd.surface_fields`): an OpenFOAM case set up with
        ``--surface-output``, or Fluent ASCII surface exports
    n_segments : with ``surfaces``, cut the arm into this many segments (default: the geometry's)
    """
    paths = [Path(p) for p in ([paths] if isinstance(paths, (str, Path)) else paths)]
    rho = check_density(rho)
    if not paths:
        raise InputError("no input files; expected force files or an OpenFOAM case folder")
    for path in paths:
        if not os.path.exists(path):  # False also for a symbolic link loop, which resolve() would raise on
            raise InputError(f"{path}: " + ("a broken symbolic link or a loop" if path.is_symlink() else
                                             "no such file or folder"))
    if fmt not in registry.FORMATS:
        raise ParameterError("fmt", f" {fmt!r}: expected one of {', '.join(registry.FORMATS)}")
    units = None if surfaces else _expand(paths, fmt)  # first: a file that is no force export says so at once
    manifest_path, record = find_manifest(paths)
    record = record or {}
    # the case's folder names it, as the user sees it (cfd_data/straight-1rad), not the name it was set up
    # under (the manifest's 'case', straight-k-1 before it was collected there)
    case = case or (manifest_path.parent.name if manifest_path else _folder_name(paths[0]))
    motion, omega, config, frame = run_description(record, manifest_path, omega, config, frame)
    configuration, geo_attrs, params = _geometry(config, geometry, record if manifest_path else None, manifest_path)
    params = params or ArmParameters()
    explicit = _manifest_map(record, manifest_path) if manifest_path else {}
    user_map = parse_map(mapping)
    explicit.update(user_map)
    compiled = parse_patterns(patterns)
    density, scale = _density(record, rho, kinematic, manifest_path) if not surfaces else (None, 1.0)

    if surfaces:
        raws, geo_attrs, params, density, scale = _surface_inputs(paths, record, manifest_path, geo_attrs, params,
                                                                  n_segments, float(omega), frame, rho, geometry)
    elif n_segments is not None:
        raise ParameterError("n_segments", "only with surfaces (per-patch forces keep the run's segments)",
                             ("surfaces",))
    else:
        raws = [raw for layout, unit in units for raw in _read(layout, unit, cumulative_bins)]
    table = merge_tables(raws)
    check_map_used(user_map, list(table.columns))
    interrupted = manifest_path is not None and _warn_incomplete(manifest_path.parent)
    if interrupted:
        table = _common_times(table)
    targets = {key: resolve_column(key, explicit, patterns=compiled) for key in table.columns}
    source = ", ".join(str(p) for p in paths)
    solver = record.get("openfoam")
    solvers = sorted({raw.solver for raw in raws})
    attrs = {
        "schema": "dragfit.forces/1", "case": str(case), **geo_attrs, "configuration": configuration,
        "omega_rad_s": float(omega), "frame": frame,
        "solver": f"OpenFOAM {solver}" if solver and all(r.format == "openfoam" for r in raws) else "; ".join(solvers),
        "format": "; ".join(sorted({raw.format for raw in raws})),
        "inputs": json.dumps(input_record(raws, paths, surfaces)),
        "force_units": "N" + (f" (kinematic input multiplied by density {scale:g} kg/m^3)" if scale != 1.0 else ""),
    }
    if density is not None:
        attrs["density_kg_m3"] = float(density)
    if manifest_path is not None:
        attrs["case_manifest"] = str(manifest_path)
        if "rig" in record:  # the two-arm rig (dragfit.cfd.tethered_rig): offset, spacing, tank
            attrs["rig"] = json.dumps(record["rig"])
        if "tow" in record:  # a towed case (dragfit.cfd.towing): speed, offset, forward axis, stream
            attrs["tow"] = json.dumps(record["tow"])
        if isinstance(record.get("resolution"), str):  # the mesh level, e.g. "k-1"
            attrs["resolution"] = record["resolution"]
    complete = completeness(table.index.to_numpy(), record, source, warn=not interrupted)
    if complete is not None:
        attrs["complete"] = complete
    ds = build_dataset(table, targets, n_segments=params.n_segments, omega=float(omega), attrs=attrs,
                       source=source, scale=1.0 if surfaces else scale, motion=motion)
    # zones that the manifest or --map sends to no segment (dragfit's own base cap) are expected
    extra = [zone for zone in unmapped_zones(ds) if explicit.get(zone, (0, None))[0] is not None]
    if extra:
        warnings.warn(f"{source}: zones mapped to no segment, kept as extra variables: {', '.join(extra)}",
                      UnmappedZoneWarning, stacklevel=2)
    return ds


def _frame_of_motion(record: dict, motion, manifest_path) -> None:
    """Raise FormatError where a manifest's frame contradicts its motion: a moving mesh writes its forces
    in the inertial frame, MRF in the rotating one (docs/data-model.md section 2). The wrong frame turns
    every force by theta, in silence."""
    frame = record.get("frame")
    if motion is None or frame is None:
        return
    expected = "rotating" if isinstance(motion, Impulsive) and motion.mesh == "mrf" else "inertial"
    if frame != expected:
        how = "an MRF run (a static mesh in a rotating frame)" if expected == "rotating" else \
            f"{'an' if motion.kind[0] in 'aeiou' else 'a'} {motion.kind} run on a moving mesh"
        raise FormatError(f"{manifest_path}: field 'frame': {frame!r}, but its motion is {how}, whose forces are "
                          f"in the {expected} frame; expected the two to agree")


def run_description(record: dict, manifest_path, omega, config, frame):
    """Return ``(motion or None, omega [rad/s], configuration, frame)`` of the run: the options where the
    case manifest ``record`` says nothing, refused where they contradict it (a prescribed motion gives
    theta(t) itself; an impulsive one, theta = omega t, needs omega; None: the impulsive motion)."""
    motion = from_record(record, str(manifest_path)) if "motion" in record else None
    _frame_of_motion(record, motion, manifest_path)
    if motion is not None and not isinstance(motion, Impulsive):
        if omega is not None:
            raise ParameterError("omega", f"the case manifest {manifest_path} prescribes a {motion.kind} motion, "
                                 "which gives theta(t); omega applies to impulsive cases only", ("omega",))
        omega = record.get("omega_rad_s")
    else:
        motion = None  # impulsive: theta = omega t at the manifest's rate; an omega given must agree with it
        omega = _agree("omega", omega, record, "omega_rad_s", manifest_path, _same_omega)
    if omega is None:
        raise ParameterError("omega", "missing; expected the rotation rate in rad/s (no case manifest "
                             f"{MANIFEST} found beside the inputs)")
    if not isinstance(omega, (int, float)) or not math.isfinite(omega) or omega <= 0:
        raise ParameterError("omega", f" {omega!r}: expected a positive finite rotation rate in rad/s")
    config = _agree("config", config, record, "configuration", manifest_path)
    if config is not None and config not in (*CONFIGURATIONS, IMPORTED):
        raise ParameterError("config", f" {config!r}: expected one of {', '.join((*CONFIGURATIONS, IMPORTED))}")
    frame = _agree("frame", frame, record, "frame", manifest_path) or "inertial"
    if frame not in FRAMES:
        raise ParameterError("frame", f" {frame!r}: expected one of {', '.join(FRAMES)}")
    if motion is None and frame == "rotating":
        motion = Impulsive(float(omega), "mrf")  # a rotating-frame (MRF) run: the motion record says so
    return motion, omega, config, frame


def input_record(raws, paths, surfaces: bool) -> list[dict]:
    """Return the provenance ``[{"path", "sha256"}]`` of every file read; refuse two named files of one content.

    Only the files named on the command line are compared: inside one OpenFOAM case two objects may
    write byte-identical files (zero moments of a symmetric arm), and a steady surface field repeats
    itself from one time step's file to the next.
    """
    files = sorted({f for raw in raws for f in raw.files})
    digests = {f: d for raw in raws for f, d in raw.digests.items()}
    digests = {f: digests[f].result() if f in digests else sha256_file(f) for f in files}
    if not surfaces:
        check_distinct({f: digests[f] for f in files if f in set(paths)})
    return [{"path": str(f), "sha256": digests[f]} for f in files]


def _surface_stl(manifest_path, geometry_path) -> Path | None:
    """Return the arm's segmented STL: the case's, else the one beside a ``mesh import`` manifest."""
    if manifest_path is not None:
        return manifest_path.parent / "constant" / "triSurface" / "arm.stl"
    if isinstance(geometry_path, (str, Path)):
        files = read_json_object(geometry_path, "a mesh manifest (JSON)").get("files") or {}
        stl = files.get("stl") if isinstance(files, dict) else None
        return Path(geometry_path).parent / stl if isinstance(stl, str) else None
    return None


def _surface_inputs(paths, record, manifest_path, geo_attrs, params, n_segments, omega, frame, rho, geometry_path):
    """Return ``(raws, geometry attrs, params, density, scale)`` of surface-field input (``--surfaces``)."""
    geometry = json.loads(geo_attrs["arm_geometry"])
    n = params.n_segments if n_segments is None else int(n_segments)
    if n != params.n_segments:
        geometry = surface_fields.resegment(geometry, n, _surface_stl(manifest_path, geometry_path))
        params = params.replace(n_segments=n)
        geo_attrs = geometry_to_attrs(geometry["configuration"], record=geometry)
    line = surface_fields.arm_centreline(geometry)
    if len(paths) == 1 and paths[0].is_dir():
        if manifest_path is None or "surface_output" not in record:
            raise InputError(f"{paths[0]}: no surface output in the case manifest; expected a case set up with "
                             "surface output ('dragfit cfd setup', docs/cfd.md) and run")
        folder = manifest_path.parent / "postProcessing" / record["surface_output"]["function_object"]
        rho = _agree("rho", rho, record, "density_kg_m3", manifest_path, _same_omega)
        density = float(rho if rho is not None else record.get("density_kg_m3", DENSITY))
        raw = surface_fields.surface_forces(surface_fields.OPENFOAM, folder, line, n, omega, frame, density)
        return [raw], geo_attrs, params, density, density
    if rho is not None:
        raise ParameterError("rho", "not with Fluent surface exports, whose pressure and shear are in Pa already")
    raw = surface_fields.surface_forces(surface_fields.FLUENT, paths, line, n, omega, frame, None)
    return [raw], geo_attrs, params, None, 1.0
