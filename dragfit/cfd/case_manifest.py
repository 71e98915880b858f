"""The CFD case manifest, ``CASE/dragfit-case.json`` (docs/data-model.md section 2).

Written by the OpenFOAM case set-up, read by the runner and by ingest: one name, one schema,
one reader.
"""

from __future__ import annotations

from pathlib import Path

from dragfit.errors import FormatError
from dragfit.limits import read_json

MANIFEST = "dragfit-case.json"
#: the run summary that ``dragfit cfd run`` writes beside the manifest
RUN_SUMMARY = "dragfit-run.json"
#: its copy, with the logs summarised, that ``dragfit cfd collect`` keeps (the layout of cfd_data/)
COLLECTED_SUMMARY = "run-summary.json"
SCHEMA = "dragfit.case/1"


def read_case_manifest(path) -> dict:
    """Return the manifest at ``path``; FormatError naming the file if it is missing or not one."""
    path = Path(path)
    record = read_json(path, "a case manifest written by `dragfit cfd setup`")
    found = record.get("schema") if isinstance(record, dict) else None
    if found != SCHEMA:
        raise FormatError(f"{path}: field 'schema' is {found!r}; expected {SCHEMA!r}")
    return record
