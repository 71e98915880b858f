"""Fluent report files (``*.out``) and legacy force-monitor history files (docs/formats.md).

A report file is a quoted title line, a redundant two-name line, then the column list in
parentheses, then space-separated rows. Column 0 is ``Iteration`` (steady) or ``Time Step``
(transient); ``flow-time`` may be anywhere. Transient files start with a time-step-0 row of
initial values (dropped); runs resumed from an older autosave repeat steps (the last
occurrence wins, rows sorted by step); numbered siblings ``name_2.out`` continue ``name.out``.
Legacy history files (``cd-1-history``) have two quoted lines and ``%.5e`` values.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd

from dragfit.atomic import atomic_write
from dragfit.cfd._text import line_of, parse_numeric_block, read_text_bytes
from dragfit.cfd.raw import RawForces, make_table
from dragfit.errors import FormatError

NAME = "fluent-report"
SUFFIXES = (".out",)
STEP_COLUMNS = ("Time Step", "Iteration")
TIME_COLUMNS = ("flow-time", "Flow Time", "flow time", "Flow-Time")
_QUOTED = re.compile(rb'"([^"]*)"')
_SIBLING = re.compile(r"^(?P<base>.+?)_(?P<n>\d+)$")


def sniff(head: bytes) -> bool:
    """Return True if the first bytes look like a Fluent report or history file."""
    first = head.lstrip(b"\xef\xbb\xbf").split(b"\n", 1)[0].strip()
    return first.startswith(b'"') and first.endswith(b'"')


def _header_blocks(data: bytes) -> list[tuple[int, int]]:
    """Return ``[(start, end)]`` byte ranges of header blocks (runs of lines starting with ``"`` or ``(``).

    Data rows hold neither character, so a one-byte search (memchr) finds every header line.
    """
    starts = []
    for marker in (b'"', b"("):
        pos = data.find(marker)
        while pos >= 0:
            line_start = data.rfind(b"\n", 0, pos) + 1
            if not data[line_start:pos].strip():
                starts.append(line_start)
            end = data.find(b"\n", pos)
            pos = -1 if end < 0 else data.find(marker, end)
    starts = sorted(set(starts))
    blocks: list[list[int]] = []
    for start in starts:
        end = data.find(b"\n", start)
        end = len(data) if end < 0 else end + 1
        if blocks and blocks[-1][1] == start:
            blocks[-1][1] = end
        else:
            blocks.append([start, end])
    return [tuple(b) for b in blocks]


def _step_spelling(name: str) -> str:
    """Return the step column's canonical name (:data:`STEP_COLUMNS`) for any spelling of it: Fluent
    versions and users write ``Timestep``, ``time-step``, ``TIME STEP``, ``iter``. ``Timestep`` once read
    as a report, the time-step-0 row of initial values kept as a sample."""
    key = "".join(ch for ch in name.lower() if ch.isalnum())
    return {"timestep": "Time Step", "iteration": "Iteration", "iter": "Iteration", "iterations": "Iteration"}.get(
        key, name)


def _columns(header: bytes, path: Path, line: int) -> list[str]:
    numbered = [(line + i, ln.strip()) for i, ln in enumerate(header.split(b"\n")) if ln.strip()]
    listed = [(n, ln) for n, ln in numbered if ln.startswith(b"(")]
    if listed:
        line, text = listed[-1]
        names = [n.decode("utf-8", "replace") for n in _QUOTED.findall(text)]
    elif len(numbered) >= 2:  # legacy history file: title, then the column names
        line, text = numbered[1]
        names = [n.decode("utf-8", "replace").replace(" etc..", "") for n in _QUOTED.findall(text)]
    else:
        raise FormatError(f"{path}: line {line}: header has no column list; expected a line "
                          '("Time Step" "report-1" ...) or a line of quoted column names')
    if len(names) < 2:
        raise FormatError(f"{path}: line {line}: header lists {names}; expected a step or time column and reports")
    names[0] = _step_spelling(names[0])
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise FormatError(f"{path}: line {line}: duplicate column names {duplicates}; expected unique report names")
    return names


def read_file(path, digests: dict | None = None) -> tuple[list[str], np.ndarray, list]:
    """Return ``(columns, values, lines)`` of one report file, rows in file order.

    values : (n_row, n_column) float; lines : one ``_RowLines`` per data block, the file line of
    each row for the error messages of the checks that come after.
    """
    path = Path(path)
    data = read_text_bytes(path, digests)
    blocks = _header_blocks(data)
    if not blocks or blocks[0][0] != 0:
        raise FormatError(f"{path}: line 1: expected a quoted title line (Fluent report file)")
    columns = _columns(data[blocks[0][0]:blocks[0][1]], path, 1)
    chunks, lines = [], []
    for i, (start, end) in enumerate(blocks):
        if i:
            again = _columns(data[start:end], path, line_of(data, start))
            if again != columns:
                raise FormatError(f"{path}: line {line_of(data, start)}: repeated header lists columns {again}; "
                                  f"expected the same columns as line 1 {columns}")
        stop = blocks[i + 1][0] if i + 1 < len(blocks) else len(data)
        first = line_of(data, end) if end < len(data) else line_of(data, len(data))
        block, offset = (data, end) if stop == len(data) else (data[end:stop], 0)
        values = parse_numeric_block(block, len(columns), path, first, offset=offset)
        chunks.append(values)
        lines.append(_RowLines(block, offset, first, len(values)))
    values = np.concatenate(chunks) if len(chunks) > 1 else chunks[0]
    if not len(values):
        raise FormatError(f"{path}: header but no data rows; expected rows of {len(columns)} numbers")
    return columns, values, lines


class _RowLines:
    """The file line of each row of one data block, worked out only when an error message needs it."""

    def __init__(self, block: bytes, offset: int, first: int, n: int):
        self.block, self.offset, self.first, self.n = block, offset, first, n

    def array(self) -> np.ndarray:
        lines = self.block[self.offset:].split(b"\n")
        offsets = [i for i, ln in enumerate(lines) if ln.strip()]  # blank lines are skipped by the parser
        return self.first + np.asarray(offsets[: self.n], dtype=int)


def sibling_key(path: Path) -> tuple[Path, str, int]:
    """Return ``(folder, base name, number)``: ``name_2.out`` -> (folder, "name", 2); ``name.out`` -> 1."""
    stem, suffix = path.stem if path.suffix else path.name, path.suffix
    match = _SIBLING.match(stem)
    if match:
        return path.parent, match["base"] + suffix, int(match["n"])
    return path.parent, stem + suffix, 1


def read(paths, *, hash_files: bool = True) -> RawForces:
    """Return the report columns of one report (a file and its numbered siblings, in order).

    Transient (``Time Step``): the time-step-0 row is dropped, repeated steps keep their last
    occurrence, rows are sorted by step, and the time is the ``flow-time`` column, which must
    increase with the step. Steady (``Iteration``): the last iteration, as one sample at t = 0.
    ``hash_files`` records each file's sha256 (from the bytes already read) in ``digests``.
    """
    paths = [Path(p) for p in ([paths] if isinstance(paths, (str, Path)) else paths)]
    columns = None
    stacks, lines, digests = [], [], {}
    for path in paths:
        cols, values, rows = read_file(path, digests if hash_files else None)
        if columns is None:
            columns = cols
        elif cols != columns:
            raise FormatError(f"{path}: columns {cols} differ from those of {paths[0]} {columns}; expected numbered "
                              "siblings of one report to list the same columns")
        stacks.append(values)
        lines.append(rows)
    values = np.concatenate(stacks) if len(stacks) > 1 else stacks[0]
    step_name = columns[0]
    time_name = next((c for c in columns if c in TIME_COLUMNS), None)
    if step_name == "Time Step" or (time_name is not None and step_name not in STEP_COLUMNS):
        table = _transient(paths, columns, values, lines, time_name)
    else:
        table = _steady(columns, values, time_name, paths[0])
    return RawForces(table=table, files=paths, format=NAME, solver="Fluent", digests=digests)


def _where(paths, lines, row: int) -> str:
    """Return ``file: line N`` of a row of the concatenated values."""
    for path, per_file in zip(paths, lines):
        for chunk in per_file:
            if row < chunk.n:
                return f"{path}: line {int(chunk.array()[row])}"
            row -= chunk.n
    return str(paths[0])


def _transient(paths, columns, values, lines, time_name) -> pd.DataFrame:
    where = paths[0] if len(paths) == 1 else f"{paths[0]} (+{len(paths) - 1} siblings)"
    if time_name is None:
        raise FormatError(f"{where}: transient report without a 'flow-time' column; expected one of "
                          f"{list(TIME_COLUMNS)} for the time axis")
    legacy = columns[0] not in STEP_COLUMNS  # legacy history file: "Flow Time" first; there is no step
    t_col = columns.index(time_name)
    step = values[:, t_col] if legacy else values[:, 0]
    rows = np.arange(len(values))
    if not legacy:
        rows = rows[step != 0]  # the time-step-0 row holds initial values, not a solution
        _check_repeats(paths, lines, step, values[:, t_col], rows)
    if legacy:  # no step: nothing tells a restart's repeated time from a shuffled or doubled row
        back = np.flatnonzero(np.diff(step) <= 0)
        if back.size:
            i = int(back[0]) + 1
            raise FormatError(f"{_where(paths, lines, i)}: flow time {float(step[i])!r} does not exceed "
                              f"{float(step[i - 1])!r} of the row before; expected a history without a step column "
                              "to increase in time (unsorted or repeated times)")
    if np.any(np.diff(step[rows]) <= 0):  # restarts: the last occurrence of a step wins, sorted by step
        order = np.lexsort((-rows, step[rows]))
        sorted_rows = rows[order]
        first_of_step = np.r_[True, np.diff(step[sorted_rows]) != 0]
        rows = sorted_rows[first_of_step]
    time = values[rows, t_col]
    back = np.flatnonzero(np.diff(time) <= 0)
    if back.size:
        i = rows[back[0] + 1]
        raise FormatError(f"{_where(paths, lines, int(i))}: flow time {float(values[i, t_col])!r} at step "
                          f"{float(step[i]):g} does not exceed {float(values[rows[back[0]], t_col])!r} of the step "
                          "before; expected time to increase with the step index (a restart repeats steps)")
    reports = [c for c in columns[int(not legacy):] if c != time_name]
    picked = _take(values, rows, [columns.index(c) for c in reports])
    return make_table(time, picked, [(c, "", "") for c in reports], source=where)


#: How far a repeated step's flow times may part [-]: the report writes 7 to 12 digits of the same time.
REPEAT_RTOL = 1e-6


def _check_repeats(paths, lines, step, time, rows) -> None:
    """Raise FormatError if a step that occurs more than once (a restart, a numbered sibling) does not
    repeat its flow time: the same step at another time is another run, not this one resumed."""
    order = np.lexsort((rows, step[rows]))
    ordered = rows[order]
    same = np.flatnonzero(np.diff(step[ordered]) == 0)
    scale = max(1.0, float(np.max(np.abs(time[rows])))) if rows.size else 1.0
    for k in same:
        first, again = int(ordered[k]), int(ordered[k + 1])
        if abs(time[again] - time[first]) > REPEAT_RTOL * scale:
            raise FormatError(f"{_where(paths, lines, again)}: step {float(step[again]):g} at flow time "
                              f"{float(time[again])!r}, but {_where(paths, lines, first)} has it at "
                              f"{float(time[first])!r}; expected a repeated step (a restart) at its own time")


def _take(values: np.ndarray, rows: np.ndarray, cols: list[int]) -> np.ndarray:
    """Return ``values[rows][:, cols]``, as a view when both are contiguous ranges (the usual file)."""
    def span(index):
        index = np.asarray(index)
        if index.size and np.array_equal(index, np.arange(index[0], index[0] + index.size)):
            return slice(int(index[0]), int(index[0]) + index.size)
        return None
    r, c = span(rows), span(cols)
    if r is not None and c is not None:
        return values[r, c]
    return values[np.ix_(rows, cols)]


def _steady(columns, values, time_name, source) -> pd.DataFrame:
    last = values[np.argmax(values[:, 0])]  # the converged (highest) iteration
    reports = [c for c in columns[1:] if c != time_name]
    return make_table([0.0], {(c, "", ""): last[[columns.index(c)]] for c in reports}, source=source)


def write(path, time, forces_by_zone: dict, *, moments_by_zone: dict | None = None, steps=None,
          name: str = "f{c}-{zone}", moment_name: str = "m{c}-{zone}", title: str | None = None,
          initial_row: bool = True, number_format=repr) -> Path:
    """Write a transient Fluent report file with one column per zone and component; return the path.

    time : (n_time,) float
        Flow times [s], increasing.
    forces_by_zone : {zone: (n_time, 3) float}
        Force on each zone [N]; columns are named ``name.format(c=x|y|z, zone=zone)``
        (``fx-seg01``). ``moments_by_zone`` likewise [N m].
    steps : (n_time,) int, optional
        Time-step indices (default 1..n_time). ``initial_row`` writes the step-0 row Fluent writes.
    number_format : callable float -> str (default ``repr``, the shortest round-trip form).
    """
    time = np.asarray(time, dtype=float)
    steps = np.arange(1, len(time) + 1) if steps is None else np.asarray(steps)
    cols, series = [], []
    for pattern, mapping in ((name, forces_by_zone), (moment_name, moments_by_zone or {})):
        for zone, arr in mapping.items():
            arr = np.asarray(arr, dtype=float).reshape(len(time), 3)
            for j, c in enumerate("xyz"):
                cols.append(pattern.format(c=c, zone=zone))
                series.append(arr[:, j])
    names = ["Time Step", *cols, "flow-time"]
    with atomic_write(path) as out:
        out.write(f'"{title or Path(path).stem}"\n')
        out.write(f'"Time Step" "{cols[0]}{" etc.." if len(cols) > 1 else ""}"\n')
        out.write("(" + " ".join(f'"{n}"' for n in names) + ")\n")
        if initial_row:
            out.write("0 " + " ".join("0" for _ in cols) + " 0\n")
        for i in range(len(time)):
            out.write(" ".join([str(int(steps[i])), *(number_format(float(s[i])) for s in series),
                                number_format(float(time[i]))]) + "\n")
    return Path(path)
