"""Files of the coefficient table: JSON (the published format), CSV and NetCDF exports.

Every writer is atomic (the file appears complete or not at all). Every reader ends in
:func:`~dragfit.coefficients.table.validate_document`, so a CSV or NetCDF table is checked
exactly like a JSON one. The CSV keeps the table-level fields (name, arm, body, method,
provenance) as one JSON comment line ``# dragfit.coefficients/1 {...}`` above the header; the
NetCDF keeps them as attributes (JSON text for ``method`` and ``provenance``).
"""

from __future__ import annotations

import io
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from dragfit import atomic
from dragfit.atomic import atomic_write
from dragfit.netcdf import load_netcdf
from dragfit.coefficients.table import (ADDED_MASS, BODY_LAMBDA, COLUMNS, NUMERIC, OPTIONAL, SCHEMA, CoefficientTable,
                                        table_from_dict)
from dragfit.errors import FormatError, InputError
from dragfit.inputs import loads_json, read_json, read_text

if TYPE_CHECKING:
    import pandas as pd

_UNITS = {"index": "1", "l": "m", "d": "m", "c": "1", "lambda_T_source": "", "added_mass_N": "kg", "C_a_N": "1"}


def _unit(column: str) -> str:
    return "kg/m" if column.startswith("lambda_") and column != "lambda_T_source" else _UNITS[column]


# --- JSON -------------------------------------------------------------------------------------

def read_table(path) -> CoefficientTable:
    """Return the table of a ``dragfit.coefficients/1`` JSON file, validated against the schema.

    Raises :class:`~dragfit.errors.FormatError` naming the file and field for every malformed
    table of docs/coefficients.md; :class:`~dragfit.errors.InputError` for a missing file.
    """
    path = Path(path)
    doc = read_json(path, "a coefficient table file")
    return table_from_dict(doc, str(path))


def write_table(table: CoefficientTable, path) -> Path:
    """Write ``table`` as a ``dragfit.coefficients/1`` JSON file (atomic); return the path."""
    path = Path(path)
    text = json.dumps(table.to_dict(), indent=2, allow_nan=False)
    with atomic_write(path) as handle:
        handle.write(text + "\n")
    return path


# --- CSV --------------------------------------------------------------------------------------

def _meta(table: CoefficientTable) -> dict:
    doc = table.to_dict()
    return {key: value for key, value in doc.items() if key != "segments"}


def write_csv(table: CoefficientTable, path) -> Path:
    """Write one row per segment with the docs/coefficients.md field names (atomic); return the path.

    The first line is ``# dragfit.coefficients/1 {JSON of name, units, arm, body, method,
    provenance}`` so that :func:`read_csv` restores the whole table (pandas reads the rows with
    ``skiprows=1``, docs/coefficients.md); ``lambda_*_std`` is empty
    where undefined. Floats are written in shortest round-trip form (exact round trip).
    """
    path = Path(path)
    frame = table.segments[list(table.columns)]
    buffer = io.StringIO()
    frame.to_csv(buffer, index=False, float_format=None, lineterminator="\n")
    with atomic_write(path) as handle:
        handle.write(f"# {SCHEMA} {json.dumps(_meta(table), allow_nan=False)}\n")
        handle.write(buffer.getvalue())
    return path


def read_csv(path) -> CoefficientTable:
    """Return the table of a CSV written by :func:`write_csv`, validated like a JSON table."""
    import pandas as pd  # here: a JSON table (the bundled ones) needs no CSV reader

    path = Path(path)
    text = read_text(path, "a coefficient table file (CSV)", "json_bytes", InputError)
    first, _, body = text.partition("\n")
    prefix = f"# {SCHEMA} "
    if not first.startswith(prefix):
        raise FormatError(f"{path}: line 1: expected the comment line '{prefix}{{...}}' of a dragfit "
                          f"coefficient CSV, got {first[:60]!r}")
    meta = loads_json(first[len(prefix):], f"{path}: line 1: the table fields")
    try:
        frame = pd.read_csv(io.StringIO(body), dtype={"lambda_T_source": str})
    except (pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        raise FormatError(f"{path}: not a CSV table of segments ({' '.join(str(exc).split())})") from None
    unknown = [c for c in frame.columns if c not in COLUMNS + ADDED_MASS]
    if unknown:
        raise FormatError(f"{path}: line 2: unknown columns {unknown}; expected {list(COLUMNS)} (and optionally "
                          f"{list(ADDED_MASS)})")
    if not isinstance(meta, dict):
        raise FormatError(f"{path}: line 1: expected a JSON object of table fields")
    doc = dict(meta, schema=SCHEMA, segments=_rows(frame))
    return table_from_dict(doc, str(path))


def _rows(frame: pd.DataFrame) -> list[dict]:
    """Return JSON-like segment rows; an empty spread becomes None, other gaps stay NaN (rejected)."""
    rows = []
    for record in frame.to_dict(orient="records"):
        row = {}
        for key, value in record.items():
            if key == "index":
                row[key] = int(value) if isinstance(value, (int, np.integer)) or (
                    isinstance(value, float) and value.is_integer()) else value
            elif key == "lambda_T_source":
                row[key] = None if not isinstance(value, str) else value
            else:
                value = float(value) if isinstance(value, (int, float, np.number)) else value
                if (key in OPTIONAL or key in ADDED_MASS) and isinstance(value, float) and math.isnan(value):
                    value = None
                row[key] = value
        if row.get("lambda_T_source") is None:
            row.pop("lambda_T_source", None)
        rows.append(row)
    return rows


# --- NetCDF -----------------------------------------------------------------------------------

def to_dataset(table: CoefficientTable):
    """Return the table as an ``xarray.Dataset`` over a ``segment`` dimension, units in attrs."""
    import xarray as xr

    seg = table.segments
    data = {}
    for column in table.columns[1:]:
        values = seg[column].to_numpy(dtype=float if column in NUMERIC + ADDED_MASS else str)
        data[column] = xr.Variable(("segment",), values, attrs={"units": _unit(column)})
    doc = table.to_dict()
    attrs = {"schema": SCHEMA, "name": table.name, "D_m": float(table.D), "L_m": float(table.L),
             "n_segments": int(table.n_segments),
             "body_lambda_N_kg_m": float(table.body_lambda_N), "body_lambda_T_kg_m": float(table.body_lambda_T),
             "method": json.dumps(doc["method"], allow_nan=False),
             "provenance": json.dumps(doc["provenance"], allow_nan=False)}
    if "laws" in doc:
        attrs["laws"] = json.dumps(doc["laws"], allow_nan=False)
    coords = {"segment": ("segment", seg["index"].to_numpy(dtype=np.int64), {"long_name": "segment index, base to tip"})}
    return xr.Dataset(data, coords=coords, attrs=attrs)


def write_netcdf(table: CoefficientTable, path) -> Path:
    """Write the table as NetCDF (h5netcdf engine, atomic); return the path."""
    return atomic.write_netcdf(to_dataset(table), path)


def read_netcdf(path) -> CoefficientTable:
    """Return the table of a NetCDF written by :func:`write_netcdf`, validated like a JSON table."""
    import pandas as pd

    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such file")
    ds = load_netcdf(path, "a NetCDF coefficient table")
    attrs = ds.attrs
    if attrs.get("schema") != SCHEMA:
        raise FormatError(f"{path}: attribute 'schema': expected {SCHEMA!r}, got {attrs.get('schema')!r}")
    missing = [name for name in ("name", "D_m", "L_m", "n_segments") if name not in attrs]
    if missing or "segment" not in ds.coords:
        raise FormatError(f"{path}: attribute {missing[0] if missing else 'segment coordinate'!r}: missing")
    frame = pd.DataFrame({"index": ds["segment"].to_numpy()})
    for column in COLUMNS[1:] + ADDED_MASS:
        if column in ds:
            frame[column] = ds[column].to_numpy()
    meta = {}
    for key in ("method", "provenance", "laws"):
        meta[key] = loads_json(attrs.get(key, "{}"), f"{path}: attribute {key!r}")
    doc = {"schema": SCHEMA, "name": str(attrs["name"]),
           "arm": {"D": float(attrs["D_m"]), "L": float(attrs["L_m"]), "n_segments": int(attrs["n_segments"])},
           "segments": _rows(frame),
           "body": {"lambda_N": float(attrs.get("body_lambda_N_kg_m", BODY_LAMBDA)),
                    "lambda_T": float(attrs.get("body_lambda_T_kg_m", BODY_LAMBDA))},
           **meta}
    return table_from_dict(doc, str(path))


#: Readers by file suffix (one line per format).
READERS = {".json": read_table, ".csv": read_csv, ".nc": read_netcdf}
WRITERS = {".json": write_table, ".csv": write_csv, ".nc": write_netcdf}


def read_any(path) -> CoefficientTable:
    """Return the table of a ``.json``, ``.csv`` or ``.nc`` file, picked by suffix."""
    path = Path(path)
    reader = READERS.get(path.suffix.lower())
    if reader is None:
        raise InputError(f"{path}: unknown coefficient-table format {path.suffix!r}; known: {', '.join(READERS)}")
    return reader(path)
