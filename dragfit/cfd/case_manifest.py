"""The CFD case manifest, ``CASE/dragfit-case.json``, and the run summary beside it (docs/data-model.md section 2).

Written by the OpenFOAM case set-up (and the runner), read by the runner, ingest, collect and the
convergence study: one name, one schema, one reader each. Every field a reader uses is checked
here on reading (:data:`MANIFEST_FIELDS`, :data:`RUN_FIELDS`): type, range and unit, so that an
``end_time_s`` of ``Infinity`` or ``"9.0"`` is refused by name instead of quietly taken for "no
end time".
"""

from __future__ import annotations

from pathlib import Path

from dragfit.errors import FormatError
from dragfit.inputs import Field, check_fields, read_json_object

MANIFEST = "dragfit-case.json"
#: the run summary that ``dragfit cfd run`` writes beside the manifest
RUN_SUMMARY = "dragfit-run.json"
#: the run summary as ``dragfit cfd collect`` keeps it (cfd_data/ layout)
COLLECTED_SUMMARY = "run-summary.json"
SCHEMA = "dragfit.case/1"
#: the configurations a manifest may name (dragfit.geometry.CONFIGURATIONS and an imported arm),
#: spelled out so that reading a manifest does not import the geometry stack
CONFIGURATION_NAMES = ("straight", "concave", "convex", "imported")

#: The fields of a case manifest that the readers use, with their types, ranges and units.
MANIFEST_FIELDS = {
    "schema": Field("string", choices=(SCHEMA,), required=True),
    "case": Field("string"),
    "configuration": Field("string", choices=CONFIGURATION_NAMES),
    "omega_rad_s": Field("number", "rad/s", low=0.0, open_low=True),
    "frame": Field("string", choices=("inertial", "rotating")),
    "motion": Field("any"),  # a legacy name or a motion object: dragfit.cfd.motion.from_record checks it
    "density_kg_m3": Field("number", "kg/m^3", low=0.0, open_low=True),
    "kinematic_viscosity_m2_s": Field("number", "m^2/s", low=0.0, open_low=True),
    "end_time_s": Field("number", "s", low=0.0, open_low=True),
    "resolution": Field("string"),
    "patches": Field("object"),
    "function_objects": Field("object"),
    "geometry": Field("object"),
    "openfoam": Field("string"),
    "layers": Field("object", nullable=True),
    "mesh_report": Field("object"),
    "surface_output": Field("object"),
    "max_courant": Field("number", "-", low=0.0, high=2.0, open_low=True),
}

#: The fields of a run summary (``dragfit-run.json``, collected as ``run-summary.json``) that readers use.
RUN_FIELDS = {
    "schema": Field("string", choices=("dragfit.run/1",)),
    "complete": Field("boolean"),
    "steps": Field("integer", "-", low=0),
    "cells": Field("integer", "-", low=0, nullable=True),
    "end_time_s": Field("number", "s", low=0.0),
    "target_end_time_s": Field("number", "s", low=0.0, open_low=True),
    "interrupted_at_s": Field("number", "s", low=0.0),
    "wall_total_s": Field("number", "s", low=0.0),
    "cpu_s": Field("number", "s", low=0.0),
    "peak_rss_mb": Field("number", "MB", low=0.0),
    "layers": Field("object"),
    "written": Field("array"),
    "attempts": Field("array"),
    "n_ranks": Field("integer", "-", low=1),
}


def read_case_manifest(path) -> dict:
    """Return the manifest at ``path``; FormatError naming the file and field if it is not one."""
    path = Path(path)
    record = read_json_object(path, "a case manifest written by `dragfit cfd setup`")
    if record.get("schema") != SCHEMA:
        raise FormatError(f"{path}: field 'schema' is {record.get('schema')!r}; expected {SCHEMA!r}")
    check_fields(record, MANIFEST_FIELDS, path)
    for name, label in (record.get("patches") or {}).items():
        if not Field("integer", low=1, nullable=True).accepts(label):
            raise FormatError(f"{path}: field 'patches.{name}': expected a segment number >= 1 or null, got {label!r}")
    for name, patch in (record.get("function_objects") or {}).items():
        if not isinstance(patch, str):
            raise FormatError(f"{path}: field 'function_objects.{name}': expected a patch name, got {patch!r}")
    return record


#: What ``dragfit cfd run`` reads of a manifest beside the files of the case.
RUN_NEEDS = ("configuration", "motion", "omega_rad_s", "frame", "end_time_s")


def check_runnable(path) -> dict:
    """Return the manifest at ``path`` if a run can follow it; FormatError naming the missing fields (a manifest of
    only its schema once ended the run in an internal KeyError)."""
    record = read_case_manifest(path)
    missing = [name for name in RUN_NEEDS if name not in record]
    if missing:
        raise FormatError(f"{path}: fields {missing} missing; expected the manifest of a case set up by "
                          "`dragfit cfd setup` (set the case up again)")
    return record


def load_run_summary(path) -> dict:
    """Return the run summary at ``path`` (``dragfit-run.json`` or ``run-summary.json``), its fields checked."""
    return check_fields(read_json_object(path, "a run summary written by `dragfit cfd run`"), RUN_FIELDS, path)
