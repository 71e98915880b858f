"""Shared text handling of the readers: whole-file bytes, line endings, numeric blocks.

Numeric blocks go through pandas' C parser in one call; only when that parse shows a problem
(text, NaN/inf, a short or long row) do we walk the lines in Python, to name the first bad one.
"""

from __future__ import annotations

import hashlib
import io
import math
import re
import threading
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from dragfit import inputs
from dragfit.errors import FormatError
from dragfit.limits import check_lines

_NON_SPACE = re.compile(rb"\S")
_TABS = bytes.maketrans(b"\t", b" ")


def read_head(path: Path, size: int = 8192) -> bytes:
    """Return the first ``size`` bytes of a text file (LF endings); reject empty and binary files."""
    head = inputs.read_head(path, "a force file", size)
    _check_text(head, head, path)
    return head.replace(b"\r\n", b"\n").replace(b"\r", b"\n")


def _check_text(data: bytes, head: bytes, path: Path) -> None:
    if _NON_SPACE.search(data) is None:  # a search, not data.strip(): no copy of a large file
        raise FormatError(f"{path}: empty file; expected a force export")
    if b"\x00" in head or _undecodable(head):
        raise FormatError(f"{path}: binary data; expected a text force export")


class Digest:
    """The sha256 of a file's bytes, computed in a thread while the caller parses them.

    hashlib releases the GIL on large buffers, so on two cores the hash costs almost nothing
    (measured: parse + hash of 100 MB 0.54 s in turn, 0.45 s overlapped).
    """

    def __init__(self, data: bytes):
        self._value: str | None = None
        self._thread = threading.Thread(target=self._run, args=(data,), daemon=True)
        self._thread.start()

    def _run(self, data: bytes) -> None:
        self._value = hashlib.sha256(data).hexdigest()

    def result(self) -> str:
        """Return the hex digest, waiting for the thread if it is still hashing."""
        self._thread.join()
        return self._value


def read_text_bytes(path: Path, digests: dict | None = None) -> bytes:
    """Return the file's bytes with CRLF/CR turned into LF; reject empty, binary and oversized files.

    ``digests``, if given, receives ``{path: Digest}`` of the bytes as stored, so that the
    inputs' hashes cost no second read (``Digest.result()`` gives the hex sha256). The size is
    checked before reading (:mod:`dragfit.inputs`, which also refuses a pipe or a device) and the
    line lengths before parsing (:mod:`dragfit.limits`), so a huge file or a line of millions of
    fields is refused instead of held and tokenised.
    """
    data = inputs.read_bytes(path, "a force file")
    _check_text(data, data[:4096], path)
    check_lines(data, path)
    if digests is not None:
        digests[Path(path)] = Digest(data)
    if b"\r" in data:
        data = data.replace(b"\r\n", b"\n").replace(b"\r", b"\n")
    return data


def _undecodable(head: bytes) -> bool:
    try:
        head.decode("utf-8")
    except UnicodeDecodeError as exc:
        return exc.start < len(head) - 4  # a multi-byte character cut by the 4 KiB window is fine
    return False


def line_of(data: bytes, offset: int) -> int:
    """Return the 1-based line number of byte ``offset``."""
    return data.count(b"\n", 0, offset) + 1


def check_increasing(time, path: Path, first_line: int, expected: str = "strictly increasing times") -> None:
    """Raise FormatError naming the first data line whose time does not exceed the one before.

    time : (n,) float
        The time column [s]; ``first_line`` is the file line of ``time[0]``.
    """
    back = np.flatnonzero(np.diff(time) <= 0)
    if back.size:
        k = int(back[0])
        raise FormatError(f"{path}: line {first_line + k + 1}: time {float(time[k + 1])!r} does not exceed "
                          f"{float(time[k])!r}; expected {expected}")


def parse_numeric_block(block: bytes, ncol: int, path: Path, first_line: int, what: str = "values",
                        sep: str = r"\s+", offset: int = 0) -> np.ndarray:
    r"""Return ``(n_row, ncol)`` float of whitespace-separated numbers; FormatError names the first bad line.

    block : the data lines (LF endings), from byte ``offset`` on (an offset spares a copy of a large
    file's tail); ``first_line`` is the file line number of the first of them.
    Whitespace-separated blocks are tried with pandas' fastest tokenizer first, a single space
    (Fluent writes single spaces), then a single space that skips runs of spaces (tabs mapped to
    spaces: OpenFOAM's padded times), then ``\s+``; a layout that does not fit an attempt fails
    on its first row, so the attempts cost little. Whatever still fails is walked line by line
    to name the first bad line.
    """
    if _NON_SPACE.search(block, offset) is None:
        return np.empty((0, ncol))
    attempts = _attempts(block, offset) if sep == r"\s+" else [(sep, False)]
    for attempt, skip in attempts:
        if skip and block.find(b"\t", offset) >= 0:
            text, start = block[offset:].translate(_TABS), 0
        else:
            text, start = block, offset
        values = _read_block(text, start, ncol, attempt, skip)
        if values is not None:
            return values
    _raise_first_bad_line(block[offset:], ncol, path, first_line, what, None if sep == r"\s+" else sep.encode())
    raise FormatError(f"{path}: line {first_line}: unreadable numeric block; expected {ncol} {what} per row")


def _attempts(block: bytes, offset: int) -> list[tuple[str, bool]]:
    """Return the tokenizers to try, fastest first, as far as the first line shows which can work."""
    while block[offset:offset + 1] == b"\n":
        offset += 1
    end = block.find(b"\n", offset)
    first = block[offset: end if end >= 0 else len(block)]
    if first.startswith((b" ", b"\t")):
        return [(r"\s+", False)]
    if b"\t" in first or b"  " in first or first.endswith(b" "):
        return [(" ", True), (r"\s+", False)]
    return [(" ", False), (" ", True), (r"\s+", False)]


def _read_block(block: bytes, offset: int, ncol: int, sep: str, skip_spaces: bool) -> np.ndarray | None:
    """Return the parsed block if every field is a finite number in exactly ``ncol`` columns, else None.

    A row with more fields than ``ncol`` is a ParserError, or for the first row a ParserWarning
    (pandas would drop the extra fields): both count as failures here, never as data.
    """
    stream = io.BytesIO(block)  # shares the bytes; seeking spares a copy of the tail
    stream.seek(offset)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", pd.errors.ParserWarning)
            # measured: no dtype= and the default chunked tokenizer are the fastest (dtype=float64 and
            # low_memory=False both cost more than the int-to-float copy they save)
            frame = pd.read_csv(stream, sep=sep, header=None, names=range(ncol), engine="c",
                                skip_blank_lines=True, index_col=False, skipinitialspace=skip_spaces)
    except (ValueError, pd.errors.ParserError, pd.errors.ParserWarning):
        return None  # a short or a long row: the slow path names it
    if not all(dtype.kind in "fiu" for dtype in frame.dtypes):
        return None  # text somewhere in a column
    values = frame.to_numpy(dtype=np.float64)
    return values if values.shape[1] == ncol and np.isfinite(values).all() else None


def _raise_first_bad_line(block: bytes, ncol: int, path: Path, first_line: int, what: str,
                          sep: bytes | None) -> None:
    lines = block.split(b"\n")
    last = len(lines) - 1
    while last >= 0 and not lines[last].strip():
        last -= 1
    for i, raw in enumerate(lines[: last + 1]):
        fields = [f.strip() for f in raw.split(sep)] if sep else raw.split()
        if not raw.strip():
            continue
        where = f"{path}: line {first_line + i}"
        text = raw.decode("utf-8", "replace").strip()
        if len(fields) != ncol:
            kind = "truncated last row" if i == last and len(fields) < ncol else "row"
            raise FormatError(f"{where}: {kind} has {len(fields)} {what}, expected {ncol}: {text[:80]!r}")
        for field in fields:
            try:
                value = float(field)
            except ValueError:
                raise FormatError(f"{where}: {field.decode('utf-8', 'replace')!r} is not a number; "
                                  f"expected {ncol} numeric {what}") from None
            if not math.isfinite(value):
                raise FormatError(f"{where}: {field.decode()!r}: expected a finite number (NaN/inf found)")
