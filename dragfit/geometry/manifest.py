"""The arm-geometry record shared by mesh manifests, CFD case manifests and forces datasets.

A record says which arm a set of files belongs to, so that no later stage re-types its
geometry: ``{"schema": "dragfit.geometry/1", "configuration", "parameters", "bend",
"rotation_axis", "frame"}``, all SI (angles in rad).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

from dragfit.errors import InputError
from dragfit.inputs import loads_json, read_json
from dragfit.geometry.parameters import CONFIGURATIONS, DEFAULT_BENDS, ArmParameters, Bend

SCHEMA = "dragfit.geometry/1"
#: The configuration of an arm from ``dragfit mesh import`` (:mod:`dragfit.geometry.imported`).
IMPORTED = "imported"

#: The CFD frame of docs/model.md section 2: base centre at the origin, rotation about +z.
ROTATION_AXIS = {"origin_m": [0.0, 0.0, 0.0], "direction": [0.0, 0.0, 1.0]}


def geometry_record(configuration: str, params: ArmParameters | None = None, bend: Bend | None = None) -> dict:
    """Return the geometry record of an arm (defaults of the configuration where omitted)."""
    if configuration not in CONFIGURATIONS:
        raise InputError(f"configuration: expected one of {', '.join(CONFIGURATIONS)}, got {configuration!r}")
    params = params or ArmParameters()
    bend = DEFAULT_BENDS[configuration] if bend is None else bend
    return {
        "schema": SCHEMA,
        "configuration": configuration,
        "parameters": params.to_dict(),
        "bend": dataclasses.asdict(bend),
        "rotation_axis": ROTATION_AXIS,
        "frame": "base centre at the origin, arm along +x at theta = 0, rotation about +z, oral side toward +y",
    }


def parse_geometry_record(record: dict, source: str = "geometry") -> tuple[str, ArmParameters, Bend]:
    """Return ``(configuration, params, bend)`` from a record; errors name ``source`` and the field."""
    if not isinstance(record, dict):
        raise InputError(f"{source}: expected a JSON object with a geometry record")
    configuration = record.get("configuration")
    if configuration == IMPORTED:  # a user's arm: the record carries its own segment table
        try:
            return configuration, ArmParameters(**record["parameters"]), Bend()
        except (KeyError, TypeError) as exc:
            raise InputError(f"{source}: field 'parameters' of an imported arm: {exc}") from None
    if configuration not in CONFIGURATIONS:
        raise InputError(f"{source}: field 'configuration': expected one of {', '.join(CONFIGURATIONS)}, got {configuration!r}")
    known = {f.name for f in dataclasses.fields(ArmParameters)}
    parameters = record.get("parameters", {})
    if not isinstance(parameters, dict) or set(parameters) - known:
        extra = sorted(set(parameters) - known) if isinstance(parameters, dict) else parameters
        raise InputError(f"{source}: field 'parameters': unknown entries {extra}")
    bend_fields = record.get("bend", dataclasses.asdict(DEFAULT_BENDS[configuration]))
    try:
        params = ArmParameters(**parameters)
        bend = Bend(**bend_fields)
    except InputError as exc:
        raise InputError(f"{source}: {exc}") from None
    except TypeError as exc:
        raise InputError(f"{source}: field 'bend': {exc}") from None
    return configuration, params, bend


def read_geometry(path) -> tuple[str, ArmParameters, Bend]:
    """Return ``(configuration, params, bend)`` from a mesh or case manifest JSON file.

    A case manifest may hold the record under ``"geometry"``; a mesh manifest is the record.
    """
    path = Path(path)
    record = read_json(path, "a mesh or case manifest (JSON)")
    if isinstance(record, dict) and "geometry" in record:
        record = record["geometry"]
    return parse_geometry_record(record, str(path))


def geometry_to_attrs(configuration: str, params: ArmParameters | None = None, bend: Bend | None = None,
                      record: dict | None = None) -> dict:
    """Return netCDF-safe attributes recording the arm geometry (``arm_geometry`` as JSON text).

    record : the full geometry record, kept as it is (an imported arm's, with its segment table).
    """
    record = record if record is not None else geometry_record(configuration, params, bend)
    return {"configuration": configuration, "arm_geometry": json.dumps(record)}


def recorded_segments(attrs: dict):
    """Return the segment table an imported arm's ``arm_geometry`` attribute carries, or None.

    Columns of :data:`dragfit.geometry.segments.COLUMNS` (lengths [m], unit vectors [-]).
    """
    import pandas as pd  # here: dragfit.geometry's parameters (all a simulation uses) need no pandas

    record = json.loads(attrs.get("arm_geometry", "{}"))
    if record.get("configuration") != IMPORTED:
        return None
    return pd.DataFrame(record["segments"])


def geometry_from_attrs(attrs: dict, source: str = "dataset") -> tuple[str, ArmParameters, Bend]:
    """Return ``(configuration, params, bend)`` from attributes written by :func:`geometry_to_attrs`."""
    if "arm_geometry" not in attrs:
        raise InputError(f"{source}: attribute 'arm_geometry' missing; expected the geometry record of the arm")
    record = loads_json(attrs["arm_geometry"], f"{source}: attribute 'arm_geometry'")
    return parse_geometry_record(record, source)
