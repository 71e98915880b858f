"""OpenFOAM ``forces`` function-object files (docs/formats.md), every fork and version, with restarts.

- ESI v1612-v2112 (v1912 is the Debian package): ``force.dat``/``moment.dat``, rows of a time
  and parenthesised vectors; the header ``# Time (total_x ...) (pressure_x ...) (viscous_x ...)``
  names them (a 4th ``porous`` group with ``porosity yes``). Binned ``forceBin.dat``: groups
  ``0:(total_x ...)`` per bin.
- ESI v2206+: the same names without parentheses, flat rows.
- Foundation 5-8 and 9+: ``forces.dat``, header ``forces(pressure viscous [porous])
  moments(...)``, rows of nested parentheses.

Columns are always named from the header, never by position. Files live in
``postProcessing/<object>/<startTime>/``; a restart writes a new ``<startTime>`` folder or, in
ESI, ``force_<startTime>.dat``; runs are applied in start-time order, a later run replacing the
earlier rows from its first time on. OpenFOAM writes kinematic forces (divided by rho) when
``rho rhoInf`` is not set; the files cannot tell, so the caller says so (``kinematic``).
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from dragfit.atomic import atomic_write
from dragfit.cfd._text import check_increasing, line_of, parse_numeric_block, read_text_bytes
from dragfit.cfd.raw import RawForces, make_table
from dragfit.errors import FormatError

NAME = "openfoam"
SUFFIXES = (".dat",)
#: file stems that hold integrated forces / moments / both (Foundation), and binned data
FORCE_STEMS = ("force", "moment", "forces", "forceBin", "momentBin")
_FILE = re.compile(r"^(?P<stem>force|moment|forces|forceBin|momentBin)(?:_(?P<start>[-+0-9.eE]+))?\.dat$")
_GROUP = re.compile(r"(?:(\d+):)?\(([^()]*)\)")
_FOUNDATION = re.compile(r"(forces|moments)\(([^()]*)\)")
_SPACES = bytes.maketrans(b"()\t", b"   ")
_PARTS = {"total": "", "pressure": "_pressure", "viscous": "_viscous", "porous": "_porous"}


def sniff(head: bytes) -> bool:
    """Return True if the first bytes look like an OpenFOAM forces file."""
    lines = [ln.strip() for ln in head.split(b"\n")[:40]]
    return bool(lines) and lines[0].startswith(b"#") and any(
        ln.startswith(b"#") and b"Time" in ln for ln in lines)


def _header(data: bytes, path: Path) -> tuple[str, str, int]:
    """Return ``(kind, names line, offset of the data)``: kind ``Force``/``Moment``/``Forces`` from line 1."""
    pos, names, kind = 0, None, ""
    while pos < len(data):
        end = data.find(b"\n", pos)
        end = len(data) if end < 0 else end + 1
        line = data[pos:end].decode("utf-8", "replace").strip()
        if line and not line.startswith("#"):
            break
        body = line.lstrip("#").strip()
        if body and not kind:
            kind = body.split()[0]
        if re.match(r"Time\b", body):
            names = body
        pos = end
    if names is None:
        raise FormatError(f"{path}: no '# Time ...' header line; expected the OpenFOAM forces header naming the columns")
    return kind, names, pos


def column_names(names_line: str, kind: str, path: Path) -> list[tuple[str, str, str]]:
    """Return ``(bin, quantity, component)`` for each data column after time, from the header line."""
    rest = names_line[len("Time"):].strip()
    base = "moment" if kind.lower().startswith("moment") else "force"
    found = _FOUNDATION.findall(rest)
    if found:  # Foundation: forces(pressure viscous porous) moments(...), each part a vector
        cols = []
        for group, parts in found:
            for part in parts.split():
                cols += [("", ("force" if group == "forces" else "moment") + _part(part, path), c) for c in "xyz"]
        return cols
    groups = _GROUP.findall(rest)
    tokens = [(b, t) for b, body in groups for t in body.split()] if groups else [("", t) for t in rest.split()]
    cols = []
    for bin_, token in tokens:
        match = re.fullmatch(r"(?:(\d+):)?([a-z]+)_([xyz])(?::(\d+))?", token)
        if not match:
            raise FormatError(f"{path}: header column {token!r}: expected names such as total_x, pressure_y, "
                              "viscous_z (ESI) or forces(pressure viscous) (Foundation)")
        b = bin_ or match[1] or match[4] or ""
        cols.append((b, base + _part(match[2], path), match[3]))
    return cols


def _part(part: str, path: Path) -> str:
    if part not in _PARTS:
        raise FormatError(f"{path}: header names a force part {part!r}; expected {', '.join(_PARTS)}")
    return _PARTS[part]


def read_file(path, digests: dict | None = None) -> tuple[np.ndarray, np.ndarray, list[tuple[str, str, str]], str]:
    """Return ``(time, values, columns, layout)`` of one file; time strictly increasing.

    time : (n_time,) float [s]; values : (n_time, n_column) float, as written (N or N/(kg/m^3)).
    """
    path = Path(path)
    data = read_text_bytes(path, digests)
    kind, names, start = _header(data, path)
    columns = column_names(names, kind, path)
    layout = "ESI v1612-v2112" if b"(" in data[start:start + 4096] else "ESI v2206+"
    if _FOUNDATION.search(names):
        layout = "Foundation"
    text = data.translate(_SPACES)  # one C pass: parentheses and tabs become field separators
    values = parse_numeric_block(text, len(columns) + 1, path, line_of(data, start), "numbers (time and components)",
                                 offset=start)
    if layout != "ESI v2206+":  # the count of numbers is right; now their grouping into vectors
        _check_vectors(data, start, len(columns), len(values), path)
    if not len(values):
        raise FormatError(f"{path}: header but no data rows; expected rows of a time and {len(columns)} numbers")
    time = values[:, 0]
    check_increasing(time, path, line_of(data, start), "increasing times within one file")
    return time, values[:, 1:], columns, layout


#: Bytes that separate numbers in a force row (blanks, line ends, parentheses), as a lookup table.
_SEPARATOR = np.zeros(256, dtype=bool)
_SEPARATOR[list(b" \t\r\n()")] = True


def _check_vectors(data: bytes, start: int, n_values: int, n_rows: int, path: Path, chunk: int = 1 << 23) -> None:
    """Raise FormatError naming the first row whose parenthesised vectors are not groups of three numbers.

    Parentheses become separators before parsing, so ``0.1 (1 2 3 4) (5 6) (7 8 9)`` passes the
    count of numbers per row; here every innermost ``( ... )`` must hold three numbers, and the
    file ``n_values / 3`` of them per row. Vectorised over windows of ``chunk`` bytes (about
    70 MB/s; memory a few times the window), so a large file costs one more pass, not a copy.
    """
    pos, groups = start, 0
    while pos < len(data):
        end = data.find(b"\n", min(pos + chunk, len(data) - 1))
        end = len(data) if end < 0 else end + 1
        window = np.frombuffer(data, np.uint8, end - pos, pos)
        separator = _SEPARATOR[window]
        first = ~separator  # the first byte of each number
        first[1:] &= separator[:-1]
        numbers = np.cumsum(first, dtype=np.int64)
        parens = np.flatnonzero((window == 40) | (window == 41))
        kinds = window[parens]
        inner = np.flatnonzero((kinds[:-1] == 40) & (kinds[1:] == 41))  # "(" then ")": an innermost group
        sizes = numbers[parens[inner + 1]] - numbers[parens[inner]]
        bad = np.flatnonzero(sizes != 3)
        if bad.size:
            line = line_of(data, pos + int(parens[inner[bad[0]]]))
            raise FormatError(f"{path}: line {line}: a vector of {int(sizes[bad[0]])} numbers; expected each "
                              "'( ... )' to hold three (x y z)")
        groups += inner.size
        pos = end
    if groups != n_rows * (n_values // 3):
        raise FormatError(f"{path}: {groups} vectors in {n_rows} rows; expected {n_values // 3} '(x y z)' per row")


def _start_of(path: Path, strict: bool = True) -> tuple[float, float]:
    """Return the order key of a file: (start-time folder, ``_<t>`` suffix or the folder time) [s].

    Both must be finite flow times >= 0: a folder ``nan`` or ``-1`` orders no restart.
    """
    try:
        folder = float(path.parent.name)
    except ValueError:
        if strict:
            raise FormatError(f"{path}: folder {path.parent.name!r} is not a start time; expected "
                              "postProcessing/<object>/<startTime>/ to order the restarts") from None
        folder = 0.0
    match = _FILE.match(path.name)
    start = float(match["start"]) if match and match["start"] else folder
    for what, value in (("folder", folder), ("start time", start)):
        if not (math.isfinite(value) and value >= 0):
            raise FormatError(f"{path}: {what} {value!r} is no start time; expected a flow time >= 0 [s] "
                              "(postProcessing/<object>/<startTime>/, force_<startTime>.dat)")
    return folder, start


def find_objects(root) -> dict[str, list[Path]]:
    """Return ``{function object name: [force files]}`` under a case, ``postProcessing`` or object folder."""
    root = Path(root)
    if (root / "postProcessing").is_dir():
        root = root / "postProcessing"
    objects: dict[str, list[Path]] = {}
    candidates = [p for p in root.rglob("*.dat") if _FILE.match(p.name)]
    for path in sorted(candidates):
        rel = path.relative_to(root).parts
        name = rel[0] if len(rel) >= 3 else root.name  # <object>/<startTime>/file, else root is the object
        objects.setdefault(name, []).append(path)
    return objects


#: Relative precision of a start time in a folder or file name [-]: OpenFOAM names times with
#: ``timePrecision`` significant digits, 6 by default, so a restart at 0.52359878 s is ``0.523599``.
START_PRECISION = 1e-5


def merge_runs(runs: list[tuple[Path, float, np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(time, values)`` of runs applied in order, each replacing earlier rows from its first time on.

    runs : ``(file, start time [s], time, values)`` in start-time order. A run whose first row
    lies before the start time its name declares (beyond the name's precision), or that starts
    where another starts (folders ``0`` and ``0.0``) with other data, contradicts the restart
    order and is refused; the same file twice (the same data) counts once.
    """
    time, values = np.empty(0), None
    previous = None
    for path, start, t, v in runs:
        if t[0] < start - START_PRECISION * max(abs(start), 1.0):
            raise FormatError(f"{path}: its first row is at t = {t[0]!r} s, before its start time {start!r} s; "
                              "expected a restart's rows to begin at its start time (a file of another run?)")
        if previous is not None and start == previous[1]:
            if np.array_equal(t, previous[2]) and np.array_equal(v, previous[3]):
                continue
            raise FormatError(f"{path}: starts at t = {start!r} s like {previous[0]}, with other data; expected one "
                              "run per start time (which one holds?)")
        previous = (path, start, t, v)
        if values is None:
            time, values = t, v
            continue
        keep = time < t[0]
        time, values = np.concatenate([time[keep], t]), np.concatenate([values[keep], v])
    return time, values


def read_object(name: str, files: list[Path], *, cumulative_bins: bool = False, hash_files: bool = True) -> RawForces:
    """Return the columns of one function object (all its restarts); zones ``name`` or ``name:bin<k>``."""
    by_stem: dict[str, list[Path]] = {}
    for path in files:
        by_stem.setdefault(_FILE.match(path.name)["stem"], []).append(path)
    columns: dict[tuple[str, str, str], np.ndarray] = {}
    time_ref, layouts, digests = None, set(), {}
    for stem, paths in sorted(by_stem.items()):
        runs, cols = [], None
        strict = len(paths) > 1
        for path in sorted(paths, key=lambda p: _start_of(p, strict)):
            t, v, c, layout = read_file(path, digests if hash_files else None)
            if cols is not None and c != cols:
                raise FormatError(f"{path}: columns differ from those of {paths[0]}; expected every restart of "
                                  f"{name}/{stem} to write the same columns")
            cols = c
            layouts.add(layout)
            runs.append((path, _start_of(path, strict)[1] if strict else float(t[0]), t, v))
        time, values = merge_runs(runs)
        if time_ref is None:
            time_ref = time
        elif not np.array_equal(time, time_ref):
            raise FormatError(f"{paths[0]}: times differ from the other files of function object {name!r}; "
                              "expected force and moment files written at the same times")
        if stem.endswith("Bin") and cumulative_bins:
            values = _uncumulate(values, cols, paths[0])
        for j, (bin_, quantity, component) in enumerate(cols):
            zone = f"{name}:bin{int(bin_) + 1}" if bin_ != "" else name
            columns[(zone, quantity, component)] = values[:, j]
    layout = " / ".join(sorted(layouts))
    return RawForces(table=make_table(time_ref, columns, source=f"function object {name!r}"), files=sorted(files),
                     format=NAME,
                     solver=f"OpenFOAM ({layout})", digests=digests)


def _uncumulate(values: np.ndarray, cols, source) -> np.ndarray:
    """Return per-bin values from running sums over the bins (``cumulative yes``); FormatError naming
    ``source`` if a bin is missing (each bin is its running sum less the one before: a gap would
    leave it without one, a ValueError once)."""
    bins = sorted({int(b) for b, _, _ in cols if b != ""})
    missing = sorted(set(range(bins[-1] + 1)) - set(bins)) if bins else []
    columns = {(b, q, c) for b, q, c in cols}
    absent = [(str(k), q, c) for k in bins for _, q, c in cols if (str(k), q, c) not in columns]
    if missing or absent:
        where = f"bins {missing}" if missing else f"bin {absent[0][0]}'s {absent[0][1]} {absent[0][2]}"
        raise FormatError(f"{source}: cumulative bins 0..{bins[-1]} lack {where}; expected every bin's running "
                          "sum (a bin is its sum less the one before)")
    out = values.copy()
    for j, (bin_, quantity, component) in enumerate(cols):
        if bin_ not in ("", "0"):
            prev = cols.index((str(int(bin_) - 1), quantity, component))
            out[:, j] = values[:, j] - values[:, prev]
    return out


def read(path, *, cumulative_bins: bool = False, hash_files: bool = True) -> list[RawForces]:
    """Return one :class:`RawForces` per function object found under ``path`` (case, postProcessing, object, file)."""
    path = Path(path)
    if path.is_file():
        name = path.parent.parent.name if _FILE.match(path.name) else path.stem
        return [read_object(name, [path], cumulative_bins=cumulative_bins, hash_files=hash_files)]
    objects = find_objects(path)
    if not objects:
        raise FormatError(f"{path}: no OpenFOAM force files; expected postProcessing/<object>/<startTime>/"
                          "force.dat (ESI), forces.dat (Foundation) or force_<t>.dat")
    return [read_object(name, files, cumulative_bins=cumulative_bins, hash_files=hash_files)
            for name, files in sorted(objects.items())]


def _vec(arr: np.ndarray, fmt) -> list[str]:
    return ["(" + " ".join(fmt(float(v)) for v in row) + ")" for row in arr]


def write(path, time, forces_by_zone: dict, *, pressure_by_zone: dict | None = None,
          moments_by_zone: dict | None = None, layout: str = "v1912", start_time: str | float = "0",
          object_name: str = "forces_{zone}", cofr=(0.0, 0.0, 0.0), number_format=repr) -> list[Path]:
    """Write one ``forces`` function object per zone under ``path/postProcessing``; return the files.

    time : (n_time,) float
        Times [s], increasing.
    forces_by_zone : {zone: (n_time, 3) float}
        Total force per zone (patch name, ``seg01``) [N, or N/(kg/m^3) for a kinematic case].
    pressure_by_zone : {zone: (n_time, 3) float}, optional
        Pressure part [N]; the viscous part is total - pressure (default: all pressure).
    moments_by_zone : {zone: (n_time, 3) float}, optional
        Total moment about ``cofr`` [N m] (default zero), written as pressure.
    layout : ``v1912`` (ESI v1612-v2112, parenthesised), ``v2206`` (ESI flat) or ``foundation`` (forces.dat).
    start_time : the ``<startTime>`` folder name, or a time [s] (a restart: write again with a later one).
    """
    time = np.asarray(time, dtype=float)
    written = []
    for zone, total in forces_by_zone.items():
        total = np.asarray(total, dtype=float).reshape(len(time), 3)
        pressure = np.asarray((pressure_by_zone or {}).get(zone, total), dtype=float).reshape(len(time), 3)
        moment = np.asarray((moments_by_zone or {}).get(zone, np.zeros((len(time), 3))), dtype=float)
        moment = moment.reshape(len(time), 3)
        start = start_time if isinstance(start_time, str) else repr(float(start_time))
        folder = Path(path) / "postProcessing" / object_name.format(zone=zone) / start
        folder.mkdir(parents=True, exist_ok=True)
        groups = {"Force": (total, pressure, total - pressure), "Moment": (moment, moment, moment - moment)}
        if layout == "foundation":
            written.append(_write_foundation(folder / "forces.dat", time, groups, cofr, number_format))
            continue
        for kind, parts in groups.items():
            written.append(_write_esi(folder / f"{kind.lower()}.dat", time, kind, parts, cofr, layout, number_format))
    return written


def _write_esi(path, time, kind, parts, cofr, layout, fmt) -> Path:
    names = [f"{p}_x {p}_y {p}_z" for p in ("total", "pressure", "viscous")]
    paren = layout == "v1912"
    if layout not in ("v1912", "v2206"):
        raise ValueError(f"layout {layout!r}: expected v1912, v2206 or foundation")
    with atomic_write(path) as out:
        out.write(f"# {kind}\n# CofR                : ({' '.join(fmt(float(c)) for c in cofr)})\n#\n")
        out.write("# Time" + "".join(f"\t({n})" if paren else f"\t{n}" for n in names) + "\n")
        vecs = [_vec(p, fmt) if paren else [" ".join(fmt(float(v)) for v in row) for row in p] for p in parts]
        sep = "\t" if paren else " "
        for i, t in enumerate(time):
            out.write(f"{fmt(float(t)):<16}" + "".join(sep + v[i] for v in vecs) + "\n")
    return Path(path)


def _write_foundation(path, time, groups, cofr, fmt) -> Path:
    (_, fp, fv), (_, mp, mv) = groups["Force"], groups["Moment"]
    with atomic_write(path) as out:
        out.write(f"# Force\n# CofR                : ({' '.join(fmt(float(c)) for c in cofr)})\n")
        out.write("# Time                forces(pressure viscous) moments(pressure viscous)\n")
        for i, t in enumerate(time):
            out.write(f"{fmt(float(t))}\t(({' '.join(fmt(float(v)) for v in fp[i])}) "
                      f"({' '.join(fmt(float(v)) for v in fv[i])})) "
                      f"(({' '.join(fmt(float(v)) for v in mp[i])}) ({' '.join(fmt(float(v)) for v in mv[i])}))\n")
    return Path(path)
