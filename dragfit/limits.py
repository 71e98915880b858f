"""Resource limits: the largest input dragfit accepts, checked before the work (docs/limits.md).

Each limit is far above real use (the paper's grids, the bundled CFD files) and exists so
that a typo or a hostile file fails at once with one line, instead of after minutes, gigabytes
or a crash. Every limit can be raised: the sweep's grid by its option ``--max-runs``, the
others by an environment variable ``DRAGFIT_MAX_<NAME>`` (the name in :data:`LIMITS`), and
the error says which.
"""

from __future__ import annotations

import dataclasses
import os

from dragfit.errors import FormatError, InputError, ParameterError


class LimitError(InputError):
    """An input beyond a stated resource limit; the message says how to raise it."""


@dataclasses.dataclass(frozen=True)
class Limit:
    """One resource limit: ``name`` (environment variable DRAGFIT_MAX_<NAME>), default, unit, why."""

    name: str
    default: int
    unit: str
    why: str

    @property
    def variable(self) -> str:
        return f"DRAGFIT_MAX_{self.name.upper()}"

    def value(self) -> int:
        """Return the limit in force: the environment variable if set (a whole number > 0), else the default."""
        text = os.environ.get(self.variable)
        if text is None:
            return self.default
        try:
            value = int(float(text))
        except (ValueError, OverflowError):  # OverflowError: inf, 1e400
            raise InputError(f"{self.variable}={text!r}: expected a whole number > 0") from None
        if value <= 0:
            raise InputError(f"{self.variable}={text!r}: expected a whole number > 0")
        return value


#: Every limit, by name. Real use for scale: the Fig. 10 grid is 200 runs, simulate's default
#: step is 140 per period and converges in 10-40 periods, the paper's arm has 10 segments, the
#: largest bundled force file is 1.3 MB with lines of 300 bytes, manifests nest 4 levels, the
#: bundled 3-cycle sculling case's motion table has 9,013 rows.
LIMITS = {limit.name: limit for limit in (
    Limit("runs", 100_000, "runs", "sweep grid: the product of the axes' lengths"),
    Limit("steps", 10_000, "steps per period", "RK4 steps per gait period; the shape of every step is precomputed, "
                                             "about 40 KB a step: 10,000 steps take 0.5 GB"),
    Limit("cycles", 100_000, "periods", "gait periods a run may take before it gives up"),
    Limit("samples", 10_000_000, "steps", "steps per period x periods of one run whose time series is kept: "
                                         "allocated up front, 9 floats a step, 10 M steps = 0.7 GB"),
    Limit("segments", 100, "segments", "segments per arm (n_segments of a geometry, a table, a dataset)"),
    Limit("mesh_faces", 5_000_000, "triangles", "estimated faces of a generated arm mesh"),
    Limit("centreline_points", 100_000, "points", "points of an imported arm's centreline, on which every face "
                                                  "is placed; a CAD export samples it with hundreds"),
    Limit("cells", 20_000_000, "cells", "cells of a case's background block before snappyHexMesh refines it; "
                                        "the bundled rig's hold some 10,000, and a cell takes about 1 kB in OpenFOAM"),
    Limit("file_bytes", 1024 ** 3, "bytes", "size of one force file or dataset a reader accepts (read whole: "
                                            "about 2x its size in memory, parsed at 130-190 MB/s)"),
    Limit("line_bytes", 1024 ** 2, "bytes", "length of one line in a force file"),
    Limit("json_bytes", 64 * 1024 ** 2, "bytes", "size of a JSON file (table, manifest)"),
    Limit("json_depth", 64, "levels", "nesting depth of a JSON document"),
    Limit("ranks", 4096, "ranks", "MPI ranks of one campaign case (np): each is a solver process and a core its "
                                  "batch job books"),
    Limit("campaign_bytes", 1024 ** 2, "bytes", "size of a campaign file (TOML), read whole"),
    Limit("motion_rows", 1_000_000, "rows", "rows of a prescribed motion's table, about 52 bytes each, which OpenFOAM "
                                           "reads whole: the cycles times the rows of a cycle, more of them for a "
                                           "shorter ramp"),
)}


def limit(name: str) -> int:
    """Return the value in force of the limit ``name`` (see :data:`LIMITS`)."""
    return LIMITS[name].value()


def check(name: str, value: int, where: str, option: str | None = None, bound: int | None = None) -> None:
    """Raise LimitError if ``value`` exceeds the limit ``name``; the message names ``where`` and the remedy.

    ``option`` names the command-line option that sets this limit (then ``bound`` is its value,
    None for the default); without one the limit is the environment variable's or the default.
    """
    item = LIMITS[name]
    if option is None:
        bound = item.value()
    elif bound is None:
        bound = item.default
    if value > bound:
        how = f"raise it with {option} N" if option else f"raise it with the environment variable {item.variable}=N"
        raise LimitError(f"{where}: {value:,} {item.unit} exceeds the limit of {bound:,} ({item.why}); {how}")


#: Arm diameter and length bounds [m]: a sucker of 1e-6 m is still 1e9 float64 ulps wide, and
#: 1e3 m keeps every mesh coordinate and area (1e6 m^2) far from overflow.
MIN_SIZE, MAX_SIZE = 1e-6, 1e3

#: Angular speed bounds [rad/s]: one turn in 72 days to 1,600 turns a second, the paper's 0.7-2 rad/s
#: in the middle. Outside them a period, a time step or an end time under- or overflows (1e-300 rad/s
#: swam at V/L 1.9e-311; 1e300 wrote an end time of 1.6e-300 s; a frequency of 1e300 Hz overflowed).
MIN_RATE, MAX_RATE = 1e-6, 1e4


def check_rate(name: str, value: float, unit: str = "rad/s", factor: float = 1.0) -> float:
    """Return ``value`` if ``|value|`` [``unit``, ``factor`` rad/s each] lies in [MIN_RATE, MAX_RATE]; else
    ParameterError naming ``name`` (a zero or a sign is the caller's to refuse first)."""
    low, high = MIN_RATE / factor, MAX_RATE / factor
    if not low <= abs(value) <= high:
        raise ParameterError(name, f"{value:g} {unit}; expected {low:.3g} to {high:.3g} {unit} in magnitude (an "
                                   "angular speed of a sculling arm, far beyond the paper's on either side)")
    return value


def check_arm(params) -> None:
    """Raise LimitError if an ArmParameters would make more segments or mesh faces than the limits.

    The face estimate counts the lateral surface, 2 n_circumferential (n_axial_per_segment
    n_segments + 2), and 16 n_sucker_sides faces per sucker (both sides of each pair); the
    default arm is estimated at 12,736 for 10,552 generated.
    """
    for name, value in (("D", params.D), ("L", params.L)):
        if not MIN_SIZE <= value <= MAX_SIZE:  # beyond these the mesh's coordinates overflow or vanish
            raise InputError(f"{name}: {value:g} m; expected an arm size between {MIN_SIZE:g} m and {MAX_SIZE:g} m")
    check("segments", int(params.n_segments), "n_segments")
    faces = 2 * int(params.n_circumferential) * (int(params.n_axial_per_segment) * int(params.n_segments) + 2) \
        + 16 * int(params.n_sucker_pairs) * int(params.n_sucker_sides)
    check("mesh_faces", faces, "n_segments x n_axial_per_segment x n_circumferential (+ suckers)")


def check_lines(data: bytes, path, offset: int = 0) -> None:
    """Raise LimitError naming the line if a line of ``data`` is longer than the limit; reject NUL bytes.

    Scans with ``rfind`` in windows of the limit's length, so a file costs about one pass at
    memory speed whatever its number of lines (a line longer than the limit is a window of
    that many bytes without a newline).
    """
    size = limit("line_bytes")
    nul = data.find(b"\x00", offset)
    if nul >= 0:
        line = data.count(b"\n", 0, nul) + 1
        raise FormatError(f"{path}: line {line}: NUL byte at offset {nul}; expected a text force export")
    pos, end = offset, len(data)
    while end - pos > size:
        last = data.rfind(b"\n", pos, pos + size + 1)
        if last < 0:
            line = data.count(b"\n", 0, pos) + 1
            raise LimitError(f"{path}: line {line}: longer than the limit of {size:,} bytes (length of one line "
                             f"in a force file); raise it with the environment variable "
                             f"{LIMITS['line_bytes'].variable}=N")
        pos = last + 1
