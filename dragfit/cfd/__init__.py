"""CFD force ingest: Fluent and OpenFOAM per-zone force exports -> the labelled forces dataset.

>>> from dragfit.cfd import ingest, write_forces
>>> ds = ingest(["case/"], config="straight", omega=1.0)  # doctest: +SKIP
>>> write_forces(ds, "straight.nc")  # doctest: +SKIP

One module per layout (``fluent_report``, ``fluent_xy``, ``fluent_forces``,
``openfoam_forces``, ``csv_forces``), each with ``read`` and ``write``; ``registry`` picks one.
The OpenFOAM case set-up lives in ``dragfit.cfd.openfoam_case`` and is not imported here.
"""

from dragfit.cfd.dataset import SCHEMA, read_forces, to_arm_frame, validate, write_forces
from dragfit.cfd.ingest import UnmappedZoneWarning, ingest
from dragfit.cfd.mapping import segment_zones
from dragfit.cfd.registry import FORMATS, READERS, detect

__all__ = ["SCHEMA", "read_forces", "to_arm_frame", "validate", "write_forces", "UnmappedZoneWarning",
           "ingest", "segment_zones", "FORMATS", "READERS", "detect"]
