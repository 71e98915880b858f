"""Reading NetCDF-4 files whole, for every stage that reads one (forces datasets, coefficient tables).

Kept apart from the stages so that ``dragfit.coefficients`` needs nothing from ``dragfit.cfd``
(the package layers follow the data flow; a table reader must not import the CFD readers).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from dragfit.errors import FormatError
from dragfit.inputs import regular_size
from dragfit.limits import check

if TYPE_CHECKING:
    import xarray as xr

#: What h5py raises on a corrupt or truncated file (measured by tests/fuzz: a bad metadata
#: checksum is a KeyError, a truncated chunk an OSError or a RuntimeError).
CORRUPT_HDF5 = (OSError, ValueError, KeyError, RuntimeError, TypeError, IndexError)


def load_netcdf(path: Path, what: str) -> xr.Dataset:
    """Return the NetCDF-4 file ``path`` loaded into memory; FormatError naming ``what`` if it is not one."""
    import xarray as xr  # here: importing a stage (dragfit.coefficients, dragfit.sim) does not load xarray

    check("file_bytes", regular_size(path, what), str(path))
    try:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            return ds.load()
    except CORRUPT_HDF5 as exc:
        raise FormatError(f"{path}: not {what} ({type(exc).__name__}: {' '.join(str(exc).split())})") from None
