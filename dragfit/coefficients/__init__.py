"""The coefficient table ``dragfit.coefficients/1`` (docs/coefficients.md).

Per-segment drag coefficients lambda_N, lambda_T [kg/m] of the quadratic law F = lambda v^2
(docs/model.md section 4): the table, its JSON Schema (``schema.json``, shipped in the package),
JSON / CSV / NetCDF files, the strip-theory estimate, and :func:`load_table` by name or path.

>>> from dragfit.coefficients import load_table
>>> table = load_table("strip")
>>> table.n_segments
10
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from dragfit.coefficients.formats import (READERS, read_any, read_csv, read_netcdf, read_table, to_dataset,
                                          write_csv, write_netcdf, write_table)
from dragfit.coefficients.laws import DEFAULT_MODEL, best_model, table_models
from dragfit.coefficients.strip import DEFAULT_C_N, PAPER_RATIO, strip_lambda_N, strip_theory_table
from dragfit.coefficients.table import (COLUMNS, SCHEMA, CoefficientTable, json_schema, make_table, table_from_dict,
                                        validate_document)
from dragfit.errors import InputError

#: Table names :func:`load_table` knows besides file paths.
NAMES = ("bundled", "strip")


def bundled_path() -> Path:
    """Return the path of the bundled table (identified from ``cfd_data/`` by ``python3 -m dragfit.identify.bundle``)."""
    return Path(str(resources.files("dragfit.coefficients").joinpath("data", "bundled.json")))


def load_table(name_or_path) -> CoefficientTable:
    """Return a table by name (``"strip"``, ``"bundled"``) or from a ``.json``/``.csv``/``.nc`` file.

    ``"strip"``: :func:`strip_theory_table` for the default arm (an estimate). ``"bundled"``: the
    table identified from the project's CFD cases, ``dragfit/coefficients/data/bundled.json``;
    an InputError says so while that file does not exist.
    """
    if isinstance(name_or_path, CoefficientTable):
        return name_or_path
    text = str(name_or_path)
    if text == "strip":
        return strip_theory_table()
    if text == "bundled":
        path = bundled_path()
        if not path.exists():
            raise InputError("coefficients 'bundled': no bundled table yet (dragfit/coefficients/data/bundled.json "
                             "is made by 'dragfit identify' from the CFD cases in cfd_data/); use 'strip' for the "
                             "strip-theory estimate or give a table file")
        return read_table(path)
    path = Path(text)
    if not path.exists():
        raise InputError(f"coefficients {text!r}: no such file; expected a table file "
                         f"({', '.join(READERS)}) or one of the names {', '.join(NAMES)}")
    return read_any(path)


__all__ = [
    "COLUMNS", "SCHEMA", "NAMES", "CoefficientTable", "json_schema", "make_table", "table_from_dict",
    "validate_document", "read_table", "write_table", "read_csv", "write_csv", "read_netcdf", "write_netcdf",
    "to_dataset", "read_any", "READERS", "strip_theory_table", "strip_lambda_N", "DEFAULT_C_N", "PAPER_RATIO",
    "load_table", "bundled_path", "DEFAULT_MODEL", "best_model", "table_models",
]
